"""Benchmark: the FE contact with J2 plasticity against the linear-elastic FE, same process.

Usage: python benchmarks/bench_fe_plastic.py [--write] [--size MM] [--cycles N]

1. Unworn contact over the cycle (16 time points) for the paper's four cups (Table 1
   thicknesses, inclination 35 deg) and for cups where the polyethylene yields (4 mm thick at
   60 deg; 4 mm at 45 deg under 1.5x the load): largest von Mises stress of the elastic trial,
   peak equivalent plastic strain (Gauss points and bearing-surface nodes), the time of one
   contact solve elastic and plastic.
2. Full runs (``--cycles``, default 5 Mc) of the 28 mm / 0.04 mm case and of the thin steep cup,
   elastic (yield_stress_mpa null) and plastic (10.8 MPa, perfectly plastic), same process:
   wear and creep volumes, peak equivalent plastic strain, wall time and the ratio.
``--write`` replaces the "Finite-element contact: plasticity" section of docs/benchmarks.md.
"""

import argparse
import time

import numpy as np

from benchmarks.report import machine_line, write_section
from hipwear.kernels.fe.contact import FiniteElementContact
from hipwear.kernels.gait import sample_cycle
from hipwear.kernels.loop import run_simulation
from hipwear.kernels.runtime import init_runtime
from hipwear.schemas import JobSpec
from hipwear.schemas.paper import PAPER_CUPS

THIN = {"head_diameter_mm": 28.0, "cup_outer_diameter_mm": 36.0, "inclination_deg": 60.0}


def spec(size_mm: float, bearing: dict, yield_stress_mpa, cycles: int | None = None) -> JobSpec:
    data = {
        "bearing": bearing,
        "material": {"yield_stress_mpa": yield_stress_mpa},
        "contact": {"model": "finite_element", "fe": {"element_size_mm": size_mm}},
    }
    if cycles is not None:
        data["schedule"] = {"cycles": cycles}
    return JobSpec.model_validate(data)


def unworn(size_mm: float, bearing: dict, load_scale: float = 1.0) -> dict:
    out = {}
    for ys in (None, 10.8):
        inputs = spec(size_mm, bearing, ys).to_kernel_inputs()
        cycle = sample_cycle(inputs.gait, inputs.time_points_per_cycle, inputs.inclination_rad)
        load = cycle.load_cup_n * load_scale
        model = FiniteElementContact(inputs)  # a fresh model: no warm start from a solve
        h = np.zeros(model.mesh.n_nodes)
        t0 = time.perf_counter()
        force, _, _ = model.solve_arrays(h, load)
        wall = time.perf_counter() - t0
        p = force / model.mesh.node_area_mm2
        key = "plastic" if ys else "elastic"
        out[f"{key}_s"] = wall
        out[f"{key}_peak_pressure_mpa"] = float(p.max())
        if model.plastic is not None:
            out["max_von_mises_mpa"] = model.plastic.max_von_mises_mpa
            out["gauss_eps_p"] = float(model.plastic.state.equivalent.max())
            out["node_eps_p"] = float(model.equivalent_plastic_strain().max())
            out["iterations"] = model.plastic.stats["iterations"]
    return out


def full_run(size_mm: float, bearing: dict, cycles: int) -> dict:
    out = {}
    for ys in (None, 10.8):
        inputs = spec(size_mm, bearing, ys, cycles).to_kernel_inputs()
        t0 = time.perf_counter()
        model = FiniteElementContact(inputs)
        result = run_simulation(inputs, contact_model=model)
        key = "plastic" if ys else "elastic"
        out[f"{key}_s"] = time.perf_counter() - t0
        out[f"{key}_wear_mm3"] = result.summary["wear_volume_mm3"]
        out[f"{key}_creep_mm3"] = result.summary["creep_volume_mm3"]
        out[f"{key}_max_pen_mm"] = result.summary["max_linear_penetration_mm"]
        out[f"{key}_eps_p"] = float(np.max(result.series["peak_equivalent_plastic_strain"]))
        if model.plastic is not None:
            out["iterations"] = model.plastic.stats["iterations"]
            out["solves"] = result.contact_solves
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--write", action="store_true")
    ap.add_argument("--size", type=float, default=1.0)
    ap.add_argument("--cycles", type=int, default=5_000_000)
    ap.add_argument("--skip-runs", action="store_true")
    ap.add_argument("--skip-unworn", action="store_true")
    args = ap.parse_args()
    init_runtime("cpu", "f64")
    unworn(2.0, THIN)  # compiles every kernel, so that the timed solves below do not
    lines = [
        machine_line(),
        "",
        f"Unworn cup, one contact solve over the 16 time points at {args.size:g} mm, 6 layers "
        "(elastic and elastic-plastic, sigma_y = 10.8 MPa, perfectly plastic):",
        "",
        "| case | max von Mises (trial) [MPa] | peak eps_p Gauss / node [-] | peak pressure "
        "elastic / plastic [MPa] | solve elastic / plastic [s] | ratio |",
        "| --- | --- | --- | --- | --- | --- |",
    ]
    cases = [
        (f"paper cup {h:g} mm head, {t:g} mm PE, 35 deg", h, t, 35.0, 1.0) for h, t in PAPER_CUPS
    ]
    cases += [("28 mm head, 4 mm PE, 60 deg", 28.0, 3.96, 60.0, 1.0)]
    cases += [("28 mm head, 4 mm PE, 45 deg, 1.5x load", 28.0, 3.96, 45.0, 1.5)]
    for label, head, thick, inc, scale in [] if args.skip_unworn else cases:
        bearing = {
            "head_diameter_mm": head,
            "radial_clearance_mm": 0.04,
            "cup_outer_diameter_mm": head + 2 * thick + 0.08,
            "inclination_deg": inc,
        }
        r = unworn(args.size, bearing, scale)
        lines.append(
            f"| {label} | {r['max_von_mises_mpa']:.2f} | {r['gauss_eps_p']:.3g} / "
            f"{r['node_eps_p']:.3g} | {r['elastic_peak_pressure_mpa']:.2f} / "
            f"{r['plastic_peak_pressure_mpa']:.2f} | {r['elastic_s']:.2f} / "
            f"{r['plastic_s']:.2f} | {r['plastic_s'] / r['elastic_s']:.2f} |"
        )
        print(lines[-1], flush=True)  # noqa: T201
    if not args.skip_runs:
        full_run(2.0, {}, 500_000)  # compiles the loop's kernels before the timed runs
        lines += [
            "",
            f"Full runs to {args.cycles:,} cycles at {args.size:g} mm, 6 layers (set-up included):",
            "",
            "| case | wear elastic / plastic [mm^3] | creep elastic / plastic [mm^3] | max "
            "penetration elastic / plastic [mm] | peak eps_p [-] | wall elastic / plastic [s] "
            "| ratio |",
            "| --- | --- | --- | --- | --- | --- | --- |",
        ]
        for label, bearing in (
            ("paper case 28 mm / 0.04 mm, 35 deg", {}),
            ("28 mm head, 4 mm PE, 60 deg", THIN),
        ):
            r = full_run(args.size, bearing, args.cycles)
            lines.append(
                f"| {label} | {r['elastic_wear_mm3']:.2f} / {r['plastic_wear_mm3']:.2f} | "
                f"{r['elastic_creep_mm3']:.2f} / {r['plastic_creep_mm3']:.2f} | "
                f"{r['elastic_max_pen_mm']:.4f} / {r['plastic_max_pen_mm']:.4f} | "
                f"{r['plastic_eps_p']:.3g} | {r['elastic_s']:.1f} / {r['plastic_s']:.1f} | "
                f"{r['plastic_s'] / r['elastic_s']:.2f} |"
            )
            print(lines[-1], flush=True)  # noqa: T201
    text = "\n".join(lines) + "\n"
    if args.write:
        write_section("Finite-element contact: plasticity", text)
    print(text)  # noqa: T201


if __name__ == "__main__":
    main()
