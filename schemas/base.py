"""The base of every job-spec model: strict, immutable, finite numbers only.

Every dimensional field carries its unit in its name (``_mm``, ``_mpa``, ``_deg``...) and in its
OpenAPI description, so a user never has to guess what a number means.
"""

from __future__ import annotations

from typing import Any

from pydantic import BaseModel, ConfigDict, model_validator

#: The smallest positive normal double; below it lie the subnormals.
_TINIEST_NORMAL = 2.2250738585072014e-308


class SpecModel(BaseModel):
    """Strict, immutable base: unknown keys and NaN/inf are errors, never silently dropped.

    Subnormal numbers (0 < |x| < 2.2e-308) are refused too: a Taichi process runs with the
    CPU's flush-to-zero mode, where they read as 0, so the worker would see another spec than
    the API accepted (a table whose only load is 5e-324 N "is zero throughout" there)."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)

    @model_validator(mode="before")
    @classmethod
    def _no_subnormal_numbers(cls, data: Any) -> Any:
        if isinstance(data, dict):
            for key, value in data.items():
                values = value if isinstance(value, list) else [value]
                for j, v in enumerate(values):
                    if isinstance(v, float) and 0.0 < abs(v) < _TINIEST_NORMAL:
                        where = f"{key}[{j}]" if isinstance(value, list) else str(key)
                        raise ValueError(
                            f"{where} = {v!r} is a subnormal number (below 2.2e-308 in "
                            "magnitude); give 0 or a normal number"
                        )
        return data
