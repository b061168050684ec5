"""Names of the report figures and their formats, without matplotlib: the API validates a
``kind`` query against these at import, and imports ``reports/plots.py`` only to draw."""

from __future__ import annotations

from hipwear.schemas import FIELD_UNITS

SERIES_KINDS: tuple[str, ...] = ("volume", "penetration", "wear_rate", "contact")
MAP_KINDS: tuple[str, ...] = tuple(f"map_{name}" for name in FIELD_UNITS)
KINDS: tuple[str, ...] = SERIES_KINDS + MAP_KINDS
#: Format -> media type.
FORMATS: dict[str, str] = {"png": "image/png", "svg": "image/svg+xml", "pdf": "application/pdf"}
