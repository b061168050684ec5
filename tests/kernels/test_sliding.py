"""Sliding vectors: a rotation about the cup axis has a closed-form arc at every node."""

from __future__ import annotations

import numpy as np

from kernels.sliding import compute_sliding

from .conftest import make_state


def test_rotation_about_the_pole_slides_along_parallels():
    mesh, state = make_state(n_nodes=400, n_t=4)
    phi = np.radians([10.0, 20.0, 5.0, 40.0])
    axis = np.tile([0.0, 0.0, 1.0], (4, 1))
    compute_sliding(state.point_ref_mm, axis, phi, state.slide_mm, state.slide_dir)
    p = mesh.points_mm
    r_perp = np.linalg.norm(p[:, :2], axis=1)  # R sin(theta)
    np.testing.assert_allclose(
        state.slide_mm.to_numpy(), phi[:, None] * r_perp[None, :], atol=1e-12
    )
    d = state.slide_dir.to_numpy()
    away = r_perp > 1e-9
    east = np.stack([-p[:, 1], p[:, 0], np.zeros(len(p))], axis=1)[away] / r_perp[away, None]
    for k in range(4):
        np.testing.assert_allclose(d[k, away], east, atol=1e-12)
    assert np.all(state.slide_mm.to_numpy()[:, ~away] == 0.0)  # the pole spins, it does not slide


def test_flexion_arc_length_is_angle_times_distance_from_the_axis():
    mesh, state = make_state(n_nodes=400, n_t=1)
    phi = np.radians([15.0])
    axis = np.array([[1.0, 0.0, 0.0]])
    compute_sliding(state.point_ref_mm, axis, phi, state.slide_mm, state.slide_dir)
    p = mesh.points_mm
    expected = phi[0] * np.linalg.norm(p[:, 1:], axis=1)
    np.testing.assert_allclose(state.slide_mm.to_numpy()[0], expected, atol=1e-12)
    # directions are tangent to the surface
    d = state.slide_dir.to_numpy()[0]
    np.testing.assert_allclose(np.einsum("ij,ij->i", d, mesh.normals), 0.0, atol=1e-12)
