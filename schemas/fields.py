"""The dotted field paths of a job spec, and the one a misspelt path most likely meant.

``spec_field_paths()`` walks the JobSpec model (sub-models, optional ones included), so a new
field is a path here without being listed; ``did_you_mean`` is what the CLI, the sweep grid and
the service's 422 problems suggest for an unknown key.
"""

from __future__ import annotations

import difflib
import types
import typing
from functools import cache

from pydantic import BaseModel

from .job import JobSpec

#: How alike a path must be to the misspelt one to be suggested (difflib's ratio).
CUTOFF = 0.75


def models_of(annotation: object) -> list[type[BaseModel]]:
    """The pydantic models an annotation names (``Bearing``, ``GaitTable | None``, ...)."""
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return [annotation]
    origin = typing.get_origin(annotation)
    if origin in (typing.Union, types.UnionType, typing.Annotated):
        return [m for arg in typing.get_args(annotation) for m in models_of(arg)]
    return []


@cache
def spec_field_paths() -> tuple[str, ...]:
    """Every leaf field of a JobSpec as a dotted path (``bearing.head_diameter_mm``)."""
    out: list[str] = []

    def walk(model: type[BaseModel], prefix: str) -> None:
        for name, info in model.model_fields.items():
            subs = models_of(info.annotation)
            if subs:
                for sub in subs:
                    walk(sub, f"{prefix}{name}.")
            else:
                out.append(prefix + name)

    walk(JobSpec, "")
    return tuple(dict.fromkeys(out))


def did_you_mean(path: str) -> str | None:
    """The spec field path nearest to ``path`` (a misspelt key or grid path), or None."""
    paths = spec_field_paths()
    if path in paths:
        return None
    close = difflib.get_close_matches(path, paths, n=1, cutoff=CUTOFF)
    return close[0] if close else None


def suggestion(path: str) -> str:
    """'; did you mean X?' for a misspelt path, else ''."""
    near = did_you_mean(path)
    return f"; did you mean {near}?" if near else ""
