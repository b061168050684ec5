"""Wear depth per cycle: a hand-computed single-node case for each law, and accumulation."""

from __future__ import annotations

import numpy as np
import pytest

from hipwear.kernels.creep import compute_mean_pressure
from hipwear.kernels.cross_shear import INTERVAL_RULES, compute_cross_shear
from hipwear.kernels.wear import (
    accumulate_wear,
    compute_wear_rate_archard,
    compute_wear_rate_contact_area,
    wear_law,
)

from .conftest import make_state

C0 = 2.45139242e-10  # C(CSR = 0) = (8.5e-5)^0.15 x 1e-9, by hand (docs/model.md §4)
C01 = 9.89186991e-10  # C(CSR = 0.1) = (8.5e-5 + 0.93)^0.15 x 1e-9


def run_wear(pressure, slide, csr, rule, law, archard=1e-9, cycles=0.0, state=None):
    """The same pattern on every node. Sliding alternates between the tangent directions at
    +-a from t1 with sin^2 a = csr: with equal work per interval the work tensor is
    diag(cos^2, sin^2), so the CSR is csr exactly (csr = 0 is linear whatever the work)."""
    n_t = len(pressure)
    if state is None:
        _, state = make_state(n_t=n_t)
    n = state.n_nodes
    a = np.arcsin(np.sqrt(csr))
    dirs = np.stack([[np.cos(a), (-1) ** k * np.sin(a)] for k in range(n_t)])  # (n_t, 2)
    state.slide_dir.from_numpy(np.broadcast_to(dirs, (n, n_t, 2)).copy())
    state.pressure_mpa.from_numpy(np.repeat(np.asarray(pressure, float)[:, None], n, axis=1))
    state.slide_mm.from_numpy(np.repeat(np.asarray(slide, float)[None, :], n, axis=0))
    r = INTERVAL_RULES[rule]
    compute_cross_shear(state.pressure_mpa, state.slide_mm, state.slide_dir, r, state.cross_shear)
    if law == "contact_area":
        compute_wear_rate_contact_area(
            state.pressure_mpa, state.slide_mm, r, state.cross_shear, 8.5e-5, 9.3, 0.15, 1e-9,
            state.wear_per_cycle_mm,
        )  # fmt: skip
    else:
        compute_wear_rate_archard(
            state.pressure_mpa, state.slide_mm, r, archard, state.wear_per_cycle_mm
        )
    accumulate_wear(state.wear_per_cycle_mm, float(cycles), state.wear_mm)
    compute_mean_pressure(state.pressure_mpa, state.mean_pressure_mpa)
    return state


# 8 time points; pressure on at points 1..4 only. Sliding 6 mm over interval 0 (off -> on),
# 4 mm over interval 3, 2 mm elsewhere: the two rules count the on/off intervals differently.
P = [0.0, 5.0, 6.0, 7.0, 5.0, 0.0, 0.0, 0.0]
L = [6.0, 2.0, 2.0, 4.0, 2.0, 2.0, 2.0, 2.0]


def test_contact_area_law_single_node_start_rule():
    """Checked against the hand sum: intervals 1-4 start in contact, 2 + 2 + 4 + 2 = 10 mm of
    sliding; C(0) = (8.5e-5)^0.15 x 1e-9; the cycle-mean pressure is 23 / 8 MPa."""
    state = run_wear(P, L, 0.0, "start", "contact_area")
    np.testing.assert_allclose(state.wear_per_cycle_mm.to_numpy(), C0 * 10.0, rtol=1e-7)
    np.testing.assert_allclose(state.mean_pressure_mpa.to_numpy(), 23.0 / 8, rtol=1e-12)
    np.testing.assert_allclose(state.cross_shear.to_numpy(), 0.0, atol=1e-15)


def test_contact_area_law_single_node_trapezoid_rule():
    """Checked against the hand sum: interval 0 (off -> on) counts half of 6 mm, intervals 1-3
    in full (2 + 2 + 4), interval 4 (on -> off) half of 2 mm: 12 mm, where the start rule
    gives 10 mm for the same pattern."""
    state = run_wear(P, L, 0.0, "trapezoid", "contact_area")
    np.testing.assert_allclose(state.wear_per_cycle_mm.to_numpy(), C0 * 12.0, rtol=1e-7)
    np.testing.assert_allclose(state.mean_pressure_mpa.to_numpy(), 23.0 / 8, rtol=1e-12)


def test_archard_law_single_node_trapezoid_rule():
    """Checked against the hand sum of the trapezoid work: 0.5(0+5)6 + 0.5(5+6)2 + 0.5(6+7)2
    + 0.5(7+5)4 + 0.5(5+0)2 = 68 N/mm, times k."""
    state = run_wear(P, L, 0.3, "trapezoid", "archard", archard=2e-9)
    np.testing.assert_allclose(state.wear_per_cycle_mm.to_numpy(), 2e-9 * 68.0, rtol=1e-12)


def test_archard_law_single_node_start_rule():
    """Checked against the hand sum of the start work: 5 x 2 + 6 x 2 + 7 x 4 + 5 x 2 = 60."""
    state = run_wear(P, L, 0.3, "start", "archard", archard=2e-9)
    np.testing.assert_allclose(state.wear_per_cycle_mm.to_numpy(), 2e-9 * 60.0, rtol=1e-12)


def test_contact_area_law_uses_the_cross_shear_and_ignores_the_pressure_level():
    """Checked against the hand value C(0.1) x 8 x 3 mm, for two pressure levels."""
    low = run_wear([1.0] * 8, [3.0] * 8, 0.1, "trapezoid", "contact_area")
    high = run_wear([9.0] * 8, [3.0] * 8, 0.1, "trapezoid", "contact_area")
    np.testing.assert_allclose(low.cross_shear.to_numpy(), 0.1, rtol=1e-12)
    np.testing.assert_allclose(low.wear_per_cycle_mm.to_numpy(), high.wear_per_cycle_mm.to_numpy())
    np.testing.assert_allclose(low.wear_per_cycle_mm.to_numpy(), C01 * 24.0, rtol=1e-6)


def test_wear_depth_is_linear_in_cycles_and_accumulates_over_intervals():
    """Checked against the hand value: 250k + 750k cycles of 10 C(0) mm per cycle."""
    state = run_wear(P, L, 0.0, "start", "contact_area", cycles=250_000)
    run_wear(P, L, 0.0, "start", "contact_area", cycles=750_000, state=state)
    np.testing.assert_allclose(state.wear_mm.to_numpy(), C0 * 10.0 * 1e6, rtol=1e-7)


@pytest.mark.parametrize("rule", ["start", "trapezoid"])
def test_no_contact_no_wear(rule):
    """Limiting case: without contact the contact-area law gives exactly zero."""
    state = run_wear([0.0] * 8, L, 0.3, rule, "contact_area", cycles=1e6)
    assert np.all(state.wear_per_cycle_mm.to_numpy() == 0.0)
    assert np.all(state.wear_mm.to_numpy() == 0.0)


def test_a_wear_law_without_a_kernel_is_an_error_not_another_law():
    """Before, a third law name fell through to Archard's branch (``if law == 0 ... else``)."""
    assert wear_law("archard") is not wear_law("contact_area")
    with pytest.raises(ValueError, match="wear law 'paul' is not known"):
        wear_law("paul")
