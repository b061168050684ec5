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
import fcntl
import logging
import os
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


#: The length of an SQLite database file's header [bytes].
SQLITE_HEADER_BYTES = 100
#: SQLite's result codes for a file that is not, or no longer, a database it can read.
_DAMAGED_CODES = {sqlite3.SQLITE_CORRUPT, sqlite3.SQLITE_NOTADB}


def _file_identity(path: str) -> tuple[int, int] | None:
    try:
        st = os.stat(path)
    except FileNotFoundError:
        return None
    return st.st_dev, st.st_ino


def unusable_reason(path: str) -> str | None:
    """Why the file at ``path`` cannot be a queue database, or None (also when it is missing).

    Every file this storage makes holds at least SQLite's first page by the time its creator
    lets go of the set-up lock (switching to WAL writes it), so a file shorter than SQLite's
    100-byte header is damage: truncated, or overwritten with something else. Content that is
    not SQLite's is left for SQLite to find (SQLITE_NOTADB at the first read).

    Only ``os.stat``: the file is never opened outside SQLite, because closing any descriptor
    of a file drops every POSIX lock this process holds on it, SQLite's included; another
    process would then take itself for the last user and delete the WAL in use."""
    try:
        return _size_reason(os.stat(path).st_size)
    except FileNotFoundError:
        return None


def _size_reason(size: int) -> str | None:
    """``unusable_reason`` for a file of ``size`` bytes."""
    if size == 0:
        return "it is empty (truncated)"
    if size < SQLITE_HEADER_BYTES:
        return f"it is {size} bytes, shorter than an SQLite header (truncated or overwritten)"
    return None


class HealingSqliteStorage(SqliteStorage):
    """huey's SQLite storage that survives its file being damaged, replaced, truncated or made
    read-only for a while. The queue only carries wake-up calls (the job store is the truth and
    the reconciler re-fills the queue from it), so a file that cannot be used is moved aside
    (``queue.db.damaged-<time>-<pid>``, kept for a post-mortem and named in the log) and a new
    one is made, instead of wedging every process on it:

    - before each use, a connection whose file was replaced (another process healed it) or has
      become unusable (``unusable_reason``: truncated, overwritten) is dropped;
    - a fresh connection is opened under an exclusive lock on ``<file>.lock``, after checking
      the file and moving it aside if it is damaged; switching it to WAL and creating the tables
      happen under the same lock, so no process ever sees another's half-made file;
    - an operation that fails with SQLITE_CORRUPT or SQLITE_NOTADB marks its file damaged: the
      next connection moves it aside; one that finds its tables gone recreates them;
    - a connection whose set-up fails is closed (huey's own leaks it: descriptors grew on every
      retry against a locked file).

    ``heals`` counts the files this process moved aside, ``replacements`` the times it found
    its file replaced; the reaper reconciles at once when either moves."""

    def __init__(self, *args, **kwargs) -> None:
        self._schema_lost = False
        self._identity: tuple[int, int] | None = None  # the file our connection opened
        self._damaged: tuple[int, int] | None = None  # a file an operation found damaged
        self.heals = 0
        self.replacements = 0
        super().__init__(*args, **kwargs)

    # -- connections ------------------------------------------------------------------------
    def _create_connection(self):
        with self._setup_lock():
            reason = unusable_reason(self.filename)
            identity = _file_identity(self.filename)
            if reason is None and identity is not None and identity == self._damaged:
                reason = "SQLite found it corrupt"
            if reason is not None:
                self._move_aside(reason)
            self._damaged = None
            try:
                conn = self._open()
            except sqlite3.DatabaseError as exc:
                if getattr(exc, "sqlite_errorcode", None) not in _DAMAGED_CODES:
                    raise
                # a good header over garbled pages: SQLite says so at the first read
                self._move_aside(f"SQLite: {exc}")
                conn = self._open()
            self._identity = _file_identity(self.filename)
        return conn

    def _open(self) -> sqlite3.Connection:
        """A connection set up as huey's, with the tables made; closed again if set-up fails."""
        conn = sqlite3.connect(
            self.filename, timeout=self._timeout, check_same_thread=False, **self._conn_kwargs
        )
        try:
            conn.isolation_level = None  # autocommit, as huey's own
            self._set_journal_mode(conn)
            if self._cache_mb:
                conn.execute(f"pragma cache_size={-1000 * self._cache_mb}")
            if self._fsync is not None:
                conn.execute(f"pragma synchronous={2 if self._fsync else 0}")
            for sql in self.ddl:  # a new file gets its tables before anyone else opens it
                conn.execute(sql)
        except BaseException:
            conn.close()
            raise
        return conn

    @contextlib.contextmanager
    def _setup_lock(self):
        # read-only is enough to lock, and works on a file that cannot be written
        fd = os.open(f"{self.filename}.lock", os.O_RDONLY | os.O_CREAT, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX)
            yield
        finally:
            os.close(fd)  # releases the lock

    def _move_aside(self, reason: str) -> None:
        now = time.time()
        stamp = time.strftime("%Y%m%dT%H%M%S", time.gmtime(now)) + f".{int(now * 1e6) % 10**6:06d}"
        aside = f"{self.filename}.damaged-{stamp}-{os.getpid()}"
        while os.path.exists(aside):  # never overwrite an earlier damaged file
            aside += "x"
        for suffix in ("", "-wal", "-shm"):
            with contextlib.suppress(FileNotFoundError):
                os.replace(self.filename + suffix, aside + suffix)
        self.heals += 1
        logger.error(
            "queue: %s cannot be used (%s); moved aside to %s and rebuilt empty; the "
            "reconciler enqueues the queued jobs again from the job store",
            self.filename,
            reason,
            aside,
        )

    def _drop_connection(self) -> None:
        conn = getattr(self, "_conn", None)  # huey's attribute (untyped)
        self._conn = None
        self._identity = None
        if conn is not None:
            with contextlib.suppress(sqlite3.Error):
                conn.close()

    def _connection_is_stale(self) -> bool:
        """Whether the open connection's file was replaced or has become unusable."""
        try:  # one stat per use: this runs before every queue operation
            st = os.stat(self.filename)
        except FileNotFoundError:
            st = None
        if (None if st is None else (st.st_dev, st.st_ino)) != self._identity:
            self.replacements += 1
            logger.warning("queue: %s was replaced; reconnecting to the new file", self.filename)
            return True
        reason = None if st is None else _size_reason(st.st_size)
        if reason is not None:
            self._damaged = self._identity
            logger.warning("queue: %s became unusable (%s)", self.filename, reason)
            return True
        return False

    # -- huey's one entry point to the database ---------------------------------------------
    @contextlib.contextmanager
    def db(self, commit=False, close=False):
        with self.lock:
            if self._conn is not None and self._connection_is_stale():
                self._drop_connection()
            conn = self.conn
            if self._schema_lost:
                self._schema_lost = False
                for sql in self.ddl:
                    conn.execute(sql)
            cursor = conn.cursor()
            try:
                if commit:
                    cursor.execute(self.begin_sql)
                yield cursor
            except BaseException as exc:
                if commit:
                    with contextlib.suppress(sqlite3.Error):
                        conn.rollback()
                if isinstance(exc, sqlite3.DatabaseError):
                    if "no such table" in str(exc):
                        self._schema_lost = True
                    elif getattr(exc, "sqlite_errorcode", None) in _DAMAGED_CODES:
                        self._damaged = self._identity
                    self._drop_connection()
                raise
            else:
                if commit:
                    conn.commit()
            finally:
                with contextlib.suppress(sqlite3.Error):
                    cursor.close()
                if close:
                    self._drop_connection()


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

    def rebuilds(self) -> int:
        """Queue files this process moved aside or found replaced (0 on Redis)."""
        storage = self.huey.storage
        if isinstance(storage, HealingSqliteStorage):
            return storage.heals + storage.replacements
        return 0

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
    last_error: str | None = None  # the exception type of the last failed pass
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
    job enqueued twice is claimed once. When the queue's file was rebuilt (``JobQueue.rebuilds``
    moved), reconciliation runs at once and takes every queued job, however recently enqueued:
    their messages went with the old file. A pass that fails is logged and retried; nothing a
    pass raises ends the thread, and ``alive()`` tells /health whether reconciliation is being
    done at all.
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
        self._started_at: float | None = None
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._loop, name="hipwear-reaper", daemon=True)

    def start(self) -> None:
        self._started_at = time.time()
        self._thread.start()

    def stop(self) -> None:
        self._stop.set()
        self._thread.join(timeout=5.0)

    def alive(self) -> bool:
        """False when the thread is gone, or no reconciliation succeeded in three periods."""
        if self._started_at is None:  # not started (tests, or an app without a reaper)
            return True
        if not self._thread.is_alive():
            return False
        with self.drift.lock:
            last = self.drift.checked_at or self._started_at
        return time.time() - last < 3 * self.reconcile_s + 2 * self.interval_s

    def _loop(self) -> None:
        next_reconcile = time.monotonic() + self.reconcile_s
        rebuilds = self.queue.rebuilds()
        while not self._stop.wait(self.interval_s):
            try:
                reap_once(self.store, self.queue, self.max_attempts)
                now_rebuilt = self.queue.rebuilds()
                if now_rebuilt != rebuilds:
                    reconcile_once(self.store, self.queue, 0.0, self.drift)
                    rebuilds = now_rebuilt
                    next_reconcile = time.monotonic() + self.reconcile_s
                elif time.monotonic() >= next_reconcile:
                    next_reconcile = time.monotonic() + self.reconcile_s
                    reconcile_once(self.store, self.queue, self.reconcile_s, self.drift)
            except BaseException as exc:  # the reaper must outlive any store or queue fault
                with self.drift.lock:
                    self.drift.last_error = type(exc).__name__
                logger.warning(
                    "reaper pass failed (%s: %s); retrying in %.1f s",
                    type(exc).__name__,
                    str(exc)[:200],
                    self.interval_s,
                )
                try:
                    self.store.reconnect()
                except Exception:  # a broken pool must not end the thread either
                    logger.debug("store reconnect failed", exc_info=True)
                if not isinstance(exc, Exception):  # SystemExit, KeyboardInterrupt: let go
                    raise
