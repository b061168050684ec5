"""The browser dashboard: ``/`` and the ``/ui/...`` deep links serve one HTML page, whose own
ES modules and vendored libraries come from ``service/static`` in the installed package.

Nothing it loads comes from another origin: every dashboard response carries a
Content-Security-Policy that allows this origin only (the page's one inline element, the
import map, is allowed by its hash), and ``/docs`` is Swagger UI from the same vendored
files. The page reads the job API like any client, with the token the user types in.
"""

from __future__ import annotations

import base64
import hashlib
import re
from functools import cache
from pathlib import Path
from typing import Any

from fastapi import APIRouter, FastAPI
from fastapi.openapi.docs import get_swagger_ui_html
from fastapi.responses import HTMLResponse
from fastapi.staticfiles import StaticFiles
from starlette.responses import Response
from starlette.types import Scope

from ..deps import SettingsDep

STATIC_DIR = Path(__file__).resolve().parent.parent / "static"
STATIC_URL = "/ui/static"

#: Own page code may change with every release: revalidate (ETag) on each load.
CACHE_OWN = "no-cache"
#: Vendored libraries change only with a release that renames nothing: a day without asking.
CACHE_VENDOR = "public, max-age=86400"

_INLINE_SCRIPT = re.compile(r"<script(?![^>]*\bsrc=)[^>]*>(.*?)</script>", re.S)


def _hashes(html: str) -> str:
    """CSP source expressions of the page's inline scripts (sha256, base64)."""
    return " ".join(
        f"'sha256-{base64.b64encode(hashlib.sha256(body.encode()).digest()).decode()}'"
        for body in _INLINE_SCRIPT.findall(html)
    )


def csp(html: str = "") -> str:
    """A policy that forbids every other origin: scripts, styles, images, fonts and fetches
    from this server only (inline scripts only by hash; ``data:``/``blob:`` images for
    Swagger UI's icons and the downloads). ``style-src 'unsafe-inline'`` is for the style
    attributes the libraries set on their elements (uPlot, Swagger UI)."""
    scripts = " ".join(filter(None, ["'self'", _hashes(html)]))
    return (
        "default-src 'self'; "
        f"script-src {scripts}; "
        "style-src 'self' 'unsafe-inline'; "
        "img-src 'self' data: blob:; "
        "font-src 'self'; "
        "connect-src 'self'; "
        "object-src 'none'; "
        "base-uri 'none'; "
        "form-action 'self'; "
        "frame-ancestors 'none'"
    )


@cache
def _index() -> str:
    return (STATIC_DIR / "index.html").read_text(encoding="utf-8")


def _page() -> HTMLResponse:
    html = _index()
    return HTMLResponse(
        html,
        headers={
            "Content-Security-Policy": csp(html),
            "Cache-Control": CACHE_OWN,
            "X-Content-Type-Options": "nosniff",
            "Referrer-Policy": "no-referrer",
        },
    )


class _Static(StaticFiles):
    """StaticFiles with the dashboard's cache policy and CSP on every file."""

    async def get_response(self, path: str, scope: Scope) -> Response:
        response = await super().get_response(path, scope)
        if response.status_code in (200, 304):
            vendor = path.replace("\\", "/").startswith("vendor/")
            response.headers["Cache-Control"] = CACHE_VENDOR if vendor else CACHE_OWN
            response.headers["Content-Security-Policy"] = csp()
            response.headers["X-Content-Type-Options"] = "nosniff"
        return response


router = APIRouter(include_in_schema=False)


#: HEAD too: link checkers and ``curl -I`` ask for the page that way.
PAGE_METHODS = ["GET", "HEAD"]


@router.api_route("/", methods=PAGE_METHODS, response_class=HTMLResponse)
async def index() -> HTMLResponse:
    """The dashboard (the job list)."""
    return _page()


#: The service limits a form shows beside the schema's own ranges: spec path -> Settings field.
FORM_LIMITS = {
    "mesh.bearing_nodes": "max_bearing_nodes",
    "schedule.cycles": "max_cycles",
}


@router.get("/ui/limits.json")
def limits(settings: SettingsDep) -> dict[str, Any]:
    """The limits of this service that the submit form states (a spec within the schema's
    ranges may still be over them): the largest value of each spec path, and the most points
    of a sweep. Not secret: the same numbers a refused submission names."""
    return {
        "fields": {path: getattr(settings, name) for path, name in FORM_LIMITS.items()},
        "max_sweep_points": settings.max_sweep_points,
    }


@router.api_route("/ui", methods=PAGE_METHODS, response_class=HTMLResponse)
@router.api_route("/ui/{view}", methods=PAGE_METHODS, response_class=HTMLResponse)
@router.api_route("/ui/{view}/{item}", methods=PAGE_METHODS, response_class=HTMLResponse)
async def deep_link(view: str = "", item: str = "") -> HTMLResponse:
    """Deep links (``/ui/jobs/{id}``, ``/ui/sweeps/{id}``, ``/ui/submit``, ``/ui/compare``):
    the same page; its router reads the path. An unknown view is shown as such by the page."""
    del view, item
    return _page()


def install(app: FastAPI, *, docs: bool) -> None:
    """Mount the static files and the page's routes; with ``docs``, Swagger UI at ``/docs``
    from the vendored files (FastAPI's default page loads it from a CDN)."""
    app.mount(STATIC_URL, _Static(directory=STATIC_DIR), name="ui-static")
    app.include_router(router)
    if not docs:
        return

    @app.get("/docs", include_in_schema=False)
    async def swagger() -> HTMLResponse:
        page = get_swagger_ui_html(
            openapi_url=app.openapi_url or "/openapi.json",
            title=f"{app.title} - API",
            swagger_js_url=f"{STATIC_URL}/vendor/swagger-ui/swagger-ui-bundle.js",
            swagger_css_url=f"{STATIC_URL}/vendor/swagger-ui/swagger-ui.css",
            swagger_favicon_url=f"{STATIC_URL}/vendor/swagger-ui/favicon-32x32.png",
        )
        html = bytes(page.body).decode()
        page.headers["Content-Security-Policy"] = csp(html)
        page.headers["Cache-Control"] = CACHE_OWN
        return page
