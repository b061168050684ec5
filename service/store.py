"""The job store: the only module that touches storage (SQLAlchemy 2; SQLite file or PostgreSQL).

The job record is the source of truth, not the queue. A worker *claims* a job with one atomic
``UPDATE ... WHERE status='queued' OR lease expired`` that also draws a fresh lease token;
every later write of that worker (heartbeat, progress + checkpoint, finish) is fenced on the
token, so a worker whose lease was taken over can never overwrite the new owner's work. The
reaper turns running jobs with a stale lease back into queued ones (or cancelled ones, if a
cancel was asked for), so nothing is ever stuck in ``running``.

Times are stored as float seconds since the epoch (UTC), which both back ends compare exactly.
"""

from __future__ import annotations

import io
import json
import logging
import os
import secrets
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any, TypeVar

import numpy as np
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
    and_,
    bindparam,
    create_engine,
    event,
    func,
    insert,
    or_,
    select,
    update,
)
from sqlalchemy.engine import Connection, Engine
from sqlalchemy.exc import (
    DBAPIError,
    IntegrityError,
    InterfaceError,
    InternalError,
    OperationalError,
    SQLAlchemyError,
)

from .errors import (
    JobConflictError,
    JobNotFoundError,
    LeaseLostError,
    StoreUnavailableError,
)

logger = logging.getLogger(__name__)

metadata = MetaData()

jobs = Table(
    "jobs",
    metadata,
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

#: The latest checkpoint (nodal state only), rewritten on every geometry update. ``series`` is
#: read from stores written by earlier versions and no longer written (rows go to job_series).
job_progress = Table(
    "job_progress",
    metadata,
    Column("job_id", String(32), primary_key=True),
    Column("checkpoint", LargeBinary),
    Column("series", Text),
    Column("updated_at", Float),
)

#: One row of the time series per geometry update, appended as it lands: the cost of recording
#: an update does not grow with the updates before it.
job_series = Table(
    "job_series",
    metadata,
    Column("job_id", String(32), primary_key=True),
    Column("idx", Integer, primary_key=True),
    Column("row", Text, nullable=False),
)

#: ``Idempotency-Key`` of a POST and what it created, per owner (``""`` when auth is off).
idempotency = Table(
    "idempotency",
    metadata,
    Column("owner", String(64), primary_key=True),
    Column("key", String(200), primary_key=True),
    Column("request_hash", String(64), nullable=False),
    Column("kind", String(8), nullable=False),
    Column("target_id", String(32), nullable=False),
    Column("created_at", Float, nullable=False),
)

#: What /health writes to prove the store takes writes (one row per API process).
store_probe = Table(
    "store_probe",
    metadata,
    Column("name", String(200), primary_key=True),
    Column("at", Float, nullable=False),
)

results = Table(
    "results",
    metadata,
    Column("job_id", String(32), primary_key=True),
    Column("completed", Boolean, nullable=False),
    Column("summary", Text, nullable=False),
    Column("series", Text, nullable=False),
    Column("mesh", LargeBinary, nullable=False),
)

sweeps = Table(
    "sweeps",
    metadata,
    Column("id", String(32), primary_key=True),
    Column("owner", String(64), index=True),
    Column("name", String(200)),
    Column("created_at", Float, nullable=False),
    Column("base", Text, nullable=False),
    Column("grid", Text, nullable=False),
    Column("n_points", Integer, nullable=False),
)

workers = Table(
    "workers",
    metadata,
    Column("name", String(200), primary_key=True),
    Column("arch", String(16)),
    Column("started_at", Float),
    Column("last_seen", Float, index=True),
)

#: What a job record read returns: everything the API shows, not the spec (which can be large) and
#: not the lease internals. Checkpoints and results live in their own tables and are never joined.
RECORD_COLUMNS = tuple(
    c
    for c in jobs.c
    if c.name not in ("spec", "owner", "sweep_point", "lease_token", "lease_expires_at")
)

#: Built once: building a 30-column select costs more than running it against SQLite.
_GET_JOB = select(*RECORD_COLUMNS).where(jobs.c.id == bindparam("job_id"))
_GET_OWNED_JOB = _GET_JOB.where(jobs.c.owner == bindparam("owner"))

ACTIVE = ("queued", "running")
FINAL = ("succeeded", "failed", "cancelled")


@dataclass(frozen=True)
class Claim:
    """What a worker gets when it wins a job: the spec, the fencing token, the attempt."""

    job_id: str
    token: str
    spec_json: str
    attempt: int


@dataclass(frozen=True)
class Mesh:
    """A stored bearing surface: node positions [mm], triangles and nodal fields."""

    points_mm: np.ndarray
    triangles: np.ndarray
    fields: dict[str, np.ndarray]

    def to_bytes(self) -> bytes:
        buf = io.BytesIO()
        arrays: dict[str, Any] = {"points_mm": self.points_mm, "triangles": self.triangles}
        arrays.update({f"field.{k}": np.asarray(v) for k, v in self.fields.items()})
        np.savez_compressed(buf, **arrays)
        return buf.getvalue()

    @classmethod
    def from_bytes(cls, data: bytes) -> Mesh:
        with np.load(io.BytesIO(data), allow_pickle=False) as z:
            fields = {k.removeprefix("field."): z[k] for k in z.files if k.startswith("field.")}
            return cls(z["points_mm"], z["triangles"], fields)


def new_id() -> str:
    return secrets.token_hex(16)


def is_transient(exc: BaseException) -> bool:
    """A store error that a later try can succeed at: the database unreachable, locked, read
    only, out of disk, or the connection dropped. Programming and integrity errors are not."""
    if isinstance(exc, StoreUnavailableError):
        return True
    if isinstance(exc, DBAPIError) and exc.connection_invalidated:
        return True
    return isinstance(exc, OperationalError | InterfaceError | InternalError)


T = TypeVar("T")


class Store:
    """Job records, progress, checkpoints, results, sweeps and the worker roll."""

    def __init__(self, url: str, *, busy_timeout_s: float = 30.0) -> None:
        self.url = url
        self.is_sqlite = url.startswith("sqlite")
        self.busy_timeout_s = busy_timeout_s
        if self.is_sqlite:
            self.engine = create_engine(url, connect_args={"timeout": busy_timeout_s})
            _tune_sqlite(self.engine, busy_timeout_s)
        else:
            self.engine = create_engine(url, pool_pre_ping=True, pool_size=10, max_overflow=20)
        self._pid = os.getpid()

    # -- plumbing ---------------------------------------------------------------------------

    def create_schema(self) -> None:
        """Create missing tables; tolerate another process creating them at the same moment."""
        for attempt in range(5):
            try:
                metadata.create_all(self.engine)
                return
            except DBAPIError:
                if attempt == 4:
                    raise
                time.sleep(0.2 * (attempt + 1))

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
        """``op()``, retried with backoff (0.05 s doubling to 2 s) and a fresh connection pool
        while it fails with a transient store error, for up to ``deadline_s``.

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
                self.reconnect()
                if time.monotonic() + delay > deadline or (should_give_up and should_give_up()):
                    raise StoreUnavailableError(f"The job store ({what})") from exc
                time.sleep(delay)
                delay = min(2.0, delay * 2)

    # -- jobs: create and read -----------------------------------------------------------------

    def create_job(
        self,
        spec_json: str,
        *,
        cycles_total: int,
        owner: str | None = None,
        name: str | None = None,
        sweep_id: str | None = None,
        sweep_point: dict[str, Any] | None = None,
        idempotency: tuple[str, str] | None = None,
    ) -> tuple[str, bool]:
        """Insert a queued job; return (its id, False).

        With ``idempotency = (key, request_hash)`` the key is recorded in the same transaction;
        if the key is already recorded (a retry, or a concurrent twin), nothing is inserted and
        the earlier job's id is returned with True."""
        job_id = new_id()
        row = self._job_row(job_id, spec_json, cycles_total, owner, name, sweep_id, sweep_point)
        try:
            with self._write() as conn:
                conn.execute(insert(jobs).values(**row))
                if idempotency is not None:
                    key, digest = idempotency
                    self._insert_key(conn, owner, key, digest, "job", job_id)
        except IntegrityError:
            if idempotency is None:
                raise
            return self._replay(owner, idempotency[0]), True
        return job_id, False

    @staticmethod
    def _insert_key(
        conn: Connection, owner: str | None, key: str, digest: str, kind: str, target_id: str
    ) -> None:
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

    def _replay(self, owner: str | None, key: str) -> str:
        first = self.find_idempotent(owner, key)
        if first is None:  # the integrity error was not the key's
            raise JobConflictError(key, f"Could not record Idempotency-Key {key!r}.")
        return str(first["target_id"])

    @staticmethod
    def _job_row(job_id, spec_json, cycles_total, owner, name, sweep_id, sweep_point) -> dict:
        return {
            "id": job_id,
            "owner": owner,
            "name": name,
            "sweep_id": sweep_id,
            "sweep_point": json.dumps(sweep_point) if sweep_point is not None else None,
            "status": "queued",
            "spec": spec_json,
            "created_at": time.time(),
            "attempts": 0,
            "cancel_requested": False,
            "cycles_done": 0,
            "cycles_total": cycles_total,
            "updates_done": 0,
            "has_result": False,
        }

    def get_job(self, job_id: str, owner: str | None = None) -> dict[str, Any]:
        """The job record (``RECORD_COLUMNS``); ``owner`` (when auth is on) hides other owners'
        jobs as unknown."""
        if owner is None:
            stmt, params = _GET_JOB, {"job_id": job_id}
        else:
            stmt, params = _GET_OWNED_JOB, {"job_id": job_id, "owner": owner}
        with self._read() as conn:
            row = conn.execute(stmt, params).mappings().first()
        if row is None:
            raise JobNotFoundError(job_id)
        return dict(row)

    def list_jobs(
        self,
        *,
        owner: str | None = None,
        status: str | None = None,
        sweep_id: str | None = None,
        limit: int = 50,
        offset: int = 0,
    ) -> tuple[list[dict[str, Any]], int]:
        conds = []
        if owner is not None:
            conds.append(jobs.c.owner == owner)
        if status is not None:
            conds.append(jobs.c.status == status)
        if sweep_id is not None:
            conds.append(jobs.c.sweep_id == sweep_id)
        where = and_(*conds) if conds else None
        q = (
            select(*RECORD_COLUMNS, jobs.c.sweep_point)
            .order_by(jobs.c.created_at, jobs.c.id)
            .limit(limit)
            .offset(offset)
        )
        cq = select(func.count()).select_from(jobs)
        if where is not None:
            q, cq = q.where(where), cq.where(where)
        with self._read() as conn:
            rows = [dict(r) for r in conn.execute(q).mappings()]
            total = int(conn.execute(cq).scalar_one())
        return rows, total

    def get_series(self, job_id: str) -> dict[str, list[float]]:
        """The final series if there is a result, else the series so far (maybe empty)."""
        with self._read() as conn:
            final = conn.execute(select(results.c.series).where(results.c.job_id == job_id))
            text = final.scalar_one_or_none()
            if text is not None:
                return json.loads(text)
            return self._series_so_far(conn, job_id)

    def _series_so_far(
        self, conn: Connection, job_id: str, n_rows: int | None = None
    ) -> dict[str, list[float]]:
        q = select(job_series.c.row).where(job_series.c.job_id == job_id)
        if n_rows is not None:
            q = q.where(job_series.c.idx < n_rows)
        rows = [json.loads(r) for r in conn.execute(q.order_by(job_series.c.idx)).scalars()]
        if rows:
            return {name: [row[name] for row in rows] for name in rows[0]}
        # a store written by an earlier version kept the whole series in job_progress
        text = conn.execute(
            select(job_progress.c.series).where(job_progress.c.job_id == job_id)
        ).scalar_one_or_none()
        series = json.loads(text) if text else {}
        if n_rows is not None:
            series = {k: v[:n_rows] for k, v in series.items()}
        return series

    def get_result(self, job_id: str) -> tuple[dict[str, Any], dict[str, list[float]], Mesh, bool]:
        """(summary, series, mesh, completed) of a job that has a stored result."""
        with self._read() as conn:
            row = conn.execute(select(results).where(results.c.job_id == job_id)).mappings().first()
        if row is None:
            raise JobNotFoundError(job_id, "result for job")
        return (
            json.loads(row["summary"]),
            json.loads(row["series"]),
            Mesh.from_bytes(row["mesh"]),
            bool(row["completed"]),
        )

    def get_summaries(self, job_ids: list[str]) -> dict[str, dict[str, Any]]:
        if not job_ids:
            return {}
        with self._read() as conn:
            rows = conn.execute(
                select(results.c.job_id, results.c.summary, results.c.series).where(
                    results.c.job_id.in_(job_ids)
                )
            )
            return {
                r.job_id: {"summary": json.loads(r.summary), "series": json.loads(r.series)}
                for r in rows
            }

    def load_checkpoint(self, job_id: str) -> tuple[bytes, dict[str, list[float]]] | None:
        """(checkpoint bytes, the series rows it has done) of the job's last update, or None."""
        with self._read() as conn:
            data = conn.execute(
                select(job_progress.c.checkpoint).where(job_progress.c.job_id == job_id)
            ).scalar_one_or_none()
            if data is None:
                return None
            with np.load(io.BytesIO(data), allow_pickle=False) as z:
                n_rows = int(z["updates_done"]) if "updates_done" in z.files else None
            return data, self._series_so_far(conn, job_id, n_rows)

    def is_cancel_requested(self, job_id: str) -> bool:
        with self._read() as conn:
            return bool(
                conn.execute(
                    select(jobs.c.cancel_requested).where(jobs.c.id == job_id)
                ).scalar_one_or_none()
            )

    def mark_enqueued(self, job_ids: list[str]) -> None:
        if not job_ids:
            return
        with self._write() as conn:
            conn.execute(update(jobs).where(jobs.c.id.in_(job_ids)).values(enqueued_at=time.time()))

    # -- cancellation ------------------------------------------------------------------------

    def request_cancel(self, job_id: str, owner: str | None = None) -> dict[str, Any]:
        """Cancel a queued job at once; ask a running one to stop at its next update.

        Raises:
            JobNotFoundError: no such job (for this owner).
            JobConflictError: the job has already finished.
        """
        job = self.get_job(job_id, owner)
        now = time.time()
        with self._write() as conn:
            done = conn.execute(
                update(jobs)
                .where(and_(jobs.c.id == job_id, jobs.c.status == "queued"))
                .values(status="cancelled", cancel_requested=True, finished_at=now)
            ).rowcount
            if not done:
                conn.execute(
                    update(jobs)
                    .where(and_(jobs.c.id == job_id, jobs.c.status == "running"))
                    .values(cancel_requested=True)
                )
        job = self.get_job(job_id, owner)
        if job["status"] in ("succeeded", "failed") or (
            job["status"] == "cancelled" and not job["cancel_requested"]
        ):
            raise JobConflictError(
                job_id, f"Job {job_id} has already finished as {job['status']!r}."
            )
        return job

    # -- worker side: claim, heartbeat, progress, finish ---------------------------------------

    def claim(self, job_id: str, worker: str, lease_s: float, arch: str | None) -> Claim | None:
        """Atomically take a queued job (or one with an expired lease); None if another has it."""
        now = time.time()
        token = secrets.token_hex(16)
        claimable = and_(
            jobs.c.id == job_id,
            jobs.c.cancel_requested.is_(False),
            or_(
                jobs.c.status == "queued",
                and_(jobs.c.status == "running", jobs.c.lease_expires_at < now),
            ),
        )
        with self._write() as conn:
            won = conn.execute(
                update(jobs)
                .where(claimable)
                .values(
                    status="running",
                    attempts=jobs.c.attempts + 1,
                    lease_token=token,
                    worker=worker,
                    arch=arch,
                    heartbeat_at=now,
                    lease_expires_at=now + lease_s,
                    started_at=func.coalesce(jobs.c.started_at, now),
                )
            ).rowcount
            if not won:
                return None
            row = conn.execute(
                select(jobs.c.spec, jobs.c.attempts).where(jobs.c.id == job_id)
            ).one()
        return Claim(job_id, token, row.spec, int(row.attempts))

    def _fenced(self, claim: Claim):
        return and_(
            jobs.c.id == claim.job_id,
            jobs.c.lease_token == claim.token,
            jobs.c.status == "running",
        )

    def heartbeat(self, claim: Claim, lease_s: float) -> bool:
        """Renew the lease; False when it was lost (the job is no longer this worker's)."""
        now = time.time()
        with self._write() as conn:
            n = conn.execute(
                update(jobs)
                .where(self._fenced(claim))
                .values(heartbeat_at=now, lease_expires_at=now + lease_s)
            ).rowcount
        return bool(n)

    def record_update(
        self,
        claim: Claim,
        lease_s: float,
        *,
        progress: dict[str, Any],
        checkpoint: bytes,
        index: int,
        row: dict[str, float],
    ) -> None:
        """Store progress, the checkpoint and series row ``index`` (0-based) in one transaction.

        The cost does not depend on how many updates came before: the row is appended, the
        checkpoint holds the nodal state only.

        Raises:
            LeaseLostError: the lease was taken over; nothing was written.
        """
        now = time.time()
        with self._write() as conn:
            n = conn.execute(
                update(jobs)
                .where(self._fenced(claim))
                .values(heartbeat_at=now, lease_expires_at=now + lease_s, **progress)
            ).rowcount
            if not n:
                raise LeaseLostError(claim.job_id)
            values = {"checkpoint": checkpoint, "series": None, "updated_at": now}
            changed = conn.execute(
                update(job_progress).where(job_progress.c.job_id == claim.job_id).values(**values)
            ).rowcount
            if not changed:
                conn.execute(insert(job_progress).values(job_id=claim.job_id, **values))
            # rows past the checkpoint a lost attempt may have left (never, with this
            # transaction, but a resumed run must own its rows from here on)
            conn.execute(
                job_series.delete().where(
                    and_(job_series.c.job_id == claim.job_id, job_series.c.idx >= index)
                )
            )
            conn.execute(
                insert(job_series).values(job_id=claim.job_id, idx=index, row=json.dumps(row))
            )

    def set_job_fields(self, claim: Claim, **values: Any) -> None:
        with self._write() as conn:
            conn.execute(update(jobs).where(self._fenced(claim)).values(**values))

    def finish(
        self,
        claim: Claim,
        status: str,
        *,
        summary: dict[str, Any] | None = None,
        series: dict[str, list[float]] | None = None,
        mesh: Mesh | None = None,
        completed: bool = False,
        error: str | None = None,
        error_cycle: int | None = None,
        extra: dict[str, Any] | None = None,
    ) -> None:
        """Write the final status (and result) if this worker still holds the lease.

        Raises:
            LeaseLostError: the lease was taken over; nothing was written.
        """
        now = time.time()
        values: dict[str, Any] = {
            "status": status,
            "finished_at": now,
            "lease_token": None,
            "lease_expires_at": None,
            "error": error,
            "error_cycle": error_cycle,
            "has_result": mesh is not None,
        }
        values.update(extra or {})
        with self._write() as conn:
            n = conn.execute(update(jobs).where(self._fenced(claim)).values(**values)).rowcount
            if not n:
                raise LeaseLostError(claim.job_id)
            if mesh is not None:
                conn.execute(job_series.delete().where(job_series.c.job_id == claim.job_id))
                conn.execute(results.delete().where(results.c.job_id == claim.job_id))
                conn.execute(
                    insert(results).values(
                        job_id=claim.job_id,
                        completed=completed,
                        summary=json.dumps(summary or {}),
                        series=json.dumps(series or {}),
                        mesh=mesh.to_bytes(),
                    )
                )

    def release(self, claim: Claim) -> None:
        """Give a job back to the queue (a worker shutting down before it finished)."""
        with self._write() as conn:
            conn.execute(
                update(jobs)
                .where(self._fenced(claim))
                .values(status="queued", lease_token=None, lease_expires_at=None, enqueued_at=None)
            )

    # -- the reaper ----------------------------------------------------------------------------

    def reap(self, max_attempts: int) -> list[str]:
        """Requeue running jobs whose lease is stale; return the ids that need enqueueing.

        A stale job that was asked to cancel becomes ``cancelled``; one that has used up
        ``max_attempts`` becomes ``failed``. Queued jobs that never reached the queue (the API
        died between the insert and the enqueue) are returned too.
        """
        now = time.time()
        stale = and_(jobs.c.status == "running", jobs.c.lease_expires_at < now)
        requeue: list[str] = []
        with self._write() as conn:
            conn.execute(
                update(jobs)
                .where(and_(stale, jobs.c.cancel_requested.is_(True)))
                .values(status="cancelled", finished_at=now, lease_token=None)
            )
            conn.execute(
                update(jobs)
                .where(and_(stale, jobs.c.attempts >= max_attempts))
                .values(
                    status="failed",
                    finished_at=now,
                    lease_token=None,
                    error=f"The worker running this job was lost {max_attempts} times.",
                )
            )
            ids = [r.id for r in conn.execute(select(jobs.c.id).where(stale))]
            if ids:
                conn.execute(
                    update(jobs)
                    .where(and_(stale, jobs.c.id.in_(ids)))
                    .values(
                        status="queued",
                        lease_token=None,
                        lease_expires_at=None,
                        enqueued_at=None,
                        worker=None,
                    )
                )
            for job_id in ids:
                logger.warning("job %s: its worker's lease went stale; re-queued", job_id)
            requeue = [
                r.id
                for r in conn.execute(
                    select(jobs.c.id).where(
                        and_(
                            jobs.c.status == "queued",
                            jobs.c.enqueued_at.is_(None),
                            jobs.c.created_at < now - 1.0,
                        )
                    )
                )
            ]
        return requeue

    def queued_enqueued_before(self, before: float, limit: int = 10_000) -> list[str]:
        """Queued jobs whose last enqueue is older than ``before`` (reconciliation candidates)."""
        with self._read() as conn:
            return [
                r.id
                for r in conn.execute(
                    select(jobs.c.id)
                    .where(and_(jobs.c.status == "queued", jobs.c.enqueued_at < before))
                    .order_by(jobs.c.created_at)
                    .limit(limit)
                )
            ]

    def count_active(self, owner: str | None) -> int:
        """Queued and running jobs of ``owner`` (None: the jobs without an owner)."""
        cond = jobs.c.owner.is_(None) if owner is None else jobs.c.owner == owner
        with self._read() as conn:
            return int(
                conn.execute(
                    select(func.count())
                    .select_from(jobs)
                    .where(and_(cond, jobs.c.status.in_(ACTIVE)))
                ).scalar_one()
            )

    # -- idempotency keys ----------------------------------------------------------------------

    def find_idempotent(self, owner: str | None, key: str) -> dict[str, Any] | None:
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
        return dict(row) if row else None

    # -- sweeps --------------------------------------------------------------------------------

    def create_sweep(
        self,
        *,
        owner: str | None,
        name: str | None,
        base_json: str,
        grid: dict[str, list[Any]],
        points: list[tuple[dict[str, Any], str, int]],
        idempotency: tuple[str, str] | None = None,
    ) -> tuple[str, list[str], bool]:
        """One sweep row and one job per (point, spec_json, cycles_total), in one transaction;
        (sweep id, job ids, False), or (the earlier sweep's id, [], True) for a replayed
        ``idempotency`` key (see ``create_job``)."""
        sweep_id = new_id()
        job_ids = [new_id() for _ in points]
        try:
            self._insert_sweep(sweep_id, job_ids, owner, name, base_json, grid, points, idempotency)
        except IntegrityError:
            if idempotency is None:
                raise
            return self._replay(owner, idempotency[0]), [], True
        return sweep_id, job_ids, False

    def _insert_sweep(
        self,
        sweep_id: str,
        job_ids: list[str],
        owner: str | None,
        name: str | None,
        base_json: str,
        grid: dict[str, list[Any]],
        points: list[tuple[dict[str, Any], str, int]],
        idempotency: tuple[str, str] | None,
    ) -> None:
        with self._write() as conn:
            if idempotency is not None:
                key, digest = idempotency
                self._insert_key(conn, owner, key, digest, "sweep", sweep_id)
            conn.execute(
                insert(sweeps).values(
                    id=sweep_id,
                    owner=owner,
                    name=name,
                    created_at=time.time(),
                    base=base_json,
                    grid=json.dumps(grid),
                    n_points=len(points),
                )
            )
            conn.execute(
                insert(jobs),
                [
                    self._job_row(jid, spec, cycles, owner, name, sweep_id, point)
                    for jid, (point, spec, cycles) in zip(job_ids, points, strict=True)
                ],
            )

    def get_sweep(self, sweep_id: str, owner: str | None = None) -> dict[str, Any]:
        cond = sweeps.c.id == sweep_id
        if owner is not None:
            cond = and_(cond, sweeps.c.owner == owner)
        with self._read() as conn:
            row = conn.execute(select(sweeps).where(cond)).mappings().first()
        if row is None:
            raise JobNotFoundError(sweep_id, "sweep")
        return dict(row)

    # -- workers and metrics -------------------------------------------------------------------

    def worker_seen(self, name: str, arch: str | None, started_at: float | None = None) -> None:
        now = time.time()
        with self._write() as conn:
            n = conn.execute(
                update(workers).where(workers.c.name == name).values(last_seen=now, arch=arch)
            ).rowcount
            if not n:
                conn.execute(
                    insert(workers).values(
                        name=name, arch=arch, started_at=started_at or now, last_seen=now
                    )
                )

    def recent_workers(self, within_s: float) -> list[dict[str, Any]]:
        with self._read() as conn:
            return [
                dict(r)
                for r in conn.execute(
                    select(workers)
                    .where(workers.c.last_seen > time.time() - within_s)
                    .order_by(workers.c.name)
                ).mappings()
            ]

    def status_counts(
        self, owner: str | None = None, sweep_id: str | None = None
    ) -> dict[str, int]:
        q = select(jobs.c.status, func.count()).group_by(jobs.c.status)
        if owner is not None:
            q = q.where(jobs.c.owner == owner)
        if sweep_id is not None:
            q = q.where(jobs.c.sweep_id == sweep_id)
        with self._read() as conn:
            return {r[0]: int(r[1]) for r in conn.execute(q)}

    def throughput(self, owner: str | None = None) -> tuple[float, int]:
        """(simulated cycles per second of the running jobs, cycles simulated in total), of
        ``owner``'s jobs when given."""
        mine = jobs.c.owner == owner if owner is not None else None
        rate_q = select(func.coalesce(func.sum(jobs.c.cycles_per_s), 0.0)).where(
            jobs.c.status == "running"
        )
        total_q = select(func.coalesce(func.sum(jobs.c.cycles_done), 0))
        if mine is not None:
            rate_q, total_q = rate_q.where(mine), total_q.where(mine)
        with self._read() as conn:
            rate = conn.execute(rate_q).scalar_one()
            total = conn.execute(total_q).scalar_one()
        return float(rate), int(total)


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


_stores: dict[tuple[int, str], Store] = {}


def get_store(url: str, *, busy_timeout_s: float = 30.0) -> Store:
    """One ``Store`` per process and URL (a forked worker never reuses its parent's pool)."""
    key = (os.getpid(), url)
    store = _stores.get(key)
    if store is None:
        store = Store(url, busy_timeout_s=busy_timeout_s)
        store.create_schema()
        _stores[key] = store
    return store
