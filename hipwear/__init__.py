"""hipwear: wear and creep of UHMWPE hip cups over millions of gait cycles (Liu, Fisher & Jin
2012), as a Taichi solver, a Python API and a REST job service.

    import hipwear
    result = hipwear.run({"bearing": {"head_diameter_mm": 36, "radial_clearance_mm": 0.1}})
    result.summary["mean_wear_rate_mm3_per_mc"]

    with hipwear.Client("http://127.0.0.1:8000") as client:
        job = client.wait(client.submit({}).id)

Subpackages: ``hipwear.schemas`` (the job spec, pydantic; no Taichi), ``hipwear.kernels`` (the
solver, Taichi), ``hipwear.reports`` (a result's files and figures; no Taichi),
``hipwear.service`` (the FastAPI app, the queue, the workers and the CLI). Importing
``hipwear`` never imports Taichi: ``run`` starts it on its first call, and the solver's result
types below load on first use.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from .api import Limits, Result, SpecError, WornMesh, run
from .calibration import Calibration, calibrate
from .schemas import FIELD_UNITS, SERIES_UNITS, JobSpec, JobStatus

if TYPE_CHECKING:
    from .client import Client, Job, ProblemError
    from .kernels import Checkpoint, SimulationError, SimulationResult, UpdateReport

__version__ = "0.2.0"

#: Names served from ``hipwear.kernels`` on first use: the API process (``import hipwear``, the
#: service's app) loads nothing of the solver.
_SOLVER_NAMES = ("Checkpoint", "SimulationError", "SimulationResult", "UpdateReport")
#: The service client's names, served from ``hipwear.client`` on first use: a worker or a
#: ``hipwear run`` does not load httpx (~0.14 CPU-s of each process's start).
_CLIENT_NAMES = ("Client", "Job", "ProblemError")


def __getattr__(name: str) -> Any:
    if name in _SOLVER_NAMES:
        from . import kernels

        return getattr(kernels, name)
    if name in _CLIENT_NAMES:
        from . import client

        return getattr(client, name)
    raise AttributeError(f"module 'hipwear' has no attribute {name!r}")


__all__ = [
    "FIELD_UNITS",
    "SERIES_UNITS",
    "Calibration",
    "Checkpoint",
    "Client",
    "Job",
    "JobSpec",
    "JobStatus",
    "Limits",
    "ProblemError",
    "Result",
    "SimulationError",
    "SimulationResult",
    "SpecError",
    "UpdateReport",
    "WornMesh",
    "__version__",
    "calibrate",
    "run",
]
