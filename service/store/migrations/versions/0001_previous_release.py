"""The store of the release before migrations: jobs, job_progress, results, sweeps, workers.

Exactly the tables that release's ``metadata.create_all`` made (commit 4b48432), so a store
it wrote is stamped here (``migrate.PREVIOUS_RELEASE``) and upgraded from here.

Revision ID: 0001
Revises: (none)
"""

from __future__ import annotations

import sqlalchemy as sa
from alembic import op

revision = "0001"
down_revision = None
branch_labels = None
depends_on = None


def upgrade() -> None:
    op.create_table(
        "jobs",
        sa.Column("id", sa.String(32), primary_key=True),
        sa.Column("owner", sa.String(64)),
        sa.Column("sweep_id", sa.String(32)),
        sa.Column("sweep_point", sa.Text),
        sa.Column("name", sa.String(200)),
        sa.Column("status", sa.String(16), nullable=False),
        sa.Column("spec", sa.Text, nullable=False),
        sa.Column("created_at", sa.Float, nullable=False),
        sa.Column("enqueued_at", sa.Float),
        sa.Column("started_at", sa.Float),
        sa.Column("finished_at", sa.Float),
        sa.Column("heartbeat_at", sa.Float),
        sa.Column("lease_expires_at", sa.Float),
        sa.Column("lease_token", sa.String(32)),
        sa.Column("attempts", sa.Integer, nullable=False),
        sa.Column("worker", sa.String(200)),
        sa.Column("arch", sa.String(16)),
        sa.Column("cancel_requested", sa.Boolean, nullable=False),
        sa.Column("error", sa.Text),
        sa.Column("error_cycle", sa.BigInteger),
        sa.Column("cycles_done", sa.BigInteger, nullable=False),
        sa.Column("cycles_total", sa.BigInteger, nullable=False),
        sa.Column("updates_done", sa.Integer, nullable=False),
        sa.Column("updates_total", sa.Integer),
        sa.Column("phase", sa.String(32)),
        sa.Column("elapsed_s", sa.Float),
        sa.Column("cycles_per_s", sa.Float),
        sa.Column("eta_s", sa.Float),
        sa.Column("resumed_from_cycle", sa.BigInteger),
        sa.Column("loop_wall_s", sa.Float),
        sa.Column("run_wall_s", sa.Float),
        sa.Column("has_result", sa.Boolean, nullable=False),
    )
    for column in ("owner", "sweep_id", "status", "created_at"):
        op.create_index(f"ix_jobs_{column}", "jobs", [column])
    op.create_table(
        "job_progress",
        sa.Column("job_id", sa.String(32), primary_key=True),
        sa.Column("checkpoint", sa.LargeBinary),
        sa.Column("series", sa.Text),
        sa.Column("updated_at", sa.Float),
    )
    op.create_table(
        "results",
        sa.Column("job_id", sa.String(32), primary_key=True),
        sa.Column("completed", sa.Boolean, nullable=False),
        sa.Column("summary", sa.Text, nullable=False),
        sa.Column("series", sa.Text, nullable=False),
        sa.Column("mesh", sa.LargeBinary, nullable=False),
    )
    op.create_table(
        "sweeps",
        sa.Column("id", sa.String(32), primary_key=True),
        sa.Column("owner", sa.String(64)),
        sa.Column("name", sa.String(200)),
        sa.Column("created_at", sa.Float, nullable=False),
        sa.Column("base", sa.Text, nullable=False),
        sa.Column("grid", sa.Text, nullable=False),
        sa.Column("n_points", sa.Integer, nullable=False),
    )
    op.create_index("ix_sweeps_owner", "sweeps", ["owner"])
    op.create_table(
        "workers",
        sa.Column("name", sa.String(200), primary_key=True),
        sa.Column("arch", sa.String(16)),
        sa.Column("started_at", sa.Float),
        sa.Column("last_seen", sa.Float),
    )
    op.create_index("ix_workers_last_seen", "workers", ["last_seen"])


def downgrade() -> None:
    for table in ("workers", "sweeps", "results", "job_progress", "jobs"):
        op.drop_table(table)
