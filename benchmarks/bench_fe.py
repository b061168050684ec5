"""Benchmark: full 5 Mc runs of the 28 mm / 0.04 mm case with the finite-element contact.

Usage: python -m benchmarks.bench_fe [--write] [--layout revolved|cube_sphere] [--plastic]
[element_size_mm ...] (default sizes: 2 1 0.5 0.25). Each element size runs in a fresh process
(so its peak memory is its own), as the service runs the job (implicit creep, 6 layers), on the
default install's solvers (the revolved layout needs no sparse solver at all; the cube-sphere
uses pypardiso when installed, else SuperLU). Printed per size: the set-up phases, the contact
solves, the total, time per hexahedron and peak memory per hexahedron relative to the coarsest
size (1.00 = linear growth), CG steps and the 5 Mc wear. Baseline, in this process: the
elastic-foundation job (the ratio FE / foundation). ``--plastic`` uses the default material
(J2 plasticity, yield 10.8 MPa) instead of the linear-elastic one. ``--write`` replaces the
matching section of docs/benchmarks.md. ``--tolerance-study SIZE`` runs the first size at
penetration tolerances 1e-7 .. 1e-3 of the clearance and tables what changes (the study behind
the default tolerance, docs/fe.md).
"""

import argparse
import json
import resource
import subprocess
import sys
import time

from benchmarks.report import machine_line, write_section


def fe_run(
    element_size_mm: float, layout: str, plastic: bool, tolerance_factor: float | None = None
) -> dict:
    from hipwear.kernels.contact import make_contact_model
    from hipwear.kernels.loop import run_simulation
    from hipwear.kernels.runtime import init_runtime
    from hipwear.schemas import JobSpec

    init_runtime("cpu", "f64")
    fe: dict = {"element_size_mm": element_size_mm, "layout": layout}
    if tolerance_factor is not None:  # times the default radial clearance
        fe["penetration_tolerance_mm"] = tolerance_factor * JobSpec().bearing.radial_clearance_mm
    spec = JobSpec.model_validate(
        {
            "contact": {"model": "finite_element", "fe": fe},
            "material": {} if plastic else {"yield_stress_mpa": None},
        }
    )
    inputs = spec.to_kernel_inputs()
    t0 = time.perf_counter()
    model = make_contact_model(inputs)  # as the service makes it
    result = run_simulation(inputs, contact_model=model)
    total = time.perf_counter() - t0
    t = model.timings_s
    s = result.summary
    return {
        "element_size_mm": element_size_mm,
        "backend": model.stiffness.backend,
        "bearing_nodes": model.mesh.n_nodes,
        "elements": model.shell.n_elements,
        "free_dofs": model.stiffness.n_free,
        "total_s": total,
        **{f"{k}_s": v for k, v in t.items()},
        "rest_s": total - sum(t.values()),
        **model.stats,
        "contact_calls": result.contact_solves,
        "wear_volume_mm3": s["wear_volume_mm3"],
        "creep_volume_mm3": s["creep_volume_mm3"],
        "max_linear_penetration_mm": s["max_linear_penetration_mm"],
        "initial_peak_pressure_mpa": s["initial_peak_pressure_mpa"],
        "tolerance_mm": model.penetration_tolerance_mm,
        "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
        # the J2 check: iterations that ran it, and contact solves the yield screen cleared
        **(
            {}
            if model.plastic is None
            else {
                "yield_checks": model.plastic.stats["iterations"]
                - model.plastic.stats["screened_passes"],
                "screened_solves": model.plastic.stats["screened_passes"],
            }
        ),
    }


def foundation_run() -> dict:
    from hipwear.kernels.loop import run_simulation
    from hipwear.schemas import JobSpec

    inputs = JobSpec().to_kernel_inputs()
    t0 = time.perf_counter()
    result = run_simulation(inputs)
    wall = time.perf_counter() - t0
    return {"total_s": wall, "wear_volume_mm3": result.summary["wear_volume_mm3"]}


def table(rows: list[dict], ef: dict) -> str:
    base = rows[0]
    head = (
        "| element size | bearing nodes | hexes | free dofs | solver | set-up | contact solves "
        "| rest | total | FE / foundation | time per hex | peak memory | memory per hex "
        "| CG steps | 5 Mc wear |\n|" + "---|" * 15
    )
    lines = [head]
    for r in rows:
        setup = r["assembly_s"] + r["factorization_s"] + r["compliance_s"]
        per_hex = (r["total_s"] / r["elements"]) / (base["total_s"] / base["elements"])
        mem_hex = (r["peak_rss_mb"] / r["elements"]) / (base["peak_rss_mb"] / base["elements"])
        lines.append(
            f"| {r['element_size_mm']:g} mm | {r['bearing_nodes']} | {r['elements']} "
            f"| {r['free_dofs']} | {r['backend']} | {setup:.2f} s | {r['contact_s']:.2f} s "
            f"| {r['rest_s']:.2f} s | {r['total_s']:.2f} s | {r['total_s'] / ef['total_s']:.0f}x "
            f"| {per_hex:.2f} | {r['peak_rss_mb']:.0f} MB | {mem_hex:.2f} "
            f"| {r['cg_iterations']} | {r['wear_volume_mm3']:.2f} mm³ |"
        )
    return "\n".join(lines)


def _child_run(size: float, layout: str, plastic: bool, tolerance: float | None) -> dict:
    """One FE run in a fresh process (its own peak memory and Taichi start-up)."""
    cmd = [sys.executable, "-m", "benchmarks.bench_fe", "--child", str(size), "--layout", layout]
    cmd += (["--plastic"] if plastic else []) + (
        ["--tolerance", str(tolerance)] if tolerance is not None else []
    )
    out = subprocess.run(cmd, capture_output=True, text=True, check=True).stdout
    row = json.loads(out.strip().splitlines()[-1])
    print(json.dumps(row), flush=True)
    return row


def _material(plastic: bool) -> str:
    return "elastic-plastic (yield 10.8 MPa)" if plastic else "linear elastic"


def tolerance_table(rows: list[dict], clearance_mm: float) -> str:
    """The study of ``--tolerance-study``: each result against the tightest tolerance's."""
    ref = rows[0]
    keys = (
        "wear_volume_mm3",
        "creep_volume_mm3",
        "max_linear_penetration_mm",
        "initial_peak_pressure_mpa",
    )
    head = (
        "| tolerance | CG steps | contact solves | 5 Mc wear | creep | max wear + creep depth "
        "| initial peak pressure | largest change against the tightest |\n|" + "---|" * 8
    )
    lines = [head]
    for r in rows:
        change = max(abs(r[k] / ref[k] - 1.0) for k in keys)
        lines.append(
            f"| {r['tolerance_mm']:.0e} mm ({r['tolerance_mm'] / clearance_mm:.0e} c) "
            f"| {r['cg_iterations']} | {r['contact_s']:.2f} s | {r['wear_volume_mm3']:.5f} mm³ "
            f"| {r['creep_volume_mm3']:.5f} mm³ | {r['max_linear_penetration_mm'] * 1e3:.4f} µm "
            f"| {r['initial_peak_pressure_mpa']:.5f} MPa | {change:.1e} |"
        )
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("sizes", nargs="*", type=float, default=[2.0, 1.0, 0.5, 0.25])
    parser.add_argument("--layout", default="revolved", choices=["revolved", "cube_sphere"])
    parser.add_argument("--plastic", action="store_true")
    parser.add_argument("--write", action="store_true")
    parser.add_argument(
        "--tolerance-study",
        action="store_true",
        help="the first size at penetration tolerances 1e-7 .. 1e-3 of the clearance",
    )
    parser.add_argument("--tolerance", type=float, help=argparse.SUPPRESS)
    parser.add_argument("--child", type=float, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child is not None:
        print(json.dumps(fe_run(args.child, args.layout, args.plastic, args.tolerance)))
        return
    if args.tolerance_study:
        tolerance_study(args)
        return
    from hipwear.kernels.runtime import init_runtime

    init_runtime("cpu", "f64")
    foundation_run()  # compile the shared kernels before anything is timed
    ef = foundation_run()
    print(f"elastic foundation: {ef['total_s']:.2f} s, wear {ef['wear_volume_mm3']:.2f} mm^3")
    rows = []
    for size in args.sizes:
        rows.append(_child_run(size, args.layout, args.plastic, None))
    material = _material(args.plastic)
    body = table(rows, ef)
    notes = (
        f"\n\nBaseline in the parent process: the elastic-foundation job (5018 nodes), "
        f"{ef['total_s']:.2f} s for the whole call, {ef['wear_volume_mm3']:.2f} mm³. 'time per "
        f"hex' and 'memory per hex' are relative to {rows[0]['element_size_mm']:g} mm (1.00 = "
        "linear in the elements); peak memory is the whole process's (Python, Taichi, NumPy "
        "and SciPy included)."
    )
    if "yield_checks" in rows[0]:
        checks = ", ".join(
            f"{r['element_size_mm']:g} mm {r['yield_checks']} / {r['screened_solves']}"
            for r in rows
        )
        notes += f" J2 checks run / contact solves the yield screen cleared: {checks}."
    print(body + notes)
    if args.write:
        title = f"Finite-element contact: {args.layout}, {material}"
        write_section(
            title,
            "`python -m benchmarks.bench_fe --write"
            + (" --plastic" if args.plastic else "")
            + f" --layout {args.layout} "
            + " ".join(f"{s:g}" for s in args.sizes)
            + '`: the 28 mm / 0.04 mm job for 5 Mc with `contact.model = "finite_element"`, '
            f"6 layers, implicit creep, {material}; each size in a fresh process.\n"
            f"{machine_line()}\n\n" + body + notes,
        )


def tolerance_study(args) -> None:
    from hipwear.schemas import JobSpec

    size = args.sizes[0]
    clearance = JobSpec().bearing.radial_clearance_mm
    rows = [_child_run(size, args.layout, args.plastic, f) for f in (1e-7, 1e-6, 1e-5, 1e-4, 1e-3)]
    body = tolerance_table(rows, clearance)
    print(body)
    if args.write:
        material = _material(args.plastic)
        write_section(
            f"Finite-element contact: penetration tolerance, {size:g} mm",
            "`python -m benchmarks.bench_fe --write --tolerance-study"
            + (" --plastic" if args.plastic else "")
            + f" {size:g}`: the 28 mm / 0.04 mm job for 5 Mc on the {args.layout} "
            f"{size:g} mm mesh, {material}, with the projected CG stopped at penetration "
            "tolerances from 1e-7 to 1e-3 of the radial clearance c (the largest accepted "
            "penetration on the contact set, and gap on its loaded nodes); each run in a fresh "
            "process. The last column is the largest relative change of the four results "
            "(wear, creep, the largest wear + creep depth, the initial peak pressure) against "
            f"the tightest tolerance's.\n{machine_line()}\n\n" + body,
        )


if __name__ == "__main__":
    main()
