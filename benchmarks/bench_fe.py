"""Benchmark: one full 5 Mc run of the 28 mm / 0.04 mm case with the finite-element contact.

Usage: python benchmarks/bench_fe.py [--write] [--explicit-up-to MM] [element_size_mm ...]
(default sizes: 0.5). Per element size it prints the wall time of the FE job as the service
runs it (implicit creep, the FE default) broken into assembly, factorisation, compliance (the
triangular solves for the candidate columns' symmetry orbits), contact solves and the rest of
the loop, with the headline results. Baselines, in the same process: the elastic-foundation
job (the ratio FE / foundation) and, for element sizes >= ``--explicit-up-to`` (default
1.0 mm; the explicit update is far slower on finer meshes), the same FE job with the paper's
explicit creep update (the ratio explicit / implicit). ``--write`` replaces the
"Finite-element contact" section of docs/benchmarks.md with the tables.
"""

import argparse
import dataclasses
import resource
import time

from benchmarks.report import machine_line, write_section
from kernels.fe.contact import FiniteElementContact
from kernels.loop import run_simulation
from kernels.runtime import init_runtime
from schemas import JobSpec


def fe_run(element_size_mm: float, creep_update: str | None = None) -> dict:
    spec = JobSpec(contact={"model": "finite_element", "fe": {"element_size_mm": element_size_mm}})
    inputs = spec.to_kernel_inputs()
    if creep_update is not None:
        inputs = dataclasses.replace(inputs, creep_update=creep_update)
    t0 = time.perf_counter()
    model = FiniteElementContact(inputs)
    result = run_simulation(inputs, contact_model=model)
    total = time.perf_counter() - t0
    t = model.timings_s
    s = result.summary
    g_mb = model._g_sc.nbytes / 2**20
    return {
        "element_size_mm": element_size_mm,
        "creep_update": inputs.creep_update,
        "backend": model.stiffness.backend,
        "bearing_nodes": model.mesh.n_nodes,
        "elements": model.shell.n_elements,
        "free_dofs": model.stiffness.n_free,
        "candidates": len(model._candidates),
        "solved_columns": len(model._orbit_columns),
        "compliance_mb": g_mb,
        "total_s": total,
        **{f"{k}_s": v for k, v in t.items()},
        "rest_s": total - sum(t.values()),
        **model.stats,
        "contact_calls": result.contact_solves,
        "initial_peak_pressure_mpa": s["initial_peak_pressure_mpa"],
        "wear_volume_mm3": s["wear_volume_mm3"],
        "creep_volume_mm3": s["creep_volume_mm3"],
    }


def foundation_run() -> dict:
    inputs = JobSpec().to_kernel_inputs()
    t0 = time.perf_counter()
    result = run_simulation(inputs)
    wall = time.perf_counter() - t0
    return {"total_s": wall, "wear_volume_mm3": result.summary["wear_volume_mm3"]}


def table(rows: list[dict], ef: dict) -> str:
    head = (
        "| element size | creep update | bearing nodes | hexes | free dofs "
        "| candidates / solved columns | compliance matrix "
        "| assembly | factorisation | compliance | contact solves | rest | total "
        "| FE / foundation | contact calls | CG steps | 5 Mc wear |\n|" + "---|" * 17
    )
    lines = [head]
    for r in rows:
        lines.append(
            f"| {r['element_size_mm']:g} mm | {r['creep_update']} | {r['bearing_nodes']} "
            f"| {r['elements']} | {r['free_dofs']} | {r['candidates']} / {r['solved_columns']} "
            f"| {r['compliance_mb']:.0f} MB "
            f"| {r['assembly_s']:.1f} s | {r['factorization_s']:.1f} s "
            f"| {r['compliance_s']:.1f} s | {r['contact_s']:.1f} s | {r['rest_s']:.1f} s "
            f"| {r['total_s']:.1f} s | {r['total_s'] / ef['total_s']:.0f}x "
            f"| {r['contact_calls']} | {r['cg_iterations']} | {r['wear_volume_mm3']:.2f} mm³ |"
        )
    return "\n".join(lines)


def growth(rows: list[dict]) -> str:
    """Contact-solve time per element relative to the coarsest implicit run (1.00 = linear)."""
    imp = sorted(
        (r for r in rows if r["creep_update"] == "implicit"), key=lambda r: -r["element_size_mm"]
    )
    if len(imp) < 2:
        return ""
    base = imp[0]["contact_s"] / imp[0]["elements"]
    cells = ", ".join(
        f"{r['element_size_mm']:g} mm: {r['contact_s'] / r['elements'] / base:.2f}" for r in imp
    )
    return f"Contact-solve time per hex relative to {imp[0]['element_size_mm']:g} mm: {cells}."


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("sizes", nargs="*", type=float, default=[0.5])
    parser.add_argument("--write", action="store_true")
    parser.add_argument("--explicit-up-to", type=float, default=1.0)
    args = parser.parse_args()
    init_runtime("cpu", "f64")
    foundation_run()  # compile the shared kernels before anything is timed
    ef = foundation_run()
    print(f"elastic foundation: {ef['total_s']:.2f} s, wear {ef['wear_volume_mm3']:.2f} mm^3")
    rows = []
    for size in args.sizes:
        modes = [None] + (["explicit"] if size >= args.explicit_up_to else [])
        for mode in modes:
            row = fe_run(size, mode)
            rows.append(row)
            print(" ".join(f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}"
                           for k, v in row.items()), flush=True)  # fmt: skip
    rss_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    body = table(rows, ef)
    notes = (
        f"\n\nBaseline in the same process: the elastic-foundation job (5018 nodes), "
        f"{ef['total_s']:.2f} s for the whole call, {ef['wear_volume_mm3']:.2f} mm³. "
        f"{growth(rows)} Peak RSS of the benchmark process: {rss_mb:.0f} MB."
    )
    print(body + notes)
    if args.write:
        write_section(
            "Finite-element contact",
            "`PYTHONPATH=. python benchmarks/bench_fe.py --write "
            + " ".join(f"{s:g}" for s in args.sizes)
            + '`: the 28 mm / 0.04 mm job for 5 Mc with `contact.model = "finite_element"`, '
            "6 layers, as a job runs it (implicit creep), and with the paper's explicit creep "
            f"update where it is affordable.\n{machine_line()}\n\n" + body + notes,
        )


if __name__ == "__main__":
    main()
