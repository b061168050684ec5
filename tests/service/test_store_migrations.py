"""The store's Alembic migrations (issue #9): a store of the release before migrations comes
through intact, an empty one is created at head, head is what ``tables.py`` describes, and
processes that open one fresh store at the same moment do not break each other.

The previous release's schema is written out below from that release's ``service/store.py``
(commit 4b48432), and its rows are inserted the way that release wrote them (the whole series
so far in ``job_progress.series``): none of it comes from the code under test.
"""

from __future__ import annotations

import io
import json
import multiprocessing
import uuid
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
from conftest import PG_ADMIN, _pg_reason
from sqlalchemy import (
    BigInteger,
    Boolean,
    Column,
    Float,
    Integer,
    LargeBinary,
    MetaData,
    String,
    Table,
    Text,
    create_engine,
    insert,
    inspect,
    select,
    text,
)

# -- the previous release's schema (4b48432:service/store.py), written out -----------------

OLD = MetaData()
OLD_JOBS = Table(
    "jobs",
    OLD,
    Column("id", String(32), primary_key=True),
    Column("owner", String(64), index=True),
    Column("sweep_id", String(32), index=True),
    Column("sweep_point", Text),
    Column("name", String(200)),
    Column("status", String(16), nullable=False, index=True),
    Column("spec", Text, nullable=False),
    Column("created_at", Float, nullable=False, index=True),
    Column("enqueued_at", Float),
    Column("started_at", Float),
    Column("finished_at", Float),
    Column("heartbeat_at", Float),
    Column("lease_expires_at", Float),
    Column("lease_token", String(32)),
    Column("attempts", Integer, nullable=False, default=0),
    Column("worker", String(200)),
    Column("arch", String(16)),
    Column("cancel_requested", Boolean, nullable=False, default=False),
    Column("error", Text),
    Column("error_cycle", BigInteger),
    Column("cycles_done", BigInteger, nullable=False, default=0),
    Column("cycles_total", BigInteger, nullable=False, default=0),
    Column("updates_done", Integer, nullable=False, default=0),
    Column("updates_total", Integer),
    Column("phase", String(32)),
    Column("elapsed_s", Float),
    Column("cycles_per_s", Float),
    Column("eta_s", Float),
    Column("resumed_from_cycle", BigInteger),
    Column("loop_wall_s", Float),
    Column("run_wall_s", Float),
    Column("has_result", Boolean, nullable=False, default=False),
)
OLD_PROGRESS = Table(
    "job_progress",
    OLD,
    Column("job_id", String(32), primary_key=True),
    Column("checkpoint", LargeBinary),
    Column("series", Text),
    Column("updated_at", Float),
)
OLD_RESULTS = Table(
    "results",
    OLD,
    Column("job_id", String(32), primary_key=True),
    Column("completed", Boolean, nullable=False),
    Column("summary", Text, nullable=False),
    Column("series", Text, nullable=False),
    Column("mesh", LargeBinary, nullable=False),
)
OLD_SWEEPS = Table(
    "sweeps",
    OLD,
    Column("id", String(32), primary_key=True),
    Column("owner", String(64), index=True),
    Column("name", String(200)),
    Column("created_at", Float, nullable=False),
    Column("base", Text, nullable=False),
    Column("grid", Text, nullable=False),
    Column("n_points", Integer, nullable=False),
)
OLD_WORKERS = Table(
    "workers",
    OLD,
    Column("name", String(200), primary_key=True),
    Column("arch", String(16)),
    Column("started_at", Float),
    Column("last_seen", Float, index=True),
)

NEW_TABLES = {"job_series", "idempotency", "store_probe"}
T0 = 1_700_000_000.0


def _npz(**arrays) -> bytes:
    buf = io.BytesIO()
    np.savez_compressed(buf, **arrays)
    return buf.getvalue()


def _job(job_id: str, status: str, **values) -> dict:
    row: dict = dict.fromkeys(OLD_JOBS.c.keys())  # every column: one executemany inserts all
    row |= {
        "id": job_id,
        "owner": "owner-hash",
        "name": f"job {job_id}",
        "status": status,
        "spec": json.dumps({"schedule": {"cycles": 3_000_000}}),
        "created_at": T0 + len(job_id),
        "enqueued_at": T0 + 1,
        "attempts": 0,
        "cancel_requested": False,
        "cycles_done": 0,
        "cycles_total": 3_000_000,
        "updates_done": 0,
        "has_result": False,
    }
    row.update(values)
    return row


#: The running job's series so far and its checkpoint (nodal state and, as that release's
#: checkpoints did, the series too).
RUNNING_SERIES = {"cycles": [1e5, 2e5, 3e5], "wear_volume_mm3": [0.1, 0.2, 0.3]}
CHECKPOINT = _npz(
    wear_depth_mm=np.linspace(0.0, 1e-3, 7),
    updates_done=np.array(3),
    cycles_done=np.array(300_000),
)
FINAL_SERIES = {"cycles": [1e6, 2e6, 3e6], "wear_volume_mm3": [1.0, 2.0, 3.0]}
POINTS_MM = np.arange(12.0).reshape(4, 3)
TRIANGLES = np.array([[0, 1, 2], [1, 2, 3]], dtype=np.int64)
WEAR_MM = np.array([0.0, 1e-3, 2e-3, 3e-3])
MESH = _npz(points_mm=POINTS_MM, triangles=TRIANGLES, **{"field.wear_depth_mm": WEAR_MM})

OLD_JOBS_ROWS = [
    _job("queued1", "queued"),
    _job(
        "running1",
        "running",
        started_at=T0 + 2,
        heartbeat_at=T0 + 3,
        lease_expires_at=T0 + 63,  # long expired: a worker of the old release died
        lease_token="a" * 32,
        attempts=1,
        worker="old-host:17",
        arch="cpu",
        cycles_done=300_000,
        updates_done=3,
        updates_total=30,
        phase="wear",
        elapsed_s=4.5,
        cycles_per_s=66_666.0,
        eta_s=40.5,
    ),
    _job(
        "succeeded1",
        "succeeded",
        started_at=T0 + 2,
        finished_at=T0 + 9,
        attempts=2,
        worker="old-host:18",
        arch="cpu",
        cycles_done=3_000_000,
        updates_done=30,
        updates_total=30,
        resumed_from_cycle=300_000,
        loop_wall_s=6.0,
        run_wall_s=6.5,
        has_result=True,
    ),
    _job(
        "failed1",
        "failed",
        finished_at=T0 + 5,
        attempts=1,
        error="The contact solve diverged at cycle 200000.",
        error_cycle=200_000,
    ),
    _job(
        "cancelled1",
        "cancelled",
        cancel_requested=True,
        finished_at=T0 + 6,
        attempts=1,
        cycles_done=200_000,
        updates_done=2,
        has_result=True,
    ),
    _job(
        "swept1",
        "queued",
        sweep_id="sweep1",
        sweep_point=json.dumps({"bearing.head_diameter_mm": 32}),
    ),
]


def _write_previous_release(url: str) -> None:
    """A store as the previous release left it: its tables, its rows, no alembic_version."""
    engine = create_engine(url)
    OLD.create_all(engine)
    with engine.begin() as conn:
        conn.execute(insert(OLD_JOBS), OLD_JOBS_ROWS)
        conn.execute(
            insert(OLD_PROGRESS),
            [
                {
                    "job_id": "running1",
                    "checkpoint": CHECKPOINT,
                    "series": json.dumps(RUNNING_SERIES),
                    "updated_at": T0 + 3,
                },
                # that release kept a finished job's progress row too
                {
                    "job_id": "succeeded1",
                    "checkpoint": CHECKPOINT,
                    "series": json.dumps(FINAL_SERIES),
                    "updated_at": T0 + 9,
                },
            ],
        )
        conn.execute(
            insert(OLD_RESULTS),
            [
                {
                    "job_id": "succeeded1",
                    "completed": True,
                    "summary": json.dumps({"wear_volume_mm3": 3.0}),
                    "series": json.dumps(FINAL_SERIES),
                    "mesh": MESH,
                },
                {
                    "job_id": "cancelled1",
                    "completed": False,
                    "summary": json.dumps({"wear_volume_mm3": 0.2}),
                    "series": json.dumps(RUNNING_SERIES),
                    "mesh": MESH,
                },
            ],
        )
        conn.execute(
            insert(OLD_SWEEPS).values(
                id="sweep1",
                owner="owner-hash",
                name="heads",
                created_at=T0,
                base=json.dumps({"mesh": {"bearing_nodes": 300}}),
                grid=json.dumps({"bearing.head_diameter_mm": [32]}),
                n_points=1,
            )
        )
        conn.execute(
            insert(OLD_WORKERS).values(name="old-host:17", arch="cpu", started_at=T0, last_seen=T0)
        )
    engine.dispose()


# -- databases ------------------------------------------------------------------------------


@pytest.fixture(params=["sqlite", "postgresql"])
def db_url(request, tmp_path: Path) -> Iterator[str]:
    """A fresh, empty database: a SQLite file, or a new PostgreSQL database where one runs."""
    if request.param == "sqlite":
        yield f"sqlite:///{tmp_path / 'jobs.db'}"
        return
    reason = _pg_reason()
    if reason:
        pytest.skip(reason)
    import psycopg

    dbname = f"hipwear_mig_{uuid.uuid4().hex[:12]}"
    with psycopg.connect(PG_ADMIN, autocommit=True) as conn:
        conn.execute(f'CREATE DATABASE "{dbname}"')
    yield f"postgresql+psycopg://postgres@127.0.0.1:5432/{dbname}"
    with psycopg.connect(PG_ADMIN, autocommit=True) as conn:
        conn.execute(f'DROP DATABASE IF EXISTS "{dbname}" WITH (FORCE)')


def _version(url: str) -> list[str]:
    engine = create_engine(url)
    try:
        with engine.connect() as conn:
            return list(conn.execute(text("SELECT version_num FROM alembic_version")).scalars())
    finally:
        engine.dispose()


def _schema_diff(store) -> list:
    """What separates the database from ``tables.py`` (Alembic's autogenerate comparison)."""
    from alembic.autogenerate import compare_metadata
    from alembic.runtime.migration import MigrationContext

    from hipwear.service.store import metadata

    with store.engine.connect() as conn:
        diff = compare_metadata(MigrationContext.configure(conn), metadata)
    return [d for d in diff if not (d[0] == "remove_table" and d[1].name == "alembic_version")]


# -- tests ----------------------------------------------------------------------------------


def test_a_previous_release_store_is_stamped_upgraded_and_every_job_reads_back(db_url):
    from hipwear.schemas import JobStatus
    from hipwear.service.store import Store, migrate

    _write_previous_release(db_url)
    store = Store(db_url)
    store.create_schema()
    try:
        assert _version(db_url) == [migrate.head()]
        assert NEW_TABLES <= set(inspect(store.engine).get_table_names())
        assert _schema_diff(store) == []

        jobs, total = store.list_jobs(limit=100)
        assert total == len(OLD_JOBS_ROWS)
        assert {j.id: j.status for j in jobs} == {
            r["id"]: JobStatus(r["status"]) for r in OLD_JOBS_ROWS
        }
        for old in OLD_JOBS_ROWS:
            job = store.get_job(old["id"], owner="owner-hash")
            assert isinstance(job.status, JobStatus)
            for name in ("name", "created_at", "attempts", "worker", "error", "error_cycle"):
                assert getattr(job, name) == old[name], (old["id"], name)
            for name in ("cycles_done", "cycles_total", "updates_done", "updates_total"):
                assert getattr(job, name) == old[name], (old["id"], name)
            for name in ("elapsed_s", "eta_s", "resumed_from_cycle", "loop_wall_s"):
                assert getattr(job, name) == old[name], (old["id"], name)
            assert job.cancel_requested is old["cancel_requested"]
            assert job.has_result is old["has_result"]

        # the running job's series so far, kept whole in job_progress.series by that release
        assert store.get_series("running1") == RUNNING_SERIES
        checkpoint = store.load_checkpoint("running1")
        assert checkpoint is not None
        assert checkpoint[0] == CHECKPOINT and checkpoint[1] == RUNNING_SERIES
        assert store.get_series("queued1") == {}

        result = store.get_result("succeeded1")
        assert result.completed and result.summary == {"wear_volume_mm3": 3.0}
        assert result.series == FINAL_SERIES == store.get_series("succeeded1")
        np.testing.assert_array_equal(result.mesh.points_mm, POINTS_MM)
        np.testing.assert_array_equal(result.mesh.triangles, TRIANGLES)
        np.testing.assert_array_equal(result.mesh.fields["wear_depth_mm"], WEAR_MM)
        partial = store.get_result("cancelled1")
        assert not partial.completed and partial.series == RUNNING_SERIES

        sweep = store.get_sweep("sweep1", owner="owner-hash")
        assert (sweep.name, sweep.n_points) == ("heads", 1)
        assert sweep.grid == {"bearing.head_diameter_mm": [32]}
        assert store.get_job("swept1").sweep_point == {"bearing.head_diameter_mm": 32}
        assert store.status_counts() == {
            JobStatus.queued: 2,
            JobStatus.running: 1,
            JobStatus.succeeded: 1,
            JobStatus.failed: 1,
            JobStatus.cancelled: 1,
        }

        # the old worker's expired lease is reaped, and the job resumes where it stopped: its
        # next update appends to the series the previous release had written
        assert "running1" in store.reap(max_attempts=5)
        assert store.get_job("running1").status is JobStatus.queued
        claim = store.claim("running1", "new-host:1", 60.0, "cpu")
        assert claim is not None and claim.attempt == 2
        store.record_update(
            claim,
            60.0,
            progress={"cycles_done": 400_000, "updates_done": 4},
            checkpoint=CHECKPOINT,
            index=3,
            row={"cycles": 4e5, "wear_volume_mm3": 0.4},
        )
        assert store.get_series("running1") == {
            "cycles": [1e5, 2e5, 3e5, 4e5],
            "wear_volume_mm3": [0.1, 0.2, 0.3, 0.4],
        }
        # and a new job is written and read through today's API
        job_id, replayed = store.create_job("{}", cycles_total=10, idempotency=("k", "h"))
        assert not replayed and store.get_job(job_id).status is JobStatus.queued
        assert store.find_idempotent(None, "k").target_id == job_id
    finally:
        store.dispose()

    # opening it again finds it at head and changes nothing
    again = Store(db_url)
    again.create_schema()
    assert _version(db_url) == [migrate.head()]
    assert again.list_jobs(limit=100)[1] == len(OLD_JOBS_ROWS) + 1
    again.dispose()


def test_an_empty_database_is_created_at_head_with_the_tables_of_tables_py(db_url):
    from hipwear.service.store import Store, metadata, migrate

    store = Store(db_url)
    store.create_schema()
    assert _version(db_url) == [migrate.head()]
    assert set(inspect(store.engine).get_table_names()) == {*metadata.tables, "alembic_version"}
    assert _schema_diff(store) == []
    store.dispose()


def test_a_store_made_by_create_all_before_migrations_is_adopted(db_url):
    """This release's own code created its tables with ``create_all`` before it had
    migrations: such a store (all of today's tables, no alembic_version) upgrades too."""
    from hipwear.service.store import Store, metadata, migrate

    engine = create_engine(db_url)
    metadata.create_all(engine)
    engine.dispose()
    store = Store(db_url)
    store.create_schema()
    assert _version(db_url) == [migrate.head()]
    assert _schema_diff(store) == []
    store.dispose()


def test_a_downgrade_gives_the_previous_release_its_series_back(db_url):
    from alembic import command

    from hipwear.service.store import Store, migrate

    _write_previous_release(db_url)
    store = Store(db_url)
    store.create_schema()
    with store.engine.begin() as conn:
        command.downgrade(migrate.config(conn), migrate.PREVIOUS_RELEASE)
    with store.engine.connect() as conn:
        assert set(inspect(conn).get_table_names()) == {*OLD.tables, "alembic_version"}
        series = conn.execute(
            select(OLD_PROGRESS.c.series).where(OLD_PROGRESS.c.job_id == "running1")
        ).scalar_one()
    assert json.loads(series) == RUNNING_SERIES
    store.dispose()


def _open_together(url: str, ready, done) -> None:  # noqa: ANN001 - multiprocessing proxies
    from hipwear.service.store import Store

    ready.wait(timeout=120)  # every process has imported the store: now all at once
    try:
        store = Store(url)
        store.create_schema()
        job_id, _ = store.create_job("{}", cycles_total=1)
        store.get_job(job_id)
        store.dispose()
        done.put("ok")
    except Exception as exc:  # reported to the test, which names it
        done.put(f"{type(exc).__name__}: {exc}")


def test_processes_opening_one_fresh_store_at_once_all_succeed(db_url):
    from hipwear.service.store import Store, migrate

    n = 6
    ctx = multiprocessing.get_context("spawn")
    done, ready = ctx.Queue(), ctx.Barrier(n)
    procs = [ctx.Process(target=_open_together, args=(db_url, ready, done)) for _ in range(n)]
    for p in procs:
        p.start()
    outcomes = [done.get(timeout=120) for _ in procs]
    for p in procs:
        p.join(timeout=30)
    assert outcomes == ["ok"] * n
    assert _version(db_url) == [migrate.head()]
    store = Store(db_url)
    assert store.list_jobs()[1] == n
    store.dispose()
