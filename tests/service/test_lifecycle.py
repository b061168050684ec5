"""Starting and stopping the service as docker, systemd and an operator do (issue #8 items 6, 7
and the exposure part of 10), with real ``hipwear serve`` / ``hipwear worker`` processes.

- SIGTERM to ``serve`` stops the API, hands the running job back to the queue and leaves no
  process behind; the next ``serve`` resumes the job from its checkpoint.
- kill -9 of ``serve`` or of a ``worker`` consumer: every process below it dies too (no orphan
  keeps taking jobs).
- ``serve --smoke`` on a port in use fails with one line and a non-zero exit, and submits
  nothing to whatever answers there.
- ``serve --host 0.0.0.0`` with auth off is refused unless the operator says so.
"""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
from pathlib import Path

import httpx
import pytest
from conftest import ROOT, SMALL_JOB, Pace, free_port, wait_dead, wait_until

SLOW_JOB = {**SMALL_JOB, "name": "slow"}


def _children(pid: int) -> set[int]:
    """Every live descendant of ``pid`` (from /proc)."""
    parents: dict[int, list[int]] = {}
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            stat = (entry / "stat").read_text()
        except OSError:
            continue
        fields = stat.rsplit(")", 1)[1].split()
        if fields[0] == "Z":  # a zombie is dead; its parent has not reaped it yet
            continue
        parents.setdefault(int(fields[1]), []).append(int(entry.name))
    out, todo = set(), [pid]
    while todo:
        for child in parents.get(todo.pop(), []):
            out.add(child)
            todo.append(child)
    return out


def _alive(pids: set[int]) -> set[int]:
    alive = set()
    for pid in pids:
        try:
            state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
        except OSError:
            continue
        if state != "Z":
            alive.add(pid)
    return alive


def _pace(procs) -> Pace:
    """The 0.3 s pause per update of the jobs that ``serve`` runs, on until ``off()``: only
    for a job that must be part-way through when the test stops or kills something."""
    return Pace(procs.tmp_path, 0.3)


def _serve(procs, backend, port: int, pace: Pace, *extra: str, **settings):
    # a lease far longer than any stall of a loaded 2-core machine: every hand-back these tests
    # count must come from the code under test, never from a lease that ran out meanwhile
    env = backend.env(**pace.settings, **{"lease_s": 20.0, **settings})
    return procs.start(["serve", "--port", str(port), *extra], env, "serve")


def _client(port: int) -> httpx.Client:
    return httpx.Client(base_url=f"http://127.0.0.1:{port}", timeout=10)


def _up(client: httpx.Client) -> bool:
    try:
        health = client.get("/health").json()
    except httpx.HTTPError:
        return False
    return bool(health["workers"])


def _serve_a_running_job(procs, backend, pace) -> tuple[subprocess.Popen, httpx.Client, str]:
    """A ``serve`` with a slow job part-way through: (the serve process, a client, job id)."""
    port = free_port()
    serve = _serve(procs, backend, port, pace)
    client = _client(port)
    wait_until(lambda: _up(client), 120, "serve and its worker to come up")
    job_id = client.post("/jobs", json=SLOW_JOB).json()["id"]
    wait_until(lambda: _running(client, job_id), 120, "the job to be part-way through")
    return serve, client, job_id


def _running(client: httpx.Client, job_id: str, updates: int = 2) -> dict | None:
    job = client.get(f"/jobs/{job_id}").json()
    ok = job["status"] == "running" and job["progress"]["updates_done"] >= updates
    return job if ok else None


def test_sigterm_to_serve_hands_the_job_back_and_leaves_no_process(sqlite_backend, procs):
    pace = _pace(procs)
    serve, client, job_id = _serve_a_running_job(procs, sqlite_backend, pace)
    tree = _children(serve.pid)
    assert len(tree) >= 2  # the worker consumer and its forked worker process

    serve.send_signal(signal.SIGTERM)
    assert serve.wait(timeout=60) == 0
    wait_until(lambda: not _alive(tree), 30, "every process of serve to exit")

    # the job was handed back with its checkpoint, not left running for a lease to expire
    from hipwear.service.store import Store

    store = Store(sqlite_backend.settings().store_url)
    job = store.get_job(job_id)
    assert job.status == "queued", job
    assert store.load_checkpoint(job_id) is not None
    store.dispose()

    pace.off()  # the resumed run at speed
    serve = _serve(procs, sqlite_backend, client.base_url.port, pace)
    wait_until(lambda: _up(client), 120, "serve to come up again")
    done = wait_until(
        lambda: (j := client.get(f"/jobs/{job_id}").json())["status"] == "succeeded" and j,
        180,
        "the job to finish",
    )
    assert done["attempts"] == 2 and done["resumed_from_cycle"] > 0
    serve.send_signal(signal.SIGTERM)
    assert serve.wait(timeout=60) == 0


def test_kill_9_of_a_worker_consumer_releases_its_job_and_its_workers_exit(
    backend, procs, make_client
):
    client = make_client(backend.settings(), reaper=False)
    consumer = procs.worker(backend, test_update_delay_s=0.3)
    job_id = client.post("/jobs", json=SLOW_JOB).json()["id"]
    job = wait_until(lambda: _running(client, job_id), 120, "the job to be part-way through")
    forked = _children(consumer.pid)
    assert forked
    os.kill(consumer.pid, signal.SIGKILL)
    consumer.wait(timeout=30)
    wait_until(lambda: not _alive(forked), 30, "the consumer's workers to exit")
    # released at once by the dying worker (no reaper runs here, and the lease is still valid)
    released = client.get(f"/jobs/{job_id}").json()
    assert released["status"] == "queued", released
    assert released["progress"]["updates_done"] >= job["progress"]["updates_done"]


def test_sigterm_to_a_worker_consumer_hands_its_job_back_at_once(backend, procs, make_client):
    client = make_client(backend.settings(), reaper=False)
    consumer = procs.worker(backend, test_update_delay_s=0.3)
    job_id = client.post("/jobs", json=SLOW_JOB).json()["id"]
    wait_until(lambda: _running(client, job_id), 120, "the job to be part-way through")
    forked = _children(consumer.pid)
    consumer.send_signal(signal.SIGTERM)
    consumer.wait(timeout=60)
    wait_until(lambda: not _alive(forked), 30, "the consumer's workers to exit")
    assert client.get(f"/jobs/{job_id}").json()["status"] == "queued"


def _run_cli(*args: str, env: dict[str, str], timeout: float = 120):
    return subprocess.run(
        [sys.executable, "-m", "hipwear.service.cli", *args],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
        timeout=timeout,
    )


def test_serve_smoke_on_a_port_in_use_fails_with_one_line_and_submits_nothing(
    sqlite_backend, tmp_path, procs
):
    other = sqlite_backend  # another hipwear API already answers on the port
    url = procs.api(other)
    port = int(url.rsplit(":", 1)[1])
    mine = {**sqlite_backend.values, "data_dir": tmp_path / "mine"}
    from conftest import Backend

    proc = _run_cli("serve", "--smoke", "--port", str(port), env=Backend("sqlite", mine).env())
    assert proc.returncode != 0
    err = proc.stderr.strip().splitlines()
    assert len(err) == 1 and "cannot listen" in err[0] and str(port) in err[0], proc.stderr
    assert "Traceback" not in proc.stderr and "smoke job" not in proc.stdout
    assert httpx.get(f"{url}/jobs").json()["total"] == 0
    assert not (tmp_path / "mine").exists()  # it stopped before it made anything


def test_serve_refuses_a_public_address_with_auth_off(sqlite_backend):
    proc = _run_cli(
        "serve", "--host", "0.0.0.0", "--port", str(free_port()), env=sqlite_backend.env()
    )
    assert proc.returncode == 1
    assert "HIPWEAR_AUTH_TOKENS" in proc.stderr and "0.0.0.0" in proc.stderr
    assert "Traceback" not in proc.stderr
    proc = _run_cli(
        "api", "--host", "0.0.0.0", "--port", str(free_port()), env=sqlite_backend.env()
    )
    assert proc.returncode == 1 and "refusing to serve 0.0.0.0" in proc.stderr


@pytest.mark.parametrize("extra", [{"auth_tokens": "s3cret"}, {"allow_insecure": "true"}])
def test_a_public_address_is_served_with_a_token_or_an_explicit_opt_in(
    sqlite_backend, procs, extra
):
    port = free_port()
    proc = procs.start(
        ["api", "--host", "0.0.0.0", "--port", str(port)], sqlite_backend.env(**extra), "api"
    )

    def answers():
        try:
            with socket.create_connection(("127.0.0.1", port), timeout=1):
                return True
        except OSError:
            return proc.poll() is not None  # exited: stop waiting, the assert below says why

    wait_until(answers, 60, "the API to listen")
    assert proc.poll() is None, procs.logs()
    proc.send_signal(signal.SIGTERM)
    assert proc.wait(timeout=30) == 0


def test_serve_restarts_a_worker_pool_that_died_and_kill_9_takes_the_new_pool_with_it(
    sqlite_backend, procs
):
    """Two properties on one ``serve`` (each ``serve`` start is an API, a worker consumer and
    its forked worker with Taichi's start and the kernels' front end: ~15 CPU-s): a worker pool
    killed under a running job is restarted and the job completes; then, with a second job
    part-way through on the restarted pool, kill -9 of ``serve`` takes every process below it
    with it (no orphan keeps taking jobs)."""
    pace = _pace(procs)
    serve, client, job_id = _serve_a_running_job(procs, sqlite_backend, pace)
    (pool,) = [
        p
        for p in _children(serve.pid)
        if serve.pid == _ppid(p) and b"worker" in Path(f"/proc/{p}/cmdline").read_bytes()
    ]
    forked = _children(pool)
    os.kill(pool, signal.SIGKILL)
    for pid in forked:
        wait_dead(pid)
    pace.off()  # the pool's worker is gone: the resumed run at speed
    done = wait_until(
        lambda: (j := client.get(f"/jobs/{job_id}").json())["status"] == "succeeded" and j,
        240,
        "the job to finish on the restarted pool",
    )
    assert done["attempts"] == 2 and done["resumed_from_cycle"] > 0
    assert pool not in _children(serve.pid)

    # kill -9 of serve with a job running on the restarted pool
    pace.on()
    second = client.post("/jobs", json=SLOW_JOB).json()["id"]
    wait_until(lambda: _running(client, second), 120, "the second job to be part-way through")
    tree = _children(serve.pid)
    assert len(tree) >= 2  # the worker consumer and its forked worker process
    os.kill(serve.pid, signal.SIGKILL)
    serve.wait(timeout=30)
    wait_until(lambda: not _alive(tree), 30, "the orphaned worker processes to exit")


def _ppid(pid: int) -> int:
    return int(Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[1])
