"""The job queue on huey, plus the lease/heartbeat/reaper that huey itself lacks.

huey delivers a task at most once: a task whose worker process is killed is simply gone. So the
queue only carries job ids as wake-up calls; the job record in the store is the truth. Enqueueing
a job twice is harmless (the second claim loses), which lets the reaper be generous: every job
whose lease went stale, or that never reached the queue, is enqueued again.

The embedded default is a ``SqliteHuey`` file under the data directory; ``HIPWEAR_QUEUE_URL=
redis://...`` selects ``RedisHuey`` for many machines. The task body imports ``service.worker``
lazily, so the API process (which only enqueues) never loads the solver or Taichi.
"""

from __future__ import annotations

import logging
import threading
from functools import lru_cache

from huey import Huey, RedisHuey, SqliteHuey

from .config import Settings, get_settings
from .store import Store, get_store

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

    def submit(self, job_ids: list[str], store: Store) -> None:
        """Enqueue job ids and mark them enqueued (a failure leaves them to the reaper)."""
        for job_id in job_ids:
            self.run_job(job_id)
        store.mark_enqueued(job_ids)

    def depth(self) -> int:
        return int(self.huey.pending_count())

    def ping(self) -> bool:
        self.huey.pending_count()
        return True

    def consumer(self, n_workers: int):
        """A process-worker consumer: each worker forks, then starts Taichi in its startup hook."""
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
        )


def make_huey(settings: Settings) -> Huey:
    url = settings.queue_url
    if url and url.startswith(("redis://", "rediss://", "unix://")):
        return RedisHuey(settings.queue_name, url=url, results=False, blocking=True, read_timeout=1)
    if url and not url.startswith("sqlite"):
        raise ValueError(f"HIPWEAR_QUEUE_URL={url!r} is neither redis://... nor sqlite:///...")
    path = url.removeprefix("sqlite:///") if url else str(settings.queue_file)
    settings.data_dir.mkdir(parents=True, exist_ok=True)
    return SqliteHuey(settings.queue_name, filename=path, results=False)


@lru_cache
def get_queue() -> JobQueue:
    return JobQueue(get_settings())


def reap_once(store: Store, queue: JobQueue, max_attempts: int) -> list[str]:
    """One reaper pass: requeue stale running jobs and queued jobs that missed the queue."""
    ids = store.reap(max_attempts)
    if ids:
        queue.submit(ids, store)
    return ids


class Reaper:
    """Runs ``reap_once`` every ``interval_s`` in a daemon thread (the API process runs one).

    Several reapers (several API replicas) are safe: each requeue is a conditional UPDATE, and a
    job enqueued twice is claimed once.
    """

    def __init__(self, store: Store, queue: JobQueue, interval_s: float, max_attempts: int):
        self.store, self.queue = store, queue
        self.interval_s, self.max_attempts = interval_s, max_attempts
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._loop, name="hipwear-reaper", daemon=True)

    def start(self) -> None:
        self._thread.start()

    def stop(self) -> None:
        self._stop.set()
        self._thread.join(timeout=5.0)

    def _loop(self) -> None:
        while not self._stop.wait(self.interval_s):
            try:
                reap_once(self.store, self.queue, self.max_attempts)
            except Exception:  # the reaper must outlive a store or queue outage
                logger.exception("reaper pass failed; retrying in %.1f s", self.interval_s)


def store_for(settings: Settings) -> Store:
    return get_store(settings.store_url)
