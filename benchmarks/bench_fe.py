"""Benchmark: one full 5 Mc run of the 28 mm / 0.04 mm case with the finite-element contact.

Usage: python benchmarks/bench_fe.py [element_size_mm ...]   (default 0.5)
Prints, per element size, the wall time broken into assembly, factorisation, compliance
(the triangular solves for the candidate columns), contact solves and the rest of the loop,
and the headline results (peak pressure, contact area, 5 Mc wear volume).
"""

import sys
import time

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
        "bearing_nodes": model.mesh.n_nodes,
        "elements": model.shell.n_elements,
        "candidates": len(model._candidates),
        "total_s": total,
        **{f"{k}_s": v for k, v in t.items()},
        "rest_s": rest,
        **model.stats,
        "initial_peak_pressure_mpa": s["initial_peak_pressure_mpa"],
        "initial_mean_contact_area_mm2": s["initial_mean_contact_area_mm2"],
        "wear_volume_mm3": s["wear_volume_mm3"],
        "creep_volume_mm3": s["creep_volume_mm3"],
    }


if __name__ == "__main__":
    init_runtime("cpu", "f64")
    sizes = [float(a) for a in sys.argv[1:]] or [0.5]
    for size in sizes:
        row = run(size)
        print(" ".join(f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}" for k, v in row.items()))
