"""Property-based fuzzing of the API from its own OpenAPI document (schemathesis): no 5xx, every
response matches its documented schema, and every error is a valid problem+json document."""

from __future__ import annotations

import json
import shutil
import tempfile
from pathlib import Path

import pytest

schemathesis = pytest.importorskip("schemathesis", reason="schemathesis is not installed")
from hypothesis import HealthCheck, settings  # noqa: E402
from schemathesis.checks import not_a_server_error  # noqa: E402
from schemathesis.specs.openapi.checks import (  # noqa: E402
    content_type_conformance,
    response_schema_conformance,
    status_code_conformance,
)


def problem_document(ctx, response, case) -> None:
    """Every 4xx/5xx is application/problem+json with type, title, status (= HTTP) and detail."""
    if response.status_code < 400:
        return None
    content_type = response.headers.get("content-type", [""])
    content_type = content_type[0] if isinstance(content_type, list) else content_type
    assert content_type.startswith("application/problem+json"), content_type
    body = json.loads(response.content)
    for key, kind in (("type", str), ("title", str), ("status", int), ("detail", str)):
        assert isinstance(body.get(key), kind), (key, body)
    assert body["status"] == response.status_code, body
    return None


# Built at import: schemathesis parametrizes from the schema at collection time. The data
# directory is removed when the module's tests are done (fixture below).
_DATA = tempfile.mkdtemp(prefix="hipwear-fuzz-")


def _app():
    from hipwear.service.config import Settings
    from hipwear.service.main import create_app

    # schemathesis's ASGI transport sends Host: testserver (the Host check answers only the
    # names a service is reached by)
    settings = Settings(data_dir=Path(_DATA), max_bearing_nodes=2000, allowed_hosts=["testserver"])
    return create_app(settings, reaper=False)


schema = schemathesis.openapi.from_asgi("/openapi.json", _app())


@pytest.fixture(scope="module", autouse=True)
def _cleanup():
    yield
    shutil.rmtree(_DATA, ignore_errors=True)


@schema.parametrize()
@settings(
    max_examples=30,
    deadline=None,
    suppress_health_check=list(HealthCheck),
    database=None,
)
def test_api_never_5xx_and_errors_are_problem_documents(case):
    case.call_and_validate(
        checks=[
            not_a_server_error,
            status_code_conformance,
            content_type_conformance,
            response_schema_conformance,
            problem_document,
        ]
    )
