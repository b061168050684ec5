"""The job queue on huey, plus the lease/heartbeat/reaper and reconciliation that huey lacks.

huey delivers a task at most once: a task whose worker process is killed is simply gone, and a
queue file truncated or a Redis flushed loses every waiting message. So the queue only carries
job ids as wake-up calls; the job record in the store is the truth. Enqueueing a job twice is
harmless (the second claim loses), which lets the reaper be generous:

- every running job whose lease went stale is queued and enqueued again (``Store.reap``);
- every queued job that never reached the queue (the API died between insert and enqueue, or
  the queue was down) is enqueued;
- every ``queue_reconcile_s`` the queued jobs are compared with the messages actually waiting,
  and a queued job with no message, enqueued longer ago than that, is enqueued again. The count
  is the queue's *drift*, shown in /metrics and /health.

The embedded default is a SQLite file under the data directory (huey's ``SqliteStorage``, made
to reconnect and recreate its tables after a fault); ``HIPWEAR_QUEUE_URL=redis://...`` selects
``RedisHuey`` for many machines. The task body imports ``service.worker`` lazily, so the API
process (which only enqueues) never loads the solver or Taichi.
"""

from __future__ import annotations

import contextlib
import logging
import sqlite3
import threading
import time
from dataclasses import dataclass, field

from huey import Huey, RedisHuey
from huey.storage import SqliteStorage

from .config import Settings
from .store import Store

logger = logging.getLogger(__name__)

TASK_NAME = "hipwear.run_job"


def _run_job(job_id: str) -> None:
    from . import worker  # worker processes only: this import brings in the solver

    worker.execute_job(job_id)


def _worker_startup() -> None:
    from . import worker

    worker.startup()


def _worker_shutdown() -> None:
    from . import worker

    worker.shutdown()


class HealingSqliteStorage(SqliteStorage):
    """huey's SQLite storage that survives its file being damaged, replaced or made read-only
    for a while: after an error the connection is dropped (SQLite keeps a file it opened
    read-only read-only for good), and tables that have vanished are created again."""

    def __init__(self, *args, **kwargs) -> None:
        self._schema_lost = False
        super().__init__(*args, **kwargs)

    @contextlib.contextmanager
    def db(self, commit=False, close=False):
        if self._schema_lost:
            self._schema_lost = False
            super().initialize_schema()
        try:
            with super().db(commit=commit, close=close) as curs:
                yield curs
        except sqlite3.DatabaseError as exc:
            if "no such table" in str(exc):
                self._schema_lost = True
            self._drop_connection()
            raise

    def _drop_connection(self) -> None:
        conn = getattr(self, "_conn", None)  # huey's attribute (untyped)
        self._conn = None
        if conn is not None:
            with contextlib.suppress(sqlite3.Error):
                conn.close()


class JobQueue:
    """Submit job ids to huey; the same object builds the consumer for ``hipwear worker``."""

    def __init__(self, settings: Settings) -> None:
        self.settings = settings
        self.huey = make_huey(settings)
        self.run_job = self.huey.task(name=TASK_NAME)(_run_job)
        self.huey.on_startup("hipwear.worker_startup")(_worker_startup)
        self.huey.on_shutdown("hipwear.worker_shutdown")(_worker_shutdown)

    @property
    def backend(self) -> str:
        return "redis" if isinstance(self.huey, RedisHuey) else "sqlite"

    def submit(self, job_ids: list[str], store: Store) -> list[str]:
        """Enqueue job ids and mark them enqueued; return those that reached the queue.

        A queue fault is logged, not raised: the jobs stay queued with ``enqueued_at`` unset
        and the reaper enqueues them once the queue answers again."""
        sent = []
        for job_id in job_ids:
            try:
                self.run_job(job_id)
            except Exception as exc:  # the record is the truth; the reaper retries
                logger.warning(
                    "queue: job %s not enqueued (%s); the reaper will retry",
                    job_id,
                    type(exc).__name__,
                )
                break
            sent.append(job_id)
        if sent:
            store.mark_enqueued(sent)
        return sent

    def depth(self) -> int:
        return int(self.huey.pending_count())

    def ping(self) -> bool:
        self.huey.pending_count()
        return True

    def pending_job_ids(self) -> set[str]:
        """The job ids of every message waiting in the queue."""
        return {
            str(task.args[0])
            for task in self.huey.pending()
            if task.name.endswith(TASK_NAME) and task.args
        }

    def consumer(self, n_workers: int):
        """A process-worker consumer: each worker forks, then starts Taichi in its startup hook.

        SIGTERM and SIGINT both stop it after ``shutdown_grace_s``: every running job is
        interrupted and handed back to the queue (it resumes from its checkpoint)."""
        poll = self.settings.worker_poll_s
        return self.huey.create_consumer(
            workers=n_workers,
            worker_type="process",
            periodic=False,
            initial_delay=min(0.05, poll),
            backoff=1.15,
            max_delay=poll,
            check_worker_health=True,
            health_check_interval=1.0,
            shutdown_timeout=self.settings.shutdown_grace_s,
        )


def make_huey(settings: Settings) -> Huey:
    url = settings.queue_url
    if url and url.startswith(("redis://", "rediss://", "unix://")):
        return RedisHuey(settings.queue_name, url=url, results=False, blocking=True, read_timeout=1)
    if url and not url.startswith("sqlite"):
        raise ValueError(f"HIPWEAR_QUEUE_URL={url!r} is neither redis://... nor sqlite:///...")
    path = url.removeprefix("sqlite:///") if url else str(settings.queue_file)
    settings.data_dir.mkdir(parents=True, exist_ok=True)
    return Huey(
        settings.queue_name,
        results=False,
        storage_class=HealingSqliteStorage,
        filename=path,
    )


@dataclass
class QueueDrift:
    """What reconciliation found (the API process's reaper keeps one)."""

    checked_at: float | None = None
    missing_last: int = 0  # queued jobs with no message at the last check
    requeued_total: int = 0  # jobs enqueued again because their message was lost
    lock: threading.Lock = field(default_factory=threading.Lock, repr=False)


def reap_once(store: Store, queue: JobQueue, max_attempts: int) -> list[str]:
    """One reaper pass: requeue stale running jobs and queued jobs that missed the queue."""
    ids = store.reap(max_attempts)
    if ids:
        queue.submit(ids, store)
    return ids


def reconcile_once(
    store: Store, queue: JobQueue, older_than_s: float, drift: QueueDrift | None = None
) -> list[str]:
    """Enqueue again every queued job whose message is not in the queue (lost to a truncated
    file, a Redis flush or a worker that died between dequeue and claim).

    Only jobs enqueued more than ``older_than_s`` ago count, so a message being dequeued right
    now is not doubled; if it is anyway, the duplicate's claim loses and it is skipped."""
    before = time.time() - older_than_s
    candidates = store.queued_enqueued_before(before)
    missing = []
    if candidates:
        waiting = queue.pending_job_ids()
        missing = [job_id for job_id in candidates if job_id not in waiting]
    if missing:
        logger.warning(
            "queue drift: %d queued job(s) had no queue message; enqueued again", len(missing)
        )
        queue.submit(missing, store)
    if drift is not None:
        with drift.lock:
            drift.checked_at = time.time()
            drift.missing_last = len(missing)
            drift.requeued_total += len(missing)
    return missing


class Reaper:
    """Runs ``reap_once`` every ``interval_s`` and ``reconcile_once`` every ``reconcile_s`` in
    a daemon thread (the API process runs one).

    Several reapers (several API replicas) are safe: each requeue is a conditional UPDATE, and a
    job enqueued twice is claimed once.
    """

    def __init__(
        self,
        store: Store,
        queue: JobQueue,
        interval_s: float,
        max_attempts: int,
        reconcile_s: float,
    ) -> None:
        self.store, self.queue = store, queue
        self.interval_s, self.max_attempts = interval_s, max_attempts
        self.reconcile_s = reconcile_s
        self.drift = QueueDrift()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._loop, name="hipwear-reaper", daemon=True)

    def start(self) -> None:
        self._thread.start()

    def stop(self) -> None:
        self._stop.set()
        self._thread.join(timeout=5.0)

    def _loop(self) -> None:
        next_reconcile = time.monotonic() + self.reconcile_s
        while not self._stop.wait(self.interval_s):
            try:
                reap_once(self.store, self.queue, self.max_attempts)
                if time.monotonic() >= next_reconcile:
                    next_reconcile = time.monotonic() + self.reconcile_s
                    reconcile_once(self.store, self.queue, self.reconcile_s, self.drift)
            except Exception as exc:  # the reaper must outlive a store or queue outage
                logger.warning(
                    "reaper pass failed (%s); retrying in %.1f s",
                    type(exc).__name__,
                    self.interval_s,
                )
                self.store.reconnect()
