"""Does recording progress cost the same at update 20,000 as at update 1? (issue #8 item 9)

Runs one job of many geometry updates (a 100-node cup, 4 time points, an update every 500
cycles: ~20,000 updates) through a real ``hipwear serve`` on the embedded default and samples its
progress once a second. The measure is a ratio within the same run: updates per second over the
last fifth of the job divided by updates per second over the first fifth (1.0: the cost of an
update does not grow with the updates before it; the version that rewrote the whole series and
checkpoint at every update fell from 88 to 19 updates/s, a ratio of 0.22).

    .venv/bin/python benchmarks/bench_progress.py [--updates 20000]

Prints a Markdown table (the "## Progress recording" section of docs/benchmarks.md).
"""

from __future__ import annotations

import argparse
import os
import platform
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import httpx

ROOT = Path(__file__).resolve().parents[1]


def _port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _rate(samples: list[tuple[float, int]], lo: float, hi: float) -> float:
    """Updates per second between the samples at fractions lo and hi of the updates."""
    total = samples[-1][1]
    inside = [(t, u) for t, u in samples if lo * total <= u <= hi * total]
    (t0, u0), (t1, u1) = inside[0], inside[-1]
    return (u1 - u0) / (t1 - t0) if t1 > t0 else float("nan")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--updates", type=int, default=20_000)
    args = parser.parse_args()
    interval = 500
    job = {
        "mesh": {"bearing_nodes": 100},
        "schedule": {
            "cycles": interval * args.updates,  # the schedule allows at most 20,000 updates
            "update_interval_cycles": interval,
            "time_points_per_cycle": 4,
            "creep": False,
        },
    }
    port = _port()
    with tempfile.TemporaryDirectory() as tmp:
        env = {k: v for k, v in os.environ.items() if not k.startswith("HIPWEAR_")}
        env.update(HIPWEAR_DATA_DIR=str(Path(tmp) / "data"), HIPWEAR_WORKER_NICE="0")
        log = open(Path(tmp) / "serve.log", "wb")  # noqa: SIM115 - closed below
        serve = subprocess.Popen(
            [sys.executable, "-m", "hipwear.service.cli", "serve", "--port", str(port)],
            cwd=ROOT,
            env=env,
            stdout=log,
            stderr=subprocess.STDOUT,
            start_new_session=True,
        )
        try:
            client = httpx.Client(base_url=f"http://127.0.0.1:{port}", timeout=10)
            for _ in range(600):
                try:
                    if client.get("/health").json()["workers"]:
                        break
                except httpx.HTTPError:
                    pass
                time.sleep(0.2)
            job_id = client.post("/jobs", json=job).json()["id"]
            samples: list[tuple[float, int]] = []
            while True:
                rec = client.get(f"/jobs/{job_id}").json()
                if rec["status"] == "running" and rec["progress"]["elapsed_s"]:
                    samples.append((rec["progress"]["elapsed_s"], rec["progress"]["updates_done"]))
                if rec["status"] in ("succeeded", "failed", "cancelled"):
                    break
                time.sleep(1.0)
            total = rec["progress"]["updates_done"]
        finally:
            os.killpg(serve.pid, signal.SIGTERM)
            serve.wait(timeout=60)
            log.close()
    first = _rate(samples, 0.0, 0.2)
    last = _rate(samples, 0.8, 1.0)
    machine = f"{platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}"
    print("## Progress recording\n")
    print(
        f"`python benchmarks/bench_progress.py --updates {args.updates}` on {machine}; one job of "
        f"{total} geometry updates through `hipwear serve` (SQLite store), status {rec['status']}."
    )
    print("\n| updates/s, first fifth | updates/s, last fifth | last / first |")
    print("|---|---|---|")
    print(f"| {first:.1f} | {last:.1f} | {last / first:.2f} |")


if __name__ == "__main__":
    main()
