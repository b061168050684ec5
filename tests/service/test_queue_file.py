"""A damaged SQLite queue file heals instead of wedging the service (issue #23).

What the adversarial pass saw: with a job running and three queued, ``queue.db`` truncated to
0 bytes; the queued jobs never ran, /health said ok, the log repeated ``database is locked``,
descriptors on ``queue.db`` grew, and a restarted ``serve`` exited on ``file is not a database``
(a file of random bytes too). The store is the truth: the damaged file is moved aside (kept and
named in the log), rebuilt empty, and the reconciler re-fills it from the store.

References: the jobs' final states and attempt counts (each ran once, to the end), the files on
disk, and the open descriptors the kernel lists in /proc.
"""

from __future__ import annotations

import os
import sqlite3
import threading
import time
from pathlib import Path

import pytest
from conftest import SMALL_JOB, Pace, free_port, wait_final, wait_until

from hipwear.service.queue import JobQueue, Reaper, unusable_reason


def _aside(queue_file: Path) -> list[Path]:
    """The damaged files kept beside the queue (their -wal and -shm companions left out)."""
    found = queue_file.parent.glob(queue_file.name + ".damaged-*")
    return sorted(p for p in found if not p.name.endswith(("-wal", "-shm")))


def _fds_on(path: Path, pid: int | str = "self") -> int:
    n = 0
    for fd in Path(f"/proc/{pid}/fd").iterdir():
        try:
            if os.readlink(fd).startswith(str(path)):
                n += 1
        except OSError:
            pass
    return n


def test_a_queue_file_truncated_under_open_connections_is_moved_aside_and_rebuilt(
    sqlite_backend,
):
    settings = sqlite_backend.settings()
    api, worker = JobQueue(settings), JobQueue(settings)  # two connections, as two processes
    path = settings.queue_file
    api.run_job("job-1")
    api.run_job("job-2")
    assert worker.pending_job_ids() == {"job-1", "job-2"}
    os.truncate(path, 0)
    assert unusable_reason(str(path)) == "it is empty (truncated)"

    assert api.pending_job_ids() == set()  # the lost messages: the reconciler's to re-send
    aside = _aside(path)
    assert len(aside) == 1 and aside[0].stat().st_size == 0  # kept, as it was found
    assert api.huey.storage.heals == 1
    # (read through SQLite: a plain open() and close() of the file would drop this process's
    # POSIX locks on it, SQLite's own included)
    with sqlite3.connect(path) as check:
        assert check.execute("SELECT count(*) FROM task").fetchone() == (0,)
    api.run_job("job-3")
    # the other connection finds its file replaced and follows it to the new one
    assert worker.pending_job_ids() == {"job-3"}
    assert worker.huey.storage.replacements == 1 and worker.huey.storage.heals == 0
    assert api.rebuilds() == 1 and worker.rebuilds() == 1


def test_a_file_of_random_bytes_is_moved_aside_at_start(sqlite_backend):
    settings = sqlite_backend.settings()
    settings.data_dir.mkdir(parents=True)
    junk = os.urandom(57)
    settings.queue_file.write_bytes(junk)
    queue = JobQueue(settings)  # huey creates its tables here: this raised before
    queue.run_job("job-1")
    assert queue.pending_job_ids() == {"job-1"}
    (aside,) = _aside(settings.queue_file)
    assert aside.read_bytes() == junk


def test_a_corrupt_database_behind_a_good_header_is_moved_aside(sqlite_backend):
    settings = sqlite_backend.settings()
    queue = JobQueue(settings)
    queue.run_job("job-1")
    queue.huey.storage.close()
    data = bytearray(settings.queue_file.read_bytes())
    data[16:] = b"\xa5" * (len(data) - 16)  # SQLite's header kept, every page garbled
    settings.queue_file.write_bytes(bytes(data))
    assert queue.pending_job_ids() == set()  # the connection's set-up found it, moved it aside
    assert len(_aside(settings.queue_file)) == 1
    # an operation on an open connection that SQLite answers with SQLITE_CORRUPT marks the
    # file: the next use moves it aside (WAL pages in use cannot be garbled reliably from
    # outside, so the error is raised as SQLite raises it)
    queue.run_job("job-2")
    corrupt = sqlite3.DatabaseError("database disk image is malformed")
    corrupt.sqlite_errorcode = sqlite3.SQLITE_CORRUPT
    with pytest.raises(sqlite3.DatabaseError), queue.huey.storage.db():
        raise corrupt
    assert queue.pending_job_ids() == set()
    assert len(_aside(settings.queue_file)) == 2


def test_failed_connection_set_ups_leak_no_descriptors(sqlite_backend):
    """huey's own set-up left the connection open when switching to WAL failed (locked): 2 ->
    12 descriptors in 60 s. A lock held by another process now costs no descriptor per retry."""
    import subprocess
    import sys

    settings = sqlite_backend.settings()
    queue = JobQueue(settings)
    queue.huey.storage.close()
    holder = subprocess.Popen(
        [
            sys.executable,
            "-c",
            "import sqlite3, sys; c = sqlite3.connect(sys.argv[1], isolation_level=None); "
            "c.execute('PRAGMA journal_mode=DELETE'); c.execute('BEGIN EXCLUSIVE'); "
            "print('held', flush=True); sys.stdin.read()",
            str(settings.queue_file),
        ],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        text=True,
    )
    try:
        assert holder.stdout.readline().strip() == "held"
        queue.huey.storage._timeout = 0.05
        for _ in range(10):
            with pytest.raises(sqlite3.OperationalError, match="locked"):
                queue.pending_job_ids()
        assert _fds_on(settings.queue_file) == 0
    finally:
        holder.communicate("", timeout=30)
    assert queue.pending_job_ids() == set()


class _FailingQueue:
    """A queue whose reads fail while ``broken`` is set (a queue that cannot be used)."""

    def __init__(self, queue: JobQueue) -> None:
        self.queue = queue
        self.broken = threading.Event()

    def __getattr__(self, name):
        return getattr(self.queue, name)

    def pending_job_ids(self):
        if self.broken.is_set():
            raise sqlite3.DatabaseError("file is not a database")
        return self.queue.pending_job_ids()


def test_the_reconciler_outlives_every_fault_and_health_reports_it(sqlite_backend, make_client):
    client = make_client(sqlite_backend.settings(queue_reconcile_s=0.3), reaper=False)
    store, queue = client.app.state.store, _FailingQueue(client.app.state.queue)
    client.post("/jobs", json=SMALL_JOB)
    reaper = Reaper(store, queue, interval_s=0.05, max_attempts=5, reconcile_s=0.3)
    client.app.state.reaper = reaper
    reconnects = []

    def failing_reconnect():  # even the recovery step fails: the thread must not end
        reconnects.append(1)
        raise RuntimeError("pool is broken")

    store.reconnect = failing_reconnect
    reaper.start()
    try:
        wait_until(lambda: reaper.drift.checked_at, 10, "a first reconciliation")
        assert client.get("/health").status_code == 200
        queue.broken.set()
        health = wait_until(
            lambda: (h := client.get("/health")).status_code == 503 and h.json(),
            10,
            "/health to report the reconciler stalled",
        )
        assert health["queue"] is False and health["status"] == "degraded"
        assert health["queue_drift"]["reconciler_alive"] is False
        assert health["queue_drift"]["last_error"] == "DatabaseError"
        assert reaper._thread.is_alive() and reconnects
        queue.broken.clear()
        wait_until(lambda: client.get("/health").status_code == 200, 10, "recovery")
    finally:
        reaper.stop()


class DamagedServe:
    """One ``serve`` started on a queue file of random bytes (its SQLite store and worker; a
    2 s reconciliation; the jobs paced while ``pace`` is on), shared by the two ``serve``
    tests of the module: each start is an API, a worker consumer and its forked worker with
    Taichi's start and the kernels' front end (~10-15 CPU-s, docs/tests.md)."""

    def __init__(self, tmp: Path) -> None:
        import httpx
        from conftest import FAST_TIMINGS, Backend, Processes

        self.backend = Backend("sqlite", {"data_dir": tmp / "data", **FAST_TIMINGS})
        self.procs = Processes(tmp)
        self.pace = Pace(tmp, 0.3, on=False)
        self.queue_file = self.backend.settings().queue_file
        self.queue_file.parent.mkdir(parents=True)
        self.random_bytes = os.urandom(64)
        self.queue_file.write_bytes(self.random_bytes)
        port = free_port()
        env = self.backend.env(queue_reconcile_s=2.0, **self.pace.settings)
        self.server = self.procs.start(["serve", "--port", str(port)], env, "serve")
        self.http = httpx.Client(base_url=f"http://127.0.0.1:{port}", timeout=30)
        wait_until(lambda: _status(self.http) == 200, 120, "serve to answer")

    def log(self) -> str:
        """Every line of the processes' logs (``procs.logs()`` is each log's tail)."""
        return "".join(p.read_text(errors="replace") for p in self.procs.tmp_path.glob("*.log"))


@pytest.fixture(scope="module")
def damaged_serve(tmp_path_factory):
    service = DamagedServe(tmp_path_factory.mktemp("damaged-serve"))
    try:
        yield service
    finally:
        service.http.close()
        service.procs.close()


def test_serve_starts_on_a_queue_file_of_random_bytes(damaged_serve):
    """A restart on a damaged file exited 1 ('file is not a database'); now it heals and runs.
    (On the module's ``serve``, which a later test's truncation may have healed again: the
    random file is the one aside with its bytes.)"""
    http, procs = damaged_serve.http, damaged_serve.procs
    job = wait_final(http, http.post("/jobs", json=SMALL_JOB).json()["id"], timeout_s=240)
    assert job["status"] == "succeeded", procs.logs()
    aside = [p.read_bytes() for p in _aside(damaged_serve.queue_file)]
    assert aside.count(damaged_serve.random_bytes) == 1, aside  # moved aside, as it was found


def test_a_truncated_queue_under_a_running_service_loses_no_job(damaged_serve):
    """The scenario of the issue, end to end: ``serve`` with a job running (slowed by the test
    delay) and three queued; the queue file truncated to 0 bytes. Every job must run once to
    the end, /health must say what happened, and descriptors on the file stay few. (On the
    module's ``serve``, whose start healed a file of random bytes: the counts are compared with
    those before the truncation.)"""
    http, procs, pace = damaged_serve.http, damaged_serve.procs, damaged_serve.pace
    queue_file = damaged_serve.queue_file
    drift = http.get("/health").json()["queue_drift"]
    aside, moved = len(_aside(queue_file)), damaged_serve.log().count("moved aside to")
    pace.on()  # the first job slow, until it has run through the truncation
    ids = [http.post("/jobs", json=SMALL_JOB).json()["id"] for _ in range(4)]
    wait_until(lambda: http.get(f"/jobs/{ids[0]}").json()["status"] == "running", 120, "a run")
    os.truncate(queue_file, 0)
    t0 = time.monotonic()
    for job_id in ids:
        job = wait_final(http, job_id, timeout_s=240)
        pace.off()  # the other three at speed
        assert job["status"] == "succeeded", procs.logs()
        assert job["attempts"] == 1
    healed_in = time.monotonic() - t0
    health = http.get("/health").json()
    assert health["status"] == "ok" and health["queue"] is True
    assert health["queue_drift"]["queue_files_rebuilt"] >= drift["queue_files_rebuilt"] + 1
    assert health["queue_drift"]["requeued_total"] >= drift["requeued_total"] + 1
    assert len(_aside(queue_file)) >= aside + 1
    assert damaged_serve.log().count("moved aside to") >= moved + 1
    assert _fds_on(queue_file, damaged_serve.server.pid) <= 4, healed_in


def _status(http) -> int | None:
    import httpx

    try:
        return http.get("/health").status_code
    except httpx.HTTPError:
        return None


_READER = (
    "import sys; from hipwear.service.config import Settings; "
    "from hipwear.service.queue import JobQueue; "
    "q = JobQueue(Settings(data_dir=sys.argv[1])); "
    "print(','.join(sorted(q.pending_job_ids()))); q.huey.storage.close()"
)


def test_checking_the_file_never_drops_sqlites_locks(sqlite_backend):
    """The file checks must not open the database file outside SQLite: closing any descriptor
    of it drops this process's POSIX locks, so another process closing its connection took
    itself for the last user and deleted the WAL this process was writing (messages then went
    into a deleted file: the browser tests' workers sat idle with jobs queued)."""
    import subprocess
    import sys

    settings = sqlite_backend.settings()
    api = JobQueue(settings)
    api.run_job("job-1")

    def other_process() -> str:
        out = subprocess.run(
            [sys.executable, "-c", _READER, str(settings.data_dir)],
            capture_output=True,
            text=True,
            check=True,
        )
        return out.stdout.strip()

    assert other_process() == "job-1"  # it opened, read and closed a connection of its own
    api.run_job("job-2")  # through the connection that has been open all along
    assert other_process() == "job-1,job-2"
    assert (settings.data_dir / "queue.db-wal").exists()
