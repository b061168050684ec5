"""Service exceptions: what each means and the HTTP status and title its problem document gets.

The problem documents themselves (RFC 9457, application/problem+json) are written by the API's
handlers in ``service.problems``; this module imports nothing of FastAPI, so the store, the
queue and the workers that raise these errors do not load the web framework (~0.25 CPU-s of
every worker process's start, docs/tests.md).
"""

from __future__ import annotations

import math
from typing import Any

from hipwear.schemas.api import Problem

PROBLEM_MEDIA_TYPE = "application/problem+json"

#: OpenAPI ``responses`` entry of a problem document (every route's error answers).
PROBLEM_RESPONSE: dict[str, Any] = {"model": Problem, "content": {PROBLEM_MEDIA_TYPE: {}}}
#: The error answers of a route that stores something (POST /jobs, POST /sweeps).
SUBMIT_ERRORS: dict[int | str, dict[str, Any]] = {
    status: PROBLEM_RESPONSE for status in (400, 401, 413, 415, 422, 429, 503)
}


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


class IdempotencyKeyError(ValueError, WearServiceError):
    """An ``Idempotency-Key`` that is malformed, or reused with a different request (422)."""

    status = 422
    title = "Idempotency key rejected"

    def __init__(self, key: str, reason: str) -> None:
        super().__init__(f"Idempotency-Key {key!r}: {reason}.")
        self.key, self.reason = key, reason

    def __reduce__(self):
        return (type(self), (self.key, self.reason))


class LeaseLostError(RuntimeError, WearServiceError):
    """A worker's lease on a job was taken over; it must stop writing to the job."""

    def __init__(self, job_id: str) -> None:
        super().__init__(f"The lease on job {job_id} was lost to another worker.")
        self.job_id = job_id

    def __reduce__(self):
        return (type(self), (self.job_id,))


class StoreUnavailableError(RuntimeError, WearServiceError):
    """The job store cannot be read or written right now (a transient fault: retry later)."""

    status = 503
    title = "Storage unavailable"

    def __init__(self, what: str = "The job store") -> None:
        super().__init__(f"{what} cannot be reached or written right now; retry shortly.")
        self.what = what

    def __reduce__(self):
        return (type(self), (self.what,))


class TooManyJobsError(RuntimeError, WearServiceError):
    """An owner already has as many queued and running jobs as the service allows (429)."""

    status = 429
    title = "Too many jobs"

    def __init__(
        self, active: int, adding: int, limit: int, retry_after_s: int, what: str = "jobs"
    ) -> None:
        super().__init__(
            f"You have {active} queued or running {what} and this request adds {adding}; at "
            f"most {limit} are allowed. Retry after some have finished."
        )
        self.active, self.adding, self.limit = active, adding, limit
        self.retry_after_s, self.what = retry_after_s, what

    def __reduce__(self):
        return (
            type(self),
            (self.active, self.adding, self.limit, self.retry_after_s, self.what),
        )


#: Containers nested deeper than this are shown as "..." in an error's echo of the input.
RENDER_DEPTH = 8


def render_value(value: Any, limit: int = 200, depth: int = 0) -> Any:
    """``value`` as something JSON can always carry: non-finite floats as their names, lone
    surrogates escaped, long strings, containers and deep nesting cut. Errors echo user input
    through this, so no value, however odd, can make an error response fail to render."""
    if value is None or isinstance(value, bool | int):
        if isinstance(value, int) and not isinstance(value, bool) and abs(value) > 10**300:
            return str(value)[:40] + "..."
        return value
    if isinstance(value, float):
        if math.isnan(value):
            return "NaN"
        if math.isinf(value):
            return "Infinity" if value > 0 else "-Infinity"
        return value
    if isinstance(value, bytes):
        value = value.decode("utf-8", "replace")
    if isinstance(value, str):
        text = value.encode("utf-8", "backslashreplace").decode("utf-8")
        return text if len(text) <= limit else text[:limit] + "..."
    if isinstance(value, list | tuple | dict) and depth >= RENDER_DEPTH:
        return "..."
    if isinstance(value, list | tuple):
        items = [render_value(v, limit, depth + 1) for v in value[:20]]
        return items + ["..."] if len(value) > 20 else items
    if isinstance(value, dict):
        out = {}
        for j, (k, v) in enumerate(value.items()):
            if j == 20:
                out["..."] = "..."
                break
            out[str(render_value(str(k), limit))] = render_value(v, limit, depth + 1)
        return out
    return render_value(str(value), limit)
