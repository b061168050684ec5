"""Cross-shear ratio: the limiting motions of docs/model.md §4 and the wear coefficient C(CSR)."""

import numpy as np
import pytest
import taichi as ti

from hipwear.kernels.cross_shear import INTERVAL_RULES, node_cross_shear
from hipwear.kernels.runtime import REAL, Scalars, ScalarsKN, ScalarsNK, TangentsNK
from hipwear.kernels.wear import wear_coefficient

from .conftest import make_state


@ti.kernel
def reduce_cross_shear(
    pressure_mpa: ScalarsKN,
    slide_mm: ScalarsNK,
    slide_dir: TangentsNK,
    rule: ti.i32,
    cross_shear: Scalars,
):
    for i in range(cross_shear.shape[0]):
        cross_shear[i] = node_cross_shear(i, pressure_mpa, slide_mm, slide_dir, rule)


def csr_for(angles_rad, work, rule="start"):
    """CSR on every node of a small mesh for strokes at the given tangent-plane angles, one
    per interval, with the given work (pressure; sliding 1 mm per interval)."""
    n_t = len(angles_rad)
    mesh, state = make_state(n_t=n_t)
    n = mesh.n_nodes
    dirs = np.stack([np.cos(angles_rad), np.sin(angles_rad)], axis=-1)  # (n_t, 2)
    state.slide_dir.from_numpy(np.broadcast_to(dirs, (n, n_t, 2)).copy())
    state.slide_mm.from_numpy(np.ones((n, n_t)))
    state.pressure_mpa.from_numpy(np.repeat(np.asarray(work, float)[:, None], n, axis=1))
    reduce_cross_shear(
        state.pressure_mpa, state.slide_mm, state.slide_dir, INTERVAL_RULES[rule],
        state.cross_shear,
    )  # fmt: skip
    return state.cross_shear.to_numpy()


def test_linear_reciprocating_sliding_has_zero_cross_shear():
    angles = np.where(np.arange(16) % 2, 0.0, np.pi)  # back and forth along one line
    np.testing.assert_allclose(csr_for(angles, np.full(16, 5.0)), 0.0, atol=1e-14)


def test_circular_sliding_has_cross_shear_one_half():
    angles = 2 * np.pi * np.arange(16) / 16
    np.testing.assert_allclose(csr_for(angles, np.full(16, 3.0)), 0.5, rtol=1e-12)


def test_two_perpendicular_strokes_of_equal_work_give_one_half():
    angles = np.where(np.arange(16) < 8, 0.0, np.pi / 2)
    np.testing.assert_allclose(csr_for(angles, np.full(16, 2.0)), 0.5, rtol=1e-12)


def test_perpendicular_strokes_of_unequal_work_give_the_work_fraction():
    # work 3 along t1 over 8 intervals, 1 along t2 over 8: CSR = 8 / (24 + 8) = 0.25
    k = np.arange(16)
    angles = np.where(k < 8, 0.0, np.pi / 2)
    np.testing.assert_allclose(csr_for(angles, np.where(k < 8, 3.0, 1.0)), 0.25, rtol=1e-12)


def test_cross_shear_does_not_depend_on_the_tangent_basis():
    """Rotating every stroke by the same angle (another choice of t1, t2) changes nothing."""
    k = np.arange(16)
    angles = np.where(k < 8, 0.3, 1.2)
    work = np.where(k < 8, 3.0, 1.0)
    np.testing.assert_allclose(csr_for(angles + 0.7, work), csr_for(angles, work), rtol=1e-12)


@ti.kernel
def _coefficient(csr: REAL) -> REAL:
    return wear_coefficient(csr, 8.5e-5, 9.3, 0.15, 1e-9)


@pytest.mark.parametrize("csr", [0.0, 0.05, 0.1, 0.25, 0.5])
def test_wear_coefficient_matches_model_at_tabulated_points(csr):
    """Checked against docs/model.md §4's C(CSR) = (8.5e-5 + 9.3 CSR)^0.15 x 1e-9 evaluated here in
    Python (2.4514e-10 at 0 to 1.2593e-9 at 0.5). The values are ~1e-10, so the comparison is
    relative only: pytest.approx's default absolute 1e-12 would allow 0.1-0.4%."""
    expected = (8.5e-5 + 9.3 * csr) ** 0.15 * 1e-9
    assert _coefficient(csr) == pytest.approx(expected, rel=1e-12, abs=0.0)


def test_wear_coefficient_is_nearly_flat_above_csr_one_quarter():
    """The paper: C is about constant above CSR 0.25; by hand (4.6500850 / 2.3250850)^0.15
    = 1.109566 up to 0.5."""
    assert _coefficient(0.5) / _coefficient(0.25) == pytest.approx(1.109566, rel=1e-6)
