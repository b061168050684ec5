"""The wear loop end to end: load balance at every solve, resume, early stop, result shape."""

from __future__ import annotations

import numpy as np
import pytest

from hipwear.kernels import Checkpoint, run_simulation
from hipwear.kernels.contact import ElasticFoundationContact
from hipwear.kernels.schedule import build_schedule
from hipwear.schemas import FIELD_UNITS, SERIES_UNITS, JobSpec

from .recording import recording

SMALL = {
    "mesh": {"bearing_nodes": 800},
    "schedule": {"cycles": 600_000, "update_interval_cycles": 100_000},
}


def spec_of(extra=None) -> JobSpec:
    data = {k: dict(v) for k, v in SMALL.items()}
    for k, v in (extra or {}).items():
        data.setdefault(k, {}).update(v)
    return JobSpec.model_validate(data)


RecordingContact = recording(ElasticFoundationContact)


@pytest.mark.parametrize(
    "extra",
    [
        {},
        {"gait": {"preset": "iso14242_1"}, "bearing": {"inclination_deg": 30}},
        {"bearing": {"head_diameter_mm": 36, "radial_clearance_mm": 0.3}},
        {
            "wear_law": {"kind": "archard"},
            "schedule": {"creep": False, "interval_pressure": "start"},
        },
    ],
)
def test_contact_forces_balance_the_load_at_every_time_point_of_every_update(extra):
    spec = spec_of(extra)
    model = RecordingContact(spec.to_kernel_inputs())
    result = run_simulation(spec.to_kernel_inputs(), contact_model=model)
    n_updates = len(result.series["cycles"])
    assert model.solves >= n_updates + 1  # every update, the warm-up and the final fields
    assert model.worst <= 1e-8
    assert model.min_pressure >= 0.0


def test_result_has_every_series_and_field_with_one_row_per_update():
    spec = spec_of()
    result = run_simulation(spec.to_kernel_inputs())
    sched = build_schedule(600_000, 2000, 10, 32, 100_000)
    assert set(result.series) == set(SERIES_UNITS)
    assert set(result.fields) == set(FIELD_UNITS)
    np.testing.assert_array_equal(result.series["cycles"], [u.cycles_end for u in sched])
    n = len(result.points_mm)
    assert all(v.shape == (n,) for v in result.fields.values())
    assert result.completed and result.summary["cycles"] == 600_000
    for v in result.series.values():
        assert np.all(np.isfinite(v))
    # wear and creep only grow; total = wear + creep (the paper's superposition)
    assert np.all(np.diff(result.series["wear_volume_mm3"]) > 0)
    np.testing.assert_allclose(
        result.series["total_volume_change_mm3"],
        result.series["wear_volume_mm3"] + result.series["creep_volume_mm3"],
    )
    f = result.fields
    np.testing.assert_allclose(f["total_penetration_mm"], f["wear_depth_mm"] + f["creep_depth_mm"])
    assert 0.0 <= f["cross_shear_ratio"].min() and f["cross_shear_ratio"].max() <= 0.5


def test_resumed_run_matches_an_uninterrupted_one():
    spec = spec_of()
    inputs = spec.to_kernel_inputs()
    full = run_simulation(inputs)
    saved: list[Checkpoint] = []

    def keep(report):
        saved.append(report.checkpoint)

    run_simulation(inputs, on_update=keep, should_stop=lambda: len(saved) >= 12)
    blob = saved[-1].to_bytes()
    resumed = run_simulation(inputs, resume=Checkpoint.from_bytes(blob))
    assert resumed.completed
    for name in SERIES_UNITS:
        np.testing.assert_allclose(resumed.series[name], full.series[name], rtol=1e-9, atol=1e-15)
    for name in FIELD_UNITS:
        np.testing.assert_allclose(resumed.fields[name], full.fields[name], rtol=1e-9, atol=1e-13)


def test_should_stop_ends_the_run_after_the_current_update_and_keeps_its_state():
    spec = spec_of()
    calls = []
    result = run_simulation(
        spec.to_kernel_inputs(),
        on_update=lambda r: calls.append(r.cycles_done),
        should_stop=lambda: len(calls) >= 3,
    )
    assert not result.completed
    assert len(result.series["cycles"]) == 3 == len(calls)
    assert result.checkpoint.updates_done == 3
    assert result.fields["wear_depth_mm"].max() > 0


def test_creep_off_gives_zero_creep_and_less_penetration():
    on = run_simulation(spec_of().to_kernel_inputs())
    off = run_simulation(spec_of({"schedule": {"creep": False}}).to_kernel_inputs())
    assert np.all(off.series["creep_volume_mm3"] == 0.0)
    assert off.summary["max_linear_penetration_mm"] < on.summary["max_linear_penetration_mm"]


def test_volumes_are_depths_integrated_over_the_nodal_areas():
    """Conservation: the series volume equals the integral of the returned depth field."""
    result = run_simulation(spec_of().to_kernel_inputs())
    model = ElasticFoundationContact(spec_of().to_kernel_inputs())
    area = model.mesh.node_area_mm2
    assert result.series["wear_volume_mm3"][-1] == pytest.approx(
        float(result.fields["wear_depth_mm"] @ area), rel=1e-12
    )
    assert result.series["creep_volume_mm3"][-1] == pytest.approx(
        float(result.fields["creep_depth_mm"] @ area), rel=1e-12
    )


def test_a_checkpoint_of_another_mesh_or_with_nan_is_refused_with_the_field_named():
    spec = spec_of()
    saved = []
    run_simulation(
        spec.to_kernel_inputs(), on_update=lambda r: saved.append(r.checkpoint),
        should_stop=lambda: len(saved) >= 2,
    )  # fmt: skip
    cp = saved[-1]
    other = spec_of({"mesh": {"bearing_nodes": 400}}).to_kernel_inputs()
    with pytest.raises(ValueError, match="checkpoint field wear_mm has shape"):
        run_simulation(other, resume=cp)
    cp.creep_mm[3] = np.nan
    with pytest.raises(ValueError, match="checkpoint field creep_mm holds non-finite values"):
        run_simulation(spec.to_kernel_inputs(), resume=cp)
