"""uvicorn's HTTP protocol with a deadline on each request's head.

uvicorn starts its keep-alive timer only after a response, so a connection that opens and then
sends nothing, or half a request line, is held for as long as the client likes: 50 such
connections stayed open for 60 s and more in the adversarial pass. Here every connection must
deliver a request's head within ``head_timeout_s`` of opening, and of each response it got;
one that does not is closed. A request whose head arrived (its cycle is running) is never cut.
"""

from __future__ import annotations

import asyncio
from typing import Any


def _base_protocol() -> type[asyncio.Protocol]:
    """What uvicorn's ``http="auto"`` picks: httptools where it installs, else h11."""
    try:
        from uvicorn.protocols.http.httptools_impl import HttpToolsProtocol

        return HttpToolsProtocol
    except ImportError:  # no httptools wheel for this platform
        from uvicorn.protocols.http.h11_impl import H11Protocol

        return H11Protocol


def head_deadline_protocol(head_timeout_s: float) -> type[asyncio.Protocol]:
    """uvicorn's HTTP protocol class, closing connections that keep a request head waiting."""
    base: Any = _base_protocol()

    class HeadDeadlineProtocol(base):
        def connection_made(self, transport) -> None:
            super().connection_made(transport)
            self._head_timer: asyncio.TimerHandle | None = None
            self._arm_head_deadline()

        def connection_lost(self, exc) -> None:
            self._cancel_head_deadline()
            super().connection_lost(exc)

        def on_response_complete(self) -> None:
            super().on_response_complete()
            if not self.transport.is_closing():
                self._arm_head_deadline()  # the next request's head has the same time

        def _arm_head_deadline(self) -> None:
            self._cancel_head_deadline()
            self._head_timer = self.loop.call_later(head_timeout_s, self._head_deadline_passed)

        def _cancel_head_deadline(self) -> None:
            timer = getattr(self, "_head_timer", None)
            if timer is not None:
                timer.cancel()
                self._head_timer = None

        def _head_deadline_passed(self) -> None:
            self._head_timer = None
            running = self.cycle is not None and not self.cycle.response_complete
            if not running and not self.transport.is_closing():
                self.transport.close()

    return HeadDeadlineProtocol
