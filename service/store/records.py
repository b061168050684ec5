"""What the store hands out: frozen records, never rows, dicts or tuples.

Each record mirrors the columns it is read from; JSON columns arrive decoded and statuses as
``JobStatus``. ``Mesh`` is also the codec of the result's mesh blob (``.npz``, no pickle).
"""

from __future__ import annotations

import io
import json
from collections.abc import Mapping
from dataclasses import dataclass, fields
from typing import Any

import numpy as np

from hipwear.schemas import JobStatus

Series = dict[str, list[float]]


@dataclass(frozen=True)
class JobRecord:
    """A job as the API shows it: not the spec (which can be large), not the owner and not the
    lease internals. Checkpoint and result live in their own tables and are read on their own."""

    id: str
    sweep_id: str | None
    #: The grid values of this job's sweep point (``None`` outside a sweep).
    sweep_point: dict[str, Any] | None
    name: str | None
    status: JobStatus
    created_at: float
    enqueued_at: float | None
    started_at: float | None
    finished_at: float | None
    heartbeat_at: float | None
    attempts: int
    worker: str | None
    arch: str | None
    cancel_requested: bool
    error: str | None
    error_cycle: int | None
    cycles_done: int
    cycles_total: int
    updates_done: int
    updates_total: int | None
    phase: str | None
    elapsed_s: float | None
    cycles_per_s: float | None
    eta_s: float | None
    resumed_from_cycle: int | None
    loop_wall_s: float | None
    run_wall_s: float | None
    has_result: bool

    @classmethod
    def from_row(cls, row: Mapping[Any, Any]) -> JobRecord:
        point = row["sweep_point"]
        return cls(
            **{f: row[f] for f in JOB_RECORD_FIELDS},
            sweep_point=json.loads(point) if point else None,
            attempts=int(row["attempts"] or 0),
            cancel_requested=bool(row["cancel_requested"]),
            cycles_done=int(row["cycles_done"] or 0),
            cycles_total=int(row["cycles_total"] or 0),
            updates_done=int(row["updates_done"] or 0),
            has_result=bool(row["has_result"]),
        )


#: Fields of ``JobRecord`` copied from the row as they are (the rest are decoded or coerced).
JOB_RECORD_FIELDS = tuple(
    f.name
    for f in fields(JobRecord)
    if f.name
    not in (
        "sweep_point",
        "attempts",
        "cancel_requested",
        "cycles_done",
        "cycles_total",
        "updates_done",
        "has_result",
    )
)


@dataclass(frozen=True)
class SweepRecord:
    """A sweep: its base spec (JSON, as submitted after validation), grid and size."""

    id: str
    owner: str | None
    name: str | None
    created_at: float
    base_json: str
    grid: dict[str, list[Any]]
    n_points: int

    @classmethod
    def from_row(cls, row: Mapping[Any, Any]) -> SweepRecord:
        return cls(
            id=row["id"],
            owner=row["owner"],
            name=row["name"],
            created_at=row["created_at"],
            base_json=row["base"],
            grid=json.loads(row["grid"]),
            n_points=int(row["n_points"]),
        )


@dataclass(frozen=True)
class IdempotencyRecord:
    """A recorded ``Idempotency-Key``: what kind of request used it, its hash, what it made."""

    owner: str
    key: str
    request_hash: str
    kind: str
    target_id: str
    created_at: float


@dataclass(frozen=True)
class WorkerRecord:
    """A worker in the roll: ``host:pid``, its Taichi arch and when it was last seen [s]."""

    name: str
    arch: str | None
    started_at: float | None
    last_seen: float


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


@dataclass(frozen=True)
class StoredResult:
    """A job's stored result; ``completed`` is False for a cancelled run's partial result."""

    summary: dict[str, Any]
    series: Series
    mesh: Mesh
    completed: bool
