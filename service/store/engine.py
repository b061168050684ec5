"""The connection side of the store: the engine, SQLite's tuning, read and write transactions,
the health probes and the reconnect that heals a broken pool.

``StoreBase`` is the one base every part of ``Store`` builds on; the parts use ``_read`` and
``_write`` and nothing else of SQLAlchemy's connection handling.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import TypeVar

from sqlalchemy import create_engine, event, insert, select, update
from sqlalchemy.engine import Connection, Engine
from sqlalchemy.exc import SQLAlchemyError

from . import faults, migrate
from .tables import store_probe

logger = logging.getLogger(__name__)

T = TypeVar("T")


class StoreBase:
    """The engine and its transactions (SQLite file or PostgreSQL)."""

    def __init__(self, url: str, *, busy_timeout_s: float = 30.0) -> None:
        self.url = url
        self.is_sqlite = url.startswith("sqlite")
        self.busy_timeout_s = busy_timeout_s
        if self.is_sqlite:
            self.engine = create_engine(url, connect_args={"timeout": busy_timeout_s})
            _tune_sqlite(self.engine, busy_timeout_s)
        else:
            self.engine = create_engine(url, pool_pre_ping=True, pool_size=10, max_overflow=20)

    def create_schema(self) -> None:
        """Bring the database to the newest schema (``migrate.upgrade``): create an empty one,
        adopt one of the release before migrations, apply the revisions it lacks. Safe while
        other processes do the same."""
        migrate.upgrade(self.engine)

    def dispose(self) -> None:
        self.engine.dispose()

    @contextmanager
    def _write(self) -> Iterator[Connection]:
        with self.engine.connect() as conn:
            if self.is_sqlite:
                # Take the write lock up front: a deferred transaction that upgrades from read to
                # write can fail at once with SQLITE_BUSY instead of waiting on busy_timeout.
                conn = conn.execution_options(sqlite_immediate=True)
            with conn.begin():
                yield conn

    @contextmanager
    def _read(self) -> Iterator[Connection]:
        with self.engine.connect() as conn:
            yield conn

    def ping(self) -> bool:
        with self._read() as conn:
            conn.execute(select(1))
        return True

    def probe_write(self, name: str, timeout_s: float = 1.0) -> bool:
        """Write one row, waiting at most about ``timeout_s`` for a lock; False if it fails.

        /health calls this, so a store that answers reads but refuses writes (read-only
        file or database, full disk, a lock held too long) shows as degraded."""
        ms = int(timeout_s * 1000)
        try:
            with self.engine.connect() as conn:
                if self.is_sqlite:
                    _sqlite_busy_timeout(conn, ms)
                    conn.execution_options(sqlite_immediate=True)
                try:
                    with conn.begin():
                        if not self.is_sqlite:
                            conn.exec_driver_sql(f"SET LOCAL lock_timeout = {ms}")
                            conn.exec_driver_sql(f"SET LOCAL statement_timeout = {2 * ms}")
                        now = time.time()
                        probe = update(store_probe).where(store_probe.c.name == name)
                        if not conn.execute(probe.values(at=now)).rowcount:
                            conn.execute(insert(store_probe).values(name=name, at=now))
                finally:
                    if self.is_sqlite:
                        conn.execution_options(sqlite_immediate=False)
                        _sqlite_busy_timeout(conn, int(self.busy_timeout_s * 1000))
            return True
        except SQLAlchemyError as exc:
            logger.warning("store write probe failed: %s", type(exc).__name__)
            self.reconnect()
            return False

    def reconnect(self) -> None:
        """Drop every pooled connection: one opened while the store was read-only (SQLite opens
        such a file read-only for good) or whose server went away must not be reused."""
        try:
            self.engine.dispose()
        except Exception:  # disposing a broken pool must not hide the error that led here
            logger.debug("engine dispose failed", exc_info=True)

    def retrying(
        self,
        op: Callable[[], T],
        *,
        what: str,
        deadline_s: float,
        should_give_up: Callable[[], bool] | None = None,
    ) -> T:
        """``faults.retrying`` with this store's ``reconnect`` between tries."""
        return faults.retrying(
            op,
            reconnect=self.reconnect,
            what=what,
            deadline_s=deadline_s,
            should_give_up=should_give_up,
        )


def _sqlite_busy_timeout(conn: Connection, ms: int) -> None:
    conn.exec_driver_sql(f"PRAGMA busy_timeout={ms}")
    conn.commit()  # end the transaction the statement began; the setting stays


def _tune_sqlite(engine: Engine, busy_timeout_s: float) -> None:
    @event.listens_for(engine, "connect")
    def _on_connect(dbapi_conn, _record):  # noqa: ANN001 - DB-API objects
        # Let SQLAlchemy's "begin" event issue BEGIN itself (pysqlite's own is deferred-only).
        dbapi_conn.isolation_level = None
        cur = dbapi_conn.cursor()
        cur.execute("PRAGMA journal_mode=WAL")
        cur.execute("PRAGMA synchronous=NORMAL")
        cur.execute(f"PRAGMA busy_timeout={int(busy_timeout_s * 1000)}")
        cur.close()

    @event.listens_for(engine, "begin")
    def _on_begin(conn):  # noqa: ANN001
        if conn.get_execution_options().get("sqlite_immediate"):
            conn.exec_driver_sql("BEGIN IMMEDIATE")
        else:
            conn.exec_driver_sql("BEGIN")
