"""Which store errors a later try can heal, and the retry loop the worker wraps its writes in."""

from __future__ import annotations

import logging
import time
from collections.abc import Callable
from typing import TypeVar

from sqlalchemy.exc import DBAPIError, InterfaceError, InternalError, OperationalError

from ..errors import StoreUnavailableError

logger = logging.getLogger(__name__)

T = TypeVar("T")


def is_transient(exc: BaseException) -> bool:
    """A store error that a later try can succeed at: the database unreachable, locked, read
    only, out of disk, or the connection dropped. Programming and integrity errors are not."""
    if isinstance(exc, StoreUnavailableError):
        return True
    if isinstance(exc, DBAPIError) and exc.connection_invalidated:
        return True
    return isinstance(exc, OperationalError | InterfaceError | InternalError)


def retrying(
    op: Callable[[], T],
    *,
    reconnect: Callable[[], None],
    what: str,
    deadline_s: float,
    should_give_up: Callable[[], bool] | None = None,
) -> T:
    """``op()``, retried with backoff (0.05 s doubling to 2 s), calling ``reconnect`` before
    each new try, while it fails with a transient store error, for up to ``deadline_s``.

    Raises:
        StoreUnavailableError: still failing at the deadline (or ``should_give_up``).
        Any non-transient error of ``op`` at once.
    """
    deadline = time.monotonic() + deadline_s
    delay = 0.05
    tries = 0
    while True:
        try:
            return op()
        except Exception as exc:
            if not is_transient(exc):
                raise
            tries += 1
            if tries == 1 or tries % 10 == 0:
                logger.warning(
                    "store: %s failed (%s, try %d); retrying", what, type(exc).__name__, tries
                )
            reconnect()
            if time.monotonic() + delay > deadline or (should_give_up and should_give_up()):
                raise StoreUnavailableError(f"The job store ({what})") from exc
            time.sleep(delay)
            delay = min(2.0, delay * 2)
