"""Every file of examples/ is a valid spec (or sweep) and runs: each with its own physics and a
short schedule here (the full runs are what the files describe)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

import hipwear
from hipwear.schemas.api import SweepCreate

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
SHORT = {
    "schedule__cycles": 200_000,
    "schedule__update_interval_cycles": 100_000,
    "schedule__time_points_per_cycle": 8,
    "mesh__bearing_nodes": 300,
}
JOBS = sorted(p.name for p in EXAMPLES.glob("*.json") if p.name != "sweep.json")


def test_every_example_is_listed():
    assert set(JOBS) == {
        "finite_element.json",
        "gait_table.json",
        "iso14242_archard.json",
        "paper_case.json",
    }


@pytest.mark.parametrize("name", JOBS)
def test_an_example_job_runs(name):
    extra = {}
    if name == "finite_element.json":
        extra = {"contact__fe__element_size_mm": 2.0, "contact__fe__layers": 3}
    result = hipwear.run(EXAMPLES / name, progress=False, **SHORT, **extra)
    full = hipwear.api.load_spec(EXAMPLES / name)
    assert result.completed and result.series["cycles"][-1] == 200_000
    assert result.summary["wear_volume_mm3"] > 0
    assert result.spec.gait == full.gait and result.spec.wear_law == full.wear_law
    assert result.spec.contact.model == full.contact.model


def test_the_sweep_example_is_a_valid_sweep_and_its_corners_run():
    body = SweepCreate.model_validate(json.loads((EXAMPLES / "sweep.json").read_text()))
    grid = body.grid
    assert len(grid["bearing.head_diameter_mm"]) * len(grid["bearing.radial_clearance_mm"]) == 15
    for head, clearance in [(22, 0.02), (36, 0.32)]:
        result = hipwear.run(
            body.base,
            progress=False,
            bearing__head_diameter_mm=head,
            bearing__radial_clearance_mm=clearance,
            **SHORT,
        )
        assert result.completed and result.spec.bearing.head_diameter_mm == head
