"""One series row per update (job_series), Idempotency-Key records, the /health write probe.

The previous release rewrote a job's whole series into ``job_progress.series`` on every
update; this one appends a row to ``job_series``. The series of jobs that have no result yet
(queued or running, to be resumed) move into job_series rows here, so a resumed run appends
to a complete series. A finished job's series is in ``results`` and is left alone.

A store made by this release's code before it had migrations (``create_all``) already has
these tables and is stamped at 0001 like any unversioned store, so each table is created
only where it is missing.

Revision ID: 0002
Revises: 0001
"""

from __future__ import annotations

import json

import sqlalchemy as sa
from alembic import op

revision = "0002"
down_revision = "0001"
branch_labels = None
depends_on = None

# This revision's view of the tables it reads and writes (never today's ``tables.py``).
job_progress = sa.table(
    "job_progress",
    sa.column("job_id", sa.String),
    sa.column("series", sa.Text),
)
results = sa.table("results", sa.column("job_id", sa.String))
job_series = sa.table(
    "job_series",
    sa.column("job_id", sa.String),
    sa.column("idx", sa.Integer),
    sa.column("row", sa.Text),
)


def upgrade() -> None:
    existing = set(sa.inspect(op.get_bind()).get_table_names())
    if "job_series" not in existing:
        op.create_table(
            "job_series",
            sa.Column("job_id", sa.String(32), primary_key=True),
            sa.Column("idx", sa.Integer, primary_key=True),
            sa.Column("row", sa.Text, nullable=False),
        )
    if "idempotency" not in existing:
        op.create_table(
            "idempotency",
            sa.Column("owner", sa.String(64), primary_key=True),
            sa.Column("key", sa.String(200), primary_key=True),
            sa.Column("request_hash", sa.String(64), nullable=False),
            sa.Column("kind", sa.String(8), nullable=False),
            sa.Column("target_id", sa.String(32), nullable=False),
            sa.Column("created_at", sa.Float, nullable=False),
        )
    if "store_probe" not in existing:
        op.create_table(
            "store_probe",
            sa.Column("name", sa.String(200), primary_key=True),
            sa.Column("at", sa.Float, nullable=False),
        )
    _series_to_rows()


def _series_to_rows() -> None:
    bind = op.get_bind()
    unfinished = bind.execute(
        sa.select(job_progress.c.job_id, job_progress.c.series).where(
            job_progress.c.series.is_not(None),
            job_progress.c.job_id.not_in(sa.select(results.c.job_id)),
        )
    ).all()
    for job_id, text in unfinished:
        series = json.loads(text) if text else {}
        n_rows = min((len(v) for v in series.values()), default=0)
        bind.execute(job_series.delete().where(job_series.c.job_id == job_id))
        if n_rows:
            bind.execute(
                job_series.insert(),
                [
                    {
                        "job_id": job_id,
                        "idx": i,
                        "row": json.dumps({name: v[i] for name, v in series.items()}),
                    }
                    for i in range(n_rows)
                ],
            )
        bind.execute(
            job_progress.update().where(job_progress.c.job_id == job_id).values(series=None)
        )


def downgrade() -> None:
    """Fold unfinished jobs' rows back into ``job_progress.series`` (what the previous release
    resumes from), then drop the tables."""
    bind = op.get_bind()
    rows = bind.execute(
        sa.select(job_series.c.job_id, job_series.c.row)
        .where(job_series.c.job_id.not_in(sa.select(results.c.job_id)))
        .order_by(job_series.c.job_id, job_series.c.idx)
    ).all()
    series: dict[str, dict[str, list[float]]] = {}
    for job_id, text in rows:
        for name, value in json.loads(text).items():
            series.setdefault(job_id, {}).setdefault(name, []).append(value)
    for job_id, columns in series.items():
        bind.execute(
            job_progress.update()
            .where(job_progress.c.job_id == job_id)
            .values(series=json.dumps(columns))
        )
    for table in ("store_probe", "idempotency", "job_series"):
        op.drop_table(table)
