"""Faults of the queue and the store heal without losing a job (issue #8 items 4 and 5).

- Lost queue messages (the SQLite queue's rows deleted, the Redis list flushed): the reaper's
  reconciliation finds the queued jobs that have no message, enqueues them again, reports the
  drift in /metrics and /health, and every job then runs exactly once.
- A store that cannot be written for a while (SQLite: another process holds the write lock
  longer than the busy timeout; PostgreSQL: the database turned read-only and every session
  dropped): /health says ``degraded`` (503) meanwhile, the running job waits and retries on a
  fresh connection pool instead of failing, and finishes with the same numbers as a run that
  saw no fault (rtol 1e-9, the resume tolerance); a submit meanwhile gets 503 + Retry-After.
- A job's ``error`` never carries SQL, parameters or the lease token.

The lost-messages and store-fault tests of one backend share its store, queue and one worker
(``shared``): each worker start is ~5-15 CPU-s of imports, Taichi's start and the kernels'
front end (docs/tests.md). Each reads only the jobs it made; the lost-messages test needs no
worker until its messages are dropped and requeued, so it stops one an earlier test left.
"""

from __future__ import annotations

import sqlite3
import threading
from contextlib import ExitStack

import numpy as np
import pytest
from conftest import (
    FAST_TIMINGS,
    SMALL_JOB,
    Backend,
    SharedWorker,
    redis_pg_backend_in,
    round_off,
    wait_final,
    wait_until,
)
from sqlalchemy import text
from sqlalchemy.exc import OperationalError
from test_routes import assert_problem

RECONCILE = {"queue_reconcile_s": 1.0}


def _drop_queue_messages(backend) -> int:
    """Lose every waiting message, as a truncated queue file or a Redis flush does."""
    settings = backend.settings()
    if backend.name == "sqlite":
        with sqlite3.connect(settings.queue_file) as conn:
            n = conn.execute("DELETE FROM task").rowcount
        return n
    import redis

    from hipwear.service.queue import make_huey

    key = make_huey(settings).storage.queue_key  # huey's name for the queue's list
    client = redis.Redis.from_url(settings.queue_url)
    n = client.llen(key)
    client.delete(key)
    return n


FAULT_SETTINGS = {"sqlite_busy_timeout_s": 0.5, "store_retry_s": 120.0, "lease_s": 30.0}


@pytest.fixture(scope="module", params=["sqlite", "redis+postgres"])
def shared(request, tmp_path_factory):
    tmp = tmp_path_factory.mktemp(f"faults-{request.param.replace('+', '-')}")
    with ExitStack() as stack:
        if request.param == "sqlite":
            backend = Backend("sqlite", {"data_dir": tmp / "data", **FAST_TIMINGS})
        else:
            backend = stack.enter_context(redis_pg_backend_in(tmp))
        # a backend and one worker on it (FAULT_SETTINGS, paced while ``pace`` is on)
        service = SharedWorker(backend, tmp, 0.2, **FAULT_SETTINGS)
        stack.callback(service.procs.close)  # before the backend is removed
        yield service


def test_lost_queue_messages_are_found_requeued_reported_and_run_once(shared, make_client):
    backend, procs = shared.backend, shared.procs
    shared.stop_worker()  # none may take the jobs before their messages are lost
    client = make_client(backend.settings(**RECONCILE))
    ids = [client.post("/jobs", json=SMALL_JOB).json()["id"] for _ in range(6)]
    assert client.get("/metrics").text.count("hipwear_queue_depth 6") == 1
    assert _drop_queue_messages(backend) == 6
    assert "hipwear_queue_depth 0" in client.get("/metrics").text

    def healed():
        health = client.get("/health").json()
        return health if health["queue_drift"]["requeued_total"] >= 6 else None

    health = wait_until(healed, 30, "reconciliation to enqueue the stranded jobs again")
    assert health["status"] == "ok"
    metrics = client.get("/metrics").text
    assert "hipwear_queue_depth 6" in metrics
    assert "hipwear_queue_requeued_total 6" in metrics

    # a duplicate message (a generous reaper, or reconciliation racing a dequeue) is harmless
    client.app.state.queue.submit(ids[:3], client.app.state.store)
    shared.worker()
    for job_id in ids:
        job = wait_final(client, job_id)
        assert job["status"] == "succeeded", procs.logs()
        assert job["attempts"] == 1  # ran once, duplicates and all
    # a check that ran while the last job sat between dequeue and claim counted it missing
    # (and sent a harmless duplicate): the next check, with every job finished, finds none
    wait_until(
        lambda: client.get("/health").json()["queue_drift"]["missing_last"] == 0,
        30,
        "a reconciliation that finds no queued job without its message",
    )


def test_a_job_whose_message_is_waiting_is_not_enqueued_again(sqlite_backend, make_client):
    """Reconciliation compares with the queue; it does not blindly re-send old jobs."""
    from hipwear.service.queue import reconcile_once

    client = make_client(sqlite_backend.settings(), reaper=False)
    ids = [client.post("/jobs", json=SMALL_JOB).json()["id"] for _ in range(3)]
    store, queue = client.app.state.store, client.app.state.queue
    assert reconcile_once(store, queue, older_than_s=0.0) == []
    assert queue.depth() == 3
    _drop_queue_messages(sqlite_backend)
    assert sorted(reconcile_once(store, queue, older_than_s=0.0)) == sorted(ids)
    assert queue.depth() == 3


def test_the_sqlite_queue_heals_after_its_file_loses_its_tables(sqlite_backend, make_client):
    """A queue file replaced by an empty one (tables gone): the storage recreates them."""
    client = make_client(sqlite_backend.settings(), reaper=False)
    queue = client.app.state.queue
    queue.huey.pending_count()
    with sqlite3.connect(sqlite_backend.settings().queue_file) as conn:
        conn.execute("DROP TABLE task")
    with pytest.raises(sqlite3.OperationalError):
        queue.huey.pending_count()
    assert queue.huey.pending_count() == 0  # reconnected and recreated
    assert client.post("/jobs", json=SMALL_JOB).status_code == 202
    assert queue.depth() == 1


class _StoreFault:
    """Makes the job store refuse writes, from another connection, until ``end()`` (or
    ``longest_s``, so that a failing test cannot hang on it)."""

    def __init__(self, backend, longest_s: float = 120.0) -> None:
        self.backend, self.longest_s = backend, longest_s
        self.started = threading.Event()
        self.ended = threading.Event()
        self._end = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)

    def start(self) -> None:
        self._thread.start()
        assert self.started.wait(10)

    def end(self) -> None:
        self._end.set()
        self._thread.join(timeout=30)

    def _run(self) -> None:
        settings = self.backend.settings()
        if self.backend.name == "sqlite":
            conn = sqlite3.connect(settings.store_url.removeprefix("sqlite:///"), timeout=30)
            conn.isolation_level = None
            conn.execute("BEGIN EXCLUSIVE")  # WAL: readers go on, every writer waits
            self.started.set()
            self._end.wait(self.longest_s)
            conn.execute("ROLLBACK")
            conn.close()
        else:
            import psycopg

            dbname = settings.database_url.rsplit("/", 1)[1]
            admin = settings.database_url.rsplit("/", 1)[0] + "/test"
            with psycopg.connect(admin, autocommit=True) as conn:
                conn.execute(f'ALTER DATABASE "{dbname}" SET default_transaction_read_only = on')
                _drop_sessions(conn, dbname)
                self.started.set()
                self._end.wait(self.longest_s)
                conn.execute(f'ALTER DATABASE "{dbname}" SET default_transaction_read_only = off')
                # sessions opened during the fault stay read-only: only a reconnect heals them
        self.ended.set()


def _drop_sessions(conn, dbname: str) -> None:
    conn.execute(
        "SELECT pg_terminate_backend(pid) FROM pg_stat_activity "
        "WHERE datname = %s AND pid <> pg_backend_pid()",
        (dbname,),
    )


#: 1 Mc (~30 updates): at 0.2 s a paced update, seconds for the fault to start while the job
#: runs; the pause ends with the fault (``Pace``) and the rest of the run goes at speed
FAULT_JOB = {**SMALL_JOB, "schedule": {**SMALL_JOB["schedule"], "cycles": 1_000_000}}
#: what the worker logs when a run's progress write fails and it retries (``store.faults``)
RETRYING = "store: progress write failed ("


def _retries(procs) -> int:
    """How often the worker has logged ``RETRYING`` (in its whole log: ``procs.logs()`` is
    each log's tail)."""
    return sum(p.read_text(errors="replace").count(RETRYING) for p in procs.tmp_path.glob("*.log"))


def test_a_store_that_cannot_be_written_for_a_while_delays_jobs_but_fails_none(shared, make_client):
    backend, procs, pace = shared.backend, shared.procs, shared.pace
    from hipwear.service.store import _stores

    url = backend.settings().store_url
    for key in [k for k in _stores if k[1] == url]:  # an earlier test's, with its busy timeout
        _stores.pop(key).dispose()
    client = make_client(backend.settings(**FAULT_SETTINGS))
    shared.worker()
    reference = client.post("/jobs", json={**FAULT_JOB, "name": "no fault"}).json()["id"]
    assert wait_final(client, reference)["status"] == "succeeded", procs.logs()

    pace.on()
    victim = client.post("/jobs", json={**FAULT_JOB, "name": "fault"}).json()["id"]
    wait_until(
        lambda: client.get(f"/jobs/{victim}").json()["progress"]["updates_done"] >= 2,
        120,
        "the job to be part-way through",
    )
    retries = _retries(procs)
    fault = _StoreFault(backend)
    fault.start()
    degraded = wait_until(
        lambda: (r := client.get("/health")).status_code == 503 and r.json(),
        10,
        "/health to report the store as not writable",
    )
    assert degraded["status"] == "degraded" and degraded["store_writable"] is False
    body = assert_problem(client.post("/jobs", json=SMALL_JOB), 503)
    assert "job store" in body["detail"]
    # the fault lasts until the running job's worker has met it and is retrying (a fixed 5 s
    # did not check that it had: a worker stalled that long saw no fault)
    wait_until(
        lambda: _retries(procs) > retries,
        60,
        "the running job's worker to meet the fault and retry",
    )
    assert client.get(f"/jobs/{victim}").json()["status"] == "running"
    fault.end()
    pace.off()
    assert fault.ended.is_set()

    wait_until(lambda: client.get("/health").status_code == 200, 30, "/health to recover")
    done = wait_final(client, victim, timeout_s=180)
    assert done["status"] == "succeeded", (done, procs.logs())
    assert done["attempts"] == 1 and done["error"] is None
    got = client.get(f"/jobs/{victim}/result").json()
    want = client.get(f"/jobs/{reference}/result").json()
    for name, values in want["series"].items():
        np.testing.assert_allclose(
            got["series"][name], values, rtol=1e-9, atol=round_off(values), err_msg=name
        )
    for name, values in want["fields"].items():
        np.testing.assert_allclose(got["fields"][name], values, rtol=1e-9, atol=1e-15, err_msg=name)
    # the store takes jobs again, and the worker (whose pool saw the fault) runs them
    again = client.post("/jobs", json=SMALL_JOB)
    assert again.status_code == 202
    assert wait_final(client, again.json()["id"])["status"] == "succeeded", procs.logs()


def test_a_store_error_shows_no_sql_parameters_or_lease_token(sqlite_backend):
    """``public_error`` on a real SQLAlchemy error whose statement carries the lease token."""
    from hipwear.service.store import Claim, Store
    from hipwear.service.worker import public_error

    settings = sqlite_backend.settings()
    settings.data_dir.mkdir(parents=True)
    store = Store(settings.store_url)
    store.create_schema()
    token = "f00dfeedcafe0123456789abcdef0123"
    with pytest.raises(OperationalError) as caught, store.engine.connect() as conn:
        conn.execute(text("UPDATE no_such_table SET lease_token = :t"), {"t": token})
    raw = str(caught.value)
    assert "UPDATE" in raw and token in raw  # what used to be stored on the job
    claim = Claim("job", token, "{}", 1)
    shown = public_error(caught.value, claim)
    assert "UPDATE" not in shown and token not in shown and "no_such_table" not in shown
    assert shown.startswith("OperationalError")
    assert token not in public_error(RuntimeError(f"lease {token} gone"), claim)
