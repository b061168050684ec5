"""Sliding vectors: a rotation about a fixed axis has a closed-form arc at every node."""

import numpy as np

from hipwear.kernels.sliding import compute_sliding

from .conftest import make_state


def tangent_frame(normals):
    """The tangent basis the kernel uses (kernels.sliding.tangent_basis), in NumPy."""
    ref = np.where(np.abs(normals[:, :1]) > 0.9, [[0.0, 1.0, 0.0]], [[1.0, 0.0, 0.0]])
    t1 = np.cross(normals, ref)
    t1 /= np.linalg.norm(t1, axis=1, keepdims=True)
    return t1, np.cross(normals, t1)


def sliding(n_nodes, axis, phi):
    mesh, state = make_state(n_nodes=n_nodes, n_t=len(phi))
    compute_sliding(
        state.point_ref_mm, state.normal, np.asarray(axis, float), np.asarray(phi, float),
        state.slide_mm, state.slide_dir,
    )  # fmt: skip
    t1, t2 = tangent_frame(mesh.normals)
    d2 = state.slide_dir.to_numpy()  # (n, n_t, 2)
    d3 = d2[..., :1] * t1[:, None, :] + d2[..., 1:] * t2[:, None, :]
    return mesh, state.slide_mm.to_numpy(), d2, d3


def test_rotation_about_the_pole_slides_along_parallels():
    phi = np.radians([10.0, 20.0, 5.0, 40.0])
    mesh, length, d2, d3 = sliding(400, np.tile([0.0, 0.0, 1.0], (4, 1)), phi)
    p = mesh.points_mm
    r_perp = np.linalg.norm(p[:, :2], axis=1)  # R sin(theta)
    np.testing.assert_allclose(length, r_perp[:, None] * phi[None, :], atol=1e-12)
    away = r_perp > 1e-9
    east = np.stack([-p[:, 1], p[:, 0], np.zeros(len(p))], axis=1)[away] / r_perp[away, None]
    for k in range(4):
        np.testing.assert_allclose(d3[away, k], east, atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(d2[away], axis=-1), 1.0, rtol=1e-12)
    assert np.all(length[~away] == 0.0)  # the pole spins, it does not slide


def test_flexion_arc_length_is_angle_times_distance_from_the_axis():
    phi = np.radians([15.0])
    mesh, length, d2, d3 = sliding(400, [[1.0, 0.0, 0.0]], phi)
    p = mesh.points_mm
    np.testing.assert_allclose(length[:, 0], phi[0] * np.linalg.norm(p[:, 1:], axis=1), atol=1e-12)
    # the direction is that of w x x, and tangent to the surface
    w_cross_x = np.cross([1.0, 0.0, 0.0], p)
    moving = np.linalg.norm(w_cross_x, axis=1) > 1e-9
    expected = w_cross_x[moving] / np.linalg.norm(w_cross_x[moving], axis=1, keepdims=True)
    np.testing.assert_allclose(d3[moving, 0], expected, atol=1e-12)
