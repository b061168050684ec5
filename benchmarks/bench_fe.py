"""Benchmark: one full 5 Mc run of the 28 mm / 0.04 mm case with the finite-element contact.

Usage: python benchmarks/bench_fe.py [--write] [element_size_mm ...]   (default 0.5)
Prints, per element size, the wall time broken into assembly, factorisation, compliance
(the triangular solves for the candidate columns' symmetry orbits), contact solves and the rest
of the loop, and the headline results (peak pressure, contact area, 5 Mc wear volume).
``--write`` replaces the "Finite-element contact" section of docs/benchmarks.md with the table.
"""

import sys
import time

from benchmarks.report import machine_line, write_section
from kernels.fe.contact import FiniteElementContact
from kernels.loop import run_simulation
from kernels.runtime import init_runtime
from schemas import JobSpec


def run(element_size_mm: float) -> dict:
    spec = JobSpec(contact={"model": "finite_element", "fe": {"element_size_mm": element_size_mm}})
    inputs = spec.to_kernel_inputs()
    t0 = time.perf_counter()
    model = FiniteElementContact(inputs)
    result = run_simulation(inputs, contact_model=model)
    total = time.perf_counter() - t0
    t = model.timings_s
    rest = total - sum(t.values())
    s = result.summary
    return {
        "element_size_mm": element_size_mm,
        "backend": model.stiffness.backend,
        "bearing_nodes": model.mesh.n_nodes,
        "elements": model.shell.n_elements,
        "free_dofs": model.stiffness.n_free,
        "candidates": len(model._candidates),
        "solved_columns": len(model._orbit_columns),
        "total_s": total,
        **{f"{k}_s": v for k, v in t.items()},
        "rest_s": rest,
        **model.stats,
        "initial_peak_pressure_mpa": s["initial_peak_pressure_mpa"],
        "initial_mean_contact_area_mm2": s["initial_mean_contact_area_mm2"],
        "wear_volume_mm3": s["wear_volume_mm3"],
        "creep_volume_mm3": s["creep_volume_mm3"],
    }


def table(rows: list[dict]) -> str:
    head = (
        "| element size | backend | bearing nodes | hexes | free dofs "
        "| candidates / solved columns "
        "| assembly | factorisation | compliance | contact solves | rest | total | CG steps "
        "| 5 Mc wear |\n|" + "---|" * 14
    )
    lines = [head]
    for r in rows:
        lines.append(
            f"| {r['element_size_mm']:g} mm | {r['backend']} | {r['bearing_nodes']} "
            f"| {r['elements']} | {r['free_dofs']} | {r['candidates']} / {r['solved_columns']} "
            f"| {r['assembly_s']:.1f} s | {r['factorization_s']:.1f} s "
            f"| {r['compliance_s']:.1f} s | {r['contact_s']:.1f} s | {r['rest_s']:.1f} s "
            f"| {r['total_s']:.1f} s | {r['cg_iterations']} | {r['wear_volume_mm3']:.1f} mm³ |"
        )
    return "\n".join(lines)


if __name__ == "__main__":
    init_runtime("cpu", "f64")
    args = sys.argv[1:]
    write = "--write" in args
    sizes = [float(a) for a in args if a != "--write"] or [0.5]
    rows = []
    for size in sizes:
        row = run(size)
        rows.append(row)
        fmt = [f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}" for k, v in row.items()]
        print(" ".join(fmt))
    print(table(rows))
    if write:
        write_section(
            "Finite-element contact",
            f"`PYTHONPATH=. python benchmarks/bench_fe.py --write {' '.join(args)}`: the 28 mm /"
            " 0.04 mm job for 5 Mc (32 contact calls of 16 time points).\n"
            f"{machine_line()}\n\n" + table(rows),
        )
