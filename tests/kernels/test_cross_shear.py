"""Cross-shear ratio: the limiting motions of MODEL.md §4 and the wear coefficient C(CSR)."""

import numpy as np
import pytest
import taichi as ti

from kernels.cross_shear import INTERVAL_RULES, node_cross_shear
from kernels.runtime import REAL, Scalars, ScalarsKN, Vectors, VectorsKN
from kernels.wear import wear_coefficient

from .conftest import make_state


def tangent_frame(normals):
    """The same tangent basis the kernel uses (any orthonormal pair would give the same CSR)."""
    ref = np.where(np.abs(normals[:, :1]) > 0.9, [[0.0, 1.0, 0.0]], [[1.0, 0.0, 0.0]])
    t1 = np.cross(normals, ref)
    t1 /= np.linalg.norm(t1, axis=1, keepdims=True)
    return t1, np.cross(normals, t1)


@ti.kernel
def reduce_cross_shear(
    normal: Vectors,
    pressure_mpa: ScalarsKN,
    slide_mm: ScalarsKN,
    slide_dir: VectorsKN,
    rule: ti.i32,
    cross_shear: Scalars,
):
    for i in range(cross_shear.shape[0]):
        cross_shear[i] = node_cross_shear(i, normal, pressure_mpa, slide_mm, slide_dir, rule)


def csr_for(directions_fn, work_fn, n_t=16, rule="start"):
    mesh, state = make_state(n_t=n_t)
    t1, t2 = tangent_frame(mesh.normals)
    k = np.arange(n_t)
    dirs = np.stack([directions_fn(kk, t1, t2) for kk in k])  # (n_t, n, 3)
    state.slide_dir.from_numpy(dirs)
    state.slide_mm.from_numpy(np.ones((n_t, mesh.n_nodes)))
    state.pressure_mpa.from_numpy(np.repeat(work_fn(k)[:, None], mesh.n_nodes, axis=1))
    reduce_cross_shear(
        state.normal,
        state.pressure_mpa,
        state.slide_mm,
        state.slide_dir,
        INTERVAL_RULES[rule],
        state.cross_shear,
    )
    return state.cross_shear.to_numpy()


def test_linear_reciprocating_sliding_has_zero_cross_shear():
    csr = csr_for(lambda k, t1, t2: t1 * (1 if k % 2 else -1), lambda k: np.full(len(k), 5.0))
    np.testing.assert_allclose(csr, 0.0, atol=1e-14)


def test_circular_sliding_has_cross_shear_one_half():
    n_t = 16

    def circle(k, t1, t2):
        a = 2 * np.pi * k / n_t
        return np.cos(a) * t1 + np.sin(a) * t2

    csr = csr_for(circle, lambda k: np.full(len(k), 3.0), n_t=n_t)
    np.testing.assert_allclose(csr, 0.5, rtol=1e-12)


def test_two_perpendicular_strokes_of_equal_work_give_one_half():
    csr = csr_for(lambda k, t1, t2: t1 if k < 8 else t2, lambda k: np.full(len(k), 2.0))
    np.testing.assert_allclose(csr, 0.5, rtol=1e-12)


def test_perpendicular_strokes_of_unequal_work_give_the_work_fraction():
    # work 3 along t1 over 8 intervals, 1 along t2 over 8: CSR = 8 / (24 + 8) = 0.25
    csr = csr_for(lambda k, t1, t2: t1 if k < 8 else t2, lambda k: np.where(k < 8, 3.0, 1.0))
    np.testing.assert_allclose(csr, 0.25, rtol=1e-12)


@ti.kernel
def _coefficient(csr: REAL) -> REAL:
    return wear_coefficient(csr, 8.5e-5, 9.3, 0.15, 1e-9)


@pytest.mark.parametrize(
    "csr, expected",  # hand-evaluated (8.5e-5 + 9.3 CSR)^0.15 x 1e-9, MODEL.md §4
    [(0.0, 2.4514e-10), (0.05, 8.9152e-10), (0.1, 9.8919e-10), (0.25, 1.1349e-9), (0.5, 1.2593e-9)],
)
def test_wear_coefficient_matches_model_at_tabulated_points(csr, expected):
    assert _coefficient(csr) == pytest.approx(expected, rel=1e-4)


def test_wear_coefficient_is_nearly_flat_above_csr_one_quarter():
    """The paper: C is about constant above CSR 0.25 (within 11% up to 0.5)."""
    assert _coefficient(0.5) / _coefficient(0.25) == pytest.approx(1.11, abs=0.01)
