"""``RequestGuard`` (``service/limits.py``) on a chunked body, as ASGI messages: the
in-process test client hands a body over in one message, so only a guard fed its chunks one
by one shows how it counts them (issue 31).

Reference: the byte counts by hand: five chunks of 1001 bytes are 5005 bytes, over a
2048-byte limit though every chunk is under it; two chunks of 2047 + 1 bytes are exactly the
limit, which is taken.
"""

from __future__ import annotations

import json

from conftest import run_async

from hipwear.service.limits import RequestGuard

SCOPE = {
    "type": "http",
    "method": "POST",
    "path": "/jobs",
    "headers": [(b"content-type", b"application/json")],
}


def _send_chunks(chunks: list[bytes], max_bytes: int) -> tuple[int, bytes | None]:
    """(status of the answer, the body the app behind the guard got, None if it got none)."""
    got: list[bytes] = []

    async def app(scope, receive, send):
        got.append((await receive())["body"])
        await send({"type": "http.response.start", "status": 202, "headers": []})
        await send({"type": "http.response.body", "body": b""})

    messages = [
        {"type": "http.request", "body": c, "more_body": i < len(chunks) - 1}
        for i, c in enumerate(chunks)
    ]
    sent: list[dict] = []

    async def receive():
        return messages.pop(0)

    async def send(message):
        sent.append(message)

    run_async(RequestGuard(app, max_bytes=max_bytes)(dict(SCOPE), receive, send))
    return sent[0]["status"], (got[0] if got else None)


def test_a_chunked_body_is_measured_by_its_whole_length():
    status, got = _send_chunks([b"{" + b" " * 1000] * 5, max_bytes=2048)
    assert status == 413 and got is None
    body = json.dumps({"name": "x"}).encode()
    exact = [body[:-1] + b" " * (2048 - len(body)), body[-1:]]
    assert sum(map(len, exact)) == 2048
    status, got = _send_chunks(exact, max_bytes=2048)
    assert status == 202 and got == b"".join(exact)
