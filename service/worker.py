"""The worker-process side: the only module of the service that imports ``kernels`` (and Taichi).

``startup()`` runs in huey's ``on_startup`` hook, once in every forked worker process, and starts
the Taichi runtime there (never in the consumer parent: a process that forks after ``ti.init``
hangs); it also ties the process to its parent, so a worker never outlives its consumer.
``execute_job`` then claims the job record with a lease, resumes from the stored checkpoint if
there is one, renews the lease and watches for a cancel from a thread, stores progress,
checkpoint and one series row after every geometry update, and writes the result.

A point of a sweep takes further queued, never-started points of the same sweep with it that
batch with it (``kernels.batch``: same array shapes and schedule), up to ``sweep_batch_size``
and the memory limit, each claimed with the same atomic update as a single job (so no point
runs twice at once), and runs them in the same kernel launches. Each keeps its own lease and
heartbeat, cancel flag, progress, checkpoints and result; a cancelled point leaves the batch,
the others go on; the queue messages of the points taken along find them claimed and do
nothing. A point whose run is interrupted resumes alone from its checkpoint, as any job.

Faults, and what each does to the job:

- a solver error or an unreadable spec: the job is ``failed`` with a plain message (never SQL,
  parameters or the lease token);
- a store error (locked, read only, unreachable): retried with backoff on a fresh connection
  pool for up to ``store_retry_s``; the run waits meanwhile. If the store is still down, the
  attempt is abandoned, not failed: the lease runs out and the job resumes from its last
  checkpoint on the next claim;
- SIGTERM/SIGINT, or the parent consumer dying: the job is handed back (``queued``) at once and
  the next worker resumes it from its checkpoint;
- a lease taken over by another worker: this attempt stops writing and walks away.
"""

from __future__ import annotations

import functools
import logging
import os
import socket
import threading
import time
from contextlib import ExitStack
from dataclasses import dataclass
from typing import Any

import numpy as np
from sqlalchemy.exc import SQLAlchemyError

from hipwear.kernels import init_runtime
from hipwear.kernels.batch import group_key, run_designs
from hipwear.kernels.cost import max_batch_size
from hipwear.kernels.errors import SimulationError, StopRequested
from hipwear.kernels.loop import SetupReport
from hipwear.kernels.results import Checkpoint, SimulationResult, UpdateReport
from hipwear.schemas import JobSpec, JobStatus
from hipwear.schemas.kernel_inputs import KernelInputs
from hipwear.schemas.units import reported_summary

from .config import Settings, get_settings
from .errors import LeaseLostError, StoreUnavailableError
from .lifecycle import on_orphan, terminate_self
from .store import Claim, Mesh, Store, get_store

logger = logging.getLogger(__name__)

_state: dict[str, object] = {}
#: Set when this worker's consumer process is gone: take no further job.
_orphaned = threading.Event()
#: Set while ``execute_job`` runs a job in this process.
_busy = threading.Event()

#: Longest error message stored on a job [characters].
MAX_ERROR_CHARS = 1000


def worker_name() -> str:
    return f"{socket.gethostname()}:{os.getpid()}"


def store_of(settings: Settings) -> Store:
    return get_store(settings.store_url, busy_timeout_s=settings.sqlite_busy_timeout_s)


def startup() -> None:
    """huey on_startup hook: start Taichi, announce the worker, and say what to do if the
    consumer dies (the consumer made every forked child exit with it)."""
    _state["parent"] = os.getppid()
    on_orphan(_hand_back)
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
    store = store_of(settings)
    try:
        store.worker_seen(worker_name(), arch)
    except SQLAlchemyError as exc:  # the roll is for /health only; the next beat retries
        logger.warning("worker roll not written at start-up: %s", type(exc).__name__)
    stop = threading.Event()
    _state["stop"] = stop
    thread = threading.Thread(target=_announce, args=(store, arch, stop), daemon=True)
    thread.start()
    logger.info("worker %s ready on %s", worker_name(), arch)


def shutdown() -> None:
    stop = _state.get("stop")
    if isinstance(stop, threading.Event):
        stop.set()


def _hand_back() -> None:
    """The consumer is gone: take no new job, and hand back the running one (SIGTERM raises
    KeyboardInterrupt in it, as huey's own stop does); the process then exits."""
    _orphaned.set()
    if _busy.is_set():
        terminate_self()
        deadline = time.monotonic() + 30.0
        while _busy.is_set() and time.monotonic() < deadline:
            time.sleep(0.05)


def _pace(settings: Settings) -> None:
    """Testing only: the pause after every update (``test_update_delay_s``), while
    ``test_update_delay_file`` exists where one is named."""
    delay, gate = settings.test_update_delay_s, settings.test_update_delay_file
    if delay and (gate is None or gate.exists()):
        time.sleep(delay)


def _announce(store: Store, arch: str, stop: threading.Event) -> None:
    """Refresh this worker's row in the roll /health reads."""
    interval = max(1.0, get_settings().heartbeat_s)
    while not stop.wait(interval):
        try:
            store.worker_seen(worker_name(), arch)
        except Exception:  # a store outage must not kill the worker; the next beat retries
            logger.warning("worker roll update failed; retrying in %.0f s", interval)


class _JobWatch:
    """While a job runs: renews the lease every ``heartbeat_s`` and reads the job's cancel
    flag every ``cancel_poll_s``, so ``should_stop`` costs the solver nothing and a cancel
    reaches it within about ``cancel_poll_s`` plus one stage of an update."""

    def __init__(self, store: Store, claim: Claim, settings: Settings) -> None:
        self.store, self.claim = store, claim
        self.lease_s = settings.lease_s
        self.heartbeat_s = settings.heartbeat_s
        self.cancel_poll_s = min(settings.cancel_poll_s, settings.heartbeat_s)
        self.lost = threading.Event()
        self.cancelled = threading.Event()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._loop, daemon=True, name="hipwear-lease")

    def __enter__(self) -> _JobWatch:
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        self._thread.join(timeout=5.0)

    def should_stop(self) -> bool:
        return self.lost.is_set() or self.cancelled.is_set()

    def _loop(self) -> None:
        next_beat = time.monotonic() + self.heartbeat_s
        while not self._stop.wait(self.cancel_poll_s):
            try:
                if self.store.is_cancel_requested(self.claim.job_id):
                    self.cancelled.set()
                if time.monotonic() >= next_beat:
                    next_beat = time.monotonic() + self.heartbeat_s
                    if not self.store.heartbeat(self.claim, self.lease_s):
                        self.lost.set()
                        return
            except Exception as exc:  # a store fault: the lease still has time left
                logger.warning(
                    "job %s: lease/cancel check failed (%s); retrying",
                    self.claim.job_id,
                    type(exc).__name__,
                )
                self.store.reconnect()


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


def _consumer_gone() -> bool:
    """True once this worker's consumer has died (checked directly: huey swallows the
    KeyboardInterrupt that hands a job back and would go on to the next message)."""
    if not _orphaned.is_set() and os.getppid() != _state.get("parent", os.getppid()):
        _orphaned.set()
    return _orphaned.is_set()


def execute_job(job_id: str) -> None:
    """Run one job to the end, to a cancel, or to a recorded failure."""
    if _consumer_gone():
        logger.warning("job %s: this worker's consumer is gone; not taking it", job_id)
        store = store_of(get_settings())
        try:  # the message is spent: let the reaper send it again at once
            store.mark_not_enqueued(job_id)
        except Exception as exc:  # reconciliation finds it later anyway
            logger.warning("job %s: not marked for re-enqueue (%s)", job_id, type(exc).__name__)
        return
    _busy.set()
    try:
        _execute(job_id)
    finally:
        _busy.clear()


@dataclass
class _Point:
    """One claimed job of the run: its claim, inputs, checkpoint, watch and fate."""

    claim: Claim
    spec: JobSpec
    inputs: KernelInputs
    resume: Checkpoint | None
    watch: _JobWatch | None = None
    #: why this attempt walked away from the job (lease lost, store down); nothing is written
    abandoned: str | None = None


def _execute(job_id: str) -> None:
    settings = get_settings()
    store = store_of(settings)
    retry_s = settings.store_retry_s
    name = worker_name()
    arch = str(_state.get("arch", settings.arch))
    try:
        claim = store.retrying(
            lambda: store.claim(job_id, name, settings.lease_s, arch),
            what="claim",
            deadline_s=retry_s,
        )
    except StoreUnavailableError:
        # the message is spent; the reaper's reconciliation enqueues the job again
        logger.error("job %s: store unavailable; not claimed (it will be re-enqueued)", job_id)
        return
    if claim is None:
        logger.info("job %s: not claimable (taken, finished or cancelled); skipping", job_id)
        return
    try:
        request = store.retrying(
            lambda: store.calibration_request(job_id), what="calibration read", deadline_s=retry_s
        )
    except StoreUnavailableError:
        logger.error("job %s: store unavailable; attempt abandoned to its lease", job_id)
        return
    if request is not None:
        _run_calibration(store, settings, claim, request)
        return
    first = _prepare(store, claim, retry_s)
    if first is None:
        return
    points = [first, *_claim_companions(store, settings, first, name, arch)]
    _run_points(store, settings, points)


def _run_calibration(store: Store, settings: Settings, claim: Claim, request_json: str) -> None:
    """A calibration job (POST /calibrations): ``hipwear.calibrate`` under the job's lease,
    its progress (phase, model batches) on the job row, cancel through ``should_stop``. After
    every model batch it stores a checkpoint (every model run so far) with its progress; an
    interrupted calibration resumes from it on its next claim, running only what the killed
    attempt had not (``hipwear.calibration.checkpoint_bytes``)."""
    import json

    from hipwear.calibration import CalibrationCancelled, calibrate, checkpoint_cache
    from hipwear.schemas.calibration import CalibrationCreate

    from .calibrations import prepare_request

    job_id, retry_s = claim.job_id, settings.store_retry_s
    try:
        prepared = prepare_request(CalibrationCreate.model_validate_json(request_json))
        stored = store.retrying(
            lambda: store.load_checkpoint(job_id), what="checkpoint read", deadline_s=retry_s
        )
    except StoreUnavailableError:
        logger.error("calibration %s: store unavailable; attempt abandoned to its lease", job_id)
        return
    except Exception as exc:  # job level: a stored request that no longer reads
        _record_failure(store, claim, exc, retry_s)
        return
    resume = None
    if stored is not None:
        try:
            runs = len(checkpoint_cache(stored[0], [f.path for f in prepared.params]))
            resume = stored[0]
            logger.info("calibration %s: resuming with the %d model runs of its checkpoint "
                        "(attempt %d)", job_id, runs, claim.attempt)  # fmt: skip
        except ValueError as exc:  # unreadable: start afresh (nothing of the result is lost)
            logger.warning("calibration %s: checkpoint not used (%s)", job_id, exc)
    t0 = time.perf_counter()
    progress_now: dict[str, Any] = {}
    with _JobWatch(store, claim, settings) as watch:

        def progress(info: dict) -> None:
            progress_now.update(phase=str(info["phase"]), updates_done=int(info["batches"]),
                                elapsed_s=time.perf_counter() - t0)  # fmt: skip
            _write_or_abandon(store, claim, retry_s, "progress", **progress_now)
            _pace(settings)  # tests: a batch to kill the worker in

        def save(data: bytes) -> None:
            try:
                store.retrying(
                    lambda: store.save_calibration_checkpoint(claim, settings.lease_s, data,
                                                              dict(progress_now)),
                    what="calibration checkpoint",
                    deadline_s=retry_s,
                )  # fmt: skip
            except (StoreUnavailableError, LeaseLostError) as exc:  # the run goes on; a
                # resume then redoes the batches since the last stored checkpoint
                logger.warning("calibration %s: checkpoint not stored (%s)", job_id, exc)

        try:
            cal = calibrate(prepared, on_progress=progress, should_stop=watch.should_stop,
                            checkpoint=resume, on_checkpoint=save)  # fmt: skip
        except CalibrationCancelled:
            cal = None
        except Exception as exc:  # job level: the model failed, or a bug; recorded
            if not watch.lost.is_set():
                logger.error("calibration %s failed: %s", job_id, exc)
                _record_failure(store, claim, exc, retry_s)
            return
    if watch.lost.is_set():
        logger.warning("calibration %s: lease lost; abandoning this attempt", job_id)
        return
    if cal is None:
        _finish_or_abandon(store, claim, retry_s, JobStatus.cancelled)
        return
    curves = {str(d): [np.asarray(a).tolist() for a in c] for d, c in cal.curves.items()}
    try:
        store.retrying(
            lambda: store.save_calibration_result(
                job_id, json.dumps(cal.doc), json.dumps(cal.material_set), json.dumps(curves)
            ),
            what="calibration result",
            deadline_s=retry_s,
        )
    except StoreUnavailableError:
        logger.error("calibration %s: result not stored (store unavailable); it reruns", job_id)
        return
    wall = time.perf_counter() - t0
    _finish_or_abandon(store, claim, retry_s, JobStatus.succeeded,
                       extra={"run_wall_s": wall, "elapsed_s": wall})  # fmt: skip
    logger.info("calibration %s succeeded in %.1f s", job_id, wall)


def _prepare(store: Store, claim: Claim, retry_s: float) -> _Point | None:
    """The claimed job's inputs and checkpoint; None when the attempt ends here (recorded)."""
    job_id = claim.job_id
    try:
        stored = store.retrying(
            lambda: store.load_checkpoint(job_id), what="checkpoint read", deadline_s=retry_s
        )
    except StoreUnavailableError:
        logger.error("job %s: store unavailable; attempt abandoned to its lease", job_id)
        return None
    try:
        spec = JobSpec.from_stored_json(claim.spec_json)
        inputs = spec.to_kernel_inputs()
        resume = None
        if stored is not None:
            data, series = stored
            resume = Checkpoint.from_bytes(data)
            if series:  # a checkpoint of this version holds no series; an older one does
                resume.series = series
    except Exception as exc:  # job level: a stored spec or checkpoint that cannot be read
        logger.exception("job %s: cannot prepare the run", job_id)
        _record_failure(store, claim, exc, retry_s)
        return None
    if resume is not None:
        _write_or_abandon(
            store, claim, retry_s, "resume mark", resumed_from_cycle=resume.cycles_done
        )
        logger.info(
            "job %s: resuming from cycle %d (attempt %d)", job_id, resume.cycles_done, claim.attempt
        )
    return _Point(claim, spec, inputs, resume)


def _claim_companions(
    store: Store, settings: Settings, first: _Point, name: str, arch: str
) -> list[_Point]:
    """Further queued points of the job's sweep that batch with it (``kernels.batch``: the
    same array shapes and schedule), each claimed atomically with its own lease; at most
    ``sweep_batch_size`` in all, and no more than ``max_job_memory_mb`` holds."""
    if first.resume is not None or settings.sweep_batch_size <= 1:
        return []  # a resumed point resumes alone, as any job
    limit = min(
        settings.sweep_batch_size,
        max_batch_size(first.spec, int(settings.max_job_memory_mb * 1e6)),
    )
    key = group_key(first.inputs)
    try:
        candidates = store.sweep_companions(first.claim.job_id, 4 * (limit - 1))
    except SQLAlchemyError as exc:  # the job runs alone; its companions run on their own
        logger.warning("job %s: sweep companions not read (%s)", first.claim.job_id, exc)
        return []
    out: list[_Point] = []
    for job_id, spec_json in candidates:
        if len(out) + 1 >= limit:
            break
        try:
            spec = JobSpec.from_stored_json(spec_json)
            inputs = spec.to_kernel_inputs()
        except Exception:  # left to its own message, which records the failure
            continue
        if group_key(inputs) != key:
            continue
        try:
            claim = store.claim(job_id, name, settings.lease_s, arch)
        except SQLAlchemyError:
            break
        if claim is None:  # another worker took it meanwhile
            continue
        out.append(_Point(claim, spec, inputs, None))
    if out:
        logger.info(
            "job %s: running with %d more points of its sweep in one batch: %s",
            first.claim.job_id,
            len(out),
            ", ".join(p.claim.job_id for p in out),
        )
    return out


def _run_points(store: Store, settings: Settings, points: list[_Point]) -> None:
    """Run the claimed points as one batch (one point: a batch of one), each with its own
    lease, cancel flag, progress, checkpoints and result."""
    retry_s = settings.store_retry_s

    def on_update_of(point: _Point):
        start_updates = point.resume.updates_done if point.resume is not None else 0
        start_cycles = point.resume.cycles_done if point.resume is not None else 0
        claim = point.claim
        watch = point.watch
        assert watch is not None

        def on_update(report: UpdateReport) -> None:
            if point.abandoned:
                return
            progress = _progress(report, start_updates, start_cycles)
            checkpoint = report.state_checkpoint().to_bytes()
            try:
                store.retrying(
                    lambda: store.record_update(
                        claim,
                        settings.lease_s,
                        progress=progress,
                        checkpoint=checkpoint,
                        index=report.updates_done - 1,
                        row=report.latest,
                    ),
                    what="progress write",
                    deadline_s=retry_s,
                    should_give_up=watch.lost.is_set,
                )
            except (LeaseLostError, StoreUnavailableError) as exc:
                # this point walks away (it leaves the batch at its next stop poll); the
                # others go on
                point.abandoned = type(exc).__name__
                watch.lost.set()
            _pace(settings)

        return on_update

    def on_setup_of(point: _Point):
        last: dict[str, float | str] = {"at": -1.0, "phase": ""}

        def on_setup(report: SetupReport) -> None:
            # the FE set-up (minutes on fine meshes) shows as the job's phase with its ETA;
            # at most one write a second, and always at a phase change
            now = time.perf_counter()
            if point.abandoned or (report.phase == last["phase"] and now - float(last["at"]) < 1.0):
                return
            last.update(at=now, phase=report.phase)
            _write_or_abandon(
                store, point.claim, retry_s, "set-up progress", **_setup_progress(report)
            )

        return on_setup

    with ExitStack() as stack:
        for point in points:
            point.watch = stack.enter_context(_JobWatch(store, point.claim, settings))
        t_run = time.perf_counter()
        try:
            runs = run_designs(
                [p.inputs for p in points],
                batch_size=len(points),
                on_update=[on_update_of(p) for p in points],
                resume=[p.resume for p in points],
                should_stop=[p.watch.should_stop for p in points if p.watch is not None],
                on_setup=[on_setup_of(p) for p in points],
            )
        except KeyboardInterrupt:
            # huey's stop (SIGTERM/SIGINT) or the consumer's death interrupts the worker: hand
            # the jobs back at once instead of waiting for the leases to go stale.
            for point in points:
                logger.warning(
                    "job %s: worker stopping; job released to the queue", point.claim.job_id
                )
                try:
                    store.retrying(
                        functools.partial(store.release, point.claim),
                        what="release",
                        deadline_s=5.0,
                    )
                except StoreUnavailableError:
                    logger.error(
                        "job %s: could not release it; its lease will run out", point.claim.job_id
                    )
            raise
        except Exception as exc:  # job level: record it, keep the worker alive
            for point in points:
                logger.exception("job %s failed", point.claim.job_id)
                _record_failure(store, point.claim, exc, retry_s)
            return
    run_wall_s = time.perf_counter() - t_run
    for point, run in zip(points, runs, strict=True):
        _finish_point(store, retry_s, point, run.outcome, run_wall_s)


def _finish_point(
    store: Store,
    retry_s: float,
    point: _Point,
    outcome: SimulationResult | BaseException,
    run_wall_s: float,
) -> None:
    claim, job_id = point.claim, point.claim.job_id
    assert point.watch is not None
    if point.abandoned == "StoreUnavailableError":
        logger.error(
            "job %s: store unavailable for %.0f s; attempt abandoned, it resumes from its "
            "checkpoint when the lease runs out",
            job_id,
            retry_s,
        )
        return
    if point.abandoned or point.watch.lost.is_set():
        logger.warning("job %s: lease lost to another worker; abandoning this attempt", job_id)
        return
    if isinstance(outcome, StopRequested):
        # cancelled before the first update completed: nothing to keep
        _finish_or_abandon(store, claim, retry_s, JobStatus.cancelled)
        logger.info("job %s cancelled before its first update", job_id)
        return
    if isinstance(outcome, BaseException):
        logger.error("job %s failed: %s", job_id, outcome)
        _record_failure(store, claim, outcome, retry_s)  # type: ignore[arg-type]
        return
    result = outcome
    status = JobStatus.succeeded if result.completed else JobStatus.cancelled
    extra = {
        "loop_wall_s": result.loop_wall_s,
        "run_wall_s": run_wall_s,
        "arch": result.arch,
        "cycles_per_s": None,
        "eta_s": None,
    }
    if len(result.series.get("cycles", ())) and result.completed:
        extra["cycles_done"] = int(result.series["cycles"][-1])
    _finish_or_abandon(
        store,
        claim,
        retry_s,
        status,
        summary=_summary_json(
            reported_summary(
                result.summary,
                series=result.series,
                points_mm=result.points_mm.tolist(),
                total_penetration_mm=result.fields["total_penetration_mm"].tolist(),
                **point.spec.report_settings(),
            )
        ),
        series=result.series_json(),
        mesh=_mesh_of(result),
        completed=result.completed,
        extra=extra,
    )
    logger.info("job %s %s in %.3f s of loop time", job_id, status, result.loop_wall_s)


def _progress(report: UpdateReport, start_updates: int, start_cycles: int) -> dict:
    """Progress of the job; the ETA scales the time per update of this attempt.

    Updates cost about the same whatever cycles they cover (the early creep phase takes many
    short ones), so an ETA from cycles per second reads hours on a one-second run."""
    done_here = report.updates_done - start_updates
    elapsed = report.elapsed_s
    per_update = elapsed / done_here if done_here > 0 and elapsed > 0 else None
    left = report.updates_total - report.updates_done
    return {
        "cycles_done": int(report.cycles_done),
        "cycles_total": int(report.cycles_total),
        "updates_done": int(report.updates_done),
        "updates_total": int(report.updates_total),
        "phase": str(report.phase),
        "elapsed_s": float(elapsed),
        "cycles_per_s": (report.cycles_done - start_cycles) / elapsed if elapsed > 0 else None,
        "eta_s": per_update * left if per_update is not None else None,
    }


def _setup_progress(report: SetupReport) -> dict:
    """Job columns during the contact model's set-up: its phase and the phase's remaining
    time (None while unknown: assembly, factorisation; from the solved-column rate in the
    compliance). ``elapsed_s`` stays the loop's time, which has not started."""
    return {
        "phase": str(report.phase),
        "eta_s": None if report.eta_s is None else float(report.eta_s),
    }


def _write_or_abandon(store: Store, claim: Claim, retry_s: float, what: str, **values) -> None:
    try:
        store.retrying(lambda: store.set_job_fields(claim, **values), what=what, deadline_s=retry_s)
    except StoreUnavailableError:
        logger.error("job %s: %s not stored (store unavailable)", claim.job_id, what)


def _finish_or_abandon(store: Store, claim: Claim, retry_s: float, status: JobStatus, **kw) -> None:
    try:
        store.retrying(
            lambda: store.finish(claim, status, **kw), what="final write", deadline_s=retry_s
        )
    except LeaseLostError:
        logger.warning("job %s: lease lost before the %s state was stored", claim.job_id, status)
    except StoreUnavailableError:
        logger.error(
            "job %s: store unavailable; %s state not stored, the job resumes from its "
            "checkpoint when the lease runs out",
            claim.job_id,
            status,
        )


def public_error(exc: BaseException, claim: Claim | None = None) -> str:
    """The message a job's ``error`` shows: the solver's own sentence, or the exception's type
    and message; never a store error's SQL or parameters, never the lease token."""
    if isinstance(exc, SimulationError):
        text = str(exc)
    elif isinstance(exc, SQLAlchemyError):
        text = f"{type(exc).__name__}: the job store refused an operation"
    else:
        text = f"{type(exc).__name__}: {exc}"
    if claim is not None:
        text = text.replace(claim.token, "<lease>")
    return text if len(text) <= MAX_ERROR_CHARS else text[: MAX_ERROR_CHARS - 3] + "..."


def _record_failure(store: Store, claim: Claim, exc: Exception, retry_s: float) -> None:
    cycle = getattr(exc, "cycle", None)
    _finish_or_abandon(
        store,
        claim,
        retry_s,
        JobStatus.failed,
        error=public_error(exc, claim),
        error_cycle=int(cycle) if cycle is not None else None,
    )
