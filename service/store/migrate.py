"""Schema migrations (Alembic), run programmatically: no ``alembic.ini`` at run time.

``upgrade(engine)`` brings any store to head:

- an empty database gets every revision, from the first;
- a database of the release before migrations (its tables, no ``alembic_version``) is stamped
  at ``PREVIOUS_RELEASE``, the revision that describes exactly those tables, then upgraded;
- a database at head is left alone (one read, no lock).

The API and every worker call it at start-up, often at the same moment, so the check and the
upgrade run in one transaction that holds the database's write lock: ``BEGIN IMMEDIATE`` on
SQLite, a transaction-scoped advisory lock on PostgreSQL (both run DDL inside a transaction,
so a process that dies half way leaves nothing behind). The others wait for it, then find the
store at head. A transient error (a lock held past the busy timeout, a dropped connection) is
retried a few times, as ``create_all`` was before.

Revisions are written by hand (copy the newest file in ``migrations/versions``, set its
``down_revision``); ``tests/service/test_store_migrations.py`` checks that head matches
``tables.py`` and that a store of the previous release comes through intact.
"""

from __future__ import annotations

import logging
import time
from functools import cache
from pathlib import Path

from alembic import command
from alembic.config import Config
from alembic.runtime.migration import MigrationContext
from alembic.script import ScriptDirectory
from sqlalchemy import inspect, text
from sqlalchemy.engine import Connection, Engine
from sqlalchemy.exc import DBAPIError

logger = logging.getLogger(__name__)

MIGRATIONS = Path(__file__).with_name("migrations")

#: The revision whose tables are those of the release before migrations (jobs, job_progress,
#: results, sweeps, workers): a store of that release is stamped here, then upgraded.
PREVIOUS_RELEASE = "0001"

#: PostgreSQL advisory-lock key that serialises migrations of one database (any constant
#: int64 will do; this one is "hipwear" in ASCII).
PG_LOCK_KEY = 0x68697077656172

TRIES = 5


def config(conn: Connection | None = None) -> Config:
    """An Alembic config for ``migrations/``; ``env.py`` runs on ``conn`` when given."""
    cfg = Config()
    cfg.set_main_option("script_location", str(MIGRATIONS))
    if conn is not None:
        cfg.attributes["connection"] = conn
    return cfg


@cache
def head() -> str:
    """The newest revision."""
    rev = ScriptDirectory.from_config(config()).get_current_head()
    assert rev is not None, "migrations/versions holds no revision"
    return rev


def current(conn: Connection) -> str | None:
    """The revision the database is at (None: never migrated)."""
    return MigrationContext.configure(conn).get_current_revision()


def upgrade(engine: Engine) -> None:
    """Bring the store to head; safe while other processes do the same (see the module)."""
    for attempt in range(TRIES):
        try:
            with engine.connect() as conn:
                if current(conn) == head():
                    return
            _upgrade_locked(engine)
            return
        except DBAPIError as exc:
            if attempt == TRIES - 1:
                raise
            logger.warning("store migration failed (%s); retrying", type(exc).__name__)
            time.sleep(0.2 * (attempt + 1))


def _upgrade_locked(engine: Engine) -> None:
    with engine.connect() as conn:
        if engine.dialect.name == "sqlite":
            # the store's engine turns this into BEGIN IMMEDIATE (engine._tune_sqlite)
            conn = conn.execution_options(sqlite_immediate=True)
        with conn.begin():
            if engine.dialect.name == "postgresql":
                conn.execute(text("SELECT pg_advisory_xact_lock(:key)"), {"key": PG_LOCK_KEY})
            cfg = config(conn)
            at = current(conn)
            if at is None and inspect(conn).has_table("jobs"):
                logger.info("store: tables of the release before migrations; stamping it")
                command.stamp(cfg, PREVIOUS_RELEASE)
                at = PREVIOUS_RELEASE
            if at != head():
                logger.info("store: migrating from %s to %s", at or "an empty database", head())
                command.upgrade(cfg, "head")
