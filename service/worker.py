"""The worker-process side: the only module of the service that imports ``kernels`` (and Taichi).

``startup()`` runs in huey's ``on_startup`` hook, once in every forked worker process, and starts
the Taichi runtime there (never in the consumer parent: a process that forks after ``ti.init``
hangs). ``execute_job`` then claims the job record with a lease, resumes from the stored checkpoint
if there is one, renews the lease from a heartbeat thread, stores progress + checkpoint + series
after every geometry update, polls the record's ``cancel_requested`` flag in ``should_stop`` and
writes the result. Exceptions are caught only at the job level and recorded as ``failed``.
"""

from __future__ import annotations

import logging
import os
import socket
import threading
import time

from kernels import init_runtime, run_simulation
from kernels.results import Checkpoint, SimulationResult, UpdateReport
from schemas import JobSpec

from .config import get_settings
from .errors import LeaseLostError
from .store import Claim, Mesh, Store, get_store

logger = logging.getLogger(__name__)

_state: dict[str, object] = {}


def worker_name() -> str:
    return f"{socket.gethostname()}:{os.getpid()}"


def startup() -> None:
    """huey on_startup hook: start Taichi in this worker process and announce the worker."""
    settings = get_settings()
    if settings.worker_nice:
        # Before ti.init: the solver's CPU threads inherit it. The solver uses every core it
        # sees, which on a machine shared with the API otherwise starves the request handlers.
        os.nice(settings.worker_nice)
    try:
        arch = init_runtime(settings.arch, settings.precision)
    except Exception:
        logger.critical(
            "worker %s cannot start Taichi on %s; exiting", worker_name(), settings.arch
        )
        logging.shutdown()
        os._exit(3)  # the consumer restarts it; a worker without a runtime must not take jobs
    _state["arch"] = arch
    store = get_store(settings.store_url)
    store.worker_seen(worker_name(), arch)
    stop = threading.Event()
    _state["stop"] = stop
    thread = threading.Thread(target=_announce, args=(store, arch, stop), daemon=True)
    thread.start()
    logger.info("worker %s ready on %s", worker_name(), arch)


def shutdown() -> None:
    stop = _state.get("stop")
    if isinstance(stop, threading.Event):
        stop.set()


def _announce(store: Store, arch: str, stop: threading.Event) -> None:
    """Refresh this worker's row in the roll /health reads."""
    interval = max(1.0, get_settings().heartbeat_s)
    while not stop.wait(interval):
        try:
            store.worker_seen(worker_name(), arch)
        except Exception:  # a store outage must not kill the worker; the next beat retries
            logger.exception("worker roll update failed")


class _LeaseKeeper:
    """Renews the lease every ``heartbeat_s`` while a job runs, independent of update length."""

    def __init__(self, store: Store, claim: Claim, lease_s: float, every_s: float) -> None:
        self.store, self.claim, self.lease_s, self.every_s = store, claim, lease_s, every_s
        self.lost = threading.Event()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._loop, daemon=True, name="hipwear-lease")

    def __enter__(self) -> _LeaseKeeper:
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        self._thread.join(timeout=5.0)

    def _loop(self) -> None:
        while not self._stop.wait(self.every_s):
            try:
                if not self.store.heartbeat(self.claim, self.lease_s):
                    self.lost.set()
                    return
            except Exception:  # transient store error: the lease still has time left
                logger.exception("heartbeat for job %s failed", self.claim.job_id)


def _mesh_of(result: SimulationResult) -> Mesh:
    return Mesh(
        points_mm=result.points_mm.astype(float),
        triangles=result.triangles.astype("int64"),
        fields={k: v.astype(float) for k, v in result.fields.items()},
    )


def _summary_json(summary: dict) -> dict:
    out = {}
    for key, value in summary.items():
        if hasattr(value, "tolist"):
            value = value.tolist()
        out[key] = value
    return out


def execute_job(job_id: str) -> None:
    """Run one job to the end, to a cancel, or to a recorded failure."""
    settings = get_settings()
    store = get_store(settings.store_url)
    name = worker_name()
    arch = str(_state.get("arch", settings.arch))
    claim = store.claim(job_id, name, settings.lease_s, arch)
    if claim is None:
        logger.info("job %s: not claimable (taken, finished or cancelled); skipping", job_id)
        return
    try:
        spec = JobSpec.model_validate_json(claim.spec_json)
        inputs = spec.to_kernel_inputs()
        data = store.load_checkpoint(job_id)
        resume = Checkpoint.from_bytes(data) if data else None
    except Exception as exc:  # job level: a stored spec or checkpoint that cannot be read
        logger.exception("job %s: cannot prepare the run", job_id)
        _record_failure(store, claim, exc)
        return
    if resume is not None:
        store.set_job_fields(claim, resumed_from_cycle=resume.cycles_done)
        logger.info(
            "job %s: resuming from cycle %d (attempt %d)", job_id, resume.cycles_done, claim.attempt
        )
    start_cycle = resume.cycles_done if resume is not None else 0
    delay = settings.test_update_delay_s

    with _LeaseKeeper(store, claim, settings.lease_s, settings.heartbeat_s) as keeper:

        def on_update(report: UpdateReport) -> None:
            done_here = report.cycles_done - start_cycle
            rate = done_here / report.elapsed_s if report.elapsed_s > 0 else None
            eta = (report.cycles_total - report.cycles_done) / rate if rate else None
            store.record_update(
                claim,
                settings.lease_s,
                progress=_progress(report, rate, eta),
                checkpoint=report.checkpoint.to_bytes(),
                series=report.checkpoint.series,
            )
            if delay:
                time.sleep(delay)

        def should_stop() -> bool:
            return keeper.lost.is_set() or store.is_cancel_requested(job_id)

        t_run = time.perf_counter()
        try:
            result = run_simulation(
                inputs, on_update=on_update, resume=resume, should_stop=should_stop
            )
        except LeaseLostError:
            logger.warning("job %s: lease lost to another worker; abandoning this attempt", job_id)
            return
        except KeyboardInterrupt:
            # huey's shutdown interrupts the worker: hand the job back at once (the reaper
            # enqueues it again) instead of waiting for the lease to go stale.
            logger.warning("job %s: worker stopping; job released to the queue", job_id)
            store.release(claim)
            raise
        except Exception as exc:  # job level: record it, keep the worker alive
            logger.exception("job %s failed", job_id)
            _record_failure(store, claim, exc)
            return

    run_wall_s = time.perf_counter() - t_run
    if keeper.lost.is_set():
        logger.warning("job %s: lease lost to another worker; result discarded", job_id)
        return
    status = "succeeded" if result.completed else "cancelled"
    try:
        store.finish(
            claim,
            status,
            summary=_summary_json(result.summary),
            series=result.series_json(),
            mesh=_mesh_of(result),
            completed=result.completed,
            extra={
                "loop_wall_s": result.loop_wall_s,
                "run_wall_s": run_wall_s,
                "arch": result.arch,
                "cycles_per_s": None,
                **(
                    {"cycles_done": int(result.series["cycles"][-1])}
                    if len(result.series.get("cycles", ())) and result.completed
                    else {}
                ),
            },
        )
    except LeaseLostError:
        logger.warning("job %s: lease lost before the result was stored; discarded", job_id)
        return
    logger.info("job %s %s in %.3f s of loop time", job_id, status, result.loop_wall_s)


def _progress(report: UpdateReport, rate: float | None, eta: float | None) -> dict:
    return {
        "cycles_done": int(report.cycles_done),
        "cycles_total": int(report.cycles_total),
        "updates_done": int(report.updates_done),
        "updates_total": int(report.updates_total),
        "phase": str(report.phase),
        "elapsed_s": float(report.elapsed_s),
        "cycles_per_s": rate,
        "eta_s": eta,
    }


def _record_failure(store: Store, claim: Claim, exc: Exception) -> None:
    cycle = getattr(exc, "cycle", None)
    try:
        store.finish(
            claim,
            "failed",
            error=f"{type(exc).__name__}: {exc}",
            error_cycle=int(cycle) if cycle is not None else None,
        )
    except LeaseLostError:
        logger.warning("job %s: lease lost before the failure was stored", claim.job_id)
