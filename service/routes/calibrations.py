"""``/calibrations``: fit spec fields to simulator data in a worker (docs/calibration.md).

A calibration is a job (its row carries status, lease, cancel and progress; the worker runs
``hipwear.calibrate`` for it) with its request and result in ``calibrations``."""

from __future__ import annotations

import json
from typing import Annotated, Literal

from fastapi import APIRouter, Header, Query, Response

from hipwear.reports.plot_kinds import figure_headers
from hipwear.schemas import JobStatus
from hipwear.schemas.api import JobPage
from hipwear.schemas.calibration import (
    CalibrationCreate,
    CalibrationDataError,
    CalibrationPublic,
    station_spec,
)
from hipwear.schemas.job import JobSpec

from .. import admission
from ..calibrations import prepare_request, problem_loc
from ..deps import OwnerDep, QueueDep, SettingsDep, StoreDep
from ..errors import PROBLEM_RESPONSE as PROBLEM
from ..errors import SUBMIT_ERRORS, JobConflictError, JobNotFoundError, SpecRejectedError
from ..store import Store
from .jobs import job_public

router = APIRouter(prefix="/calibrations", tags=["calibrations"])
MEDIA = {"png": "image/png", "svg": "image/svg+xml"}


def _public(store: Store, job_id: str, owner: str | None) -> CalibrationPublic:
    job = store.get_job(job_id, owner)
    if store.calibration_request(job_id) is None:
        raise JobNotFoundError(job_id, "calibration")
    stored = store.calibration_result(job_id)
    links = {"self": f"/calibrations/{job_id}"}
    if stored is not None:
        links.update(
            plot=f"/calibrations/{job_id}/plot",
            material_set=f"/calibrations/{job_id}/material_set",
        )
    return CalibrationPublic(
        id=job_id,
        name=job.name,
        status=job.status.value,
        phase=job.phase,
        batches=job.updates_done or 0,
        elapsed_s=job.elapsed_s,
        error=job.error,
        created_at=job.created_at,
        finished_at=job.finished_at,
        cancel_requested=bool(job.cancel_requested),
        result=json.loads(stored["doc"]) if stored is not None else None,
        links=links,
    )


@router.post(
    "",
    status_code=202,
    response_model=CalibrationPublic,
    responses=SUBMIT_ERRORS,
    summary="Submit a calibration",
)
def create_calibration(
    body: CalibrationCreate,
    response: Response,
    settings: SettingsDep,
    store: StoreDep,
    queue: QueueDep,
    owner: OwnerDep,
    idempotency_key: Annotated[
        str | None, Header(description="Makes a retry safe (see POST /jobs).")
    ] = None,
) -> CalibrationPublic:
    """Read and check the data and the fit (422 naming the row and column, before anything is
    queued), check every station's design against the service limits, then queue it."""

    def create(idempotency) -> tuple[str, bool]:
        try:
            prepared = prepare_request(body)
        except CalibrationDataError as err:
            raise SpecRejectedError(
                [
                    {
                        "loc": problem_loc(str(p["loc"])),
                        "msg": p["msg"],
                        "value": p.get("value"),
                    }
                    for p in err.problems
                ]  # fmt: skip
            ) from None
        cycles = prepared.data.max_cycles
        errors = []
        starts = {fp.path: float(fp.start or 0.0) for fp in prepared.params}
        for design in prepared.data.designs():
            tree = station_spec(prepared.spec, design, starts)
            tree["schedule"]["cycles"] = cycles
            errors += admission.spec_errors(
                JobSpec.model_validate(tree), settings, prefix=f"body.data (design {design})"
            )
        if errors:
            raise SpecRejectedError(errors)
        admission.check_quota(store, owner, 1, settings)
        tree = prepared.spec.model_dump(mode="json")
        tree["schedule"]["cycles"] = cycles
        job_id, replayed = store.create_calibration(
            owner=owner,
            name=body.name,
            request_json=body.model_dump_json(),
            spec_json=JobSpec.model_validate(tree).model_dump_json(),
            cycles_total=cycles,
            idempotency=idempotency,
        )
        if not replayed:
            queue.submit([job_id], store)
        return job_id, replayed

    job_id, replayed = admission.submit_once(
        store, owner, idempotency_key, "calib", body.model_dump_json(), create
    )
    admission.mark_created(response, f"/calibrations/{job_id}", replayed)
    return _public(store, job_id, owner)


@router.get(
    "",
    response_model=JobPage,
    responses={401: PROBLEM, 422: PROBLEM},
    summary="List calibrations",
)
def list_calibrations(
    settings: SettingsDep,
    store: StoreDep,
    owner: OwnerDep,
    status: Annotated[JobStatus | None, Query(description="Only those with this status.")] = None,
    limit: Annotated[int, Query(ge=1, le=1000, description="Page size [-].")] = 50,
    offset: Annotated[int, Query(ge=0, le=10**9, description="Calibrations to skip [-].")] = 0,
) -> JobPage:
    """The calibrations' jobs (status, progress: model batches done, name), oldest first, as
    ``GET /jobs`` lists jobs; ``GET /calibrations/{id}`` has the result."""
    limit = min(limit, settings.page_size_max)
    records, total = store.list_jobs(
        owner=owner, status=status, limit=limit, offset=offset, calibrations_only=True
    )
    return JobPage(items=[job_public(j) for j in records], total=total, limit=limit, offset=offset)


@router.get(
    "/{calibration_id}",
    response_model=CalibrationPublic,
    responses={401: PROBLEM, 404: PROBLEM},
    summary="A calibration's status, progress and result",
)
def get_calibration(calibration_id: str, store: StoreDep, owner: OwnerDep) -> CalibrationPublic:
    return _public(store, calibration_id, owner)


@router.delete(
    "/{calibration_id}",
    status_code=202,
    response_model=CalibrationPublic,
    responses={401: PROBLEM, 404: PROBLEM, 409: PROBLEM},
    summary="Cancel a calibration",
)
def cancel_calibration(calibration_id: str, store: StoreDep, owner: OwnerDep) -> CalibrationPublic:
    """A queued calibration is cancelled at once; a running one stops at its next model
    batch (or inside it). A finished one answers 409."""
    _public(store, calibration_id, owner)  # 404 for what is not a calibration
    store.request_cancel(calibration_id, owner)
    return _public(store, calibration_id, owner)


def _stored(store: Store, calibration_id: str, owner: str | None) -> dict:
    public = _public(store, calibration_id, owner)
    stored = store.calibration_result(calibration_id)
    if stored is None:
        raise JobConflictError(
            calibration_id, f"Calibration {calibration_id} has no result yet ({public.status})."
        )
    return stored


@router.get(
    "/{calibration_id}/material_set",
    responses={401: PROBLEM, 404: PROBLEM, 409: PROBLEM},
    summary="The calibrated material set (the material-library format)",
)
def get_material_set(calibration_id: str, store: StoreDep, owner: OwnerDep) -> Response:
    stored = _stored(store, calibration_id, owner)
    return Response(stored["material_set"], media_type="application/json")


@router.get(
    "/{calibration_id}/plot",
    response_class=Response,
    responses={
        401: PROBLEM,
        404: PROBLEM,
        409: PROBLEM,
        422: PROBLEM,
        200: {"content": {m: {} for m in MEDIA.values()}},
    },  # fmt: skip
    summary="Data and fitted curves with their band, or the residuals (PNG or SVG)",
)
def get_calibration_plot(
    calibration_id: str,
    store: StoreDep,
    owner: OwnerDep,
    kind: Annotated[Literal["fit", "residuals"], Query(description="fit or residuals")] = "fit",
    format: Annotated[Literal["png", "svg"], Query(description="png or svg")] = "png",
) -> Response:
    stored = _stored(store, calibration_id, owner)
    from hipwear.reports import calibration as figures  # matplotlib on the first figure
    from hipwear.reports.plots import figure_bytes

    doc = json.loads(stored["doc"])
    if kind == "fit":
        curves = {int(k): v for k, v in json.loads(stored["curves"]).items()}
        fig = figures.fit_figure(doc, curves)
    else:
        fig = figures.residual_figure(doc)
    return Response(
        figure_bytes(fig, format),
        media_type=MEDIA[format],
        headers=figure_headers(f"{calibration_id}-{kind}.{format}"),
    )
