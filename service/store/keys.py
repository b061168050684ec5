"""``Idempotency-Key`` records: a POST's key, the hash of what it asked for, what it made.

The key is inserted in the transaction that creates the job or sweep, so a retry (or a
concurrent twin) hits the primary key and replays the first request's target instead.
"""

from __future__ import annotations

import time

from sqlalchemy import and_, insert, select
from sqlalchemy.engine import Connection

from ..errors import IdempotencyKeyError, JobConflictError
from .engine import StoreBase
from .records import IdempotencyRecord
from .tables import idempotency


def insert_key(
    conn: Connection, owner: str | None, key: str, digest: str, kind: str, target_id: str
) -> None:
    """Record ``key`` in the caller's transaction; an existing key raises ``IntegrityError``."""
    conn.execute(
        insert(idempotency).values(
            owner=owner or "",
            key=key,
            request_hash=digest,
            kind=kind,
            target_id=target_id,
            created_at=time.time(),
        )
    )


class KeysMixin(StoreBase):
    def find_idempotent(self, owner: str | None, key: str) -> IdempotencyRecord | None:
        with self._read() as conn:
            row = (
                conn.execute(
                    select(idempotency).where(
                        and_(idempotency.c.owner == (owner or ""), idempotency.c.key == key)
                    )
                )
                .mappings()
                .first()
            )
        return IdempotencyRecord(**row) if row else None

    def _replay(self, owner: str | None, key: str, kind: str, digest: str) -> str:
        """The target of an earlier request with ``key`` (after an insert hit the key).

        The earlier request must be this one: a concurrent twin with another body (or of
        another kind) that won the insert makes this one a reuse of the key, never a replay.

        Raises:
            IdempotencyKeyError: the key was recorded for a different request.
        """
        first = self.find_idempotent(owner, key)
        if first is None:  # the integrity error was not the key's
            raise JobConflictError(key, f"Could not record Idempotency-Key {key!r}.")
        if first.kind != kind or first.request_hash != digest:
            raise IdempotencyKeyError(key, f"was already used for a different {first.kind} request")
        return first.target_id
