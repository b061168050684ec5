"""CPU per launch of the solver's per-update kernels on a worn batch (issue 27).

    .venv/bin/python benchmarks/bench_kernel_cpu.py [B] [NODES]

B designs (``bench_batch_cpu.py``'s set, default 100) at NODES nodes (5000) run 12 updates of
the schedule through ``kernels.loop._advance``; then each kernel of an update is launched 5
times on that worn state and its process CPU time (both threads) and wall time per launch are
printed. The Newton evaluation is one evaluation (a solve makes several: the kernel profiler's
count, ``ti.init(kernel_profiler=True)``). ``advance_nodes`` is launched with zero cycles, so
the state does not move between launches.
"""

import resource
import sys
import time
from collections.abc import Callable
from dataclasses import replace

import numpy as np
import taichi as ti
from bench_batch_cpu import designs

from hipwear.kernels import init_runtime


def cpu_s() -> float:
    ru = resource.getrusage(resource.RUSAGE_SELF)
    return ru.ru_utime + ru.ru_stime


def bench(name: str, fn: Callable[[], object], reps: int = 5) -> None:
    fn()
    ti.sync()
    c0, t0 = cpu_s(), time.perf_counter()
    for _ in range(reps):
        fn()
    ti.sync()
    c, w = (cpu_s() - c0) / reps, (time.perf_counter() - t0) / reps
    print(f"{name:36s} CPU {c * 1e3:8.2f} ms  wall {w * 1e3:8.2f} ms", flush=True)


def main() -> int:
    b = int(sys.argv[1]) if len(sys.argv) > 1 else 100
    nodes = int(sys.argv[2]) if len(sys.argv) > 2 else 5000
    init_runtime("cpu")
    from hipwear.kernels import foundation, step
    from hipwear.kernels.contact import make_contact_model
    from hipwear.kernels.loop import _advance, _Loop
    from hipwear.kernels.membership import Members
    from hipwear.kernels.runtime import BLOCK
    from hipwear.kernels.schedule import schedule_for
    from hipwear.kernels.state import small_vectors_to_numpy

    ds = [replace(d, bearing_nodes=nodes) for d in designs(b)]
    model = make_contact_model(ds)
    loop = _Loop(ds, model)
    loop.compile_kernels(0)
    series = Members([None] * b, [None] * b).series()
    cycles = 0
    for upd in schedule_for(ds[0])[:12]:
        _advance(loop, upd, cycles, series)
        cycles = upd.cycles_end
    s, m = loop.state, model
    disp = np.ascontiguousarray(small_vectors_to_numpy(s.head_disp_mm))
    q = b * s.n_t
    m.prepare_nodes(s)
    bench("Newton evaluation", lambda: m._evaluate(s, disp, np.ones(q, dtype=np.int32)))
    bench(
        "fields + contact area",
        lambda: foundation.write_foundation_fields(
            s.normal, m._stiffness, m._gap(s), disp, m.clearance_mm, s.triangle_area_mm2,
            s.triangles, BLOCK, s.pressure_mpa, np.empty((q, foundation.n_blocks(s.n_triangles))),
            s.contact_area_mm2,
        ),
    )  # fmt: skip
    bench("warm start (lost force)", lambda: m.warm_start(s))
    bench("stiffness and chunk bounds", lambda: m.prepare_nodes(s))
    bench("rim pressure", loop.rim)
    bench(
        "steps 2-5 (advance_nodes)",
        lambda: step.advance_nodes(
            s, loop.rule, loop.law, loop.wear_params, cycles, 0, loop.creep_per_mpa,
            loop.log10_minutes(cycles), loop.creep_on, BLOCK,
        ),
    )  # fmt: skip
    bench("copy of the penetration", lambda: m._previous_mm.copy_from(s.penetration_mm))
    return 0


if __name__ == "__main__":
    sys.exit(main())
