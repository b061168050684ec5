"""Solver exceptions; each keeps its fields and pickles (workers send them across processes)."""

from __future__ import annotations


class SimulationError(Exception):
    """Base of every solver failure; ``cycle`` is where it happened (None before the loop)."""

    def __init__(self, message: str, cycle: int | None = None):
        super().__init__(message, cycle)
        self.message = message
        self.cycle = cycle

    def __str__(self) -> str:
        where = "" if self.cycle is None else f" (at cycle {self.cycle})"
        return f"{self.message}{where}"


class ContactSolveError(SimulationError, ArithmeticError):
    """The head-displacement solve did not balance the load within tolerance."""


class SimulationDivergedError(SimulationError, ArithmeticError):
    """A state field became non-finite."""


class CreepNotConvergedError(SimulationError, ArithmeticError):
    """The implicit creep fixed point did not reach its tolerance."""


class StopRequested(Exception):
    """Raised inside an update when ``should_stop`` turned True; ``run_simulation`` catches it,
    puts back the state of the last completed update and returns early (``completed=False``).
    It escapes ``run_simulation`` only when no update had completed (then there is no result)."""
