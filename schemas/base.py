"""Base model and unit-annotated types shared by every job-spec model.

Every dimensional field carries its unit in its name (``_mm``, ``_mpa``, ``_deg``...) and in its
OpenAPI description, so a user never has to guess what a number means.
"""

from __future__ import annotations

from typing import Annotated

from pydantic import AfterValidator, BaseModel, ConfigDict, Field


def _finite(value: float) -> float:
    if value != value or value in (float("inf"), float("-inf")):
        raise ValueError(f"must be a finite number, got {value}")
    return value


class SpecModel(BaseModel):
    """Strict, immutable base: unknown keys and NaN/inf are errors, never silently dropped."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


FiniteFloat = Annotated[float, AfterValidator(_finite)]
Millimetres = Annotated[float, Field(description="[mm]"), AfterValidator(_finite)]
Megapascals = Annotated[float, Field(description="[MPa]"), AfterValidator(_finite)]
Degrees = Annotated[float, Field(description="[deg]"), AfterValidator(_finite)]
