"""Nothing lost: a worker killed with SIGKILL mid-run is replaced, the reaper re-queues its job
once the lease goes stale, and the job resumes from its checkpoint to the same result as an
uninterrupted run; an API restart keeps queued jobs; no job is left in ``running``.

The two kill tests share one SQLite store and one worker pool at 0.25 s per update (``paced``:
a pool start is ~10-15 CPU-s of imports, Taichi's start and the kernels' front end,
docs/tests.md); a test that finds the pool killed by an earlier one starts a new one. Each
reads only its own jobs. The API-restart test keeps a store and worker of its own: its jobs
must stay queued, with no worker running, until the API has restarted."""

from __future__ import annotations

import io
import os
import signal

import numpy as np
import pytest
from conftest import (
    SMALL_JOB,
    expire_lease,
    round_off,
    shared_sqlite_worker,
    wait_dead,
    wait_final,
    wait_until,
)


def _pid_of(worker: str) -> int:
    return int(worker.rsplit(":", 1)[1])


@pytest.fixture(scope="module")
def paced(tmp_path_factory):
    """A SQLite store and a worker pool (``hipwear worker``, one process, 0.25 s per update
    while ``pace`` is on: each kill test turns it on before it starts the pool and off once it
    has killed it)."""
    with shared_sqlite_worker(tmp_path_factory.mktemp("paced"), 0.25) as service:
        yield service


def _paced_pool(paced):
    """The running pool, paced: started where there is none or an earlier test killed it."""
    paced.pace.on()
    return paced.worker()


def test_kill_9_mid_run_resumes_from_checkpoint_to_the_same_result(paced, make_client):
    """The job restarts exactly at the cycle of the checkpoint the killed attempt left (read
    from the store while nobody can move it: the reaper pass, ``reap_once``, is run by the
    test once the lease is stale), which is the cycle the uninterrupted run reached after the
    same number of updates (cycles, not an update count)."""
    _paced_pool(paced)
    procs = paced.procs
    settings = paced.backend.settings()
    client = make_client(settings, reaper=False)
    store = client.app.state.store
    victim = client.post("/jobs", json={**SMALL_JOB, "name": "killed"}).json()["id"]

    def mid_run():
        job = client.get(f"/jobs/{victim}").json()
        return job if job["status"] == "running" and job["progress"]["updates_done"] >= 4 else None

    job = wait_until(mid_run, 120, "the job to be part-way through")
    assert job["progress"]["cycles_done"] < 300000
    os.kill(_pid_of(job["worker"]), signal.SIGKILL)
    wait_dead(_pid_of(job["worker"]))
    paced.pace.off()  # the resume and the reference at speed
    # the killed attempt writes no more and, without a reaper pass, nobody takes the job over
    at_kill = client.get(f"/jobs/{victim}").json()
    assert at_kill["attempts"] == 1 and at_kill["worker"] == job["worker"]
    data, _ = store.load_checkpoint(victim)
    with np.load(io.BytesIO(data), allow_pickle=False) as z:
        checkpoint_cycles, checkpoint_updates = int(z["cycles_done"]), int(z["updates_done"])
    assert checkpoint_cycles == at_kill["progress"]["cycles_done"]
    assert checkpoint_updates == at_kill["progress"]["updates_done"] >= 4
    from hipwear.service.queue import reap_once

    expire_lease(store, victim)
    assert reap_once(store, client.app.state.queue, settings.max_attempts) == [victim]

    reference = client.post("/jobs", json={**SMALL_JOB, "name": "uninterrupted"}).json()["id"]
    done = wait_final(client, victim)
    assert done["status"] == "succeeded", procs.logs()
    assert done["attempts"] == 2
    assert done["resumed_from_cycle"] == checkpoint_cycles
    assert done["worker"] != job["worker"]
    ref = wait_final(client, reference)
    assert ref["status"] == "succeeded" and ref["attempts"] == 1
    ref_cycles = client.get(f"/jobs/{reference}/result").json()["series"]["cycles"]
    assert ref_cycles[checkpoint_updates - 1] == checkpoint_cycles

    got = client.get(f"/jobs/{victim}/result").json()
    want = client.get(f"/jobs/{reference}/result").json()
    assert got["series"].keys() == want["series"].keys()
    for name, values in want["series"].items():
        np.testing.assert_allclose(
            got["series"][name], values, rtol=1e-9, atol=round_off(values), err_msg=name
        )
    for name, value in want["summary"].items():
        np.testing.assert_allclose(got["summary"][name], value, rtol=1e-9, err_msg=name)
    for name, values in want["fields"].items():
        np.testing.assert_allclose(got["fields"][name], values, rtol=1e-9, atol=1e-15, err_msg=name)
    assert client.get("/jobs", params={"status": "running"}).json()["total"] == 0


def test_api_restart_keeps_queued_jobs_and_they_run_afterwards(sqlite_backend, procs, make_client):
    first = make_client(sqlite_backend.settings())
    ids = [first.post("/jobs", json=SMALL_JOB).json()["id"] for _ in range(3)]
    cancelled = first.post("/jobs", json=SMALL_JOB).json()["id"]
    first.delete(f"/jobs/{cancelled}")
    first.__exit__(None, None, None)  # the API goes away; nothing ran yet

    from hipwear.service.store import _stores

    for key in list(_stores):
        _stores.pop(key).dispose()  # a fresh process would have no pooled connections either

    second = make_client(sqlite_backend.settings())
    page = second.get("/jobs", params={"status": "queued"}).json()
    assert sorted(j["id"] for j in page["items"]) == sorted(ids)
    assert second.get(f"/jobs/{cancelled}").json()["status"] == "cancelled"
    procs.worker(sqlite_backend)
    for job_id in ids:
        assert wait_final(second, job_id)["status"] == "succeeded", procs.logs()
    assert second.get(f"/jobs/{cancelled}").json()["attempts"] == 0


def test_reaper_cancels_a_stale_job_that_was_asked_to_cancel(paced, make_client):
    pool = _paced_pool(paced)
    settings = paced.backend.settings()
    client = make_client(settings, reaper=False)
    job_id = client.post("/jobs", json=SMALL_JOB).json()["id"]
    job = wait_until(
        lambda: (j := client.get(f"/jobs/{job_id}").json())["progress"]["updates_done"] >= 2 and j,
        120,
        "the job to make progress",
    )
    os.killpg(pool.pid, signal.SIGKILL)  # the whole pool dies: nobody can stop it
    pool.wait(timeout=30)
    wait_dead(_pid_of(job["worker"]))
    paced.pace.off()
    client.delete(f"/jobs/{job_id}")
    assert client.get(f"/jobs/{job_id}").json()["status"] == "running"
    expire_lease(client.app.state.store, job_id)
    from hipwear.service.queue import reap_once

    wait_until(
        lambda: (
            reap_once(client.app.state.store, client.app.state.queue, settings.max_attempts)
            is not None
            and client.get(f"/jobs/{job_id}").json()["status"] == "cancelled"
        ),
        60,
        "the reaper to settle the stale job",
    )
    series = client.get(f"/jobs/{job_id}/series").json()
    assert len(series["series"]["cycles"]) >= job["progress"]["updates_done"]
