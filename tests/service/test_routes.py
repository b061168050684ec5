"""Route-level behaviour that needs no worker (and so never imports Taichi): validation and
limits as problem documents, paging, cancelling a queued job, auth, sweeps, health, metrics."""

from __future__ import annotations

import json
import sys

import pytest
from conftest import SMALL_JOB

PROBLEM_KEYS = {"type", "title", "status", "detail"}


def assert_problem(resp, status: int) -> dict:
    assert resp.status_code == status, resp.text
    assert resp.headers["content-type"].startswith("application/problem+json")
    body = resp.json()
    assert PROBLEM_KEYS <= set(body)
    assert body["status"] == status
    return body


@pytest.fixture
def client(sqlite_backend, make_client):
    return make_client(sqlite_backend.settings())


def test_post_job_answers_202_with_location_and_the_queued_record(client):
    resp = client.post("/jobs", json=SMALL_JOB)
    assert resp.status_code == 202
    job = resp.json()
    assert resp.headers["location"] == f"/jobs/{job['id']}"
    assert job["status"] == "queued"
    assert job["progress"]["cycles_total"] == 300000
    assert job["attempts"] == 0
    assert client.get(resp.headers["location"]).json()["id"] == job["id"]


def test_invalid_spec_is_a_422_problem_naming_the_field_and_value(client):
    body = assert_problem(client.post("/jobs", json={"mesh": {"bearing_nodes": -5}}), 422)
    assert body["errors"][0]["loc"] == "body.mesh.bearing_nodes"
    assert body["errors"][0]["value"] == -5
    assert "body.mesh.bearing_nodes" in body["detail"] and "-5" in body["detail"]


def test_unknown_field_is_rejected_not_dropped(client):
    body = assert_problem(client.post("/jobs", json={"bearing": {"radius_in": 3}}), 422)
    assert body["errors"][0]["loc"] == "body.bearing.radius_in"


def test_cross_field_rule_names_the_value(client):
    spec = {"bearing": {"head_diameter_mm": 40, "cup_outer_diameter_mm": 40.5}}
    body = assert_problem(client.post("/jobs", json=spec), 422)
    assert "cup_outer_diameter_mm=40.5" in body["detail"]


def test_service_limits_come_from_settings(sqlite_backend, make_client):
    client = make_client(sqlite_backend.settings(max_bearing_nodes=1000, max_cycles=10_000))
    body = assert_problem(client.post("/jobs", json=SMALL_JOB), 422)
    locs = {e["loc"]: e["value"] for e in body["errors"]}
    assert locs == {"body.schedule.cycles": 300000}
    spec = {
        "mesh": {"bearing_nodes": 2000},
        "schedule": {"cycles": 1000, "update_interval_cycles": 500},
    }
    body = assert_problem(client.post("/jobs", json=spec), 422)
    assert body["errors"][0] == {
        "loc": "body.mesh.bearing_nodes",
        "msg": "must be at most 1000 on this service",
        "value": 2000,
    }
    assert client.get("/jobs").json()["total"] == 0


def test_oversized_request_is_413_problem(sqlite_backend, make_client):
    client = make_client(sqlite_backend.settings(max_request_bytes=2048))
    big = {"name": "x" * 150, "gait": {"preset": "paul"}, "pad": "y" * 5000}
    assert_problem(client.post("/jobs", json=big), 413)
    chunks = (b"{" + b" " * 1000 for _ in range(5))
    assert_problem(
        client.post("/jobs", content=chunks, headers={"content-type": "application/json"}), 413
    )


def test_a_body_of_exactly_the_limit_is_taken(sqlite_backend, make_client):
    """The limit is the largest body taken (docs/service.md: a body *over* MAX_REQUEST_BYTES
    gets 413): a job padded with blanks to exactly 2048 bytes is queued, one byte more is
    refused."""
    client = make_client(sqlite_backend.settings(max_request_bytes=2048))
    text = json.dumps(SMALL_JOB)
    headers = {"content-type": "application/json"}
    exact = (text + " " * (2048 - len(text))).encode()
    assert len(exact) == 2048
    assert client.post("/jobs", content=exact, headers=headers).status_code == 202
    assert_problem(client.post("/jobs", content=exact + b" ", headers=headers), 413)


def test_unknown_job_is_404_problem_and_unready_result_is_409(client):
    assert_problem(client.get("/jobs/0123"), 404)
    assert_problem(client.get("/jobs/0123/result"), 404)
    job_id = client.post("/jobs", json=SMALL_JOB).json()["id"]
    for path in ("result", "mesh", "mesh?format=obj", "mesh?format=vtu"):
        body = assert_problem(client.get(f"/jobs/{job_id}/{path}"), 409)
        assert "queued" in body["detail"]
    series = client.get(f"/jobs/{job_id}/series").json()
    assert series["series"] == {} and series["final"] is False


def test_list_is_paged_and_filters_by_status(client):
    ids = [client.post("/jobs", json=SMALL_JOB).json()["id"] for _ in range(5)]
    client.delete(f"/jobs/{ids[0]}")
    page = client.get("/jobs", params={"limit": 2, "offset": 1}).json()
    assert page["total"] == 5 and [j["id"] for j in page["items"]] == ids[1:3]
    queued = client.get("/jobs", params={"status": "queued"}).json()
    assert queued["total"] == 4
    cancelled = client.get("/jobs", params={"status": "cancelled"}).json()["items"]
    assert [j["id"] for j in cancelled] == [ids[0]]
    assert_problem(client.get("/jobs", params={"status": "done"}), 422)


def test_cancelling_a_queued_job_is_immediate_and_final(client):
    job_id = client.post("/jobs", json=SMALL_JOB).json()["id"]
    resp = client.delete(f"/jobs/{job_id}")
    assert resp.status_code == 202
    assert resp.json()["status"] == "cancelled"
    assert client.get(f"/jobs/{job_id}").json()["finished_at"] is not None
    assert client.delete(f"/jobs/{job_id}").status_code == 202  # idempotent


def test_sweep_makes_one_job_per_grid_point(client):
    grid = {"bearing.head_diameter_mm": [28, 32], "bearing.radial_clearance_mm": [0.02, 0.04, 0.08]}
    resp = client.post("/sweeps", json={"base": SMALL_JOB, "grid": grid, "name": "d x c"})
    assert resp.status_code == 202, resp.text
    sweep = resp.json()
    assert sweep["n_points"] == 6 and len(sweep["points"]) == 6
    assert {
        (p["point"]["bearing.head_diameter_mm"], p["point"]["bearing.radial_clearance_mm"])
        for p in sweep["points"]
    } == {(d, c) for d in (28, 32) for c in (0.02, 0.04, 0.08)}
    assert sweep["status_counts"] == {"queued": 6}
    assert client.get(resp.headers["location"]).json()["id"] == sweep["id"]
    job = client.get(f"/jobs/{sweep['points'][0]['job_id']}").json()
    assert job["sweep_id"] == sweep["id"]


def test_sweep_errors_name_the_grid_entry(sqlite_backend, make_client):
    client = make_client(sqlite_backend.settings(max_sweep_points=4))
    body = assert_problem(client.post("/sweeps", json={"grid": {"bearing.diameter": [1]}}), 422)
    assert body["errors"][0]["loc"] == "body.grid.bearing.diameter"
    body = assert_problem(
        client.post("/sweeps", json={"grid": {"bearing.radial_clearance_mm": [0.04, -1.0]}}), 422
    )
    assert "-1.0" in body["detail"]
    body = assert_problem(
        client.post("/sweeps", json={"grid": {"bearing.head_diameter_mm": [28, 30, 32, 34, 36]}}),
        422,
    )
    assert "at most 4" in body["detail"]
    assert client.get("/jobs").json()["total"] == 0
    assert_problem(client.get("/sweeps/nope"), 404)


def test_health_is_open_and_metrics_are_prometheus_text(sqlite_backend, make_client):
    client = make_client(sqlite_backend.settings(auth_tokens=["alpha"], admin_tokens=["ops"]))
    health = client.get("/health").json()
    assert health["status"] == "ok" and health["store"] and health["queue"]
    assert health["store_writable"] is True
    assert health["queue_backend"] == "sqlite"
    assert_problem(client.get("/metrics"), 401)
    client.post("/jobs", json=SMALL_JOB, headers={"Authorization": "Bearer alpha"})
    text = client.get("/metrics", headers={"Authorization": "Bearer ops"}).text
    assert 'hipwear_jobs{status="queued"} 1' in text
    assert "hipwear_queue_depth 1" in text
    assert "hipwear_queue_missing 0" in text and "hipwear_queue_requeued_total 0" in text
    assert "hipwear_simulated_cycles_per_second" in text


def test_auth_on_another_token_cannot_read_cancel_or_list_a_job(sqlite_backend, make_client):
    client = make_client(sqlite_backend.settings(auth_tokens=["alpha", "beta"]))
    a = {"Authorization": "Bearer alpha"}
    b = {"Authorization": "Bearer beta"}
    assert_problem(client.post("/jobs", json=SMALL_JOB), 401)
    assert_problem(client.post("/jobs", json=SMALL_JOB, headers={"Authorization": "Bearer x"}), 401)
    job_id = client.post("/jobs", json=SMALL_JOB, headers=a).json()["id"]
    assert client.get(f"/jobs/{job_id}", headers=a).status_code == 200
    for method, path in [
        ("GET", ""),
        ("GET", "/series"),
        ("GET", "/result"),
        ("GET", "/mesh"),
        ("DELETE", ""),
    ]:
        assert_problem(client.request(method, f"/jobs/{job_id}{path}", headers=b), 404)
    assert client.get("/jobs", headers=b).json()["total"] == 0
    assert client.get("/jobs", headers=a).json()["total"] == 1
    assert client.get(f"/jobs/{job_id}", headers=a).json()["status"] == "queued"
    sweep = client.post(
        "/sweeps", json={"base": SMALL_JOB, "grid": {"bearing.head_diameter_mm": [28]}}, headers=a
    ).json()
    assert_problem(client.get(f"/sweeps/{sweep['id']}", headers=b), 404)


def test_unknown_route_and_method_are_problems(client):
    assert_problem(client.get("/nothing"), 404)
    assert_problem(client.put("/jobs"), 405)


def test_api_never_imports_taichi():
    import subprocess

    code = (
        "import sys, hipwear, hipwear.service.main, hipwear.service.queue\n"
        "import hipwear.service.store, hipwear.service.routes.jobs\n"
        "from hipwear.service.main import create_app\n"
        "create_app\n"
        "bad = sorted(m for m in sys.modules if m.startswith(('taichi', 'hipwear.kernels')))\n"
        "assert not bad, bad\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True, cwd=str(__import__("conftest").ROOT))


def test_issue_26_the_iso14242_4_example_is_accepted_and_bad_translations_are_422(client):
    import json
    from pathlib import Path

    example = json.loads(
        (Path(__file__).resolve().parents[2] / "examples" / "iso14242_4.json").read_text()
    )
    assert client.post("/jobs", json=example).status_code == 202
    spring = example["gait"]["translation"]
    negative = {**spring, "stiffness_n_per_mm": -5}
    bad = {**example, "gait": {**example["gait"], "translation": negative}}
    body = assert_problem(client.post("/jobs", json=bad), 422)
    assert "stiffness_n_per_mm" in json.dumps(body) and "-5" in json.dumps(body)
    fe = {**example, "contact": {"model": "finite_element"}}
    assert "elastic_foundation" in json.dumps(assert_problem(client.post("/jobs", json=fe), 422))
