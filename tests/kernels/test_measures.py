"""Volumes integrate a known depth field exactly, to mesh error that converges at second order.

Closed forms on the hemisphere of radius R: a uniform depth d0 has volume 2 pi R^2 d0; the
depth d0 cos(theta) = d0 z / R has volume (d0 / R) int z dA = d0 pi R^2.
"""

from __future__ import annotations

import numpy as np
import pytest

from hipwear.kernels.measures import N_MEASURES, reduce_measures

from .conftest import make_state

R = 14.04


def measure(state):
    out = np.zeros(N_MEASURES)
    reduce_measures(state.area_mm2, state.wear_mm, state.creep_mm, state.pressure_mpa, 64, out)
    return out


def test_cosine_depth_field_volume_converges_to_the_closed_form():
    """Checked against the closed forms above: each volume is exactly the nodal-area sum of
    its depth (1e-12), the uniform one is 2 pi R^2 d0 up to the area error of the mesh (test_
    mesh), the cosine one converges at second order to d0 pi R^2 (measured -5.0e-3 at 527
    nodes to -7.8e-5 at 32167), and the maxima are exact."""
    d0 = 0.1
    errors, spacing = [], []
    for n in (500, 2000, 8000, 32000):
        mesh, state = make_state(n_nodes=n, n_t=2, radius_mm=R)
        z = mesh.points_mm[:, 2]
        state.wear_mm.from_numpy(d0 * z / R)
        state.creep_mm.from_numpy(np.full(mesh.n_nodes, d0))
        state.pressure_mpa.from_numpy(np.outer([3.0, 7.0], z / R))  # peak at the 2nd point
        v_w, v_c, m_h, m_w, m_c, p_max = measure(state)
        assert v_w == pytest.approx(float(d0 * z / R @ mesh.node_area_mm2), rel=1e-12)
        assert v_c == pytest.approx(d0 * mesh.node_area_mm2.sum(), rel=1e-12)
        errors.append(abs(v_w - d0 * np.pi * R**2) / (d0 * np.pi * R**2))
        spacing.append(np.sqrt(2 * np.pi * R**2 / mesh.n_nodes))
        assert v_c == pytest.approx(2 * np.pi * R**2 * d0, rel=4e-3)  # area error, see test_mesh
        assert (m_w, m_c) == (pytest.approx(d0, rel=1e-12), pytest.approx(d0, rel=1e-12))
        assert m_h == pytest.approx(2 * d0, rel=1e-12)  # at the pole, where both are d0
        assert p_max == pytest.approx(7.0, rel=1e-12)
    order = np.polyfit(np.log(spacing), np.log(errors), 1)[0]
    assert order == pytest.approx(2.0, abs=0.3)
    assert errors[-1] < 1e-4
