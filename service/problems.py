"""The API's answers to errors: RFC 9457 problem documents (application/problem+json).

Every error the API returns, from a bad field to an unknown route, is a problem document with
``type``, ``title``, ``status`` and ``detail``; validation errors add ``errors``, one entry per bad
field naming its location and the rejected value. The exceptions and their statuses are
``service.errors``'.
"""

from __future__ import annotations

import logging
from typing import Any

from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse
from sqlalchemy.exc import DataError, SQLAlchemyError
from starlette.exceptions import HTTPException as StarletteHTTPException

from hipwear.schemas.fields import suggestion

from .errors import (
    PROBLEM_MEDIA_TYPE,
    SpecRejectedError,
    StoreUnavailableError,
    TooManyJobsError,
    WearServiceError,
    render_value,
)

logger = logging.getLogger(__name__)


def problem(
    status: int, title: str, detail: str, instance: str | None = None, **extra: Any
) -> JSONResponse:
    """A problem+json response."""
    body: dict[str, Any] = {
        "type": "about:blank",
        "title": title,
        "status": status,
        "detail": detail,
    }
    if instance:
        body["instance"] = instance
    body.update(extra)
    headers = {"WWW-Authenticate": "Bearer"} if status == 401 else None
    return JSONResponse(body, status_code=status, media_type=PROBLEM_MEDIA_TYPE, headers=headers)


def _validation_entries(exc: RequestValidationError) -> list[dict[str, Any]]:
    entries = []
    for err in exc.errors():
        loc = ".".join(str(p) for p in err.get("loc", ()))
        msg = err.get("msg", "")
        if err.get("type") == "extra_forbidden":  # a misspelt key: name the nearest field
            msg += suggestion(loc.removeprefix("body."))
        entries.append({"loc": loc, "msg": msg, "value": render_value(err.get("input"))})
    return entries


async def _on_validation(request: Request, exc: RequestValidationError) -> JSONResponse:
    entries = _validation_entries(exc)
    first = entries[0] if entries else {"loc": "body", "msg": "invalid", "value": None}
    value = first["value"]
    shown = value if not isinstance(value, dict | list) else "(object)"
    detail = f"{first['loc']}: {first['msg']} (got {shown!r})."
    return problem(422, "Invalid request", detail, request.url.path, errors=entries)


async def _on_service_error(request: Request, exc: WearServiceError) -> JSONResponse:
    extra: dict[str, Any] = {}
    if isinstance(exc, SpecRejectedError):
        extra["errors"] = [{**e, "value": render_value(e.get("value"))} for e in exc.errors]
    if exc.status >= 500:
        logger.error("service error: %s", exc)
    resp = problem(exc.status, exc.title, str(exc), request.url.path, **extra)
    if isinstance(exc, TooManyJobsError):
        resp.headers["Retry-After"] = str(exc.retry_after_s)
    elif isinstance(exc, StoreUnavailableError):
        resp.headers["Retry-After"] = "5"
    return resp


async def _on_storage_error(request: Request, exc: SQLAlchemyError) -> JSONResponse:
    """A store fault the route did not expect: 503, without SQL, parameters or tokens.

    A value the database refuses (``DataError``: a string it cannot hold, a number out of its
    column's range) is the request's fault, not an outage: 422, so a client never retries it
    forever. The edge guard refuses the known cases first (NUL in a string); this is the net."""
    if isinstance(exc, DataError):
        logger.warning("store refused a value on %s %s", request.method, request.url.path)
        return problem(
            422,
            "Invalid request",
            "The store refused a value of this request (a string or number it cannot hold).",
            request.url.path,
        )
    logger.error("store error on %s %s: %s", request.method, request.url.path, type(exc).__name__)
    store = getattr(request.app.state, "store", None)
    if store is not None:
        store.reconnect()  # a session opened during the fault may stay broken (read-only)
    err = StoreUnavailableError()
    resp = problem(err.status, err.title, str(err), request.url.path)
    resp.headers["Retry-After"] = "5"
    return resp


async def _on_http(request: Request, exc: StarletteHTTPException) -> JSONResponse:
    titles = {
        400: "Bad request",
        401: "Unauthorized",
        404: "Not found",
        405: "Method not allowed",
        413: "Request too large",
        415: "Unsupported media type",
        429: "Too many requests",
    }
    title = titles.get(exc.status_code, "HTTP error")
    detail = exc.detail if isinstance(exc.detail, str) else title
    resp = problem(exc.status_code, title, detail, request.url.path)
    if exc.headers:
        resp.headers.update(exc.headers)
    return resp


async def _on_unexpected(request: Request, exc: Exception) -> JSONResponse:
    logger.exception("unhandled error on %s %s", request.method, request.url.path)
    return problem(
        500, "Internal error", f"The server failed: {type(exc).__name__}.", request.url.path
    )


def install_handlers(app: FastAPI) -> None:
    """Register the one handler table: every error leaves as problem+json."""
    # Starlette types a handler as taking any Exception; each of these gets only its own class.
    app.add_exception_handler(RequestValidationError, _on_validation)  # type: ignore[arg-type]
    app.add_exception_handler(WearServiceError, _on_service_error)  # type: ignore[arg-type]
    app.add_exception_handler(SQLAlchemyError, _on_storage_error)  # type: ignore[arg-type]
    app.add_exception_handler(StarletteHTTPException, _on_http)  # type: ignore[arg-type]
    app.add_exception_handler(Exception, _on_unexpected)
