"""The worker roll (/health) and the counts behind /metrics."""

from __future__ import annotations

import time

from sqlalchemy import func, insert, select, update

from hipwear.schemas import JobStatus

from .engine import StoreBase
from .records import WorkerRecord
from .tables import jobs, workers


class WorkersMixin(StoreBase):
    def worker_seen(self, name: str, arch: str | None, started_at: float | None = None) -> None:
        now = time.time()
        with self._write() as conn:
            n = conn.execute(
                update(workers).where(workers.c.name == name).values(last_seen=now, arch=arch)
            ).rowcount
            if not n:
                conn.execute(
                    insert(workers).values(
                        name=name, arch=arch, started_at=started_at or now, last_seen=now
                    )
                )

    def recent_workers(self, within_s: float) -> list[WorkerRecord]:
        """Workers seen in the last ``within_s`` [s], by name."""
        with self._read() as conn:
            return [
                WorkerRecord(**r)
                for r in conn.execute(
                    select(workers)
                    .where(workers.c.last_seen > time.time() - within_s)
                    .order_by(workers.c.name)
                ).mappings()
            ]

    def status_counts(self, owner: str | None = None) -> dict[JobStatus, int]:
        """Jobs per status (of ``owner``'s jobs when given); absent statuses have none."""
        q = select(jobs.c.status, func.count()).group_by(jobs.c.status)
        if owner is not None:
            q = q.where(jobs.c.owner == owner)
        with self._read() as conn:
            return {r[0]: int(r[1]) for r in conn.execute(q)}

    def throughput(self, owner: str | None = None) -> tuple[float, int]:
        """(simulated cycles per second of the running jobs, cycles simulated in total), of
        ``owner``'s jobs when given."""
        mine = jobs.c.owner == owner if owner is not None else None
        rate_q = select(func.coalesce(func.sum(jobs.c.cycles_per_s), 0.0)).where(
            jobs.c.status == JobStatus.running
        )
        total_q = select(func.coalesce(func.sum(jobs.c.cycles_done), 0))
        if mine is not None:
            rate_q, total_q = rate_q.where(mine), total_q.where(mine)
        with self._read() as conn:
            rate = conn.execute(rate_q).scalar_one()
            total = conn.execute(total_q).scalar_one()
        return float(rate), int(total)
