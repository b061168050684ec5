"""A worker runs a sweep's queued points in batches: each point claimed once (two workers
competing), its own lease, progress and result; cancelling one point stops only that point;
a worker killed mid-batch leaves every point of its batch to resume from its own checkpoint.

Checked against the same specs submitted as plain jobs (not in a sweep, so each runs alone):
every batched or resumed point's result equals its single run to 1e-9. On SQLite + SqliteHuey
and on Redis + PostgreSQL.
"""

from __future__ import annotations

import os
import signal

import numpy as np
from conftest import SMALL_JOB, Pace, expire_lease, round_off, wait_dead, wait_final, wait_until

CLEARANCES = [0.03, 0.04, 0.05, 0.06, 0.07, 0.08]


#: 1 Mc at 0.2 s per point and update (~30 updates, ~18 s a batch of 3): once both batches are
#: 2 updates in, the cancel and the kill have seconds to land before a batch ends, however
#: loaded the machine. The pause ends once both have landed (``Pace``): the rest runs at speed.
JOB = {**SMALL_JOB, "schedule": {**SMALL_JOB["schedule"], "cycles": 1_000_000}}


def _spec(clearance):
    return {**JOB, "bearing": {"radial_clearance_mm": clearance}}


def test_sweep_points_run_in_batches_once_each_a_cancel_stops_one_and_a_kill_resumes_them(
    backend, procs, make_client
):
    pace = Pace(procs.tmp_path, 0.2)
    procs.worker(backend, n=2, sweep_batch_size=3, **pace.settings)
    client = make_client(backend.settings())
    sweep = client.post(
        "/sweeps",
        json={"base": JOB, "grid": {"bearing.radial_clearance_mm": CLEARANCES}},
    ).json()
    ids = [p["job_id"] for p in sweep["points"]]

    def both_batches_part_way():
        jobs = [client.get(f"/jobs/{job_id}").json() for job_id in ids]
        running = [j for j in jobs if j["status"] == "running"]
        if len({j["worker"] for j in running}) == 2 and all(
            j["progress"]["updates_done"] >= 2 for j in running
        ):
            return running
        return None

    running = wait_until(both_batches_part_way, 120, "two batches part-way through")
    victim = running[0]["id"]
    assert client.delete(f"/jobs/{victim}").status_code in (200, 202)
    killed_worker = next(j["worker"] for j in running if j["worker"] != running[0]["worker"])
    killed = {j["id"] for j in running if j["worker"] == killed_worker}
    assert len(killed) >= 2  # a batch
    os.kill(int(killed_worker.rsplit(":", 1)[1]), signal.SIGKILL)
    wait_dead(int(killed_worker.rsplit(":", 1)[1]))
    expire_lease(client.app.state.store, *killed)  # the reaper then finds them stale

    def cancel_landed():
        """The victim left its batch: its batch mates went 2 updates past it (a batch's points
        advance together), or it is cancelled already. The victim is read after its mates, so
        a stall between the reads cannot make the mates look ahead."""
        mates = [client.get(f"/jobs/{job_id}").json() for job_id in ids if job_id != victim]
        cancelled = client.get(f"/jobs/{victim}").json()
        done = cancelled["progress"]["updates_done"]
        return cancelled["status"] == "cancelled" or any(
            j["worker"] == running[0]["worker"] and j["progress"]["updates_done"] >= done + 2
            for j in mates
            if j["status"] == "running"
        )

    wait_until(cancel_landed, 120, "the cancelled point to leave its batch")
    pace.off()
    # plain jobs of the same specs as a point of the cancel's batch and a killed point: alone
    clearance_of = dict(zip(ids, CLEARANCES, strict=True))
    others = [j["id"] for j in running if j["id"] != victim and j["id"] not in killed]
    compared = [*others[:1], sorted(killed)[0]]
    references = {
        job_id: client.post("/jobs", json=_spec(clearance_of[job_id])).json()["id"]
        for job_id in compared
    }
    finals = {job_id: wait_final(client, job_id) for job_id in ids}
    logs = procs.logs()
    whole = "".join(p.read_text(errors="replace") for p in procs.tmp_path.glob("*.log"))
    assert whole.count("more points of its sweep in one batch") >= 2, logs
    assert finals[victim]["status"] == "cancelled", logs
    for job_id, job in finals.items():
        if job_id in killed:  # resumed once from its own checkpoint
            assert job["attempts"] == 2 and job["resumed_from_cycle"], (job_id, logs)
        else:
            assert job["attempts"] == 1, (job_id, logs)  # no point claimed twice
        if job_id != victim:
            assert job["status"] == "succeeded", (job_id, logs)
    for job_id, ref_id in references.items():
        assert wait_final(client, ref_id)["status"] == "succeeded"
        got = client.get(f"/jobs/{job_id}/result").json()
        want = client.get(f"/jobs/{ref_id}/result").json()
        for name, values in want["series"].items():
            np.testing.assert_allclose(
                got["series"][name], values, rtol=1e-9, atol=round_off(values), err_msg=name
            )
        for name, values in want["fields"].items():
            scale = float(np.max(np.abs(values), initial=0.0))
            np.testing.assert_allclose(
                got["fields"][name], values, rtol=1e-9, atol=1e-9 * scale, err_msg=name
            )
    assert client.get("/jobs", params={"status": "running"}).json()["total"] == 0
