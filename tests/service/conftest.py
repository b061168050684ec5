"""Fixtures for the service tests: real apps, real worker processes, real SQLite files in tmp
dirs, and Redis/PostgreSQL on 127.0.0.1 where they run (skipped with the reason otherwise).

Worker and API processes are started in their own sessions and killed (SIGKILL to the process
group) in teardown, so no test leaves a process behind.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import uuid
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import httpx
import pytest

from tests.polling import free_port, wait_until  # noqa: F401 (the tests import them from here)

ROOT = Path(__file__).resolve().parents[2]
REDIS_URL = "redis://127.0.0.1:6379/0"
PG_ADMIN = "postgresql://postgres@127.0.0.1:5432/test"

#: A small job that runs in well under a second once compiled.
SMALL_JOB = {
    "mesh": {"bearing_nodes": 300},
    "schedule": {"cycles": 300000, "update_interval_cycles": 50000, "time_points_per_cycle": 8},
}

#: Short heartbeat and reaper periods, and a lease far longer than any stall of a loaded 2-core
#: machine (a worker at nice 10 compiling kernels can go seconds without renewing): a live
#: worker never loses its job by accident, so every requeue and ``attempts`` count a test sees
#: is the code's doing. A test that kills a worker ends the dead worker's lease itself
#: (``expire_lease``), as the lease would run out, instead of waiting the lease out.
FAST_TIMINGS = {
    "lease_s": 60.0,
    "heartbeat_s": 0.3,
    "reaper_interval_s": 0.3,
    "worker_poll_s": 0.05,
}


class Pace:
    """A worker's pause after every update (``test_update_delay_s``) that lasts only while the
    test needs a slow run (a window to kill or cancel it in): ``settings`` go to the worker,
    ``off()`` ends the pause for every worker started with them, and the rest of their runs
    go at full speed (the pause file is gone); ``on()`` starts it again."""

    def __init__(self, tmp_path: Path, delay_s: float, on: bool = True) -> None:
        self.file = tmp_path / f"paced-{uuid.uuid4().hex[:8]}"
        self.settings = {"test_update_delay_s": delay_s, "test_update_delay_file": self.file}
        if on:
            self.on()

    def on(self) -> None:
        self.file.touch()

    def off(self) -> None:
        self.file.unlink(missing_ok=True)


def run_async(coro):
    """``asyncio.run(coro)`` on a thread of its own: this process may hold the browser tests'
    session-wide playwright, whose event loop runs on the main thread, where ``asyncio.run``
    refuses to start a second one (an xdist process runs files of both folders)."""
    import asyncio
    from concurrent.futures import ThreadPoolExecutor

    with ThreadPoolExecutor(1) as pool:
        return pool.submit(asyncio.run, coro).result()


def wait_dead(pid: int, timeout_s: float = 30.0) -> None:
    """Wait until process pid has exited (gone, or a zombie: it runs no more code)."""

    def dead() -> bool:
        try:
            stat = Path(f"/proc/{pid}/stat").read_text()
        except (FileNotFoundError, ProcessLookupError):
            return True
        return stat.rsplit(")", 1)[1].split()[0] in ("Z", "X")

    wait_until(dead, timeout_s, f"process {pid} to exit")


def expire_lease(store, *job_ids: str) -> None:
    """The leases of these running jobs run out now: what happens ``lease_s`` after their worker
    died (call it once the worker is dead, ``wait_dead``; a live one would renew)."""
    from sqlalchemy import update

    from hipwear.service.store import jobs

    with store.engine.begin() as conn:
        conn.execute(
            update(jobs)
            .where(jobs.c.id.in_(job_ids), jobs.c.status == "running")
            .values(lease_expires_at=0.0)
        )


def env_of(values: dict[str, object]) -> dict[str, str]:
    return {f"HIPWEAR_{k.upper()}": str(v) for k, v in values.items() if v is not None}


class Backend:
    """Where a test's store and queue live, as settings values."""

    def __init__(self, name: str, values: dict[str, object]) -> None:
        self.name = name
        self.values = values

    def settings(self, **extra):
        from hipwear.service.config import Settings

        return Settings(**{**self.values, **extra})

    def env(self, **extra) -> dict[str, str]:
        env = {k: v for k, v in os.environ.items() if not k.startswith("HIPWEAR_")}
        env.update(env_of({**self.values, **extra}))
        env["PYTHONPATH"] = str(ROOT)
        return env


def _redis_reason() -> str | None:
    try:
        import redis
    except ImportError:
        return "the redis client is not installed"
    try:
        redis.Redis.from_url(REDIS_URL, socket_connect_timeout=1).ping()
    except Exception as exc:  # any failure means: no usable Redis here
        return f"no Redis at {REDIS_URL}: {exc}"
    return None


def _pg_reason() -> str | None:
    try:
        import psycopg
    except ImportError:
        return "psycopg is not installed"
    try:
        psycopg.connect(PG_ADMIN, connect_timeout=2).close()
    except Exception as exc:
        return f"no PostgreSQL at {PG_ADMIN}: {exc}"
    return None


@pytest.fixture
def sqlite_backend(tmp_path: Path) -> Backend:
    return Backend("sqlite", {"data_dir": tmp_path / "data", **FAST_TIMINGS})


@pytest.fixture
def redis_pg_backend(tmp_path: Path) -> Iterator[Backend]:
    with redis_pg_backend_in(tmp_path) as backend:
        yield backend


@contextmanager
def redis_pg_backend_in(tmp_path: Path) -> Iterator[Backend]:
    """A Redis queue and a PostgreSQL database of their own (``redis_pg_backend``, for a
    fixture of a wider scope), removed at the end; the test skips where either is missing."""
    for reason in (_redis_reason(), _pg_reason()):
        if reason:
            pytest.skip(reason)
    import psycopg
    import redis

    dbname = f"hipwear_test_{uuid.uuid4().hex[:12]}"
    with psycopg.connect(PG_ADMIN, autocommit=True) as conn:
        conn.execute(f'CREATE DATABASE "{dbname}"')
    queue_name = f"hipwear-test-{uuid.uuid4().hex[:12]}"
    yield Backend(
        "redis+postgres",
        {
            "data_dir": tmp_path / "data",
            "database_url": f"postgresql://postgres@127.0.0.1:5432/{dbname}",
            "queue_url": REDIS_URL,
            "queue_name": queue_name,
            **FAST_TIMINGS,
        },
    )
    from hipwear.service.store import _stores

    for key in [k for k in _stores if dbname in k[1]]:
        _stores.pop(key).dispose()
    with psycopg.connect(PG_ADMIN, autocommit=True) as conn:
        conn.execute(f'DROP DATABASE IF EXISTS "{dbname}" WITH (FORCE)')
    client = redis.Redis.from_url(REDIS_URL)
    # huey keeps only the letters and digits of the queue name in its keys
    for key in client.scan_iter(f"*{''.join(c for c in queue_name if c.isalnum())}*"):
        client.delete(key)


@pytest.fixture(params=["sqlite", "redis+postgres"])
def backend(request) -> Backend:
    name = "sqlite_backend" if request.param == "sqlite" else "redis_pg_backend"
    return request.getfixturevalue(name)


class Processes:
    """Starts service processes in their own sessions; kills every one of them at teardown."""

    def __init__(self, tmp_path: Path) -> None:
        self.tmp_path = tmp_path
        self.procs: list[subprocess.Popen] = []

    def start(self, args: list[str], env: dict[str, str], log_name: str) -> subprocess.Popen:
        log = open(self.tmp_path / f"{log_name}-{len(self.procs)}.log", "wb")  # noqa: SIM115
        proc = subprocess.Popen(
            [sys.executable, "-m", "hipwear.service.cli", "-v", *args],
            cwd=ROOT,
            env=env,
            stdout=log,
            stderr=subprocess.STDOUT,
            start_new_session=True,
        )
        log.close()
        self.procs.append(proc)
        return proc

    def worker(self, backend: Backend, n: int = 1, **extra):
        return self.start(["worker"], backend.env(workers=n, **extra), "worker")

    def api(self, backend: Backend, **extra) -> str:
        port = free_port()
        self.start(["api", "--port", str(port)], backend.env(**extra), "api")
        url = f"http://127.0.0.1:{port}"
        wait_until(lambda: _answers(url), 60.0, "the API to answer /health")
        return url

    def kill(self, proc: subprocess.Popen) -> None:
        if proc.poll() is None:
            try:
                os.killpg(proc.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
        proc.wait(timeout=30)

    def logs(self) -> str:
        return "\n".join(p.read_text(errors="replace")[-4000:] for p in self.tmp_path.glob("*.log"))

    def close(self) -> None:
        for proc in self.procs:
            self.kill(proc)


class SharedWorker:
    """A backend and one worker process on it, shared by the tests of a module: its
    ``Processes``, a ``Pace`` (off until a test turns it on) and the worker settings it starts
    with. ``worker()`` starts the worker where none runs (first use, or a test killed it)."""

    def __init__(self, backend: Backend, tmp: Path, delay_s: float, **settings) -> None:
        self.backend = backend
        self.procs = Processes(tmp)
        self.pace = Pace(tmp, delay_s, on=False)
        self.settings = settings
        self._worker: subprocess.Popen | None = None

    def worker(self) -> subprocess.Popen:
        if self._worker is None or self._worker.poll() is not None:
            self._worker = self.procs.worker(self.backend, **self.pace.settings, **self.settings)
        return self._worker

    def stop_worker(self) -> None:
        if self._worker is not None:
            self.procs.kill(self._worker)


@contextmanager
def shared_sqlite_worker(tmp: Path, delay_s: float) -> Iterator[SharedWorker]:
    """A ``SharedWorker`` on a SQLite store in ``tmp`` (``FAST_TIMINGS``); its processes are
    killed on exit."""
    service = SharedWorker(Backend("sqlite", {"data_dir": tmp / "data", **FAST_TIMINGS}), tmp,
                           delay_s)  # fmt: skip
    try:
        yield service
    finally:
        service.procs.close()


def _answers(url: str) -> bool:
    try:
        return httpx.get(f"{url}/health", timeout=1.0).status_code == 200
    except httpx.HTTPError:
        return False


@pytest.fixture
def procs(tmp_path: Path) -> Iterator[Processes]:
    p = Processes(tmp_path)
    try:
        yield p
    finally:
        p.close()


def run_cli(*args: str, env: dict[str, str] | None = None, cwd: Path | None = None, timeout=300):
    """``python -m hipwear.service.cli ARGS`` to its end, output captured (the CLI tests)."""
    return subprocess.run(
        [sys.executable, "-m", "hipwear.service.cli", *args],
        cwd=cwd or ROOT,
        env=env,
        capture_output=True,
        text=True,
        timeout=timeout,
    )


def wait_final(client, job_id: str, timeout_s: float = 120.0) -> dict:
    """Poll GET /jobs/{id} until the job reaches a final status; return the record."""

    def done():
        job = client.get(f"/jobs/{job_id}").json()
        return job if job["status"] in ("succeeded", "failed", "cancelled") else None

    return wait_until(done, timeout_s, f"job {job_id} to finish")


@pytest.fixture
def make_client():
    """``make_client(settings)``: a TestClient on a fresh app (lifespan and reaper running)."""
    from fastapi.testclient import TestClient

    from hipwear.service.main import create_app

    clients = []

    def make(settings, **kwargs):
        client = TestClient(create_app(settings, **kwargs), base_url="http://127.0.0.1")
        client.__enter__()
        clients.append(client)
        return client

    yield make
    for c in clients:
        c.__exit__(None, None, None)


def round_off(values) -> float:
    """The absolute tolerance of comparing a resumed run's series column with an uninterrupted
    one's: 1e-9 of the column's largest magnitude. A resume agrees to round-off, and a column
    whose entries are zero in exact arithmetic (a contact force's component across a symmetric
    cup, ``contact_force_n``) holds that round-off, not a value a relative tolerance can
    compare."""
    import numpy as np

    return 1e-9 * float(np.max(np.abs(np.asarray(values, dtype=float)), initial=0.0))
