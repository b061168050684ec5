"""A sweep's grid against the service's most points (``service/sweeps.py``, issue 31).

Reference: the limit as documented (``max_sweep_points``: "most jobs one sweep may create"),
with the grid's size by hand (3 clearances x 2 heads = 6 points).
"""

from __future__ import annotations

import pytest

from hipwear.schemas.api import SweepCreate
from hipwear.service.errors import SpecRejectedError
from hipwear.service.sweeps import expand_grid

GRID = {"bearing.radial_clearance_mm": [0.02, 0.04, 0.08], "bearing.head_diameter_mm": [28, 36]}


def test_a_grid_of_exactly_the_most_points_is_expanded_and_one_over_is_refused():
    body = SweepCreate.model_validate({"grid": GRID})
    points = expand_grid(body, 6)
    assert len(points) == 6
    assert {
        (p["bearing.radial_clearance_mm"], p["bearing.head_diameter_mm"]) for p, _ in points
    } == {(c, h) for c in (0.02, 0.04, 0.08) for h in (28, 36)}
    for point, spec in points:
        assert spec.bearing.radial_clearance_mm == point["bearing.radial_clearance_mm"]
        assert spec.bearing.head_diameter_mm == point["bearing.head_diameter_mm"]
    with pytest.raises(SpecRejectedError) as err:
        expand_grid(body, 5)
    assert "the grid has 6 points; at most 5 are allowed" in str(err.value.errors)
