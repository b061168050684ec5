"""``/health`` (always open) and ``/metrics`` (Prometheus text exposition)."""

from __future__ import annotations

import logging
from datetime import UTC, datetime

from fastapi import APIRouter, Response
from fastapi.responses import PlainTextResponse

from schemas import JobStatus
from schemas.api import Health, WorkerPublic

from ..deps import OwnerDep, QueueDep, StoreDep
from .jobs import PROBLEM

logger = logging.getLogger(__name__)

router = APIRouter(tags=["health"])

WORKER_SEEN_S = 30.0


@router.get("/health", response_model=Health, responses={503: {"model": Health}})
def health(store: StoreDep, queue: QueueDep, response: Response) -> Health:
    """Liveness: store and queue reachable, the workers seen in the last 30 s and their arch."""
    try:
        store_ok = store.ping()
    except Exception:  # report, never raise: this is the probe
        logger.exception("health: store unreachable")
        store_ok = False
    try:
        queue_ok = queue.ping()
    except Exception:
        logger.exception("health: queue unreachable")
        queue_ok = False
    seen = []
    if store_ok:
        seen = [
            WorkerPublic(
                name=w["name"],
                arch=w["arch"],
                last_seen=datetime.fromtimestamp(w["last_seen"], UTC),
            )
            for w in store.recent_workers(WORKER_SEEN_S)
        ]
    ok = store_ok and queue_ok
    if not ok:
        response.status_code = 503
    return Health(
        status="ok" if ok else "degraded",
        store=store_ok,
        queue=queue_ok,
        queue_backend=queue.backend,
        workers=seen,
    )


@router.get(
    "/metrics",
    response_class=PlainTextResponse,
    responses={200: {"content": {"text/plain": {}}}, 401: PROBLEM},
)
def metrics(store: StoreDep, queue: QueueDep, owner: OwnerDep) -> PlainTextResponse:
    """Prometheus text: jobs by status, queue depth, simulated cycles per second, workers."""
    del owner  # only checks the token when auth is on
    counts = store.status_counts()
    rate, total = store.throughput()
    depth = queue.depth()
    n_workers = len(store.recent_workers(WORKER_SEEN_S))
    lines = [
        "# HELP hipwear_jobs Jobs in the store by status.",
        "# TYPE hipwear_jobs gauge",
    ]
    lines += [f'hipwear_jobs{{status="{s.value}"}} {counts.get(s.value, 0)}' for s in JobStatus]
    lines += [
        "# HELP hipwear_queue_depth Task messages waiting in the queue.",
        "# TYPE hipwear_queue_depth gauge",
        f"hipwear_queue_depth {depth}",
        "# HELP hipwear_simulated_cycles_per_second Gait cycles per second of all running jobs.",
        "# TYPE hipwear_simulated_cycles_per_second gauge",
        f"hipwear_simulated_cycles_per_second {rate!r}",
        "# HELP hipwear_simulated_cycles_total Gait cycles simulated, all jobs.",
        "# TYPE hipwear_simulated_cycles_total counter",
        f"hipwear_simulated_cycles_total {total}",
        "# HELP hipwear_workers Workers seen in the last 30 s.",
        "# TYPE hipwear_workers gauge",
        f"hipwear_workers {n_workers}",
    ]
    return PlainTextResponse("\n".join(lines) + "\n", media_type="text/plain; version=0.0.4")
