"""Service exceptions and their mapping to RFC 9457 problem documents (application/problem+json).

Every error the API returns, from a bad field to an unknown route, is a problem document with
``type``, ``title``, ``status`` and ``detail``; validation errors add ``errors``, one entry per bad
field naming its location and the rejected value.
"""

from __future__ import annotations

import logging
from typing import Any

from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse
from starlette.exceptions import HTTPException as StarletteHTTPException

logger = logging.getLogger(__name__)

PROBLEM_MEDIA_TYPE = "application/problem+json"


class WearServiceError(Exception):
    """Base of every service error; ``status`` and ``title`` pick the HTTP answer."""

    status = 500
    title = "Internal error"


class JobNotFoundError(LookupError, WearServiceError):
    status = 404
    title = "Job not found"

    def __init__(self, job_id: str, kind: str = "job") -> None:
        super().__init__(f"There is no {kind} with id {job_id!r}.")
        self.job_id = job_id
        self.kind = kind

    def __reduce__(self):  # keep the fields through pickling
        return (type(self), (self.job_id, self.kind))


class ResultNotReadyError(RuntimeError, WearServiceError):
    status = 409
    title = "Result not ready"

    def __init__(self, job_id: str, status: str) -> None:
        super().__init__(f"Job {job_id} has no result yet: its status is {status!r}.")
        self.job_id = job_id
        self.job_status = status

    def __reduce__(self):
        return (type(self), (self.job_id, self.job_status))


class JobConflictError(RuntimeError, WearServiceError):
    status = 409
    title = "Conflict"

    def __init__(self, job_id: str, message: str) -> None:
        super().__init__(message)
        self.job_id = job_id

    def __reduce__(self):
        return (type(self), (self.job_id, str(self)))


class SpecRejectedError(ValueError, WearServiceError):
    """A request that parses but breaks a service limit or a sweep grid rule (422)."""

    status = 422
    title = "Invalid request"

    def __init__(self, errors: list[dict[str, Any]]) -> None:
        first = errors[0]
        super().__init__(f"{first['loc']}: {first['msg']} (got {first.get('value')!r})")
        self.errors = errors

    def __reduce__(self):
        return (type(self), (self.errors,))


class LeaseLostError(RuntimeError, WearServiceError):
    """A worker's lease on a job was taken over; it must stop writing to the job."""

    def __init__(self, job_id: str) -> None:
        super().__init__(f"The lease on job {job_id} was lost to another worker.")
        self.job_id = job_id

    def __reduce__(self):
        return (type(self), (self.job_id,))


class RequestTooLargeError(ValueError, WearServiceError):
    status = 413
    title = "Request too large"

    def __init__(self, limit: int) -> None:
        super().__init__(f"The request body is larger than the limit of {limit} bytes.")
        self.limit = limit

    def __reduce__(self):
        return (type(self), (self.limit,))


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


def _jsonable(value: Any) -> Any:
    if value is None or isinstance(value, bool | int | float | str):
        return value
    if isinstance(value, list | tuple):
        return [_jsonable(v) for v in value]
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, bytes):
        return value.decode("utf-8", "replace")
    return str(value)


def _validation_entries(exc: RequestValidationError) -> list[dict[str, Any]]:
    entries = []
    for err in exc.errors():
        loc = ".".join(str(p) for p in err.get("loc", ()))
        entries.append(
            {"loc": loc, "msg": err.get("msg", ""), "value": _jsonable(err.get("input"))}
        )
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
        extra["errors"] = [{**e, "value": _jsonable(e.get("value"))} for e in exc.errors]
    if exc.status >= 500:
        logger.error("unhandled service error: %s", exc)
    return problem(exc.status, exc.title, str(exc), request.url.path, **extra)


async def _on_http(request: Request, exc: StarletteHTTPException) -> JSONResponse:
    titles = {
        400: "Bad request",
        401: "Unauthorized",
        404: "Not found",
        405: "Method not allowed",
        413: "Request too large",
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
    app.add_exception_handler(StarletteHTTPException, _on_http)  # type: ignore[arg-type]
    app.add_exception_handler(Exception, _on_unexpected)
