"""Alembic's environment: run the revisions on the connection ``migrate.upgrade`` passes in.

That connection is already inside the transaction that holds the migration lock, so Alembic
opens no transaction of its own (it sees an external one) and everything commits together.
"""

from __future__ import annotations

from alembic import context

from hipwear.service.store.tables import metadata

connection = context.config.attributes.get("connection")
if connection is None:
    raise RuntimeError(
        "The store's migrations run through hipwear.service.store.migrate.upgrade(engine), "
        "which passes its connection in; they have no alembic.ini of their own."
    )
context.configure(connection=connection, target_metadata=metadata, render_as_batch=True)
with context.begin_transaction():
    context.run_migrations()
