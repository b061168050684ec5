"""Convergence of the 5 Mc wear volume under mesh and time refinement (issue 2's criteria)."""

from __future__ import annotations

import pytest

from hipwear.kernels import run_simulation
from hipwear.schemas import JobSpec


def wear_5mc(**overrides) -> float:
    data = {"mesh": {}, "schedule": {}}
    for dotted, v in overrides.items():
        group, key = dotted.split("__")
        data[group][key] = v
    return run_simulation(JobSpec.model_validate(data).to_kernel_inputs()).summary[
        "wear_volume_mm3"
    ]


@pytest.mark.slow
def test_wear_volume_changes_less_than_2_percent_with_four_times_the_nodes():
    coarse = wear_5mc()  # default mesh: 5000 nodes
    fine = wear_5mc(mesh__bearing_nodes=20_000)
    assert abs(fine - coarse) / fine < 0.02


@pytest.mark.slow
def test_wear_volume_changes_less_than_2_percent_from_16_to_32_time_points():
    n16 = wear_5mc()
    n32 = wear_5mc(schedule__time_points_per_cycle=32)
    assert abs(n32 - n16) / n32 < 0.02


@pytest.mark.slow
def test_halving_the_update_interval_changes_wear_volume_less_than_1_percent():
    base = wear_5mc()
    half = wear_5mc(schedule__update_interval_cycles=125_000)
    assert abs(half - base) / half < 0.01
