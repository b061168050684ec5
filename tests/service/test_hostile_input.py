"""Requests an attacker or an unlucky client sends: each gets a 4xx problem document naming what
is wrong, and the service (and the keep-alive connection) keeps answering.

Issue #8 items 2 (a 2 KB sweep that wedged the API), 3 (NaN, Infinity, 1e400 and lone
surrogates answered 500 and reset the connection; malformed JSON; non-JSON bodies).
"""

from __future__ import annotations

import http.client
import json

import pytest
from conftest import SMALL_JOB
from test_routes import assert_problem

TABLE = {
    "time_s": [0, 0.25, 0.5, 0.75],
    "load_n": [3000, 1000, 3000, 300],
    "flexion_deg": [30, 0, -15, 0],
    "rotation_deg": [0, 5, 0, -5],
}


@pytest.fixture
def client(sqlite_backend, make_client):
    return make_client(sqlite_backend.settings())


def _post_raw(client, path: str, body: bytes | str, content_type="application/json"):
    headers = {"content-type": content_type} if content_type else {}
    return client.post(path, content=body, headers=headers)


HEAD = "body.bearing.head_diameter_mm"


@pytest.mark.parametrize(
    ("raw", "loc", "shown"),
    [
        ('{"bearing": {"head_diameter_mm": NaN}}', HEAD, "NaN"),
        ('{"bearing": {"head_diameter_mm": Infinity}}', HEAD, "Infinity"),
        ('{"material": {"poisson_ratio": -Infinity}}', "body.material.poisson_ratio", "-Infinity"),
        ('{"bearing": {"head_diameter_mm": 1e400}}', HEAD, "1e400"),
        ('{"gait": {"table": {"load_n": [1, NaN]}}}', "body.gait.table.load_n.1", "NaN"),
        ('{"name": "a\\ud800b"}', "body.name", "a\\ud800b"),
        ('{"name": "\\udfff"}', "body.name", "\\udfff"),
    ],
)
def test_non_json_numbers_and_lone_surrogates_are_422_naming_the_field(client, raw, loc, shown):
    body = assert_problem(_post_raw(client, "/jobs", raw), 422)
    assert body["errors"][0]["loc"] == loc
    assert body["errors"][0]["value"] == shown
    assert loc in body["detail"]
    assert client.get("/jobs").json()["total"] == 0  # nothing was stored


def test_a_surrogate_in_a_key_is_422_and_renders(client):
    body = assert_problem(_post_raw(client, "/jobs", '{"\\ud83d": 1}'), 422)
    assert body["errors"][0]["value"] == "\\ud83d"


def test_a_sweep_with_nan_in_its_grid_is_422(client):
    raw = '{"grid": {"bearing.radial_clearance_mm": [0.02, NaN]}}'
    body = assert_problem(_post_raw(client, "/sweeps", raw), 422)
    assert body["errors"][0]["loc"] == "body.grid.bearing.radial_clearance_mm.1"


@pytest.mark.parametrize("raw", ['{"bearing": ', "{'a': 1}", "[1, 2", "\x00\x01", '{"a": 1} x'])
def test_malformed_json_is_a_400_problem_with_the_position(client, raw):
    body = assert_problem(_post_raw(client, "/jobs", raw), 400)
    assert "not valid JSON" in body["detail"] and "line 1 column" in body["detail"]


def test_a_body_that_is_not_utf8_is_400(client):
    body = assert_problem(_post_raw(client, "/jobs", b'{"name": "\xff\xfe"}'), 400)
    assert "UTF-8" in body["detail"]


def test_a_huge_integer_literal_is_refused_not_converted(client):
    raw = '{"mesh": {"bearing_nodes": ' + "9" * 5000 + "}}"
    body = assert_problem(_post_raw(client, "/jobs", raw), 422)
    assert body["errors"][0]["loc"] == "body.mesh.bearing_nodes"


def test_deeply_nested_json_is_refused(client):
    assert_problem(_post_raw(client, "/jobs", "[" * 100_000 + "]" * 100_000), 400)


@pytest.mark.parametrize(
    "content_type", ["text/plain", "application/x-www-form-urlencoded", "multipart/form-data", None]
)
def test_a_body_that_is_not_declared_json_is_415(client, content_type):
    body = assert_problem(_post_raw(client, "/jobs", json.dumps(SMALL_JOB), content_type), 415)
    assert "application/json" in body["detail"]


def test_json_media_types_with_parameters_are_accepted(client):
    resp = _post_raw(client, "/jobs", json.dumps(SMALL_JOB), "application/json; charset=utf-8")
    assert resp.status_code == 202
    resp = _post_raw(client, "/jobs", json.dumps(SMALL_JOB), "application/merge-patch+json")
    assert resp.status_code == 202


def test_a_2kb_sweep_of_16_by_16_values_is_refused_at_once(client):
    """16 fields x 16 values is 2^64 points: np.prod overflowed to 0, the limit check passed
    and the API expanded the product until memory ran out."""
    fields = [
        "bearing.head_diameter_mm",
        "bearing.radial_clearance_mm",
        "bearing.cup_outer_diameter_mm",
        "bearing.inclination_deg",
        "material.elastic_modulus_mpa",
        "material.poisson_ratio",
        "material.creep_coefficient_per_mpa",
        "wear_law.csr_offset",
        "wear_law.csr_slope",
        "wear_law.csr_exponent",
        "wear_law.csr_scale",
        "mesh.bearing_nodes",
        "schedule.cycles",
        "schedule.time_points_per_cycle",
        "schedule.initial_phase_minutes",
        "schedule.cycles_per_minute",
    ]
    grid = {f: list(range(1, 17)) for f in fields}
    raw = json.dumps({"base": SMALL_JOB, "grid": grid})
    assert len(raw) < 4096
    body = assert_problem(_post_raw(client, "/sweeps", raw), 422)
    assert body["errors"][0]["loc"] == "body.grid"
    assert str(16**16) in body["errors"][0]["msg"]
    assert client.get("/health").status_code == 200


def test_a_sweep_over_a_table_base_is_accepted(client):
    """The table round trip (item 1) also broke sweeps whose base had a gait table."""
    resp = client.post(
        "/sweeps",
        json={
            "base": {**SMALL_JOB, "gait": {"table": TABLE}},
            "grid": {"bearing.radial_clearance_mm": [0.02, 0.04]},
        },
    )
    assert resp.status_code == 202, resp.text
    assert resp.json()["n_points"] == 2


def test_the_keep_alive_connection_survives_every_bad_request(sqlite_backend, procs):
    """Against a real uvicorn: one connection, every odd request in turn, each answered with a
    4xx, and a good request on the same connection still answered."""
    url = procs.api(sqlite_backend)
    host, port = url.removeprefix("http://").split(":")
    conn = http.client.HTTPConnection(host, int(port), timeout=10)
    bad = [
        ("POST", "/jobs", '{"bearing": {"head_diameter_mm": NaN}}', "application/json", 422),
        ("POST", "/jobs", '{"name": "\\ud800"}', "application/json", 422),
        ("POST", "/jobs", '{"x": 1e400}', "application/json", 422),
        ("POST", "/jobs", '{"bearing": ', "application/json", 400),
        ("POST", "/jobs", "name=x", "application/x-www-form-urlencoded", 415),
        ("GET", "/jobs?limit=NaN", None, None, 422),
        ("GET", "/jobs?status=%ED%A0%80", None, None, 422),
        ("GET", "/jobs/%ED%A0%80", None, None, 404),
        ("GET", "/jobs/" + "a" * 5000, None, None, 404),
        ("DELETE", "/jobs/nope", None, None, 404),
        ("PUT", "/jobs", "{}", "application/json", 405),
    ]
    for method, path, body, ctype, status in bad:
        headers = {"content-type": ctype} if ctype else {}
        conn.request(method, path, body=body, headers=headers)
        resp = conn.getresponse()
        data = resp.read()
        assert resp.status == status, (method, path, resp.status, data[:300])
        assert resp.getheader("content-type", "").startswith("application/problem+json")
        json.loads(data)
    conn.request("GET", "/health")
    resp = conn.getresponse()
    assert resp.status == 200 and json.loads(resp.read())["store"] is True
    conn.close()
