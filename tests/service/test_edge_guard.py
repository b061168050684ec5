"""The edge of the API, second hardening round (issue #23): Host names (DNS rebinding), NUL in
strings, nesting depth, nosniff, figure headers and user text in figures.

Each test sends what the adversarial pass sent and checks the answer the issue asks for; the
references are the HTTP status codes and header values the docs promise (docs/service.md).
"""

from __future__ import annotations

import http.client
import io
import json

import pytest
from conftest import SMALL_JOB, run_async
from test_routes import assert_problem


@pytest.fixture
def client(sqlite_backend, make_client):
    return make_client(sqlite_backend.settings())


# -- Host ------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "host", ["evil.example", "evil.example:8000", "127.0.0.1.evil.example", "localhostx", ""]
)
def test_a_host_the_service_is_not_reached_by_gets_400_and_nothing_is_listed(client, host):
    client.post("/jobs", json=SMALL_JOB)
    for method, path in (("GET", "/jobs"), ("POST", "/jobs"), ("GET", "/health"), ("GET", "/")):
        resp = client.request(method, path, headers={"host": host}, json=SMALL_JOB)
        body = assert_problem(resp, 400)
        assert "HIPWEAR_ALLOWED_HOSTS" in body["detail"]
        assert "items" not in body
    assert client.get("/jobs").json()["total"] == 1  # the refused POST stored nothing


@pytest.mark.parametrize(
    "host",
    [
        "localhost",
        "LOCALHOST:8000",
        "127.0.0.1:8000",
        "[::1]:8000",
        "[::1]",
        "localhost.",
        "0.0.0.0:8000",  # what serve --smoke sends when bound to every interface
        "192.0.2.7",  # any IP literal: no DNS name, so nothing to rebind
        "[2001:db8::1]:8000",
    ],
)
def test_the_loopback_names_and_ip_literals_are_answered(client, host):
    assert client.get("/jobs", headers={"host": host}).status_code == 200


def test_allowed_hosts_are_configurable_and_the_bind_address_is_allowed(
    sqlite_backend, make_client
):
    named = make_client(
        sqlite_backend.settings(allowed_hosts="wear.lab.example,127.0.0.1", host="10.1.2.3")
    )
    assert named.get("/jobs", headers={"host": "wear.lab.example:8000"}).status_code == 200
    assert named.get("/jobs", headers={"host": "10.1.2.3:8000"}).status_code == 200
    assert_problem(named.get("/jobs", headers={"host": "localhost"}), 400)
    assert_problem(named.get("/jobs", headers={"host": "lab.example"}), 400)
    wildcard = make_client(sqlite_backend.settings(allowed_hosts="*"))
    assert wildcard.get("/jobs", headers={"host": "any.example"}).status_code == 200


def test_a_rebinding_page_cannot_reach_a_real_server(sqlite_backend, procs):
    """Against uvicorn: a raw request with a foreign Host is refused, the real one answered."""
    url = procs.api(sqlite_backend)
    host, port = url.removeprefix("http://").split(":")
    conn = http.client.HTTPConnection(host, int(port), timeout=10)
    conn.request("GET", "/jobs", headers={"Host": "attacker.example"})
    resp = conn.getresponse()
    assert resp.status == 400 and b"attacker.example" in resp.read()
    conn.request("GET", "/jobs")
    resp = conn.getresponse()
    assert resp.status == 200 and json.loads(resp.read())["total"] == 0
    conn.close()


# -- NUL -------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("raw", "loc"),
    [
        ('{"name": "a\\u0000b"}', "body.name"),
        ('{"name": "ok", "gait": {"preset": "\\u0000"}}', "body.gait.preset"),
        ('{"a\\u0000": 1}', "body.a\x00"),
    ],
)
def test_a_nul_in_a_string_is_422_naming_the_field_on_every_store(backend, make_client, raw, loc):
    """The same body, the same answer: PostgreSQL cannot keep NUL in text and answered 503
    'retry' (a client following it retried for ever); SQLite accepted it."""
    client = make_client(backend.settings())
    resp = client.post("/jobs", content=raw, headers={"content-type": "application/json"})
    body = assert_problem(resp, 422)
    assert "Retry-After" not in resp.headers
    assert body["errors"][0]["loc"] == loc
    assert "NUL" in body["errors"][0]["msg"]
    sweep = {"base": SMALL_JOB, "grid": {"bearing.head_diameter_mm": [28]}, "name": "x\x00"}
    assert assert_problem(client.post("/sweeps", json=sweep), 422)["errors"][0]["loc"] == (
        "body.name"
    )
    assert client.get("/jobs").json()["total"] == 0


def test_a_value_the_database_refuses_is_422_not_an_outage():
    """The net under the guard: a DataError from any store is the request's fault (the handler
    runs on a thread of its own: ``conftest.run_async``)."""
    from sqlalchemy.exc import DataError
    from starlette.requests import Request

    from hipwear.service.problems import _on_storage_error

    request = Request({"type": "http", "method": "POST", "path": "/jobs", "headers": []})
    error = DataError("INSERT", {}, Exception("NUL"))
    resp = run_async(_on_storage_error(request, error))
    assert resp.status_code == 422 and "retry-after" not in resp.headers


# -- nesting ---------------------------------------------------------------------------------
def _nested(depth: int) -> str:
    return '{"name": ' + "[" * depth + "]" * depth + "}"


def test_every_nesting_depth_gets_a_4xx_and_the_service_answers_after(client):
    """Depth ~950 answered 500 (RecursionError while rendering the validation error)."""
    from hipwear.service.limits import MAX_DEPTH

    for depth in [*range(1, 60), *range(60, 1500, 37), 940, 950, 960, 990, 999, 1000, 5000]:
        resp = client.post(
            "/jobs", content=_nested(depth), headers={"content-type": "application/json"}
        )
        # the body nests depth + 1 levels: the object, then the arrays
        expected = 400 if depth + 1 > MAX_DEPTH else 422
        assert resp.status_code == expected, (depth, resp.status_code, resp.text[:200])
    assert client.get("/health").status_code == 200


def test_an_error_echo_of_a_deep_value_is_cut_not_recursed():
    from hipwear.service.errors import RENDER_DEPTH, render_value

    deep: list = []
    node = deep
    for _ in range(5000):
        node.append([])
        node = node[0]
    shown = render_value(deep)
    depth = 0
    while isinstance(shown, list):
        shown = shown[0]
        depth += 1
    assert shown == "..." and depth == RENDER_DEPTH


# -- headers ---------------------------------------------------------------------------------
def test_every_answer_carries_nosniff(client):
    job_id = client.post("/jobs", json=SMALL_JOB).json()["id"]
    answers = [
        client.get("/jobs"),
        client.get(f"/jobs/{job_id}"),
        client.get(f"/jobs/{job_id}/series", params={"format": "csv"}),
        client.get("/jobs/nope"),  # a route's problem document
        client.post("/jobs", content="{", headers={"content-type": "application/json"}),
        client.get("/"),
        client.get("/ui/app.js"),
        client.get("/health"),
        client.get("/metrics"),
        client.get("/no/such/route"),
    ]
    for resp in answers:
        assert resp.headers.get("x-content-type-options") == "nosniff", resp.request.url


def test_a_figure_is_served_under_a_policy_that_runs_and_loads_nothing():
    from hipwear.reports.plot_kinds import FIGURE_CSP, figure_headers

    headers = figure_headers("a-b.svg")
    assert headers["Content-Security-Policy"] == FIGURE_CSP
    directives = {d.split()[0]: d.split()[1:] for d in FIGURE_CSP.split("; ")}
    assert directives["default-src"] == ["'none'"] and "sandbox" in directives
    assert "script-src" not in directives  # falls back to default-src 'none'
    assert headers["Content-Disposition"] == 'inline; filename="a-b.svg"'


# -- user text in figures --------------------------------------------------------------------
@pytest.mark.parametrize("name", ["$\\frac{$", "$x$", "cost $5 and $6", "\\$", "a_b^c {}"])
def test_a_sweep_name_is_drawn_letter_for_letter(name):
    """``$\\frac{$`` made GET /sweeps/{id}/plot 500 (matplotlib parsed it as math text). The
    reference is matplotlib's own literal mode (``parse_math=False``) on the raw text: the
    figure drawn from the sweep name must have the same pixels."""
    import matplotlib

    matplotlib.use("Agg")
    from hipwear.reports import plots

    lines = {name: [(0.02, 10.0), (0.04, 12.0)]}
    fig = plots.sweep_figure(lines, "radial clearance [mm]", "wear rate", title=name)
    for fmt in ("png", "svg", "pdf"):
        assert plots.figure_bytes(fig, fmt)
    reference = plots.sweep_figure(
        {"": [(0.02, 10.0), (0.04, 12.0)]}, "radial clearance [mm]", "wear rate"
    )
    with plots._style():  # the figure's own rc settings (font sizes) for the edits
        ax = reference.axes[0]
        ax.lines[0].set_label(name)
        plots.legend_below(reference, ax, ncols=3)  # as sweep_figure places its legend
        for text in reference.legends[0].get_texts():
            text.set_parse_math(False)
        ax.set_title(name, parse_math=False)
    drawn = io.BytesIO(plots.figure_bytes(fig, "png"))
    expected = io.BytesIO(plots.figure_bytes(reference, "png"))
    assert drawn.getvalue() == expected.getvalue()
