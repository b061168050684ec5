"""``/calibrations``: the example calibrates through the service (a real worker process), with
progress, result, plots and the material set; bad data answer 422 naming the row and the
column before anything is queued; a calibration can be cancelled.

The two tests that run calibrations share one SQLite store and one worker (``served``: each
worker start is ~5-15 CPU-s of imports, Taichi's start and the kernels' front end,
docs/tests.md); each reads only the calibrations it made. The others keep stores of their own
(they count every job of theirs).
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from conftest import shared_sqlite_worker, wait_until

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "calibration"
COARSE = {"mesh": {"bearing_nodes": 300}, "schedule": {"time_points_per_cycle": 8}}


def _body(**options):
    base = json.loads((EXAMPLE / "base.json").read_text())
    base.update(COARSE)
    return {
        "name": "example",
        "base": base,
        "data_csv": (EXAMPLE / "data.csv").read_text(),
        "fit": [{"path": "wear_law.csr_scale", "lower": 1e-10, "upper": 1e-8}],
        "options": {"bootstrap": 10, "relative_errors": True, **options},
    }


def _final(client, cid: str, timeout_s: float = 240.0) -> dict:
    def done():
        body = client.get(f"/calibrations/{cid}").json()
        return body if body["status"] in ("succeeded", "failed", "cancelled") else None

    return wait_until(done, timeout_s, f"calibration {cid} to finish")


@pytest.fixture(scope="module")
def served(tmp_path_factory):
    """A SQLite store and one worker (paced at 0.5 s a model batch while ``pace`` is on)."""
    with shared_sqlite_worker(tmp_path_factory.mktemp("calibrations"), 0.5) as service:
        yield service


def test_the_example_calibrates_through_the_service(served, make_client):
    served.worker()
    procs, sqlite_backend = served.procs, served.backend
    client = make_client(sqlite_backend.settings())
    r = client.post("/calibrations", json=_body())
    assert r.status_code == 202, r.text
    cid = r.json()["id"]
    assert r.headers["Location"] == f"/calibrations/{cid}"
    body = _final(client, cid)
    assert body["status"] == "succeeded", (body, procs.logs())
    assert body["batches"] > 0
    e = body["result"]["estimates"]["wear_law.csr_scale"]
    assert 1.8e-9 < e["value"] < 2.2e-9 and e["ci95"][0] < e["value"] < e["ci95"][1]
    for kind in ("fit", "residuals"):
        png = client.get(f"/calibrations/{cid}/plot", params={"kind": kind})
        assert png.status_code == 200 and png.content[:4] == b"\x89PNG"
    # each kind is its own figure (the route: "data and fitted curves ..., or the residuals")
    titles = {"fit": "data and fitted model", "residuals": "Residuals per station"}
    for kind, title in titles.items():
        svg = client.get(f"/calibrations/{cid}/plot", params={"kind": kind, "format": "svg"})
        assert svg.status_code == 200 and title in svg.text, kind
        assert all(t not in svg.text for k, t in titles.items() if k != kind), kind
    mset = client.get(f"/calibrations/{cid}/material_set").json()
    assert mset["wear_law"]["csr_scale"] == e["value"]
    assert client.delete(f"/calibrations/{cid}").status_code == 409
    # the calibration's job is a job like any other
    assert client.get(f"/jobs/{cid}").json()["status"] == "succeeded"


def test_bad_data_answer_422_naming_the_row_and_column(sqlite_backend, make_client):
    client = make_client(sqlite_backend.settings())
    body = _body()
    body["data_csv"] = body["data_csv"].replace("D1S1,1000000,", "D1S1,400000,", 1)
    r = client.post("/calibrations", json=body)
    assert r.status_code == 422
    assert "line 7, column cycles" in r.text and "does not exceed 500000" in r.text
    body = _body()
    body["fit"][0]["lower"] = 2e-9
    r = client.post("/calibrations", json=body)
    assert r.status_code == 422 and "lies outside the bounds" in r.text
    assert client.get("/jobs").json()["total"] == 0


def test_a_queued_calibration_is_cancelled(sqlite_backend, make_client):
    client = make_client(sqlite_backend.settings())  # no worker: it stays queued
    cid = client.post("/calibrations", json=_body()).json()["id"]
    r = client.delete(f"/calibrations/{cid}")
    assert r.status_code == 202 and r.json()["status"] == "cancelled"
    assert client.get(f"/calibrations/{cid}/plot").status_code == 409
    assert client.get("/calibrations/0123456789abcdef0123456789abcdef").status_code == 404


def test_a_killed_calibration_resumes_from_its_checkpoint_to_the_same_result(served, make_client):
    """The worker is killed (SIGKILL) after a few model batches; the reaper re-queues the job
    and the next attempt starts from the checkpoint the killed one stored: it runs only the
    model runs that checkpoint lacks (its runs + the checkpoint's = the uninterrupted run's),
    and ends with the uninterrupted calibration's estimates, intervals and residuals."""
    import os
    import signal

    from conftest import expire_lease, wait_dead

    from hipwear.calibration import checkpoint_cache
    from hipwear.service.queue import reap_once

    procs, sqlite_backend, pace = served.procs, served.backend, served.pace
    pace.on()  # slow until the kill; the resume and the reference at speed
    served.worker()
    settings = sqlite_backend.settings()
    client = make_client(settings, reaper=False)
    store = client.app.state.store
    body = _body(bootstrap=20)
    victim = client.post("/calibrations", json={**body, "name": "killed"}).json()["id"]

    def mid_run():
        job = client.get(f"/jobs/{victim}").json()
        return job if job["status"] == "running" and job["progress"]["updates_done"] >= 3 else None

    job = wait_until(mid_run, 180, "the calibration to be part-way through")
    pid = int(job["worker"].rsplit(":", 1)[1])
    os.kill(pid, signal.SIGKILL)
    wait_dead(pid)
    pace.off()
    data, _ = store.load_checkpoint(victim)
    cached = checkpoint_cache(data, ["wear_law.csr_scale"])
    assert len(cached) >= 3 * 2  # at least 3 batches of 2 designs' runs were kept
    expire_lease(store, victim)
    assert reap_once(store, client.app.state.queue, settings.max_attempts) == [victim]

    reference = client.post("/calibrations", json={**body, "name": "whole"}).json()["id"]
    got, want = _final(client, victim, 400), _final(client, reference, 400)
    assert got["status"] == want["status"] == "succeeded", procs.logs()
    assert client.get(f"/jobs/{victim}").json()["attempts"] == 2
    g, w = got["result"], want["result"]
    assert g["optimizer"]["resumed_runs"] == len(cached) and w["optimizer"]["resumed_runs"] == 0
    assert g["optimizer"]["designs_run"] + len(cached) == w["optimizer"]["designs_run"]
    assert g["estimates"] == w["estimates"]  # the same bits: the same model runs, replayed
    assert g["goodness_of_fit"] == w["goodness_of_fit"]
    assert [s["fitted_mm3"] for s in g["stations"]] == [s["fitted_mm3"] for s in w["stations"]]
    assert g["leave_one_design_out"] == w["leave_one_design_out"]


def test_the_calibrations_list_has_the_calibrations_and_not_the_other_jobs(
    sqlite_backend, make_client
):
    """GET /calibrations pages the calibrations' jobs only (a plain job beside them is not
    listed), oldest first, with the status filter of GET /jobs; GET /jobs still has both."""
    from conftest import SMALL_JOB

    client = make_client(sqlite_backend.settings())  # no worker: they stay queued
    first = client.post("/calibrations", json={**_body(), "name": "first"}).json()["id"]
    job = client.post("/jobs", json=SMALL_JOB).json()["id"]
    second = client.post("/calibrations", json={**_body(), "name": "second"}).json()["id"]
    client.delete(f"/calibrations/{second}")
    page = client.get("/calibrations").json()
    assert [j["id"] for j in page["items"]] == [first, second] and page["total"] == 2
    assert [j["name"] for j in page["items"]] == ["first", "second"]
    cancelled = client.get("/calibrations", params={"status": "cancelled"}).json()
    assert [j["id"] for j in cancelled["items"]] == [second]
    assert {j["id"] for j in client.get("/jobs").json()["items"]} == {first, job, second}


def test_bad_json_data_and_base_gaps_answer_422_naming_where(sqlite_backend, make_client):
    """The JSON form of the data (``data``, not ``data_csv``) is read as the CSV is: a bad row
    is named by its index in ``rows`` and its column; a field the base lacks once a fit sets
    a sub-object (the hood's height) is named in the body's base, not in its data; both data
    forms at once are refused. Nothing is queued. Reference: the rows and fields built here."""
    client = make_client(sqlite_backend.settings())
    rows = [
        {"station": "A", "cycles": 500000, "mass_loss_mg": 10.0},
        {"station": "A", "cycles": 400000, "mass_loss_mg": 19.0},
    ]
    body = {**_body(), "data_csv": None, "data": {"rows": rows, "density_g_per_cm3": 0.93}}
    r = client.post("/calibrations", json=body)
    assert r.status_code == 422, r.text
    (e,) = r.json()["errors"]
    assert e["loc"] == "body.data (rows[1], column cycles)" and e["value"] == 400000
    assert "400000 does not exceed 500000 (rows[0])" in e["msg"]
    body = _body()
    body["fit"] = [{"path": "cup.hood.extent_deg", "lower": 1.0, "upper": 90.0, "start": 30.0}]
    r = client.post("/calibrations", json=body)
    assert r.status_code == 422, r.text
    (e,) = r.json()["errors"]
    assert e["loc"] == "body.base.cup.hood.height_deg"
    assert e["msg"] == "cup.hood.height_deg: Field required"
    r = client.post("/calibrations", json={**_body(), "data": {"rows": rows}})
    assert r.status_code == 422 and "give the data once" in r.text
    assert client.get("/jobs").json()["total"] == 0
