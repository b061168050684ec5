"""200 short jobs submitted concurrently to a live API: all accepted, all finish, none run twice.

The workers here use the test double in ``fake_kernels/`` (see its docstring for why): the
store, the queue, the claim and the worker processes are all real.
"""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor

import httpx
import pytest
from conftest import SMALL_JOB, wait_until

N_JOBS = 200


@pytest.mark.parametrize("backend_name", ["sqlite", "redis+postgres"])
def test_200_concurrent_jobs_are_all_accepted_finish_and_none_runs_twice(
    backend_name, request, procs
):
    backend = request.getfixturevalue(
        "sqlite_backend" if backend_name == "sqlite" else "redis_pg_backend"
    )
    url = procs.api(backend)
    procs.worker(backend, n=2, fake_solver=True)

    def submit(i: int) -> httpx.Response:
        with httpx.Client(base_url=url, timeout=60.0) as c:
            return c.post("/jobs", json={**SMALL_JOB, "name": f"job-{i}"})

    with ThreadPoolExecutor(max_workers=50) as pool:
        responses = list(pool.map(submit, range(N_JOBS)))
    assert [r.status_code for r in responses] == [202] * N_JOBS, procs.logs()
    ids = {r.json()["id"] for r in responses}
    assert len(ids) == N_JOBS

    client = httpx.Client(base_url=url, timeout=30.0)

    def all_final():
        page = client.get("/jobs", params={"limit": 200, "status": "succeeded"}).json()
        return page["total"] == N_JOBS

    wait_until(all_final, 180, "all 200 jobs to succeed")
    jobs = client.get("/jobs", params={"limit": 200}).json()["items"]
    assert {j["id"] for j in jobs} == ids
    assert {j["attempts"] for j in jobs} == {1}  # each claimed exactly once
    assert {j["status"] for j in jobs} == {"succeeded"}
    assert sum(1 for j in jobs if j["result_available"]) == N_JOBS
    metrics = client.get("/metrics").text
    assert f'hipwear_jobs{{status="succeeded"}} {N_JOBS}' in metrics
    client.close()
