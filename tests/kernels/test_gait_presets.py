"""Every channel of the gait presets against values read from their sources (issue 31).

The angles are decoded from the sampled orientation ``head_in_cup`` (the public output the
sliding kernels use), not read from the waveform code: at inclination 0 the cup frame is the
lab frame turned by IE(t) about the load line, so M = R_z(-IE) R_x(FE) R_y(AA), whose last row
is (-cos FE sin AA, sin FE, cos FE cos AA), and whose (0, 1), (1, 1) entries are
(sin IE cos FE, cos IE cos FE). Hence FE = asin M21, AA = atan2(-M20, M22),
IE = atan2(M01, M11) (the cup's rotation about the load line).

Sources:

- ProSim walking: Liu, Fisher & Jin (2012) as docs/model.md §11.1 quotes the paper's inputs:
  FE -15 to +30 deg of the head, IE +-10 deg of the cup, period 1 s, twin-peak load; the
  reconstruction's peaks are 3.0 kN (docs/model.md §3.2; the paper's 2632 N first peak is not
  reproduced, §10.2).
- ISO 14242-1: the standard's published summary as EndoLab's test page gives it
  (https://endolab.org/hip-implants/iso-14242-1): double-peak force according to Paul, force
  maximum 3.0 kN, frequency 1.0 Hz, flexion-extension +25/-18 deg, abduction-adduction +7/-4
  deg, rotation +2/-11 deg (of the head). The standard rotates the head about the load line;
  the preset turns the cup the opposite way (docs/model.md §3.3), so the cup's IE spans
  +11/-2 deg. The phases between channels are the reconstruction's (that summary states none)
  and are not checked here.
"""

from __future__ import annotations

import numpy as np
import pytest

from hipwear.kernels.gait import sample_cycle
from hipwear.schemas import JobSpec

N_T = 3600  # 0.1 deg of phase: extremes sampled to ~1e-4 of their amplitude


def _angles_deg(preset: str, n_t: int = N_T):
    spec = JobSpec.model_validate({"gait": {"preset": preset}}).to_kernel_inputs()
    c = sample_cycle(spec.gait, n_t, 0.0)
    m = c.head_in_cup
    fe = np.degrees(np.arcsin(m[:, 2, 1]))
    aa = np.degrees(np.arctan2(-m[:, 2, 0], m[:, 2, 2]))
    ie_cup = np.degrees(np.arctan2(m[:, 0, 1], m[:, 1, 1]))
    return c, fe, aa, ie_cup


def _local_maxima(f: np.ndarray) -> np.ndarray:
    return np.flatnonzero((f > np.roll(f, 1)) & (f >= np.roll(f, -1)))


def test_prosim_channels_span_the_papers_ranges():
    c, fe, aa, ie = _angles_deg("prosim_walking")
    assert c.time_s[1] - c.time_s[0] == pytest.approx(1.0 / N_T)  # 1 s period
    assert fe.max() == pytest.approx(30.0, abs=1e-3)
    assert fe.min() == pytest.approx(-15.0, abs=1e-3)
    np.testing.assert_allclose(aa, 0.0, atol=1e-9)  # two-axis: no abduction
    assert ie.max() == pytest.approx(10.0, abs=1e-3)
    assert ie.min() == pytest.approx(-10.0, abs=1e-3)


def test_iso14242_channels_span_the_standards_ranges():
    c, fe, aa, ie_cup = _angles_deg("iso14242_1")
    assert c.time_s[1] - c.time_s[0] == pytest.approx(1.0 / N_T)  # 1.0 Hz
    assert fe.max() == pytest.approx(25.0, abs=1e-3)
    assert fe.min() == pytest.approx(-18.0, abs=1e-3)
    assert aa.max() == pytest.approx(7.0, abs=1e-3)
    assert aa.min() == pytest.approx(-4.0, abs=1e-3)
    ie_head = -ie_cup  # the head's rotation relative to the cup about the load line
    assert ie_head.max() == pytest.approx(2.0, abs=1e-3)
    assert ie_head.min() == pytest.approx(-11.0, abs=1e-3)


@pytest.mark.parametrize("preset", ["prosim_walking", "iso14242_1"])
def test_preset_load_is_a_double_peak_of_3_kn_pushing_the_head_into_the_cup(preset):
    c, *_ = _angles_deg(preset)
    f = c.load_magnitude_n
    assert f.max() == pytest.approx(3000.0, rel=1e-6)
    peaks = _local_maxima(f)
    high = peaks[f[peaks] > 0.9 * f.max()]
    assert len(high) == 2, c.time_s[peaks]  # twin peaks, both in stance (first 60% or so)
    assert np.all(c.time_s[high] < 0.62)
    # between them a valley clearly below the peaks
    lo, hi = high
    assert f[lo:hi].min() < 0.75 * f.max()
    assert np.all(f > 0.0)
    # inclination 0: the load acts along +z of the cup, towards the pole, with the magnitude
    np.testing.assert_allclose(c.load_cup_n[:, :2], 0.0, atol=1e-9 * f.max())
    np.testing.assert_allclose(c.load_cup_n[:, 2], f, rtol=1e-12)


def test_a_gait_tables_columns_reach_the_kernels_in_their_units_and_signs():
    """A user table with distinct, known values per row (docs/model.md §3.4): degrees of head
    flexion about lab x, head abduction about lab y, cup rotation about the load line, and a
    load in N along the load line towards the cup; period 2 s. Sampled at the table's own
    times, every row comes back exactly (this also checks the decoding above)."""
    t = 2.0 * np.arange(8) / 8
    load = [300.0, 1200.0, 2900.0, 2000.0, 1700.0, 2600.0, 800.0, 400.0]
    table = {
        "period_s": 2.0,
        "time_s": t.tolist(),
        "load_n": load,
        "flexion_deg": [10, 20, -5, 0, 12, -17, 3, 8],
        "abduction_deg": [1, -2, 6, 0, -4, 5, 2, -1],
        "rotation_deg": [3, -9, 0, 7, -2, 11, -6, 4],
    }
    spec = JobSpec.model_validate({"gait": {"table": table, "preset": None}}).to_kernel_inputs()
    c = sample_cycle(spec.gait, 8, 0.0)
    np.testing.assert_allclose(c.time_s, t, rtol=1e-12)
    np.testing.assert_allclose(c.load_magnitude_n, load, rtol=1e-12)
    np.testing.assert_allclose(c.load_cup_n[:, 2], load, rtol=1e-12)  # +z: into the cup
    np.testing.assert_allclose(c.load_cup_n[:, :2], 0.0, atol=1e-9)
    m = c.head_in_cup
    np.testing.assert_allclose(np.degrees(np.arcsin(m[:, 2, 1])), table["flexion_deg"], atol=1e-9)
    np.testing.assert_allclose(
        np.degrees(np.arctan2(-m[:, 2, 0], m[:, 2, 2])), table["abduction_deg"], atol=1e-9
    )
    np.testing.assert_allclose(
        np.degrees(np.arctan2(m[:, 0, 1], m[:, 1, 1])), table["rotation_deg"], atol=1e-9
    )
