"""The units labs and clinics report (schemas/units.py, docs/model.md §9.4), each against a
number worked out by hand here, not by the code under test."""

from __future__ import annotations

import json
import math

import pytest

from hipwear.schemas import JobSpec
from hipwear.schemas.results import SUMMARY_UNITS, upgrade_series
from hipwear.schemas.units import (
    load_direction_cup,
    penetration_direction,
    reported_series,
    reported_summary,
)

#: A run of 2.5 Mc: 30 mm^3 worn, 0.2 mm deepest total penetration, 0.05 mm deepest wear.
SUMMARY = {
    "cycles": 2_500_000,
    "wear_volume_mm3": 30.0,
    "max_linear_penetration_mm": 0.2,
    "max_wear_depth_mm": 0.05,
}
SETTINGS = {"density_g_per_cm3": 0.94, "cycles_per_year": 1.5e6, "inclination_deg": 35.0}


def test_gravimetric_rate_is_volumetric_rate_times_density():
    s = reported_summary(SUMMARY, **SETTINGS)
    # 30 mm^3 / 2.5 Mc = 12 mm^3/Mc; x 0.94 mg/mm^3 = 11.28 mg/Mc; 30 x 0.94 = 28.2 mg
    assert s["mean_wear_rate_mm3_per_mc"] == pytest.approx(12.0, rel=1e-12)
    assert s["mean_wear_rate_mg_per_mc"] == pytest.approx(11.28, rel=1e-12)
    assert s["wear_mass_mg"] == pytest.approx(28.2, rel=1e-12)
    assert s["density_g_per_cm3"] == 0.94


def test_linear_penetration_rate_per_mc_and_per_year():
    s = reported_summary(SUMMARY, **SETTINGS)
    # 0.2 mm / 2.5 Mc = 0.08 mm/Mc; 1.5 Mc a year: 0.12 mm/year
    assert s["mean_linear_penetration_rate_mm_per_mc"] == pytest.approx(0.08, rel=1e-12)
    assert s["mean_linear_penetration_rate_mm_per_year"] == pytest.approx(0.12, rel=1e-12)
    # wear alone: 0.05 / 2.5 = 0.02 mm/Mc, 0.03 mm/year
    assert s["mean_linear_wear_rate_mm_per_mc"] == pytest.approx(0.02, rel=1e-12)
    assert s["mean_linear_wear_rate_mm_per_year"] == pytest.approx(0.03, rel=1e-12)
    assert s["cycles_per_year"] == 1.5e6


def test_last_interval_rate_comes_from_the_series_and_a_legacy_series_too():
    series = {"interval_wear_rate_mm3_per_mc": [20.0, 11.0, 10.0]}
    s = reported_summary(SUMMARY, series=series, **SETTINGS)
    assert s["last_interval_wear_rate_mm3_per_mc"] == 10.0
    assert s["last_interval_wear_rate_mg_per_mc"] == pytest.approx(9.4, rel=1e-12)
    legacy = reported_summary(SUMMARY, series={"wear_rate_mm3_per_mc": [7.0]}, **SETTINGS)
    assert legacy["last_interval_wear_rate_mm3_per_mc"] == 7.0


def test_a_summary_of_an_earlier_release_gets_the_one_name_of_the_mean_rate():
    old = {**SUMMARY, "wear_rate_mm3_per_mc": 12.0}
    s = reported_summary(old, **SETTINGS)
    assert "wear_rate_mm3_per_mc" not in s
    assert s["mean_wear_rate_mm3_per_mc"] == pytest.approx(12.0)
    # idempotent: a filled summary reads back the same
    assert reported_summary(s, **SETTINGS) == s


def test_every_reported_key_has_a_unit():
    s = reported_summary(
        SUMMARY,
        series={"interval_wear_rate_mm3_per_mc": [1.0]},
        points_mm=[[0.0, 0.0, 14.0]],
        total_penetration_mm=[0.1],
        **SETTINGS,
    )
    assert set(s) <= set(SUMMARY_UNITS), set(s) - set(SUMMARY_UNITS)


def test_penetration_direction_is_the_deepest_nodes_radial_direction():
    # three nodes on a 14 mm sphere: the pole, 35 deg towards -x (the load line), the rim
    a = math.radians(35.0)
    points = [[0.0, 0.0, 14.0], [-14 * math.sin(a), 0.0, 14 * math.cos(a)], [14.0, 0.0, 0.0]]
    d = penetration_direction(points, [0.05, 0.2, 0.01])
    assert d == pytest.approx((-math.sin(a), 0.0, math.cos(a)), abs=1e-12)
    s = reported_summary(
        SUMMARY, points_mm=points, total_penetration_mm=[0.05, 0.2, 0.01], **SETTINGS
    )
    assert s["penetration_angle_from_cup_axis_deg"] == pytest.approx(35.0, abs=1e-9)
    assert s["penetration_angle_from_load_line_deg"] == pytest.approx(0.0, abs=1e-6)
    assert load_direction_cup(0.0) == (0.0, 0.0, 1.0)
    # nothing penetrated: no direction, never a guessed one
    assert penetration_direction(points, [0.0, 0.0, 0.0]) is None


def test_reported_series_columns_by_hand():
    series = {"wear_volume_mm3": [1.0, 3.0], "interval_wear_rate_mm3_per_mc": [10.0, 20.0]}
    out = reported_series(series, density_g_per_cm3=0.5)
    assert out == {"wear_mass_mg": [0.5, 1.5], "interval_wear_rate_mg_per_mc": [5.0, 10.0]}


def test_a_stored_series_of_an_earlier_release_reads_back_with_the_new_column_name():
    old = {"cycles": [1.0], "wear_rate_mm3_per_mc": [3.0]}
    assert upgrade_series(old) == {"cycles": [1.0], "interval_wear_rate_mm3_per_mc": [3.0]}


def test_density_and_cycles_per_year_are_spec_fields_with_their_defaults():
    spec = JobSpec()
    assert spec.material.density_g_per_cm3 == 0.93
    assert spec.schedule.cycles_per_year == 2.24e6
    assert spec.report_settings() == {
        "density_g_per_cm3": 0.93,
        "cycles_per_year": 2.24e6,
        "inclination_deg": spec.bearing.inclination_deg,
    }
    for path, bad in (
        ("material", {"density_g_per_cm3": -1.0}),
        ("schedule", {"cycles_per_year": 0}),
    ):
        with pytest.raises(ValueError, match=next(iter(bad))):
            JobSpec.model_validate({path: bad})


def test_a_spec_stored_by_0_4_reads_back_and_computes_as_before():
    """0.5 adds only the reported-unit fields: a 0.4 spec gets their defaults, and its kernel
    inputs are those of the same spec written now."""
    old = JobSpec().model_dump(mode="json")
    old["spec_version"] = "0.4"
    del old["material"]["density_g_per_cm3"]
    del old["schedule"]["cycles_per_year"]
    spec = JobSpec.from_stored_json(json.dumps(old))
    assert spec.spec_version == "0.5"
    assert spec.to_kernel_inputs() == JobSpec().to_kernel_inputs()


def test_every_unit_is_the_one_its_name_says():
    """Reference: the naming convention of the contract (a column ends in its unit), not the
    tables themselves: ``_mpa`` is MPa, ``_mm3`` mm^3, ``_mm2`` mm^2, ``_mm`` mm, ``_n`` N,
    ``_mg`` mg, ``_s`` s; a rate ``_per_mc`` is per million cycles."""
    from hipwear.schemas.results import (
        CYCLE_SERIES_UNITS,
        DERIVED_SERIES_UNITS,
        FIELD_UNITS,
        SERIES_UNITS,
    )

    suffixes = {"_mpa": "MPa", "_mm3": "mm^3", "_mm2": "mm^2", "_mm": "mm", "_n": "N",
                "_mg": "mg", "_s": "s"}  # fmt: skip
    tables = (SERIES_UNITS, CYCLE_SERIES_UNITS, DERIVED_SERIES_UNITS, FIELD_UNITS, SUMMARY_UNITS)
    checked = 0
    for units in tables:
        for name, unit in units.items():
            if "_per_" in name:
                base, per = name.rsplit("_per_", 1)
                if per == "mc":
                    assert unit.endswith("per million cycles"), (name, unit)
                    base_unit = next((u for s, u in suffixes.items() if base.endswith(s)), None)
                    if base_unit is not None:
                        assert unit.startswith(base_unit + " per"), (name, unit)
                        checked += 1
                continue
            for suffix, expected in suffixes.items():
                if name.endswith(suffix):
                    assert unit.split(" ", 1)[0] == expected, (name, unit)
                    checked += 1
                    break
    assert checked > 20
