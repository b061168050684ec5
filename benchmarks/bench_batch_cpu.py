"""One batch of B designs at 5k nodes in one process: CPU, wall and peak memory (issue 27).

    .venv/bin/python benchmarks/bench_batch_cpu.py 1000 [CHUNK]

The designs are ``bench_throughput.py``'s (head 28/32/36 mm, clearance 0.02-0.10 mm,
inclination 30-42 deg, 5 Mc), run by ``kernels.batch.run_designs`` as one batch after a
two-design warm-up (compilation), or as batches of at most CHUNK designs (a study or a sweep
of B designs runs in the batches its memory budget sizes: at most 253 at 5k nodes). Prints
the wall time, the process CPU time (both threads), the designs per second that CPU time
allows on two idle cores (2 B / CPU), and the growth of the peak RSS over the batch (VmHWM
reset before). Run it in another checkout's directory with that tree first on ``sys.path`` to
measure that tree (``bench_throughput.py`` alternates two trees, which a 1000-design batch
makes long).
"""

import os
import resource
import sys
import time

from bench_sweep import _designs as designs  # the same set as bench_sweep and bench_throughput

from hipwear.kernels import init_runtime
from hipwear.kernels.batch import run_designs


def cpu_s() -> float:
    ru = resource.getrusage(resource.RUSAGE_SELF)
    return ru.ru_utime + ru.ru_stime


def peak_mb() -> float:
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmHWM"):
                return int(line.split()[1]) / 1024
    return 0.0


def main() -> int:
    b = int(sys.argv[1]) if len(sys.argv) > 1 else 100
    chunk = int(sys.argv[2]) if len(sys.argv) > 2 else b
    init_runtime("cpu")
    run_designs(designs(2), batch_size=2)
    ds = designs(b)
    with open("/proc/self/clear_refs", "w") as f:
        f.write("5")
    with open("/proc/self/statm") as f:
        before = int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2**20
    print(f"load before {os.getloadavg()}", flush=True)
    c0, t0 = cpu_s(), time.perf_counter()
    runs = run_designs(ds, batch_size=chunk)
    wall, cpu = time.perf_counter() - t0, cpu_s() - c0
    assert all(not isinstance(r.outcome, BaseException) for r in runs)
    grow = peak_mb() - before
    print(
        f"B={b} in batches of {chunk}: wall {wall:.1f} s ({b / wall:.2f} designs/s), "
        f"CPU {cpu:.1f} s "
        f"({cpu / b * 1e3:.1f} ms/design; 2 idle cores: {2 * b / cpu:.1f} designs/s), "
        f"peak +{grow:.0f} MB ({grow / b:.2f} MB/design), "
        f"wear0 {runs[0].outcome.summary['wear_volume_mm3']!r}; load after {os.getloadavg()}",
        flush=True,
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
