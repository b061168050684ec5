"""``hipwear`` command line: ``run`` simulates one job locally and writes its result files.

Bad input (an invalid spec, an unreadable file) exits with status 2 and the validation message,
never a traceback. ``kernels`` (and so Taichi) is imported only by the subcommands that simulate.
"""

from __future__ import annotations

import argparse
import json
import logging
import sys
import time
from pathlib import Path

from pydantic import ValidationError

from schemas import JobSpec
from schemas.results import SERIES_UNITS

from .export import obj_text, series_csv, vtu_bytes

logger = logging.getLogger(__name__)

EXIT_BAD_INPUT = 2
EXIT_FAILED = 1


class BadInput(Exception):
    """Input the user must fix; its message is shown as it is."""


def format_validation_error(err: ValidationError) -> str:
    """One line per problem: the field path, the message and the bad value."""
    lines = []
    for e in err.errors():
        loc = ".".join(str(p) for p in e["loc"]) or "(spec)"
        value = e.get("input")
        shown = json.dumps(value) if isinstance(value, int | float | str | bool) else None
        msg = e["msg"].removeprefix("Value error, ")
        lines.append(f"{loc}: {msg}" + (f" (got {shown})" if shown is not None else ""))
    return "invalid job spec:\n  " + "\n  ".join(lines)


def load_spec(path: str | None, overrides: dict) -> JobSpec:
    """The job spec from an optional JSON file, with command-line overrides applied."""
    data: dict = {}
    if path is not None:
        try:
            data = json.loads(Path(path).read_text())
        except OSError as err:
            raise BadInput(f"cannot read spec file {path}: {err.strerror}") from err
        except json.JSONDecodeError as err:
            raise BadInput(f"spec file {path} is not valid JSON: {err}") from err
        if not isinstance(data, dict):
            raise BadInput(f"spec file {path} must hold a JSON object, not {type(data).__name__}")
    for dotted, value in overrides.items():
        if value is None:
            continue
        node = data
        *parents, leaf = dotted.split(".")
        for p in parents:
            child = node.setdefault(p, {})
            if not isinstance(child, dict):
                raise BadInput(f"spec key {p} must be an object to set {dotted}")
            node = child
        node[leaf] = value
    try:
        return JobSpec.model_validate(data)
    except ValidationError as err:
        raise BadInput(format_validation_error(err)) from err


def _summary_table(summary: dict, wall_s: float, arch: str) -> str:
    rows = [
        ("cycles", f"{summary.get('cycles', 0):,}", ""),
        ("bearing nodes", f"{summary.get('n_nodes', 0):,}", ""),
    ]
    for key, label, unit in [
        ("wear_volume_mm3", "wear volume", "mm^3"),
        ("creep_volume_mm3", "creep volume", "mm^3"),
        ("total_volume_change_mm3", "total volume change", "mm^3"),
        ("wear_rate_mm3_per_mc", "mean wear rate", "mm^3/Mc"),
        ("max_linear_penetration_mm", "max linear penetration", "mm"),
        ("max_wear_depth_mm", "max wear depth", "mm"),
        ("max_creep_mm", "max creep", "mm"),
        ("initial_peak_pressure_mpa", "peak pressure (unworn)", "MPa"),
        ("initial_mean_contact_area_mm2", "mean contact area (unworn)", "mm^2"),
        ("creep_share_at_1mc", "creep share of volume at 1 Mc", "-"),
    ]:
        if key in summary:
            rows.append((label, f"{summary[key]:.4g}", unit))
    rows.append(("loop wall time", f"{wall_s:.3f}", f"s on {arch}"))
    width = max(len(r[0]) for r in rows)
    return "\n".join(f"  {a:<{width}}  {b:>12}  {c}" for a, b, c in rows) + "\n"


def _check_cost(spec: JobSpec, no_limits: bool) -> None:
    """Refuse, before allocating anything, a job whose estimated memory or work exceeds the
    limits (the service's settings: HIPWEAR_MAX_JOB_MEMORY_MB, HIPWEAR_MAX_JOB_CPU_S)."""
    if no_limits:
        return
    from schemas.cost import check_cost

    from .config import Settings

    settings = Settings()
    errors = check_cost(
        spec,
        max_memory_bytes=int(settings.max_job_memory_mb * 1e6),
        max_work_s=settings.max_job_cpu_s,
        prefix="spec",
    )
    if errors:
        lines = [f"{e['loc'].removeprefix('spec.')}: {e['msg']} (got {e['value']})" for e in errors]
        raise BadInput(
            "job refused before it started:\n  "
            + "\n  ".join(lines)
            + "\n  (raise HIPWEAR_MAX_JOB_MEMORY_MB / HIPWEAR_MAX_JOB_CPU_S, or pass --no-limits)"
        )


def cmd_run(args: argparse.Namespace) -> int:
    spec = load_spec(
        args.spec,
        {
            "bearing.head_diameter_mm": args.head_diameter,
            "bearing.radial_clearance_mm": args.radial_clearance,
            "schedule.cycles": args.cycles,
            "schedule.creep": False if args.no_creep else None,
            "contact.model": args.contact,
            "mesh.bearing_nodes": args.nodes,
        },
    )
    _check_cost(spec, args.no_limits)
    out = Path(args.out)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise BadInput(f"cannot create output directory {out}: {err.strerror}") from err

    from kernels import SimulationError, init_runtime, run_simulation
    from kernels.runtime import RuntimeConfigError

    try:
        arch = init_runtime(args.arch)
    except RuntimeConfigError as err:
        sys.stderr.write(f"hipwear: {err}\n")
        return EXIT_FAILED
    from tqdm import tqdm

    # The bar counts geometry updates, not cycles: every update costs about the same, while the
    # early creep phase covers few cycles in many updates, so a cycle-based ETA read hours on a
    # one-second run.
    bar = tqdm(unit="update", disable=args.quiet, dynamic_ncols=True)

    def progress(report) -> None:
        if bar.total != report.updates_total:
            bar.total = report.updates_total
        bar.update(report.updates_done - bar.n)
        bar.set_postfix_str(
            f"{report.cycles_done:,} of {report.cycles_total:,} cycles, {report.phase}, "
            f"wear {report.latest['wear_volume_mm3']:.3g} mm^3"
        )

    t0 = time.perf_counter()
    try:
        result = run_simulation(spec.to_kernel_inputs(), on_update=progress)
    except SimulationError as err:
        bar.close()
        sys.stderr.write(f"hipwear: simulation failed: {err}\n")
        return EXIT_FAILED
    bar.close()
    total_s = time.perf_counter() - t0
    doc = {
        "spec": spec.model_dump(mode="json"),
        "series": result.series_json(),
        "summary": result.summary,
        "fields": result.fields_json(),
        "units": {"series": SERIES_UNITS},
        "arch": result.arch,
        "completed": result.completed,
        "timing": {"wall_s": result.loop_wall_s, "run_simulation_s": total_s},
    }
    (out / "result.json").write_text(json.dumps(doc, indent=1))
    (out / "series.csv").write_text(series_csv(result.series))
    (out / "cup.obj").write_text(
        obj_text(
            result.points_mm,
            result.triangles,
            result.fields["total_penetration_mm"],
            "total_penetration_mm",
        )
    )
    (out / "cup.vtu").write_bytes(vtu_bytes(result.points_mm, result.triangles, result.fields))
    sys.stdout.write(f"hipwear run: {spec.bearing.head_diameter_mm} mm head, ")
    sys.stdout.write(f"{spec.bearing.radial_clearance_mm} mm clearance, {spec.contact.model}\n")
    sys.stdout.write(_summary_table(result.summary, result.loop_wall_s, arch))
    sys.stdout.write(f"  files in {out}/: result.json series.csv cup.obj cup.vtu\n")
    return 0


def cmd_schema(args: argparse.Namespace) -> int:
    """Print (or write) the JSON Schema of a job spec."""
    text = json.dumps(JobSpec.model_json_schema(), indent=1) + "\n"
    if args.out:
        Path(args.out).write_text(text)
    else:
        sys.stdout.write(text)
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="hipwear", description=__doc__.splitlines()[0])
    parser.add_argument("-v", "--verbose", action="store_true", help="log at INFO level")
    sub = parser.add_subparsers(dest="command", required=True)
    run = sub.add_parser("run", help="simulate one job locally and write its result files")
    run.add_argument("spec", nargs="?", help="job spec JSON file (default: the paper's case)")
    run.add_argument("--head-diameter", type=float, metavar="MM", help="head diameter [mm]")
    run.add_argument("--radial-clearance", type=float, metavar="MM", help="radial clearance [mm]")
    run.add_argument("--cycles", type=int, metavar="N", help="gait cycles to simulate")
    run.add_argument("--no-creep", action="store_true", help="switch creep off")
    run.add_argument(
        "--contact", choices=["elastic_foundation", "finite_element"], help="contact model"
    )
    run.add_argument("--nodes", type=int, metavar="N", help="bearing-surface nodes")
    run.add_argument("--arch", choices=["cpu", "cuda"], default="cpu", help="Taichi backend")
    run.add_argument("--out", required=True, metavar="DIR", help="output directory")
    run.add_argument("--quiet", action="store_true", help="no progress bar")
    run.add_argument(
        "--no-limits",
        action="store_true",
        help="run even if the job's estimated memory or work exceeds the limits",
    )
    run.set_defaults(func=cmd_run)
    schema = sub.add_parser("schema", help="print the JSON Schema of a job spec")
    schema.add_argument("--out", metavar="FILE", help="write it to FILE instead")
    schema.set_defaults(func=cmd_schema)
    for register in _EXTRA_COMMANDS:
        register(sub)
    return parser


#: Functions ``f(subparsers)`` that add further subcommands (the service's serve/api/worker).
_EXTRA_COMMANDS: list = []


def _service_commands(sub) -> None:
    """``serve``, ``api`` and ``worker`` (service/commands.py)."""
    from .commands import register

    register(sub)


_EXTRA_COMMANDS.append(_service_commands)


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    logging.basicConfig(
        level=logging.INFO if args.verbose else logging.WARNING,
        format="%(asctime)s %(levelname)s %(name)s: %(message)s",
    )
    try:
        return int(args.func(args) or 0)
    except BadInput as err:
        sys.stderr.write(f"hipwear: {err}\n")
        return EXIT_BAD_INPUT


if __name__ == "__main__":
    sys.exit(main())
