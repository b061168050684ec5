"""API memory under slow readers of a large mesh (issue #23: 183 -> 405 MB under 20 slow readers
of a 3.7 MB mesh, 305 MB after).

Starts ``hipwear api`` on a temporary SQLite store, writes one finished job with a 20k-node
mesh straight into the store, then reads ``GET /jobs/{id}/mesh`` (JSON) with 1 and then with
20 readers that each take 64 KiB every 50 ms, sampling the API's resident memory (VmRSS) every
0.1 s. The baseline is the single reader in the same script: the 20 readers should cost about
what one does, since they share one rendered copy.

    .venv/bin/python -m benchmarks.bench_downloads [--readers 20] [--nodes 20000]
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import tempfile
import threading
import time
from pathlib import Path

import httpx
import numpy as np

from benchmarks.bench_service import _port, _start, _stop, wait_healthy

ROOT = Path(__file__).resolve().parents[1]


def _rss_mb(pid: int) -> float:
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024
    return float("nan")


def _slow_read(url: str, done: list[int]) -> None:
    with httpx.Client(timeout=120) as http, http.stream("GET", url) as resp:
        n = 0
        for chunk in resp.iter_bytes(64 * 1024):
            n += len(chunk)
            time.sleep(0.05)
        done.append(n)


def _peak_during(pid: int, readers: int, url: str) -> tuple[float, float, int]:
    done: list[int] = []
    threads = [threading.Thread(target=_slow_read, args=(url, done)) for _ in range(readers)]
    t0 = time.perf_counter()
    for t in threads:
        t.start()
    peak = _rss_mb(pid)
    while any(t.is_alive() for t in threads):
        peak = max(peak, _rss_mb(pid))
        time.sleep(0.1)
    return peak, time.perf_counter() - t0, sum(done)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--readers", type=int, default=20)
    ap.add_argument("--nodes", type=int, default=20000)
    args = ap.parse_args()
    sys.path.insert(0, str(ROOT))
    from hipwear.schemas import JobStatus
    from hipwear.service.store import Mesh, get_store

    tmp = Path(tempfile.mkdtemp(prefix="hipwear-bench-dl-"))
    port = _port()
    env = {k: v for k, v in os.environ.items() if not k.startswith("HIPWEAR_")}
    env.update(HIPWEAR_DATA_DIR=str(tmp), PYTHONPATH=str(ROOT))
    api = _start(["api", "--port", str(port)], env, tmp / "api.log")
    base = f"http://127.0.0.1:{port}"
    try:
        wait_healthy(base)
        job_id = httpx.post(f"{base}/jobs", json={"mesh": {"bearing_nodes": 300}}).json()["id"]
        store = get_store(f"sqlite:///{tmp / 'jobs.db'}")
        claim = store.claim(job_id, "bench:1", 600.0, "cpu")
        rng = np.random.default_rng(1)
        n = args.nodes
        fields = {f"field_{k}": rng.uniform(0, 1, n) for k in range(6)}
        mesh = Mesh(rng.uniform(-14, 14, (n, 3)), rng.integers(0, n, (2 * n, 3)), fields)
        store.finish(claim, JobStatus.succeeded, summary={}, series={}, mesh=mesh, completed=True)
        url = f"{base}/jobs/{job_id}/mesh"
        idle = _rss_mb(api.pid)
        one_peak, one_s, one_bytes = _peak_during(api.pid, 1, url)
        many_peak, many_s, many_bytes = _peak_during(api.pid, args.readers, url)
        after = _rss_mb(api.pid)
    finally:
        _stop(api)
    body_mb = one_bytes / 2**20
    print(
        f"machine: {platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}"
    )
    print(f"mesh JSON body: {body_mb:.1f} MB ({args.nodes} nodes)")
    print("| readers | API RSS before [MB] | peak [MB] | growth [MB] | read time [s] |")
    print("|---|---|---|---|---|")
    print(f"| 1 | {idle:.0f} | {one_peak:.0f} | {one_peak - idle:.0f} | {one_s:.1f} |")
    print(
        f"| {args.readers} | {one_peak:.0f} | {many_peak:.0f} | {many_peak - idle:.0f} | "
        f"{many_s:.1f} |"
    )
    print(f"after the readers: {after:.0f} MB; bytes served {many_bytes / 2**20:.0f} MB")
    print(
        f"growth with {args.readers} readers / growth with 1: "
        f"{(many_peak - idle) / max(one_peak - idle, 1e-9):.2f}"
    )


if __name__ == "__main__":
    main()
