"""Service benchmark on the embedded default (SQLite store + SqliteHuey, one real worker).

Measures
  1. the service's overhead on a short job: end-to-end time (POST until a poller sees
     ``succeeded``) minus the solver loop time (``loop_wall_s``), and minus the whole solver call
     (``run_wall_s``: set-up and kernel compilation included), after one warm-up job;
  2. ``POST /jobs`` latency with 50 concurrent clients;
  3. ``GET /jobs/{id}`` latency with 50 concurrent pollers, with the worker busy on a long job
     and with no worker running.

    .venv/bin/python benchmarks/bench_service.py [--jobs 5] [--requests 40]

Prints a Markdown table (the "## Service" section of docs/benchmarks.md).
"""

from __future__ import annotations

import argparse
import asyncio
import importlib.util
import os
import platform
import signal
import socket
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import httpx

ROOT = Path(__file__).resolve().parents[1]
SHORT_JOB = {
    "mesh": {"bearing_nodes": 300},
    "schedule": {"cycles": 300000, "update_interval_cycles": 50000, "time_points_per_cycle": 8},
}
#: Runs long enough (minutes on 2 cores) to keep the worker busy through one polling phase.
LONG_JOB = {"mesh": {"bearing_nodes": 50000}, "schedule": {"cycles": 100_000_000}}
N_CLIENTS = 50


def _port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _start(args: list[str], env: dict[str, str], log: Path) -> subprocess.Popen:
    with open(log, "wb") as fh:
        return subprocess.Popen(
            [sys.executable, "-m", "hipwear.service.cli", *args],
            cwd=ROOT,
            env=env,
            stdout=fh,
            stderr=subprocess.STDOUT,
            start_new_session=True,
        )


def wait_healthy(url: str, tries: int = 300) -> None:
    """Until ``url``'s /health answers 200 (0.1 s between tries)."""
    for _ in range(tries):
        try:
            if httpx.get(f"{url}/health", timeout=1).status_code == 200:
                return
        except httpx.HTTPError:
            time.sleep(0.1)


def _stop(proc: subprocess.Popen) -> None:
    if proc.poll() is None:
        os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()


def _server_stack() -> str:
    """The event loop and HTTP parser uvicorn's "auto" picks in this environment."""
    loop = "uvloop" if importlib.util.find_spec("uvloop") else "asyncio"
    http = "httptools" if importlib.util.find_spec("httptools") else "h11"
    return f"{loop} + {http}"


def _pct(values: list[float], q: float) -> float:
    s = sorted(values)
    return s[min(len(s) - 1, int(round(q * (len(s) - 1))))]


def overhead(url: str, n_jobs: int) -> list[dict[str, float]]:
    rows = []
    with httpx.Client(base_url=url, timeout=60.0) as c:
        for i in range(n_jobs + 1):
            t0 = time.perf_counter()
            job = c.post("/jobs", json=SHORT_JOB).json()
            while job["status"] in ("queued", "running"):
                time.sleep(0.005)
                job = c.get(f"/jobs/{job['id']}").json()
            e2e = time.perf_counter() - t0
            assert job["status"] == "succeeded", job
            if i == 0:
                continue  # warm-up: the worker's first run compiles from Taichi's offline cache
            rows.append(
                {
                    "e2e_s": e2e,
                    "loop_s": job["loop_wall_s"],
                    "run_s": job["run_wall_s"],
                    "minus_loop_s": e2e - job["loop_wall_s"],
                    "minus_run_s": e2e - job["run_wall_s"],
                }
            )
    return rows


async def _latency(
    url: str, method: str, path_of, per_client: int, interval_s: float = 0.0
) -> list[float]:
    """Latencies of ``N_CLIENTS`` concurrent clients; each waits ``interval_s`` between the
    starts of its requests (0: back to back, i.e. saturation)."""
    times: list[float] = []
    limits = httpx.Limits(max_connections=N_CLIENTS, max_keepalive_connections=N_CLIENTS)
    async with httpx.AsyncClient(base_url=url, timeout=60.0, limits=limits) as c:

        async def client(k: int) -> None:
            if interval_s:
                await asyncio.sleep(interval_s * k / N_CLIENTS)  # spread the pollers' phases
            for i in range(per_client):
                t0 = time.perf_counter()
                if method == "POST":
                    r = await c.post("/jobs", json=SHORT_JOB)
                    assert r.status_code == 202, r.text
                else:
                    r = await c.get(path_of(k, i))
                    assert r.status_code == 200, r.text
                times.append(time.perf_counter() - t0)
                if interval_s:
                    await asyncio.sleep(max(0.0, interval_s - (time.perf_counter() - t0)))

        await asyncio.gather(*(client(k) for k in range(N_CLIENTS)))
    return times


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--jobs", type=int, default=5, help="short jobs timed for the overhead")
    ap.add_argument("--requests", type=int, default=40, help="requests per concurrent client")
    ap.add_argument(
        "--interval", type=float, default=0.5, help="seconds between one client's requests"
    )
    args = ap.parse_args()

    data = Path(tempfile.mkdtemp(prefix="hipwear-bench-"))
    env = {k: v for k, v in os.environ.items() if not k.startswith("HIPWEAR_")}
    env.update(HIPWEAR_DATA_DIR=str(data), PYTHONPATH=str(ROOT))
    port = _port()
    url = f"http://127.0.0.1:{port}"
    api = _start(["api", "--port", str(port)], env, data / "api.log")
    worker = _start(["worker"], env, data / "worker.log")
    try:
        wait_healthy(url)
        rows = overhead(url, args.jobs)
        iv = args.interval
        done = [j["id"] for j in httpx.get(f"{url}/jobs", params={"limit": 200}).json()["items"]]
        long_id = httpx.post(f"{url}/jobs", json=LONG_JOB).json()["id"]

        def long_status() -> str:
            return httpx.get(f"{url}/jobs/{long_id}").json()["status"]

        while long_status() == "queued":
            time.sleep(0.05)
        busy = asyncio.run(
            _latency(
                url, "GET", lambda k, i: f"/jobs/{done[(k * 7 + i) % len(done)]}", args.requests, iv
            )
        )
        busy_throughout = long_status() == "running"
        _stop(worker)  # the other latency phases measure the API alone (jobs stay queued)
        post = asyncio.run(_latency(url, "POST", None, args.requests, iv))
        ids = [j["id"] for j in httpx.get(f"{url}/jobs", params={"limit": 200}).json()["items"]]

        def path(k: int, i: int) -> str:
            return f"/jobs/{ids[(k * 7 + i) % len(ids)]}"

        get = asyncio.run(_latency(url, "GET", path, args.requests, iv))
        t0 = time.perf_counter()
        sat = asyncio.run(_latency(url, "GET", path, args.requests))
        sat_rps = len(sat) / (time.perf_counter() - t0)
    finally:
        _stop(worker)
        _stop(api)

    ms = 1e3
    med = {k: statistics.median(r[k] for r in rows) for k in rows[0]}
    worst = {k: max(r[k] for r in rows) for k in rows[0]}
    lines = [
        f"Machine: {platform.machine()}, {os.cpu_count()} cores, Python "
        f"{platform.python_version()}; API (uvicorn, 1 process, {_server_stack()}) and 1 worker "
        "on the embedded "
        "default (SQLite store + SqliteHuey); clients on the same machine.",
        "",
        f"Short job ({SHORT_JOB}), {len(rows)} runs after one warm-up, median (worst):",
        "",
        "| quantity | time |",
        "|---|---|",
        f"| end to end (POST to `succeeded` seen by a 5 ms poller) | {med['e2e_s']:.3f} s "
        f"({worst['e2e_s']:.3f} s) |",
        f"| solver loop (`loop_wall_s`) | {med['loop_s']:.3f} s ({worst['loop_s']:.3f} s) |",
        f"| whole solver call incl. set-up and kernel compile (`run_wall_s`) "
        f"| {med['run_s']:.3f} s ({worst['run_s']:.3f} s) |",
        f"| **end to end minus loop** | **{med['minus_loop_s']:.3f} s** "
        f"({worst['minus_loop_s']:.3f} s) |",
        f"| end to end minus whole solver call (queue, claim, checkpoints, result store, poll) "
        f"| {med['minus_run_s']:.3f} s ({worst['minus_run_s']:.3f} s) |",
        "",
        f"Request latency, {N_CLIENTS} concurrent clients x {args.requests} requests, each "
        f"client starting a request every {iv} s ({N_CLIENTS / iv:.0f} requests/s offered):",
        "",
        "| request | p50 | p99 | max |",
        "|---|---|---|---|",
        f"| `POST /jobs` | {_pct(post, 0.5) * ms:.1f} ms | {_pct(post, 0.99) * ms:.1f} ms | "
        f"{max(post) * ms:.1f} ms |",
        f"| `GET /jobs/{{id}}`, no worker running | {_pct(get, 0.5) * ms:.1f} ms "
        f"| {_pct(get, 0.99) * ms:.1f} ms | {max(get) * ms:.1f} ms |",
        f"| `GET /jobs/{{id}}`, the worker running a {LONG_JOB['mesh']['bearing_nodes']}-node job"
        f"{'' if busy_throughout else ' (it finished during the phase)'} "
        f"| {_pct(busy, 0.5) * ms:.1f} ms | {_pct(busy, 0.99) * ms:.1f} ms "
        f"| {max(busy) * ms:.1f} ms |",
        f"| `GET /jobs/{{id}}`, back to back (saturation, {sat_rps:.0f} requests/s) "
        f"| {_pct(sat, 0.5) * ms:.1f} ms | {_pct(sat, 0.99) * ms:.1f} ms "
        f"| {max(sat) * ms:.1f} ms |",
    ]
    print("\n".join(lines))


if __name__ == "__main__":
    main()
