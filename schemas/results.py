"""Names and units of what a run returns: the time series and the nodal fields.

These names are a contract shared by the solver, the CLI files and the REST API.
"""

from __future__ import annotations

from enum import StrEnum

#: Time-series columns, one value per geometry update, with their units.
SERIES_UNITS: dict[str, str] = {
    "cycles": "cycles",
    "wear_volume_mm3": "mm^3",
    "creep_volume_mm3": "mm^3",
    "total_volume_change_mm3": "mm^3",
    "max_linear_penetration_mm": "mm",
    "max_wear_depth_mm": "mm",
    "max_creep_mm": "mm",
    "peak_pressure_mpa": "MPa",
    "mean_contact_area_mm2": "mm^2",
    "wear_rate_mm3_per_mc": "mm^3 per million cycles",
    # added in 0.3: a series stored before it lacks the column (those runs were elastic)
    "peak_equivalent_plastic_strain": "-",
}

#: Nodal fields on the bearing surface at the end of a run, with their units.
FIELD_UNITS: dict[str, str] = {
    "wear_depth_mm": "mm",
    "creep_depth_mm": "mm",
    "total_penetration_mm": "mm",
    "pressure_at_peak_load_mpa": "MPa",
    "cycle_mean_pressure_mpa": "MPa",
    "cross_shear_ratio": "-",
    # added in 0.3 (FE contact with material.yield_stress_mpa; 0 for the elastic foundation)
    "equivalent_plastic_strain": "-",
}


class JobStatus(StrEnum):
    queued = "queued"
    running = "running"
    succeeded = "succeeded"
    failed = "failed"
    cancelled = "cancelled"
