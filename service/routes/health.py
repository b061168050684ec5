"""``/health`` (always open) and ``/metrics`` (Prometheus text exposition).

/health is the probe of load balancers and ``docker``: it reads *and writes* the store (a store
that answers reads but refuses writes is degraded: no job can make progress), pings the queue,
and reports the queue's drift. It names no host or process to callers that are not admins.
/metrics shows a token its own jobs only; admin tokens (and everyone, with auth off) see all.
"""

from __future__ import annotations

import logging
import os
import socket
import threading
import time
from datetime import UTC, datetime

from fastapi import APIRouter, Request, Response
from fastapi.responses import PlainTextResponse

from hipwear.schemas import JobStatus
from hipwear.schemas.api import Health, QueueDriftPublic, WorkerPublic

from ..deps import CallerDep, QueueDep, StoreDep, authenticate
from ..errors import PROBLEM_RESPONSE
from ..store import Store

logger = logging.getLogger(__name__)

router = APIRouter(tags=["health"])

WORKER_SEEN_S = 30.0
#: A write probe result is reused this long, so frequent polling adds no write load [s].
PROBE_TTL_S = 1.0

_probe_lock = threading.Lock()
_probe: dict[str, tuple[float, bool]] = {}


def _writable(store: Store) -> bool:
    key = store.url
    with _probe_lock:
        cached = _probe.get(key)
        if cached is not None and time.monotonic() - cached[0] < PROBE_TTL_S:
            return cached[1]
        ok = store.probe_write(f"api:{socket.gethostname()}:{os.getpid()}")
        _probe[key] = (time.monotonic(), ok)
        return ok


def _is_admin(request: Request) -> bool:
    try:
        return authenticate(
            request.app.state.settings, request.headers.get("authorization", "")
        ).admin
    except Exception:  # no or a bad token: /health stays open, it just shows less
        return False


@router.get("/health", response_model=Health, responses={503: {"model": Health}})
def health(request: Request, store: StoreDep, queue: QueueDep, response: Response) -> Health:
    """Liveness: store readable and writable, queue reachable, queue drift, and the workers
    seen in the last 30 s with their arch. 503 with ``status: degraded`` when any check fails."""
    try:
        store_ok = store.ping()
    except Exception as exc:  # report, never raise: this is the probe
        logger.warning("health: store unreachable (%s)", type(exc).__name__)
        store.reconnect()
        store_ok = False
    writable = _writable(store) if store_ok else False
    try:
        queue_ok = queue.ping()
    except Exception as exc:
        logger.warning("health: queue unreachable (%s)", type(exc).__name__)
        queue_ok = False
    admin = _is_admin(request)
    seen = []
    if store_ok:
        try:
            seen = [
                WorkerPublic(
                    name=w.name if admin else None,
                    arch=w.arch,
                    last_seen=datetime.fromtimestamp(w.last_seen, UTC),
                )
                for w in store.recent_workers(WORKER_SEEN_S)
            ]
        except Exception as exc:
            logger.warning("health: worker roll unreadable (%s)", type(exc).__name__)
    reaper = request.app.state.reaper
    reconciling = reaper.alive()
    if not reconciling:
        logger.warning("health: the reaper has not reconciled the queue in three periods")
    drift = reaper.drift
    with drift.lock:
        drift_public = QueueDriftPublic(
            checked_at=datetime.fromtimestamp(drift.checked_at, UTC) if drift.checked_at else None,
            missing_last=drift.missing_last,
            requeued_total=drift.requeued_total,
            reconciler_alive=reconciling,
            last_error=drift.last_error,
            queue_files_rebuilt=queue.rebuilds(),
        )
    queue_ok = queue_ok and reconciling
    ok = store_ok and writable and queue_ok
    if not ok:
        response.status_code = 503
    return Health(
        status="ok" if ok else "degraded",
        store=store_ok,
        store_writable=writable,
        queue=queue_ok,
        queue_backend=queue.backend,
        queue_drift=drift_public,
        workers=seen,
    )


@router.get(
    "/metrics",
    response_class=PlainTextResponse,
    responses={200: {"content": {"text/plain": {}}}, 401: PROBLEM_RESPONSE},
)
def metrics(
    request: Request, store: StoreDep, queue: QueueDep, caller: CallerDep
) -> PlainTextResponse:
    """Prometheus text: jobs by status and simulated cycles; for admins (and with auth off) the
    queue depth, its drift, the simulation speed and the workers too."""
    owner = None if caller.admin else caller.owner
    counts = store.status_counts(owner=owner)
    rate, total = store.throughput(owner=owner)
    lines = [
        "# HELP hipwear_jobs Jobs in the store by status.",
        "# TYPE hipwear_jobs gauge",
    ]
    lines += [f'hipwear_jobs{{status="{s.value}"}} {counts.get(s, 0)}' for s in JobStatus]
    lines += [
        "# HELP hipwear_simulated_cycles_per_second Gait cycles per second of the running jobs.",
        "# TYPE hipwear_simulated_cycles_per_second gauge",
        f"hipwear_simulated_cycles_per_second {rate!r}",
        "# HELP hipwear_simulated_cycles_total Gait cycles simulated.",
        "# TYPE hipwear_simulated_cycles_total counter",
        f"hipwear_simulated_cycles_total {total}",
    ]
    if caller.admin:
        drift = request.app.state.reaper.drift
        lines += [
            "# HELP hipwear_queue_depth Task messages waiting in the queue.",
            "# TYPE hipwear_queue_depth gauge",
            f"hipwear_queue_depth {queue.depth()}",
            "# HELP hipwear_queue_missing Queued jobs without a queue message at the last "
            "reconciliation (enqueued again).",
            "# TYPE hipwear_queue_missing gauge",
            f"hipwear_queue_missing {drift.missing_last}",
            "# HELP hipwear_queue_requeued_total Jobs enqueued again after their message was lost.",
            "# TYPE hipwear_queue_requeued_total counter",
            f"hipwear_queue_requeued_total {drift.requeued_total}",
            "# HELP hipwear_workers Workers seen in the last 30 s.",
            "# TYPE hipwear_workers gauge",
            f"hipwear_workers {len(store.recent_workers(WORKER_SEEN_S))}",
        ]
    return PlainTextResponse("\n".join(lines) + "\n", media_type="text/plain; version=0.0.4")
