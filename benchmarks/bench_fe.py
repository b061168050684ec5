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
matching section of docs/benchmarks.md.
"""

import argparse
import json
import resource
import subprocess
import sys
import time

from benchmarks.report import machine_line, write_section


def fe_run(element_size_mm: float, layout: str, plastic: bool) -> dict:
    from hipwear.kernels.fe.contact import FiniteElementContact
    from hipwear.kernels.loop import run_simulation
    from hipwear.kernels.runtime import init_runtime
    from hipwear.schemas import JobSpec

    init_runtime("cpu", "f64")
    spec = JobSpec.model_validate(
        {
            "contact": {
                "model": "finite_element",
                "fe": {"element_size_mm": element_size_mm, "layout": layout},
            },
            "material": {} if plastic else {"yield_stress_mpa": None},
        }
    )
    inputs = spec.to_kernel_inputs()
    t0 = time.perf_counter()
    model = FiniteElementContact(inputs)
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
        "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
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


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("sizes", nargs="*", type=float, default=[2.0, 1.0, 0.5, 0.25])
    parser.add_argument("--layout", default="revolved", choices=["revolved", "cube_sphere"])
    parser.add_argument("--plastic", action="store_true")
    parser.add_argument("--write", action="store_true")
    parser.add_argument("--child", type=float, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child is not None:
        print(json.dumps(fe_run(args.child, args.layout, args.plastic)))
        return
    from hipwear.kernels.runtime import init_runtime

    init_runtime("cpu", "f64")
    foundation_run()  # compile the shared kernels before anything is timed
    ef = foundation_run()
    print(f"elastic foundation: {ef['total_s']:.2f} s, wear {ef['wear_volume_mm3']:.2f} mm^3")
    rows = []
    for size in args.sizes:
        cmd = [sys.executable, "-m", "benchmarks.bench_fe", "--child", str(size)]
        cmd += ["--layout", args.layout] + (["--plastic"] if args.plastic else [])
        out = subprocess.run(cmd, capture_output=True, text=True, check=True).stdout
        rows.append(json.loads(out.strip().splitlines()[-1]))
        print(json.dumps(rows[-1]), flush=True)
    material = "elastic-plastic (yield 10.8 MPa)" if args.plastic else "linear elastic"
    body = table(rows, ef)
    notes = (
        f"\n\nBaseline in the parent process: the elastic-foundation job (5018 nodes), "
        f"{ef['total_s']:.2f} s for the whole call, {ef['wear_volume_mm3']:.2f} mm³. 'time per "
        f"hex' and 'memory per hex' are relative to {rows[0]['element_size_mm']:g} mm (1.00 = "
        "linear in the elements); peak memory is the whole process's (Python, Taichi, NumPy "
        "and SciPy included)."
    )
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


if __name__ == "__main__":
    main()
