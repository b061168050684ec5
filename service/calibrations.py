"""Calibration to simulator data: what ``hipwear calibrate`` (cli.py) and ``POST /calibrations``
(routes/calibrations.py, the worker) share. The fit itself is ``hipwear.calibration``."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any

from hipwear.schemas.calibration import CalibrationCreate, CalibrationOptions, FitParameter

if TYPE_CHECKING:
    from hipwear.calibration import Prepared

EXIT_BAD_INPUT = 2
EXIT_FAILED = 1
#: CalibrationOptions fields whose option is not the field's name with dashes.
OPTION_OF = {"density_g_per_cm3": "--density"}


def prepare_request(body: CalibrationCreate) -> Prepared:
    """A POST /calibrations body read and checked as ``hipwear.calibration.prepare`` does
    (no solver: the API process calls it before it queues anything)."""
    import json

    from hipwear.calibration import prepare

    if body.data_csv is not None:
        text, name = body.data_csv, "data.csv"
    else:
        text, name = json.dumps(body.data), "data.json"
    return prepare(
        name, base=body.base, fit=body.fit, options=body.options, data_text=text, data_name=name
    )


def parse_fit(items: list[str]) -> list[FitParameter]:
    """``--fit PATH=LO:HI[:START]`` arguments as fit parameters; ValueError naming the bad one."""
    out = []
    for item in items:
        path, sep, bounds = item.partition("=")
        parts = bounds.split(":") if sep else []
        if not path.strip() or len(parts) not in (2, 3):
            raise ValueError(
                f"--fit {item!r}: give PATH=LOWER:UPPER or PATH=LOWER:UPPER:START, e.g. "
                "wear_law.csr_scale=1e-10:1e-8"
            )
        try:
            values = [float(p) for p in parts]
        except ValueError:
            raise ValueError(f"--fit {item!r}: the bounds {bounds!r} are not numbers") from None
        out.append(
            FitParameter(
                path=path.strip(),
                lower=values[0],
                upper=values[1],
                start=values[2] if len(values) > 2 else None,
            )
        )
    return out


def problem_text(problem: dict[str, Any], data_name: str) -> str:
    """One problem of a CalibrationDataError as the command line says it: a fit parameter's
    as --fit, the data's with the file name."""
    loc = str(problem["loc"])
    if loc.startswith("fit["):
        return f"--fit {problem['msg']}"
    if loc.startswith("base spec"):
        return f"--base {loc.removeprefix('base spec ')}: {problem['msg']}"
    return f"{data_name}, {loc}: {problem['msg']}"


def problem_loc(loc: str) -> str:
    """A CalibrationDataError's location as a 422 problem names it: a fit parameter's and the
    base spec's in the body (``body.fit[0].lower``, ``body.base.cup.hood.height_deg``), the
    data's inside ``body.data (...)``."""
    if loc.startswith("fit"):
        return f"body.{loc}"
    if loc.startswith("base spec "):
        return "body.base." + loc.removeprefix("base spec ").split(" (", 1)[0]
    return f"body.data ({loc})"


def cmd_calibrate(args: argparse.Namespace) -> int:
    """``hipwear calibrate DATA --base SPEC --fit PATH=LO:HI ... --out DIR``."""
    from pydantic import ValidationError

    from hipwear.api import SpecError
    from hipwear.calibration import CalibrationError, calibrate, prepare
    from hipwear.schemas.calibration import CalibrationDataError

    def bad(msg: str) -> int:
        sys.stderr.write(f"hipwear calibrate: {msg}\n")
        return EXIT_BAD_INPUT

    try:
        fit = parse_fit(args.fit)
        options = CalibrationOptions(
            fd_step=args.fd_step,
            bootstrap=args.bootstrap,
            bootstrap_refit=args.bootstrap_refit,
            leave_one_design_out=not args.no_lodo,
            relative_errors=args.relative_errors,
            seed=args.seed,
            max_evaluations=args.max_evaluations,
            density_g_per_cm3=args.density,
        )
    except ValueError as err:  # ValidationError is a ValueError
        if isinstance(err, ValidationError):
            first = err.errors()[0]
            loc = ".".join(str(p) for p in first["loc"])
            option = OPTION_OF.get(loc, "--" + loc.replace("_", "-"))
            return bad(f"{option}: {first['msg']} (got {first.get('input')!r})")
        return bad(str(err))
    try:
        prepared = prepare(args.data, base=args.base, fit=fit, options=options)
    except CalibrationDataError as err:
        return bad("\n".join(problem_text(p, args.data) for p in err.problems))
    except SpecError as err:
        return bad(f"--base {args.base}: {err}")
    out = Path(args.out)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        return bad(f"cannot create output directory {out}: {err.strerror}")
    bar = None
    if not args.quiet:
        from tqdm.auto import tqdm

        bar = tqdm(unit="batch", dynamic_ncols=True, desc="calibrate")

    def progress(info: dict[str, Any]) -> None:
        if bar is not None:
            bar.set_postfix_str(f"{info['phase']}, {info['designs_run']} designs")
            bar.update(1)

    try:
        cal = calibrate(prepared, arch=args.arch, on_progress=progress)
    except CalibrationError as err:
        sys.stderr.write(f"hipwear calibrate: {err}\n")
        return EXIT_FAILED
    finally:
        if bar is not None:
            bar.close()
    files = cal.write(out)
    lines = [f"hipwear calibrate: {cal.doc['data']['n_points']} points of "
             f"{cal.doc['data']['n_stations']} stations, {cal.doc['data']['n_designs']} "
             f"design(s)"]  # fmt: skip
    for path, e in cal.estimates.items():
        lo, hi = e["ci95"]
        flag = "" if e["identifiable"] else "  NOT IDENTIFIABLE by these data"
        se = "-" if e["stderr"] is None else f"{e['stderr']:.3g}"
        lines.append(f"  {path} = {e['value']:.5g} (stderr {se}, 95% [{lo:.4g}, {hi:.4g}]){flag}")
    lines.append(f"files in {out}/: " + " ".join(f.name for f in files))
    sys.stdout.write("\n".join(lines) + "\n")
    return 0


def register(sub: Any) -> None:
    """The ``calibrate`` subcommand."""
    p = sub.add_parser(
        "calibrate",
        help="fit spec fields to simulator wear data (CSV or JSON), with uncertainty",
        description=(
            "Fit numeric spec fields (wear-law scale or constants, the creep constant, ...) to "
            "a lab's gravimetric or volumetric simulator data by weighted nonlinear least "
            "squares, the model run batched; writes DIR/calibration.json, report.md, fit.png, "
            "residuals.png and calibrated_material.json (docs/calibration.md)."
        ),
    )
    p.add_argument("data", metavar="DATA", help="the data file, CSV or JSON "
                   "(examples/calibration/data.csv)")  # fmt: skip
    p.add_argument("--base", metavar="SPEC", help="base job spec JSON (default: the paper's case)")
    p.add_argument(
        "--fit",
        action="append",
        required=True,
        metavar="PATH=LO:HI[:START]",
        help="a float spec field to fit, with its bounds (repeatable), e.g. "
        "wear_law.csr_scale=1e-10:1e-8",
    )
    p.add_argument("--out", required=True, metavar="DIR", help="output directory")
    p.add_argument("--density", type=float, metavar="G_PER_CM3",
                   help="density converting mass to volume (overrides the data file's and the "
                   "material's) [g/cm^3]")  # fmt: skip
    p.add_argument("--bootstrap", type=int, default=200, metavar="N",
                   help="bootstrap replicates over stations (default 200; 0: none)")  # fmt: skip
    p.add_argument("--bootstrap-refit", action="store_true",
                   help="refit each replicate with the model (slow), not one step")  # fmt: skip
    p.add_argument("--relative-errors", action="store_true",
                   help="weight each point by 1/observed^2 (errors grow with wear)")  # fmt: skip
    p.add_argument("--no-lodo", action="store_true", help="skip the leave-one-design-out refits")
    p.add_argument("--fd-step", type=float, default=0.02, help="relative finite-difference step")
    p.add_argument("--max-evaluations", type=int, default=40, help="model evaluations per fit")
    p.add_argument("--seed", type=int, default=0, help="bootstrap seed")
    p.add_argument("--arch", choices=["cpu", "cuda"], default="cpu", help="Taichi backend")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_calibrate)
