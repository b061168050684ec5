"""Gait presets and tables (MODEL.md §2)."""

from __future__ import annotations

import numpy as np
import pytest

from hipwear.kernels.gait import interval_rotations, sample_cycle
from hipwear.schemas import JobSpec


def cycle_of(data, n_t=16, inclination=0.0):
    return sample_cycle(JobSpec.model_validate(data).to_kernel_inputs().gait, n_t, inclination)


def test_prosim_load_has_twin_peaks_valley_and_swing():
    c = cycle_of({}, n_t=1000)
    f, t = c.load_magnitude_n, c.time_s
    assert f.max() == pytest.approx(3000.0, rel=1e-3)
    assert f[np.argmin(abs(t - 0.13))] == pytest.approx(3000, rel=1e-3)
    assert f[np.argmin(abs(t - 0.45))] == pytest.approx(3000, rel=1e-3)
    assert f[np.argmin(abs(t - 0.30))] == pytest.approx(1800, rel=1e-3)
    assert np.all(np.abs(f[t >= 0.6] - 300.0) < 1e-6)


def test_load_direction_in_the_cup_frame_follows_the_inclination():
    c = cycle_of({}, inclination=np.radians(35.0))
    unit = c.load_cup_n / c.load_magnitude_n[:, None]
    # the cup rotates about the load line, so the load stays fixed in the cup frame
    np.testing.assert_allclose(
        unit, np.tile([-np.sin(np.radians(35)), 0, np.cos(np.radians(35))], (16, 1)), atol=1e-12
    )


def test_prosim_flexion_range_gives_45_degrees_per_half_cycle():
    """FE swings 45 deg (-15 to +30) each half cycle; summed interval rotations of FE alone
    would be 90 deg per cycle, the IE adds to it."""
    c = cycle_of({}, n_t=256)
    axis, angle = interval_rotations(c)
    assert np.degrees(angle.sum()) > 90.0
    assert np.degrees(angle.sum()) < 90.0 + 40.0 + 1.0


def test_table_reproducing_the_preset_kinematics_gives_the_same_rotations():
    t = np.arange(64) / 64
    table = {
        "time_s": t.tolist(),
        "load_n": (1000 + 0 * t).tolist(),
        "flexion_deg": (7.5 + 22.5 * np.cos(2 * np.pi * t)).tolist(),
        "rotation_deg": (10 * np.sin(2 * np.pi * t)).tolist(),
    }
    a = cycle_of({"gait": {"table": table}}, n_t=16)
    b = cycle_of({}, n_t=16)
    np.testing.assert_allclose(a.head_in_cup, b.head_in_cup, atol=1e-12)
    np.testing.assert_allclose(a.load_magnitude_n, 1000.0)


def test_iso_preset_ranges():
    c = cycle_of({"gait": {"preset": "iso14242_1"}}, n_t=2000)
    assert c.load_magnitude_n.max() == pytest.approx(3000.0, rel=1e-3)
    assert c.load_magnitude_n.min() == pytest.approx(300.0, rel=1e-3)
