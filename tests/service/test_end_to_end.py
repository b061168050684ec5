"""End to end with real worker processes (``hipwear worker``) and the real solver: the embedded
default (SQLite store + SqliteHuey) and Redis + PostgreSQL where they run on this machine.

The SQLite tests share one store and one worker (``sqlite_service``): each worker start is
~10-15 CPU-s of imports, Taichi's start and the kernels' front end (docs/tests.md), and none of
these tests kills or reconfigures it. Each reads only the jobs it made, and counts what it
expects in the shared store from what was there before it."""

from __future__ import annotations

import csv
import io
import re

import meshio
import numpy as np
import pytest
from conftest import (
    FAST_TIMINGS,
    SMALL_JOB,
    Backend,
    Pace,
    Processes,
    wait_final,
    wait_until,
)

from hipwear.schemas import FIELD_UNITS, SERIES_UNITS
from hipwear.schemas.results import CYCLE_SERIES_UNITS, DERIVED_SERIES_UNITS


def parse_obj(text: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    verts, colours, faces = [], [], []
    for line in text.splitlines():
        parts = line.split()
        if parts and parts[0] == "v":
            verts.append([float(x) for x in parts[1:4]])
            colours.append([float(x) for x in parts[4:7]])
        elif parts and parts[0] == "f":
            faces.append([int(x.split("/")[0]) - 1 for x in parts[1:4]])
    return np.array(verts), np.array(colours), np.array(faces)


#: The pace of the shared worker while the cancel test runs: it needs a job that cannot
#: finish before its cancel lands (``test_cancel_a_running_job_stops_it_and_keeps_what_it_``
#: ``computed``); the other tests run at speed.
UPDATE_DELAY_S = 0.3


@pytest.fixture(scope="module")
def sqlite_pace(tmp_path_factory) -> Pace:
    """The shared worker's pause (``Pace``), off but for the cancel test."""
    return Pace(tmp_path_factory.mktemp("e2e-pace"), UPDATE_DELAY_S, on=False)


@pytest.fixture(scope="module")
def sqlite_service(tmp_path_factory, sqlite_pace):
    """(backend, processes): one SQLite store and one worker (one process, at ``UPDATE_DELAY_S``
    per update while ``sqlite_pace`` is on) that the module's SQLite tests share."""
    tmp = tmp_path_factory.mktemp("e2e")
    backend = Backend("sqlite", {"data_dir": tmp / "data", **FAST_TIMINGS})
    processes = Processes(tmp)
    try:
        processes.worker(backend, **sqlite_pace.settings)
        yield backend, processes
    finally:
        processes.close()


@pytest.fixture(params=["sqlite", "redis+postgres"])
def served(request):
    """(backend, processes) with a worker running: the module's SQLite one, or a Redis +
    PostgreSQL backend of the test's own with a worker of its own."""
    if request.param == "sqlite":
        return request.getfixturevalue("sqlite_service")
    backend = request.getfixturevalue("redis_pg_backend")
    procs = request.getfixturevalue("procs")
    procs.worker(backend)
    return backend, procs


def succeeded_in_metrics(client) -> int:
    text = client.get("/metrics").text
    return int(re.search(r'^hipwear_jobs\{status="succeeded"\} (\d+)$', text, re.M).group(1))


def succeeded_in_store(client) -> int:
    """The succeeded rows of the store's jobs table, counted in SQL (not by the service)."""
    from sqlalchemy import text

    with client.app.state.store.engine.connect() as conn:
        return conn.execute(text("SELECT count(*) FROM jobs WHERE status = 'succeeded'")).scalar()


def test_a_job_runs_to_succeeded_and_serves_series_result_and_meshes(served, make_client, tmp_path):
    backend, procs = served
    client = make_client(backend.settings())
    succeeded_before = succeeded_in_store(client)  # 0 in a fresh store
    resp = client.post("/jobs", json={**SMALL_JOB, "name": "e2e"})
    assert resp.status_code == 202
    job_id = resp.json()["id"]
    job = wait_final(client, job_id)
    assert job["status"] == "succeeded", (job, procs.logs())
    assert job["attempts"] == 1 and job["arch"] == "cpu" and job["worker"]
    assert job["progress"]["fraction"] == 1.0
    assert job["progress"]["cycles_done"] == 300000
    assert job["result_available"] and job["started_at"] and job["finished_at"]

    series = client.get(f"/jobs/{job_id}/series").json()
    # the solver's columns and the gravimetric ones the service derives (#25)
    shown = {**SERIES_UNITS, **CYCLE_SERIES_UNITS, **DERIVED_SERIES_UNITS}
    assert series["final"] and set(series["series"]) == set(shown)
    assert series["units"] == shown
    n_rows = len(series["series"]["cycles"])
    assert series["series"]["cycles"][-1] == 300000
    rows = list(csv.DictReader(io.StringIO(client.get(f"/jobs/{job_id}/series?format=csv").text)))
    assert len(rows) == n_rows
    np.testing.assert_allclose(
        [float(r["wear_volume_mm3"]) for r in rows], series["series"]["wear_volume_mm3"], rtol=1e-9
    )

    result = client.get(f"/jobs/{job_id}/result").json()
    assert result["completed"] and result["summary"]["cycles"] == 300000
    assert result["series"] == series["series"]
    assert set(result["fields"]) == set(FIELD_UNITS)

    mesh = client.get(f"/jobs/{job_id}/mesh").json()
    verts = np.array(mesh["vertices_mm"])
    faces = np.array(mesh["faces"])
    assert verts.shape[1] == 3 and faces.shape[1] == 3 and faces.max() < len(verts)
    assert mesh["fields"]["wear_depth_mm"]["unit"] == "mm"
    assert len(mesh["fields"]["wear_depth_mm"]["values"]) == len(verts)

    obj = client.get(f"/jobs/{job_id}/mesh", params={"format": "obj", "field": "wear_depth_mm"})
    assert obj.status_code == 200
    overts, colours, ofaces = parse_obj(obj.text)
    np.testing.assert_allclose(overts, verts, rtol=1e-8, atol=1e-9)
    np.testing.assert_array_equal(ofaces, faces)
    assert colours.shape == (len(verts), 3) and 0.0 <= colours.min() and colours.max() <= 1.0

    vtu = client.get(f"/jobs/{job_id}/mesh", params={"format": "vtu"})
    assert vtu.status_code == 200
    path = tmp_path / "cup.vtu"
    path.write_bytes(vtu.content)
    grid = meshio.read(path)
    np.testing.assert_allclose(grid.points, verts, rtol=1e-12)
    np.testing.assert_array_equal(grid.cells_dict["triangle"], faces)
    np.testing.assert_allclose(
        grid.point_data["total_penetration_mm"],
        result["fields"]["total_penetration_mm"],
        rtol=1e-12,
    )

    health = client.get("/health").json()
    assert health["workers"] and health["workers"][0]["arch"] == "cpu"
    assert health["queue_backend"] == ("sqlite" if backend.name == "sqlite" else "redis")
    # the one job this test made is the one more succeeded job in the store, and the metric
    # counts the store's succeeded jobs
    assert succeeded_in_store(client) == succeeded_before + 1
    assert succeeded_in_metrics(client) == succeeded_before + 1


def test_cancel_a_running_job_stops_it_and_keeps_what_it_computed(
    sqlite_service, sqlite_pace, make_client
):
    # 3 Mc at 0.3 s per update: ~70 updates, so the cancel cannot come too late for a job
    # that has done 2 of them, however slow the machine (no window to land in)
    long_job = {**SMALL_JOB, "schedule": {**SMALL_JOB["schedule"], "cycles": 3_000_000}}
    backend, procs = sqlite_service
    client = make_client(backend.settings())
    sqlite_pace.on()
    job_id = client.post("/jobs", json=long_job).json()["id"]
    queued_id = client.post("/jobs", json=SMALL_JOB).json()["id"]
    wait_until(
        lambda: client.get(f"/jobs/{job_id}").json()["progress"]["updates_done"] >= 2,
        120,
        "the job to make progress",
    )
    partial = client.get(f"/jobs/{job_id}/series").json()
    assert partial["status"] == "running" and not partial["final"]
    assert len(partial["series"]["cycles"]) >= 2
    resp = client.delete(f"/jobs/{job_id}")
    assert resp.status_code == 202 and resp.json()["cancel_requested"]
    assert client.delete(f"/jobs/{queued_id}").json()["status"] == "cancelled"
    job = wait_final(client, job_id)
    sqlite_pace.off()
    assert job["status"] == "cancelled", procs.logs()
    progress = job["progress"]
    assert 2 <= progress["updates_done"] < progress["updates_total"]
    result = client.get(f"/jobs/{job_id}/result").json()
    assert result["completed"] is False
    # what it computed: every update it did, and the cycles where the last one ended
    assert len(result["series"]["cycles"]) == progress["updates_done"]
    assert result["series"]["cycles"][-1] == progress["cycles_done"] < 3_000_000
    assert client.get(f"/jobs/{job_id}/mesh?format=obj").status_code == 200
    body = client.delete(f"/jobs/{job_id}")
    assert body.status_code == 202  # cancelling a cancelled job changes nothing
    queued = client.get(f"/jobs/{queued_id}").json()
    assert queued["status"] == "cancelled" and queued["attempts"] == 0
    done = client.post("/jobs", json=SMALL_JOB).json()["id"]
    wait_final(client, done)
    assert client.delete(f"/jobs/{done}").status_code == 409
    assert client.get("/jobs", params={"status": "running"}).json()["total"] == 0


@pytest.mark.slow
def test_sweep_reports_metrics_per_grid_point(sqlite_service, make_client):
    backend, _ = sqlite_service
    client = make_client(backend.settings())
    grid = {"bearing.radial_clearance_mm": [0.04, 0.1]}
    sweep = client.post("/sweeps", json={"base": SMALL_JOB, "grid": grid}).json()
    for p in sweep["points"]:
        wait_final(client, p["job_id"])
    table = client.get(f"/sweeps/{sweep['id']}").json()
    assert table["status_counts"] == {"succeeded": 2}
    for p in table["points"]:
        m = p["metrics"]
        assert m["mean_wear_rate_mm3_per_mc"] > 0 and m["max_linear_penetration_mm"] > 0
        assert m["creep_volume_mm3"] > 0 and m["wear_volume_5mc_mm3"] is None
