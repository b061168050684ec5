"""Uncertainty studies (``hipwear.study``) on the command line and in the service.

``hipwear study [FILE] --vary 'PATH~DIST' ... --samples N --seed S --out DIR`` checks the study,
draws its samples and runs them locally, batched (``kernels.batch.run_designs``); DIR gets
samples.csv, samples.parquet, study.json, the figures and report.html. ``POST /studies``
(``routes/studies.py``) checks and draws the same way and queues the samples as the points of a
sweep (``store.create_study``), so any worker claims them in batches and a killed worker costs
only its batch, which resumes from its checkpoint; the result is computed from the points'
final series by the same ``hipwear.study.finish``.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

from pydantic import ValidationError

from hipwear.schemas.study import StudyCreate, StudyError, parse_vary

#: Keys of a study file (the body of POST /studies, as examples/study.json).
STUDY_KEYS = set(StudyCreate.model_fields)


class _Cli:
    """What ``hipwear study`` takes from ``cli.py`` (which imports this module): its bad-input
    exception (exit 2), its output-directory helper and its failure status."""

    bad_input: type[Exception] = ValueError
    output_dir: Callable[[str], Path] = Path
    exit_failed: int = 1


def _bad(msg: str) -> Exception:
    return _Cli.bad_input(msg)


def _read(path: str, what: str) -> dict:
    try:
        data = json.loads(Path(path).read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as err:
        raise _bad(f"{what} {path}: cannot be read as JSON ({err})") from None
    if not isinstance(data, dict):
        raise _bad(f"{what} {path}: must be a JSON object")
    return data


def study_from_args(args: argparse.Namespace) -> StudyCreate:
    """The study of ``hipwear study``: FILE is a study file (keys of ``StudyCreate``) or a
    base job spec; the options add to it or replace its values."""
    data: dict[str, Any] = {}
    if args.spec is not None:
        raw = _read(args.spec, "study file")
        data = dict(raw) if "base" in raw or "vary" in raw else {"base": raw}
    vary = dict(data.get("vary") or {})
    try:
        for item in args.vary or []:
            path, dist = parse_vary(item)
            vary[path] = dist
    except StudyError as err:
        raise _bad(str(err)) from None
    data["vary"] = vary
    if args.calibration is not None:
        data["calibration"] = _read(args.calibration, "calibration file")
    for key in ("samples", "seed", "method", "name"):
        if getattr(args, key, None) is not None:
            data[key] = getattr(args, key)
    if args.indices:
        data["indices"] = True
    if args.out_of_range is not None:
        data["out_of_range"] = args.out_of_range
    try:
        return StudyCreate.model_validate(data)
    except ValidationError as err:
        from hipwear.api import format_validation_error

        raise _bad(
            format_validation_error(err).replace("invalid job spec", "invalid study")
        ) from None


def _loc_for_cli(loc: str) -> str:
    """A study error's field as the command line names it (``--vary PATH``, ``--samples``)."""
    if loc.startswith("vary."):
        return f"--vary {loc.removeprefix('vary.')}"
    if loc == "vary" or loc.startswith("vary ("):  # nothing varied; a sample's spec invalid
        return f"--{loc}"
    if loc in ("samples", "seed", "indices"):
        return f"--{loc}"
    if loc.startswith("calibration"):
        return f"--calibration ({loc})"
    return loc


def cmd_study(args: argparse.Namespace) -> int:
    """Draw and run a study locally; DIR/samples.csv, samples.parquet, study.json, report.html."""
    import hipwear.study as hs
    from hipwear.api import Limits, SpecError

    from .config import Settings

    body = study_from_args(args)
    try:
        _, d, specs = hs.prepare(body)
    except StudyError as err:
        raise _bad(f"{_loc_for_cli(err.loc)}: {err.msg}") from None
    settings = Settings()
    limits: Limits | bool = (
        False
        if args.no_limits
        else Limits(max_memory_mb=settings.max_job_memory_mb, max_cpu_s=settings.max_job_cpu_s)
    )
    if args.batch is not None and args.batch < 1:
        raise _bad(f"--batch must be at least 1, got {args.batch}")
    out = _Cli.output_dir(args.out)
    bar = None
    tick = None
    if not args.quiet:
        from tqdm.auto import tqdm

        from hipwear.kernels.schedule import schedule_for

        total = sum(len(schedule_for(s.to_kernel_inputs())) for s in specs)
        bar = tqdm(total=total, unit="update", dynamic_ncols=True, desc=f"{len(specs)} samples")

        def tick(report) -> None:
            bar.update(1)

    from hipwear.kernels.runtime import RuntimeConfigError

    try:
        res = hs.run_study(
            body, arch=args.arch, batch_size=args.batch, limits=limits, on_update=tick
        )
    except SpecError as err:
        raise _bad(f"{err} (or pass --no-limits)") from None
    except RuntimeConfigError as err:
        sys.stderr.write(f"hipwear: {err}\n")
        return _Cli.exit_failed
    finally:
        if bar is not None:
            bar.close()
    res.write(out)
    failed = sum(1 for s in res.status if s != "succeeded")
    wear = res.stats["outcomes"].get("wear_rate_mm3_per_mc")
    line = (
        f"; wear rate mean {wear['mean']:.4g} mm^3/Mc, p5-p95 {wear['p5']:.4g}-{wear['p95']:.4g}"
        if wear
        else ""
    )
    sys.stdout.write(
        f"hipwear study: {len(res.status)} designs in batches of at most "
        f"{res.meta['batch_size']} in {res.meta['wall_s']:.1f} s, {failed} failed{line}; files "
        f"in {out}/: samples.csv samples.parquet study.json report.html\n"
    )
    return _Cli.exit_failed if failed else 0


def register(sub, bad_input: type[Exception], output_dir, exit_failed: int) -> None:
    """Add ``study`` to the ``hipwear`` subparsers (with the CLI's error type, output-directory
    helper and failure status)."""
    _Cli.bad_input, _Cli.output_dir, _Cli.exit_failed = bad_input, output_dir, exit_failed
    p = sub.add_parser(
        "study", help="Monte Carlo / Latin hypercube / Sobol study over a spec, with statistics"
    )
    p.add_argument(
        "spec",
        nargs="?",
        help="a study file (name, base, vary, samples, ...: the body of POST /studies, like "
        "examples/study.json) or a base job spec JSON file (default: the paper's case)",
    )
    p.add_argument(
        "--vary",
        action="append",
        metavar="PATH~DIST",
        help="a field and its distribution: normal(MEAN,SD), lognormal(MU,SIGMA), "
        "uniform(LOW,HIGH), truncnorm(MEAN,SD,LOW,HIGH), triangular(LOW,MODE,HIGH), "
        "choice(V1,V2,...); e.g. 'bearing.inclination_deg~normal(45,5)'",
    )
    p.add_argument(
        "--calibration",
        metavar="FILE",
        help="a calibration.json: its estimates vary as a multivariate normal",
    )
    p.add_argument("--samples", type=int, metavar="N", help="samples (default 100)")
    p.add_argument("--seed", type=int, metavar="S", help="seed (default 0)")
    p.add_argument("--method", choices=["monte_carlo", "latin_hypercube", "sobol"], help="sampling")
    p.add_argument(
        "--indices",
        action="store_true",
        help="Sobol first-order and total indices (SALib's Saltelli scheme: N (k+2) runs)",
    )
    p.add_argument(
        "--out-of-range",
        choices=["truncate", "reject"],
        help="a sample outside its field's range: truncate the distribution, or reject the "
        "study (default)",
    )
    p.add_argument("--name", help="a label for the study")
    p.add_argument("--out", required=True, metavar="DIR", help="output directory")
    p.add_argument("--batch", type=int, metavar="N", help="most designs per batch")
    p.add_argument("--arch", choices=["cpu", "cuda"], default="cpu", help="Taichi backend")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--no-limits", action="store_true", help="run samples over the cost limits")
    p.set_defaults(func=cmd_study)


# -- the service: a study is a sweep whose points are its samples ----------------------------

#: The key of a job's sweep point that holds its sample's index.
SAMPLE_KEY = "sample"
ACTIVE = ("queued", "running")


def create(
    body: StudyCreate, settings, store, queue, owner: str | None, idem=None
) -> tuple[str, bool]:
    """Check and draw the study, admit every sample's spec (limits, cost, quota), and queue
    the samples as the points of one sweep; (study id, replayed). Nothing is stored when any
    check fails."""
    import hipwear.study as hs

    from . import admission
    from .errors import SpecRejectedError

    try:
        _, d, specs = hs.prepare(body, settings.max_study_runs)
    except StudyError as err:
        raise SpecRejectedError(
            [{"loc": f"body.{err.loc}", "msg": err.msg, "value": err.value}]
        ) from None
    errors: list[dict] = []
    for i, spec in enumerate(specs):
        errors += admission.spec_errors(spec, settings, prefix=f"body.base (sample {i})")
        if errors:
            break  # the samples share the base: the first one names what is over
    if errors:
        raise SpecRejectedError(errors)
    admission.check_quota(store, owner, len(specs), settings, study=True)
    points = [
        ({SAMPLE_KEY: i, **hs.sample_point(d, i)}, s.model_dump_json(), s.schedule.cycles)
        for i, s in enumerate(specs)
    ]
    grid = {p: [float(v) for v in d.values[:, j]] for j, p in enumerate(d.paths)}
    study_id, job_ids, replayed = store.create_sweep(
        owner=owner,
        name=body.name,
        base_json=body.base.model_dump_json(),
        grid=grid,
        points=points,
        idempotency=idem,
        study=body.model_dump_json(),
    )
    if not replayed:
        queue.submit(job_ids, store)
    return study_id, replayed


def _latest(store, study_id: str) -> tuple[StudyCreate, Any, dict[int, Any]]:
    """(request, sweep, the latest job of every sample)."""
    sweep, request = store.get_study_request(study_id)
    jobs, _ = store.list_jobs(sweep_id=study_id, limit=10**7)
    latest: dict[int, Any] = {}
    for job in jobs:  # oldest first: a resumed sample's new job wins
        latest[int((job.sweep_point or {})[SAMPLE_KEY])] = job
    return StudyCreate.model_validate_json(request), sweep, latest


def public(store, study_id: str, owner: str | None):
    """``StudyPublic`` of the study: the status of each sample's latest job, the progress."""
    from datetime import UTC, datetime

    from hipwear.schemas.study import StudyPublic

    store.get_study_request(study_id, owner)  # 404 for another owner's study
    body, sweep, latest = _latest(store, study_id)
    counts: dict[str, int] = {}
    for job in latest.values():
        counts[job.status.value] = counts.get(job.status.value, 0) + 1
    total = sum(j.cycles_total for j in latest.values()) or 1
    done = sum(
        j.cycles_total if j.status.value == "succeeded" else j.cycles_done for j in latest.values()
    )
    return StudyPublic(
        id=study_id,
        name=sweep.name,
        created_at=datetime.fromtimestamp(sweep.created_at, UTC),
        n_runs=sweep.n_points,
        status_counts=counts,
        samples_done=sum(1 for j in latest.values() if j.has_result),
        progress=done / total,
        finished=not any(j.status.value in ACTIVE for j in latest.values()),
        request=body,
    )


def cancel(store, study_id: str, owner: str | None) -> None:
    """Cancel every queued or running sample (a running batch stops at its next update)."""
    from .errors import JobConflictError

    store.get_study_request(study_id, owner)
    _, _, latest = _latest(store, study_id)
    for job in latest.values():
        if job.status.value in ACTIVE:
            try:
                store.request_cancel(job.id, owner)
            except JobConflictError:
                pass  # it finished meanwhile


def resume(settings, store, queue, study_id: str, owner: str | None) -> int:
    """Queue again every sample whose latest job was cancelled or failed (a new job of the
    same spec in the same sweep); the number queued. A sample that succeeded is not rerun."""
    from . import admission

    sweep, _ = store.get_study_request(study_id, owner)
    _, _, latest = _latest(store, study_id)
    again = [j for j in latest.values() if j.status.value in ("cancelled", "failed")]
    if not again:
        return 0
    admission.check_quota(store, owner, len(again), settings, study=True)
    points = []
    for j in again:
        spec_json = store.get_spec_json(j.id)
        points.append((j.sweep_point, spec_json, j.cycles_total))
    ids = store.add_sweep_jobs(study_id, owner, sweep.name, points)
    queue.submit(ids, store)
    return len(ids)


def result(store, study_id: str, owner: str | None):
    """The study's ``StudyResult`` from its samples' stored series; ``JobConflictError``
    (409) while a sample is queued or running. Failed or cancelled samples count as failed."""
    import numpy as np

    import hipwear.study as hs
    from hipwear.schemas.study import check_study

    from .errors import JobConflictError

    store.get_study_request(study_id, owner)
    body, sweep, latest = _latest(store, study_id)
    active = [j for j in latest.values() if j.status.value in ACTIVE]
    if active:
        raise JobConflictError(
            study_id,
            f"Study {study_id} has {len(active)} of {len(latest)} samples still queued or "
            "running; its result comes when none is.",
        )
    plan = check_study(body, max(len(latest), 1))
    n = sweep.n_points
    values = np.array(
        [[latest[i].sweep_point[f.path] for f in plan.factors] for i in range(n)], dtype=float
    )
    problem = None
    if body.indices:
        problem = {
            "num_vars": len(plan.factors),
            "names": [f.path for f in plan.factors],
            "bounds": [[0.0, 1.0]] * len(plan.factors),
        }
    d = hs.Draw(plan, values, problem)
    specs = hs.sample_specs(body, d)
    done = store.final_series([j.id for j in latest.values() if j.has_result])
    series: list[Any] = []
    for i in range(n):
        job = latest[i]
        if job.id in done:
            series.append(done[job.id])
        else:
            series.append(job.error or job.status.value)
    return hs.finish(body, d, specs, series, {"study_id": study_id, "n_runs": n})
