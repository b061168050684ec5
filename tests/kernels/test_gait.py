"""Gait presets and tables (docs/model.md §3)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import quad

from hipwear.kernels.gait import interval_rotations, sample_cycle
from hipwear.schemas import JobSpec


def cycle_of(data, n_t=16, inclination=0.0):
    return sample_cycle(JobSpec.model_validate(data).to_kernel_inputs().gait, n_t, inclination)


def test_prosim_load_has_twin_peaks_valley_and_swing():
    """Checked against the knots of the reconstruction (README "Model choices"): 3.0 kN at
    0.13 and 0.45 s, 1.8 kN at 0.30 s, 0.3 kN from 0.60 s. At 1000 points those times are
    sampled exactly and the shape-preserving cubic passes through its knots (round-off)."""
    c = cycle_of({}, n_t=1000)
    f, t = c.load_magnitude_n, c.time_s
    assert f.max() == pytest.approx(3000.0, rel=1e-12)
    assert f[np.argmin(abs(t - 0.13))] == pytest.approx(3000, rel=1e-12)
    assert f[np.argmin(abs(t - 0.45))] == pytest.approx(3000, rel=1e-12)
    assert f[np.argmin(abs(t - 0.30))] == pytest.approx(1800, rel=1e-12)
    assert np.all(np.abs(f[t >= 0.6] - 300.0) < 1e-9)
    assert np.argmax(f) in (130, 450) and c.peak_index == np.argmax(f)


def test_load_direction_in_the_cup_frame_follows_the_inclination():
    """Checked against the hand direction (-sin 35, 0, cos 35) of the load line in the cup."""
    c = cycle_of({}, inclination=np.radians(35.0))
    unit = c.load_cup_n / c.load_magnitude_n[:, None]
    # the cup rotates about the load line, so the load stays fixed in the cup frame
    np.testing.assert_allclose(
        unit, np.tile([-np.sin(np.radians(35)), 0, np.cos(np.radians(35))], (16, 1)), atol=1e-12
    )


@pytest.mark.parametrize("inclination_deg", [0.0, 35.0])
def test_prosim_interval_rotations_sum_to_the_arc_length_of_the_relative_motion(inclination_deg):
    """Checked against the closed-form angular speed: the head flexes by FE(t) about x, the
    cup turns by IE(t) about the load line, so the head seen from the cup turns at
    |w| = sqrt(FE'^2 + IE'^2) (the two axes stay perpendicular; the fixed inclination drops
    out), FE' = -45 pi sin(2 pi t), IE' = 20 pi cos(2 pi t) deg/s. Its integral over the cycle
    (105.914 deg) is what the interval angles sum to as n_t grows; the chords fall short at
    second order: -0.64%, -0.040%, -0.0025% at 16, 64, 256 points. Tolerance 1e-4 at 256
    (a 5% flexion amplitude error changes the sum by ~4%)."""
    deg = np.pi / 180.0

    def speed(t):
        return np.hypot(45 * np.pi * np.sin(2 * np.pi * t), 20 * np.pi * np.cos(2 * np.pi * t))

    arc_deg = quad(speed, 0.0, 1.0, epsabs=1e-12, limit=200)[0]
    c = cycle_of({}, n_t=256, inclination=np.radians(inclination_deg))
    axis, angle = interval_rotations(c)
    assert angle.sum() / deg == pytest.approx(arc_deg, rel=1e-4)
    assert angle.sum() / deg < arc_deg  # chords of the path
    np.testing.assert_allclose(np.linalg.norm(axis, axis=1), 1.0, rtol=1e-12)


def test_table_reproducing_the_preset_kinematics_gives_the_same_rotations():
    """Checked against the preset: a table of the same waveforms, sampled at 64 points that
    include the 16 of the cycle, gives the same orientations (so each column is read as
    what it names)."""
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
    """Checked against the knots of the ISO 14242-1 reconstruction: 3.0 kN peaks at 0.12 and
    0.50 s (sampled exactly at 2000 points), 0.3 kN swing."""
    c = cycle_of({"gait": {"preset": "iso14242_1"}}, n_t=2000)
    assert c.load_magnitude_n.max() == pytest.approx(3000.0, rel=1e-12)
    assert c.load_magnitude_n.min() == pytest.approx(300.0, rel=1e-12)
