"""A job record as ``GET /jobs/{id}`` shows it (``service/routes/jobs.py``, issue 31): the
progress fraction is cycles done over cycles, and the speed and ETA are shown only while the
job runs.

Reference: hand-made records with numbers worked out by hand (250,000 of 1,000,000 cycles is
0.25), not the store's bookkeeping.
"""

from __future__ import annotations

import pytest

from hipwear.schemas import JobStatus
from hipwear.service.routes.jobs import job_public
from hipwear.service.store.records import JobRecord


def _record(status: JobStatus, **kw) -> JobRecord:
    values = dict(
        id="0123abcd", sweep_id=None, sweep_point=None, name=None, status=status,
        created_at=1.0, enqueued_at=1.0, started_at=2.0, finished_at=None, heartbeat_at=3.0,
        attempts=1, worker="w:1", arch="cpu", cancel_requested=False, error=None,
        error_cycle=None, cycles_done=250_000, cycles_total=1_000_000, updates_done=3,
        updates_total=12, phase="steady", elapsed_s=10.0, cycles_per_s=25_000.0, eta_s=30.0,
        resumed_from_cycle=None, loop_wall_s=None, run_wall_s=None, has_result=False,
    )  # fmt: skip
    values.update(kw)
    return JobRecord(**values)


def test_a_running_job_shows_its_fraction_of_cycles_speed_and_eta():
    p = job_public(_record(JobStatus.running)).progress
    assert p.fraction == pytest.approx(0.25, rel=1e-12)
    assert (p.cycles_done, p.cycles_total, p.updates_done) == (250_000, 1_000_000, 3)
    assert (p.cycles_per_s, p.eta_s) == (25_000.0, 30.0)


@pytest.mark.parametrize("status", [JobStatus.succeeded, JobStatus.cancelled, JobStatus.queued])
def test_a_job_that_does_not_run_shows_no_speed_or_eta(status):
    done = 1_000_000 if status is JobStatus.succeeded else 250_000
    p = job_public(_record(status, cycles_done=done)).progress
    assert p.fraction == pytest.approx(done / 1_000_000, rel=1e-12)
    assert p.cycles_per_s is None and p.eta_s is None
