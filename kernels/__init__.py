"""Taichi kernels of the wear and creep model. Nothing runs at import time: call
``init_runtime`` once per process (after any fork), then ``run_simulation`` (one design),
``run_batch`` (designs of one shape in the same launches) or ``kernels.batch.run_designs``
(any designs, grouped and batched)."""

from .errors import ContactSolveError, SimulationDivergedError, SimulationError
from .loop import run_batch, run_simulation
from .results import Checkpoint, SimulationResult, UpdateReport
from .runtime import REAL, RuntimeConfigError, active_arch, init_runtime
from .state import CupState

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
