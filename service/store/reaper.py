"""The reaper's queries: stale leases back to queued (or cancelled, or failed), queued jobs
that never reached the queue, and the candidates of queue reconciliation."""

from __future__ import annotations

import logging
import time

from sqlalchemy import and_, select, update

from hipwear.schemas import JobStatus

from .engine import StoreBase
from .tables import jobs

logger = logging.getLogger(__name__)


class ReaperMixin(StoreBase):
    def reap(self, max_attempts: int) -> list[str]:
        """Requeue running jobs whose lease is stale; return the ids that need enqueueing.

        A stale job that was asked to cancel becomes ``cancelled``; one that has used up
        ``max_attempts`` becomes ``failed``. Queued jobs that never reached the queue (the API
        died between the insert and the enqueue) are returned too.
        """
        now = time.time()
        stale = and_(jobs.c.status == JobStatus.running, jobs.c.lease_expires_at < now)
        with self._write() as conn:
            conn.execute(
                update(jobs)
                .where(and_(stale, jobs.c.cancel_requested.is_(True)))
                .values(status=JobStatus.cancelled, finished_at=now, lease_token=None)
            )
            conn.execute(
                update(jobs)
                .where(and_(stale, jobs.c.attempts >= max_attempts))
                .values(
                    status=JobStatus.failed,
                    finished_at=now,
                    lease_token=None,
                    error=f"The worker running this job was lost {max_attempts} times.",
                )
            )
            ids = [r.id for r in conn.execute(select(jobs.c.id).where(stale))]
            if ids:
                conn.execute(
                    update(jobs)
                    .where(and_(stale, jobs.c.id.in_(ids)))
                    .values(
                        status=JobStatus.queued,
                        lease_token=None,
                        lease_expires_at=None,
                        enqueued_at=None,
                        worker=None,
                    )
                )
            for job_id in ids:
                logger.warning("job %s: its worker's lease went stale; re-queued", job_id)
            return [
                r.id
                for r in conn.execute(
                    select(jobs.c.id).where(
                        and_(
                            jobs.c.status == JobStatus.queued,
                            jobs.c.enqueued_at.is_(None),
                            jobs.c.created_at < now - 1.0,
                        )
                    )
                )
            ]

    def queued_enqueued_before(self, before: float, limit: int = 10_000) -> list[str]:
        """Queued jobs whose last enqueue is older than ``before`` (reconciliation candidates)."""
        with self._read() as conn:
            return [
                r.id
                for r in conn.execute(
                    select(jobs.c.id)
                    .where(and_(jobs.c.status == JobStatus.queued, jobs.c.enqueued_at < before))
                    .order_by(jobs.c.created_at)
                    .limit(limit)
                )
            ]
