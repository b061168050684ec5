"""JobSpec: the paper's defaults, the JSON contract, and clear errors for bad input."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pint
import pytest
from pydantic import ValidationError

from hipwear.schemas import JobSpec
from hipwear.schemas.job import DEG_TO_RAD, MM3_PER_NM_TO_MM3_PER_NMM

UREG = pint.UnitRegistry()


def errors_of(data: dict) -> list[dict]:
    with pytest.raises(ValidationError) as exc:
        JobSpec.model_validate(data)
    return exc.value.errors()


def test_defaults_are_the_papers_28mm_004mm_case():
    spec = JobSpec()
    assert spec.bearing.head_diameter_mm == 28.0
    assert spec.bearing.radial_clearance_mm == 0.04
    assert spec.bearing.cup_outer_diameter_mm == 44.0
    assert spec.bearing.inclination_deg == 35.0
    assert spec.material.elastic_modulus_mpa == 500.0
    assert spec.material.poisson_ratio == 0.4
    assert spec.wear_law.kind == "contact_area"
    assert spec.gait.preset == "prosim_walking"
    assert spec.contact.model == "elastic_foundation"
    assert spec.schedule.cycles == 5_000_000
    assert spec.schedule.time_points_per_cycle == 16
    assert spec.schedule.update_interval_cycles == 250_000
    assert spec.bearing.thickness_mm == pytest.approx(22.0 - 14.04)
    # the creep clock: the paper's initial phase is "2000 min = 64,000 cycles" (32 a minute)
    assert spec.schedule.initial_phase_minutes == 2000.0
    assert spec.schedule.initial_phase_minutes * spec.schedule.cycles_per_minute == 64_000


def test_contract_keys_round_trip_through_json():
    data = {
        "bearing": {
            "head_diameter_mm": 36,
            "radial_clearance_mm": 0.1,
            "cup_outer_diameter_mm": 44,
            "inclination_deg": 0,
        },
        "material": {
            "elastic_modulus_mpa": 600,
            "poisson_ratio": 0.45,
            "creep_coefficient_per_mpa": 1e-3,
        },
        "wear_law": {"kind": "archard", "archard_factor_mm3_per_nm": 2e-6},
        "gait": {"preset": "iso14242_1"},
        "contact": {"model": "elastic_foundation"},
        "mesh": {"bearing_nodes": 2000},
        "schedule": {"cycles": 1000, "time_points_per_cycle": 32, "creep": False},
    }
    spec = JobSpec.model_validate(data)
    again = JobSpec.model_validate_json(spec.model_dump_json())
    assert again == spec


def test_json_schema_exports_every_contract_field_with_units():
    schema = JobSpec.model_json_schema()
    text = json.dumps(schema)
    for key in [
        "head_diameter_mm",
        "radial_clearance_mm",
        "cup_outer_diameter_mm",
        "inclination_deg",
        "elastic_modulus_mpa",
        "poisson_ratio",
        "bearing_nodes",
        "time_points_per_cycle",
        "update_interval_cycles",
    ]:
        assert key in text
    assert "[mm]" in text and "[MPa]" in text and "[deg]" in text


@pytest.mark.parametrize(
    "data, loc, needle",
    [
        (
            {"bearing": {"radial_clearance_mm": 0}},
            ("bearing", "radial_clearance_mm"),
            "greater than 0",
        ),
        (
            {"bearing": {"radial_clearance_mm": -0.1}},
            ("bearing", "radial_clearance_mm"),
            "greater than 0",
        ),
        (
            {"bearing": {"radial_clearance_mm": float("nan")}},
            ("bearing", "radial_clearance_mm"),
            "finite",
        ),
        (
            {"bearing": {"head_diameter_mm": float("inf")}},
            ("bearing", "head_diameter_mm"),
            "finite",
        ),
        ({"bearing": {"cup_outer_diameter_mm": 28.5}}, ("bearing",), "thickness of 0.21"),
        ({"bearing": {"cup_outer_diameter_mm": 20}}, ("bearing",), "cup_outer_diameter_mm=20"),
        ({"bearing": {"color": "red"}}, ("bearing", "color"), "Extra inputs"),
        ({"unknown": 1}, ("unknown",), "Extra inputs"),
        ({"mesh": {"bearing_nodes": 10**9}}, ("mesh", "bearing_nodes"), "less than or equal"),
        ({"schedule": {"cycles": 0}}, ("schedule", "cycles"), "greater than or equal"),
        ({"schedule": {"cycles": 10**12}}, ("schedule", "cycles"), "less than or equal"),
        ({"material": {"poisson_ratio": 0.5}}, ("material", "poisson_ratio"), "less than 0.5"),
        ({"contact": {"model": "magic"}}, ("contact", "model"), "elastic_foundation"),
        ({"wear_law": {"kind": "linear"}}, ("wear_law", "kind"), "contact_area"),
        ({"schedule": {"creep_update": "semi"}}, ("schedule", "creep_update"), "'implicit'"),
        ({"schedule": {"creep_tolerance": 0}}, ("schedule", "creep_tolerance"), "greater than"),
        (
            {"schedule": {"creep_max_iterations": 0}},
            ("schedule", "creep_max_iterations"),
            "greater than or equal",
        ),
    ],
)
def test_invalid_specs_name_the_field_and_value(data, loc, needle):
    errs = errors_of(data)
    assert any(tuple(e["loc"][: len(loc)]) == loc and needle in e["msg"] for e in errs), errs


def test_gait_table_with_mismatched_lengths_is_rejected():
    table = {
        "time_s": [0, 0.25, 0.5, 0.75],
        "load_n": [1, 2, 3],
        "flexion_deg": [0] * 4,
        "rotation_deg": [0] * 4,
    }
    (err,) = errors_of({"gait": {"table": table}})
    assert err["loc"] == ("gait", "table")
    assert "load_n has 3 samples but time_s has 4" in err["msg"]


def test_gait_table_with_negative_load_names_the_sample():
    table = {
        "time_s": [0, 0.25, 0.5, 0.75],
        "load_n": [100, -5, 3, 4],
        "flexion_deg": [0] * 4,
        "rotation_deg": [0] * 4,
    }
    (err,) = errors_of({"gait": {"table": table}})
    assert "load_n[1] = -5.0 is negative" in err["msg"]


def test_gait_table_times_must_increase_and_close_periodically():
    base = {"load_n": [1, 2, 3, 4], "flexion_deg": [0, 1, 2, 3], "rotation_deg": [0] * 4}
    (err,) = errors_of({"gait": {"table": {**base, "time_s": [0, 0.5, 0.5, 0.75]}}})
    assert "time_s[2] = 0.5 does not exceed" in err["msg"]
    (err,) = errors_of({"gait": {"table": {**base, "time_s": [0, 0.25, 0.5, 1.0]}}})
    assert "at t = period_s must equal" in err["msg"]


def test_gait_gives_preset_or_table_not_both():
    table = {
        "time_s": [0, 0.25, 0.5, 0.75],
        "load_n": [1, 2, 3, 4],
        "flexion_deg": [0] * 4,
        "rotation_deg": [0] * 4,
    }
    (err,) = errors_of({"gait": {"preset": "prosim_walking", "table": table}})
    assert "give one of them" in err["msg"]
    assert JobSpec.model_validate({"gait": {"table": table}}).gait.table is not None


def test_unit_conversions_are_pinned_by_pint():
    """Checked against pint's factors, and the converted inputs against hand values
    (2e-6 mm^3/(N m) = 2e-9 mm^3/(N mm), 30 deg = pi/6 rad, R_c = 14 + 0.04 mm), relative
    only: pytest.approx's default absolute 1e-12 would hide a 0.05% error on 2e-9."""
    factor = (1 * UREG("mm**3/(N*m)")).to("mm**3/(N*mm)").magnitude
    assert MM3_PER_NM_TO_MM3_PER_NMM == pytest.approx(factor, rel=1e-15)
    assert DEG_TO_RAD == pytest.approx((1 * UREG.degree).to("radian").magnitude, rel=1e-15)
    ki = JobSpec.model_validate(
        {
            "wear_law": {"kind": "archard", "archard_factor_mm3_per_nm": 2e-6},
            "bearing": {"inclination_deg": 30},
        }
    ).to_kernel_inputs()
    assert ki.archard_factor_mm3_per_nmm == pytest.approx(2e-9, rel=1e-12, abs=0.0)
    assert ki.inclination_rad == pytest.approx(math.pi / 6, rel=1e-12)
    assert ki.head_radius_mm == 14.0 and ki.cup_radius_mm == pytest.approx(14.04, rel=1e-12)
    assert ki.cup_outer_radius_mm == 22.0 and ki.thickness_mm == pytest.approx(7.96, rel=1e-12)


def test_gait_table_angles_are_converted_column_by_column():
    """Checked against hand values: each table column in degrees arrives in its own
    kernel field in radians (x pi / 180), the missing abduction as zeros."""
    table = {
        "time_s": [0.0, 0.25, 0.5, 0.75],
        "load_n": [100.0, 200.0, 300.0, 400.0],
        "flexion_deg": [0.0, 10.0, 20.0, 30.0],
        "rotation_deg": [0.0, -5.0, 5.0, 90.0],
    }
    gait = JobSpec.model_validate({"gait": {"table": table}}).to_kernel_inputs().gait
    assert gait.preset is None and gait.load_n == (100.0, 200.0, 300.0, 400.0)
    assert gait.flexion_rad == pytest.approx([0.0, math.pi / 18, math.pi / 9, math.pi / 6])
    assert gait.rotation_rad == pytest.approx([0.0, -math.pi / 36, math.pi / 36, math.pi / 2])
    assert gait.abduction_rad == (0.0, 0.0, 0.0, 0.0) and gait.time_s == tuple(table["time_s"])


def test_spec_is_frozen():
    spec = JobSpec()
    with pytest.raises(ValidationError):
        spec.bearing.head_diameter_mm = 30  # type: ignore[misc]


def test_committed_json_schema_is_current():
    """docs/jobspec.schema.json is what users' tools validate against: regenerate it with
    ``hipwear schema --out docs/jobspec.schema.json`` whenever the spec changes."""
    path = Path(__file__).parents[2] / "docs" / "jobspec.schema.json"
    assert json.loads(path.read_text()) == JobSpec.model_json_schema()


def test_creep_update_defaults_to_explicit_for_the_foundation_and_implicit_for_the_fe():
    """The paper's explicit update for the foundation, the implicit one for the FE (docs/fe.md:
    the explicit one is not mesh-converged there); an explicit choice is kept for both."""
    assert JobSpec().to_kernel_inputs().creep_update == "explicit"
    fe = {"contact": {"model": "finite_element"}}
    assert JobSpec.model_validate(fe).to_kernel_inputs().creep_update == "implicit"
    for choice in ("explicit", "implicit"):
        spec = JobSpec.model_validate({**fe, "schedule": {"creep_update": choice}})
        assert spec.to_kernel_inputs().creep_update == choice


def test_the_thinnest_accepted_cup_is_half_a_millimetre():
    """Limit by hand: a 28 mm head with 0.04 mm clearance has R_c = 14.04 mm, so a 29.1 mm
    cup is 0.51 mm thick (taken) and a 29.06 mm cup 0.49 mm (refused, naming 0.49)."""
    JobSpec.model_validate({"bearing": {"cup_outer_diameter_mm": 29.1}})
    (err,) = errors_of({"bearing": {"cup_outer_diameter_mm": 29.06}})
    assert "thickness of 0.49 mm" in err["msg"] and "at least 0.5 mm" in err["msg"]


def test_a_schedule_of_20000_updates_is_taken_and_one_more_is_refused():
    """Limit by hand: 2,000,000 cycles at 100 per update are 20000 geometry updates (the
    most allowed); 2,000,100 cycles are 20001."""
    JobSpec.model_validate({"schedule": {"cycles": 2_000_000, "update_interval_cycles": 100}})
    (err,) = errors_of({"schedule": {"cycles": 2_000_100, "update_interval_cycles": 100}})
    assert "needs 20001 geometry updates; at most 20000" in err["msg"]
