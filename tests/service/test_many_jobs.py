"""200 short jobs submitted concurrently to a live API: all accepted, all finish, none run twice.

Everything is real: the API process, the store, the queue, the claim and two worker processes
running the real solver. Each worker compiles its kernels once (from Taichi's offline cache),
after which a job this small is a few hundredths of a second of solver loop, so 200 of them fit
the suite's time budget without a test double.
"""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor

import httpx
import pytest
from conftest import wait_until

N_JOBS = 200

#: The smallest job that still runs the whole pipeline: 2 geometry updates (2 checkpoints), creep,
#: a stored result with a mesh.
TINY_JOB = {
    "mesh": {"bearing_nodes": 100},
    "schedule": {
        "cycles": 2000,
        "initial_phase_steps": 3,
        "update_interval_cycles": 1000,
        "time_points_per_cycle": 4,
    },
}


def test_tiny_job_is_a_valid_spec():
    from hipwear.schemas import JobSpec

    spec = JobSpec.model_validate(TINY_JOB)
    assert spec.schedule.cycles == 2000


@pytest.mark.parametrize("backend_name", ["sqlite", "redis+postgres"])
def test_200_concurrent_jobs_are_all_accepted_finish_and_none_runs_twice(
    backend_name, request, procs
):
    backend = request.getfixturevalue(
        "sqlite_backend" if backend_name == "sqlite" else "redis_pg_backend"
    )
    # one owner submits them all: the per-owner quota (default 100 active jobs) is raised.
    # The lease is far longer than any stall of a loaded 2-core machine (the suite's 2 s one
    # ran out once under CI plus a benchmark, and the reaper rightly ran that job again):
    # "none runs twice" must be the claim's doing, never a lease that expired meanwhile
    # (test_crash_resume covers the expiry itself)
    url = procs.api(backend, max_active_jobs_per_owner=N_JOBS, lease_s=30.0)
    procs.worker(backend, n=2, lease_s=30.0)

    def submit(i: int) -> httpx.Response:
        with httpx.Client(base_url=url, timeout=60.0) as c:
            return c.post("/jobs", json={**TINY_JOB, "name": f"job-{i}"})

    with ThreadPoolExecutor(max_workers=50) as pool:
        responses = list(pool.map(submit, range(N_JOBS)))
    assert [r.status_code for r in responses] == [202] * N_JOBS, procs.logs()
    ids = {r.json()["id"] for r in responses}
    assert len(ids) == N_JOBS

    client = httpx.Client(base_url=url, timeout=30.0)

    def all_final():
        page = client.get("/jobs", params={"limit": 1, "status": "succeeded"}).json()
        return page["total"] == N_JOBS

    wait_until(all_final, 300, "all 200 jobs to succeed")
    jobs = client.get("/jobs", params={"limit": 200}).json()["items"]
    assert {j["id"] for j in jobs} == ids
    assert {j["attempts"] for j in jobs} == {1}  # each claimed exactly once
    assert {j["status"] for j in jobs} == {"succeeded"}
    assert sum(1 for j in jobs if j["result_available"]) == N_JOBS
    for job_id in sorted(ids)[:: N_JOBS // 10]:  # spot-check stored results of real runs
        result = client.get(f"/jobs/{job_id}/result")
        assert result.status_code == 200, result.text
        body = result.json()
        assert body["completed"] is True
        assert body["series"]["cycles"][-1] == TINY_JOB["schedule"]["cycles"]
        assert body["summary"]["wear_volume_mm3"] > 0.0
        assert body["summary"]["creep_volume_mm3"] > 0.0
        assert len(body["fields"]["total_penetration_mm"]) >= TINY_JOB["mesh"]["bearing_nodes"]
    metrics = client.get("/metrics").text
    assert f'hipwear_jobs{{status="succeeded"}} {N_JOBS}' in metrics
    client.close()
