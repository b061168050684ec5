"""ASGI middleware at the edge of the API: what a request body may be, and a last line of defence.

``RequestGuard`` buffers the body (it is small by construction) and, before any route sees it:

- refuses a body over ``max_bytes`` with 413 (Content-Length up front, chunked bodies counted);
- refuses a non-empty body whose Content-Type is not JSON with 415;
- refuses a body that is not JSON at all with 400 (the position of the syntax error named);
- refuses JSON that Python's parser accepts but JSON does not (``NaN``, ``Infinity``), numbers
  that overflow a double (``1e400``) and strings with lone UTF-16 surrogates (``"\\ud800"``)
  with 422, naming each bad value's location (``body.bearing.head_diameter_mm``) and showing
  the value as the text it was sent as. Such values cannot be rendered back in a JSON error,
  stored or simulated, so they never reach validation.

It refuses, before anything else, a request whose ``Host`` header names a host the service is
not meant to be reached by (400): with auth off, a web page that rebinds its own DNS name to
127.0.0.1 would otherwise reach the API from the user's browser (DNS rebinding). An IP literal
is always answered: rebinding needs a DNS name of the attacker's, which is what Host carries.
It refuses JSON nested deeper than ``MAX_DEPTH`` (400: no spec is nested more than a few
levels, and deep trees make every later step, the error rendering included, recurse) and
strings holding NUL (422: PostgreSQL cannot store them, and the same body must get the same
answer on every store).

Every response carries ``X-Content-Type-Options: nosniff``.

It also turns an exception that escapes the app into a 500 problem document *without*
re-raising, so uvicorn keeps the keep-alive connection: one bad request never resets the next.
"""

from __future__ import annotations

import json
import logging
import math
import re
from typing import Any

from .errors import PROBLEM_MEDIA_TYPE, render_value

logger = logging.getLogger(__name__)

_BODY_METHODS = {"POST", "PUT", "PATCH"}
_SURROGATE = re.compile("[\ud800-\udfff]")
#: Deepest nesting of arrays and objects a body may have (a job spec has about 5 levels).
MAX_DEPTH = 32
_NOSNIFF = (b"x-content-type-options", b"nosniff")


class _NotJsonNumber:
    """A number literal that JSON cannot carry as a finite double, kept as its text."""

    def __init__(self, text: str) -> None:
        self.text = text


def _parse_float(text: str) -> float | _NotJsonNumber:
    value = float(text)
    return value if math.isfinite(value) else _NotJsonNumber(text)


def _parse_int(text: str) -> int | _NotJsonNumber:
    # Python ints are unbounded; a 5000-digit integer is a denial of service to convert.
    if len(text.lstrip("-")) > 300:
        return _NotJsonNumber(text[:20] + "...")
    return int(text)


def strict_json_errors(body: bytes) -> tuple[int, str, list[dict[str, Any]]] | None:
    """(status, detail, errors) for a body that must be refused, or None if it is clean JSON."""
    try:
        text = body.decode("utf-8")
    except UnicodeDecodeError as err:
        return 400, f"The request body is not UTF-8: byte {err.start} is invalid.", []
    try:
        tree = json.loads(
            text,
            parse_float=_parse_float,
            parse_int=_parse_int,
            parse_constant=_NotJsonNumber,
        )
    except json.JSONDecodeError as err:
        return (
            400,
            f"The request body is not valid JSON: {err.msg} at line {err.lineno} column "
            f"{err.colno}.",
            [],
        )
    except RecursionError:
        return 400, f"The request body is nested deeper than {MAX_DEPTH} levels.", []
    if _depth(tree) > MAX_DEPTH:
        return 400, f"The request body is nested deeper than {MAX_DEPTH} levels.", []
    errors: list[dict[str, Any]] = []
    _walk(tree, "body", errors)
    if not errors:
        return None
    first = errors[0]
    detail = f"{first['loc']}: {first['msg']} (got {first['value']})."
    return 422, detail, errors


def _depth(tree: Any) -> int:
    """How deeply ``tree`` nests arrays and objects, counted without recursion."""
    deepest = 0
    stack = [(tree, 1)]
    while stack:
        node, depth = stack.pop()
        if isinstance(node, dict | list):
            deepest = max(deepest, depth)
            if depth > MAX_DEPTH:
                break
            children = node.values() if isinstance(node, dict) else node
            stack.extend((child, depth + 1) for child in children)
    return deepest


def _string_error(text: str) -> str | None:
    """Why a JSON string cannot be taken, or None."""
    if _SURROGATE.search(text):
        return "holds a lone UTF-16 surrogate, which is not a character"
    if "\x00" in text:
        return "holds a NUL character (\\u0000), which text fields cannot keep"
    return None


def _walk(node: Any, loc: str, errors: list[dict[str, Any]], depth: int = 0) -> None:
    if len(errors) >= 20:
        return
    if isinstance(node, _NotJsonNumber):
        errors.append(
            {
                "loc": loc,
                "msg": "must be a finite number that fits a double (NaN, Infinity and "
                "overflowing literals are not JSON numbers)",
                "value": node.text,
            }
        )
    elif isinstance(node, str):
        why = _string_error(node)
        if why:
            errors.append({"loc": loc, "msg": why, "value": render_value(node)})
    elif isinstance(node, dict):
        for key, value in node.items():
            why = _string_error(key)
            if why:
                errors.append(
                    {
                        "loc": f"{loc}.{render_value(key)}",
                        "msg": f"key {why}",
                        "value": render_value(key),
                    }
                )
                continue
            _walk(value, f"{loc}.{key}", errors, depth + 1)
    elif isinstance(node, list):
        for j, value in enumerate(node):
            _walk(value, f"{loc}.{j}", errors, depth + 1)


def _is_json(content_type: str) -> bool:
    media = content_type.split(";", 1)[0].strip().lower()
    return media == "application/json" or (
        media.startswith("application/") and media.endswith("+json")
    )


def host_name(header: str) -> str:
    """The name part of a ``Host`` header: lower case, without port, brackets or final dot."""
    value = header.strip().lower()
    if value.startswith("["):  # an IPv6 literal, "[::1]:8000"
        end = value.find("]")
        name = value[1:end] if end > 0 else value
    else:
        head, sep, port = value.rpartition(":")
        name = head if sep and port.isdigit() and ":" not in head else value
    return name.rstrip(".")


def _is_ip_address(name: str) -> bool:
    """An IP literal names no DNS record, so no page can rebind it: always answered."""
    import ipaddress

    try:
        ipaddress.ip_address(name)
    except ValueError:
        return False
    return True


class RequestGuard:
    """Host, body size, media type and strict JSON at the edge; 500s that keep the connection."""

    def __init__(self, app, max_bytes: int, hosts: frozenset[str] = frozenset({"*"})) -> None:
        self.app = app
        self.max_bytes = max_bytes
        self.hosts = hosts

    async def __call__(self, scope, receive, server_send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, server_send)
            return

        async def send(message):  # every answer, the guard's own included, gets nosniff
            if message["type"] == "http.response.start":
                headers = list(message.get("headers", ()))
                if not any(name.lower() == _NOSNIFF[0] for name, _ in headers):
                    message = {**message, "headers": [*headers, _NOSNIFF]}
            await server_send(message)

        headers = dict(scope.get("headers", ()))
        if "*" not in self.hosts:
            raw = headers.get(b"host", b"").decode("latin-1")
            name = host_name(raw)
            if name not in self.hosts and not _is_ip_address(name):
                shown = render_value(raw, 80) if raw else "none"
                await _problem(
                    scope,
                    send,
                    400,
                    "Bad request",
                    f"The Host header names {shown!r}, which this service does not answer to "
                    "(HIPWEAR_ALLOWED_HOSTS lists the names it does).",
                )
                return
        length = headers.get(b"content-length")
        if length is not None:
            try:
                too_big = int(length) > self.max_bytes
            except ValueError:
                too_big = False
            if too_big:
                await self._too_large(scope, send)
                return
        chunks: list[bytes] = []
        seen = 0
        while True:
            message = await receive()
            if message["type"] != "http.request":
                break
            chunk = message.get("body", b"")
            seen += len(chunk)
            if seen > self.max_bytes:
                await self._too_large(scope, send)
                return
            chunks.append(chunk)
            if not message.get("more_body", False):
                break
        body = b"".join(chunks)
        if body.strip() and scope.get("method") in _BODY_METHODS:
            content_type = headers.get(b"content-type", b"").decode("latin-1")
            if not _is_json(content_type):
                shown = content_type or "none"
                await _problem(
                    scope,
                    send,
                    415,
                    "Unsupported media type",
                    f"The request body must be application/json; its Content-Type is {shown}.",
                )
                return
            refused = strict_json_errors(body)
            if refused is not None:
                status, detail, errors = refused
                title = "Invalid request" if status == 422 else "Bad request"
                await _problem(scope, send, status, title, detail, errors=errors or None)
                return

        sent = False
        started = False

        async def replay():
            nonlocal sent
            if not sent:
                sent = True
                return {"type": "http.request", "body": body, "more_body": False}
            return await receive()

        async def tracking_send(message):
            nonlocal started
            if message["type"] == "http.response.start":
                started = True
            await send(message)

        try:
            await self.app(scope, replay, tracking_send)
        except Exception as exc:  # the last line: log it, answer 500, keep the connection
            logger.exception("unhandled error on %s %s", scope.get("method"), scope.get("path"))
            if not started:
                await _problem(
                    scope,
                    send,
                    500,
                    "Internal error",
                    f"The server failed: {type(exc).__name__}.",
                )

    async def _too_large(self, scope, send) -> None:
        await _problem(
            scope,
            send,
            413,
            "Request too large",
            f"The request body is larger than the limit of {self.max_bytes} bytes.",
        )


async def _problem(scope, send, status: int, title: str, detail: str, **extra: Any) -> None:
    doc: dict[str, Any] = {
        "type": "about:blank",
        "title": title,
        "status": status,
        "detail": detail,
        "instance": render_value(scope.get("path", "")),
    }
    doc.update({k: v for k, v in extra.items() if v is not None})
    body = json.dumps(doc).encode()
    await send(
        {
            "type": "http.response.start",
            "status": status,
            "headers": [
                (b"content-type", PROBLEM_MEDIA_TYPE.encode()),
                (b"content-length", str(len(body)).encode()),
            ],
        }
    )
    await send({"type": "http.response.body", "body": body})
