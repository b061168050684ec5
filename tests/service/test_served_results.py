"""What the service serves is what the solver computes (issue #14's service test, issue #8 item 1).

Each spec goes through POST /jobs, a real worker process and the store, and the served series,
summary and nodal fields are compared with ``run_simulation`` of the same spec in this process
(the reference: the solver called directly, no service in between). Tolerance rtol 1e-9: the
worker's kernels sum in parallel with atomics, so two processes agree to round-off, not bits.
The gait table case is the one that failed on every worker before (the stored spec did not
validate back). Failure paths too: a solver failure is ``failed`` with the solver's message and
cycle; a job whose worker keeps dying is failed after ``max_attempts``; a worker whose lease was
taken over cannot write to the job.
"""

from __future__ import annotations

import os
import signal

import numpy as np
import pytest
from conftest import SMALL_JOB, Pace, expire_lease, round_off, wait_dead, wait_final, wait_until

SCHEDULE = {"cycles": 300_000, "update_interval_cycles": 100_000, "time_points_per_cycle": 8}
TABLE_WITH_ABDUCTION = {
    "time_s": [0.0, 0.125, 0.25, 0.375, 0.5, 0.625, 0.75, 0.875],
    "load_n": [300, 2400, 1200, 2000, 400, 150, 150, 300],
    "flexion_deg": [25, 15, 0, -10, -15, 5, 25, 30],
    "abduction_deg": [-3, 2, 5, 3, 0, -5, -7, -5],
    "rotation_deg": [2, 0, -2, -5, -8, -2, 4, 3],
}
SPECS = {
    "preset": {**SMALL_JOB},
    "table_with_abduction": {
        "mesh": {"bearing_nodes": 300},
        "gait": {"table": TABLE_WITH_ABDUCTION},
        "schedule": SCHEDULE,
    },
    "iso_archard": {
        "mesh": {"bearing_nodes": 300},
        "gait": {"preset": "iso14242_1"},
        "wear_law": {"kind": "archard", "archard_factor_mm3_per_nm": 1.066e-6},
        "schedule": {**SCHEDULE, "creep": False},
    },
    "finite_element": {
        "contact": {"model": "finite_element", "fe": {"element_size_mm": 2.0, "layers": 3}},
        "schedule": SCHEDULE,
    },
}


#: Implicit creep allowed one fixed-point iteration at the tightest tolerance: it cannot
#: converge (``test_a_solver_failure_is_failed_with_the_solvers_message_and_cycle``)
FAILING = {
    **SMALL_JOB,
    "schedule": {
        **SMALL_JOB["schedule"],
        "creep_update": "implicit",
        "creep_tolerance": 1e-13,
        "creep_max_iterations": 1,
    },
}


@pytest.fixture(scope="module")
def service(tmp_path_factory):
    """(backend, processes, pace): the module's SQLite store and its one worker (paced while
    ``pace`` is on)."""
    from conftest import FAST_TIMINGS, Backend, Processes

    tmp = tmp_path_factory.mktemp("served")
    backend = Backend("sqlite", {"data_dir": tmp / "data", **FAST_TIMINGS})
    procs = Processes(tmp)
    pace = Pace(tmp, 0.3, on=False)
    try:
        procs.worker(backend, **pace.settings)
        yield backend, procs, pace
    finally:
        procs.close()


@pytest.fixture(scope="module")
def served(service):
    """Every spec of SPECS, and FAILING, run by the module's worker through one API (one
    worker start for the module, not one per test): name -> (job, result, status code of GET
    result). The API is closed after (its reaper would run beside a later test's)."""
    from fastapi.testclient import TestClient

    from hipwear.service.main import create_app

    backend, _, _ = service
    with TestClient(create_app(backend.settings()), base_url="http://127.0.0.1") as client:
        specs = {**SPECS, "failing": FAILING}
        ids = {name: client.post("/jobs", json=spec).json()["id"] for name, spec in specs.items()}
        out = {}
        for name, job_id in ids.items():
            job = wait_final(client, job_id, timeout_s=300)
            got = client.get(f"/jobs/{job_id}/result")
            out[name] = (job, got.json() if got.status_code == 200 else None, got.status_code)
    return out


@pytest.mark.parametrize("name", list(SPECS))
def test_a_served_job_equals_the_solver_run_directly(served, taichi_arch, name):
    from hipwear.kernels import run_simulation
    from hipwear.schemas import JobSpec

    job, result, _ = served[name]
    assert job["status"] == "succeeded", job
    direct = run_simulation(JobSpec.model_validate(SPECS[name]).to_kernel_inputs())
    spec = JobSpec.model_validate(SPECS[name])
    # the solver's columns, and the gravimetric ones the service adds (schemas/units.py)
    derived = {"wear_mass_mg", "interval_wear_rate_mg_per_mc"}
    assert result["series"].keys() == direct.series.keys() | derived
    for key, values in direct.series.items():
        np.testing.assert_allclose(result["series"][key], values, rtol=1e-9, err_msg=key)
    rho = spec.material.density_g_per_cm3
    np.testing.assert_allclose(
        result["series"]["wear_mass_mg"], direct.series["wear_volume_mm3"] * rho, rtol=1e-9
    )
    assert result["summary"].keys() >= direct.summary.keys()
    for key, value in direct.summary.items():
        np.testing.assert_allclose(result["summary"][key], value, rtol=1e-9, err_msg=key)
    # mg/Mc = mm^3/Mc x density, by hand from the direct run
    mean = direct.series["wear_volume_mm3"][-1] / direct.series["cycles"][-1] * 1e6
    s = result["summary"]
    np.testing.assert_allclose(s["mean_wear_rate_mg_per_mc"], mean * rho, rtol=1e-9)
    assert result["summary_units"]["mean_wear_rate_mg_per_mc"] == "mg per million cycles"
    assert result["fields"].keys() == direct.fields.keys()
    for key, values in direct.fields.items():
        np.testing.assert_allclose(
            result["fields"][key], values, rtol=1e-9, atol=1e-12, err_msg=key
        )
    assert job["progress"]["cycles_done"] == SPECS[name].get("schedule", {}).get(
        "cycles", SMALL_JOB["schedule"]["cycles"]
    )


def test_a_solver_failure_is_failed_with_the_solvers_message_and_cycle(served, taichi_arch):
    """FAILING cannot converge: the direct run raises CreepNotConvergedError, the served job
    (run by the module's worker) carries its message and cycle, and has no result."""
    from hipwear.kernels import SimulationError, run_simulation
    from hipwear.schemas import JobSpec

    with pytest.raises(SimulationError) as direct:
        run_simulation(JobSpec.model_validate(FAILING).to_kernel_inputs())
    job, _, result_status = served["failing"]
    assert job["status"] == "failed"
    assert job["error"] == str(direct.value)
    assert job["error_cycle"] == direct.value.cycle
    assert result_status == 409


def test_a_job_whose_worker_keeps_dying_is_failed_after_max_attempts(
    sqlite_backend, procs, make_client
):
    client = make_client(sqlite_backend.settings(max_attempts=2))
    job_id = client.post("/jobs", json={**SMALL_JOB, "name": "doomed"}).json()["id"]
    for attempt in (1, 2):
        worker = procs.worker(sqlite_backend, test_update_delay_s=0.5)
        job = wait_until(
            lambda a=attempt: (
                (j := client.get(f"/jobs/{job_id}").json())["attempts"] == a
                and j["status"] == "running"
                and j
            ),
            120,
            f"attempt {attempt} to run",
        )
        os.killpg(worker.pid, signal.SIGKILL)  # the whole pool: nobody hands the job back
        worker.wait(timeout=30)
        wait_dead(int(job["worker"].rsplit(":", 1)[1]))
        expire_lease(client.app.state.store, job_id)  # the reaper then finds it stale
    job = wait_final(client, job_id, timeout_s=60)
    assert job["status"] == "failed"
    assert job["error"] == "The worker running this job was lost 2 times."
    assert job["attempts"] == 2


def test_a_worker_whose_lease_was_taken_over_cannot_write_to_the_job(service, make_client):
    """Fencing: the test takes the lease the way a second worker would (claim after expiry),
    the first worker's next write is refused and it walks away; the thief hands the job back,
    and the job then finishes from the checkpoint with the numbers of an uninterrupted run.
    On the module's worker (its log's tail has one walk-away line: this test's)."""
    sqlite_backend, procs, pace = service
    client = make_client(sqlite_backend.settings(), reaper=True)
    pace.on()  # until the first worker has walked away
    store = client.app.state.store
    job_id = client.post("/jobs", json=SMALL_JOB).json()["id"]
    first = wait_until(
        lambda: (j := client.get(f"/jobs/{job_id}").json())["progress"]["updates_done"] >= 2 and j,
        120,
        "the job to be part-way through",
    )
    from sqlalchemy import select, update

    from hipwear.service.store import jobs
    from hipwear.service.store.records import Claim

    # (two transactions: a read that then writes cannot wait for SQLite's lock, it fails)
    with store.engine.begin() as conn:
        first_token = conn.execute(select(jobs.c.lease_token).where(jobs.c.id == job_id)).scalar()

    def steal():
        with store.engine.begin() as conn:  # the lease runs out (a stalled worker, say)
            conn.execute(update(jobs).where(jobs.c.id == job_id).values(lease_expires_at=0.0))
        return store.claim(job_id, "thief:1", 60.0, "cpu")

    # the live worker's heartbeat can renew between the expiry and the claim: try again then
    thief = wait_until(steal, 30, "a claim of the expired lease")
    assert thief.attempt == 2 and thief.token != first_token
    # the first worker's attempt ends (its run returns and it writes nothing after this line)
    wait_until(
        lambda: "lease lost to another worker; abandoning this attempt" in procs.logs(),
        60,
        "the first worker to walk away from its lost lease",
    )
    pace.off()  # the resumed run and the reference at speed
    held = client.get(f"/jobs/{job_id}").json()
    assert held["worker"] == "thief:1" and held["status"] == "running"
    assert held["progress"]["updates_done"] >= first["progress"]["updates_done"]
    # and a write with the first attempt's token is refused, whenever it comes
    stale = Claim(job_id=job_id, token=first_token, spec_json=thief.spec_json, attempt=1)
    assert store.heartbeat(stale, 60.0) is False
    assert client.get(f"/jobs/{job_id}").json()["progress"] == held["progress"]
    store.release(thief)
    done = wait_final(client, job_id)
    assert done["status"] == "succeeded" and done["attempts"] == 3, procs.logs()
    reference = wait_final(client, client.post("/jobs", json=SMALL_JOB).json()["id"])
    got = client.get(f"/jobs/{job_id}/result").json()
    want = client.get(f"/jobs/{reference['id']}/result").json()
    for key, values in want["series"].items():
        np.testing.assert_allclose(
            got["series"][key], values, rtol=1e-9, atol=round_off(values), err_msg=key
        )


def test_a_gait_table_job_runs_to_the_end_on_redis_and_postgres(
    redis_pg_backend, procs, make_client
):
    """Item 1 on Redis + PostgreSQL too: the stored table spec validates back on the worker
    (on SQLite: the module's ``served["table_with_abduction"]``, checked above against the
    direct run, so SQLite needs no second worker here)."""
    backend = redis_pg_backend
    client = make_client(backend.settings())
    procs.worker(backend)
    job = wait_final(client, client.post("/jobs", json=SPECS["table_with_abduction"]).json()["id"])
    assert job["status"] == "succeeded", (job, procs.logs())
    assert job["progress"]["cycles_done"] == SCHEDULE["cycles"]
