"""Taichi kernels of the wear and creep model. Nothing runs at import time: call
``init_runtime`` once per process (after any fork), then ``run_simulation`` (one design),
``run_batch`` (designs of one shape in the same launches) or ``kernels.batch.run_designs``
(any designs, grouped and batched).

Importing the package imports no Taichi: each name below loads its module on first use, so
the plain-Python modules (``schedule``, ``mesh``, ``gait``, ``material``, ``results``,
``errors``, ``fe.hexmesh``: the schedule, the meshes and their counts) serve a process that
must not load Taichi, such as the API's."""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from .errors import ContactSolveError, SimulationDivergedError, SimulationError
    from .loop import run_batch, run_simulation
    from .results import Checkpoint, SimulationResult, UpdateReport
    from .runtime import REAL, RuntimeConfigError, active_arch, init_runtime
    from .state import CupState

#: Each exported name -> the module that defines it.
_HOMES = {
    "REAL": "runtime",
    "Checkpoint": "results",
    "ContactSolveError": "errors",
    "CupState": "state",
    "RuntimeConfigError": "runtime",
    "SimulationDivergedError": "errors",
    "SimulationError": "errors",
    "SimulationResult": "results",
    "UpdateReport": "results",
    "active_arch": "runtime",
    "init_runtime": "runtime",
    "run_batch": "loop",
    "run_simulation": "loop",
}


def __getattr__(name: str) -> Any:
    home = _HOMES.get(name)
    if home is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{home}", __name__), name)
    globals()[name] = value  # the next lookup is a plain attribute
    return value


__all__ = [
    "REAL",
    "Checkpoint",
    "ContactSolveError",
    "CupState",
    "RuntimeConfigError",
    "SimulationDivergedError",
    "SimulationError",
    "SimulationResult",
    "UpdateReport",
    "active_arch",
    "init_runtime",
    "run_batch",
    "run_simulation",
]
