"""Element stiffness and pressure load of the trilinear hexahedron against NumPy written here.

The reference integrates K^e = int B^T D B dV with 2 x 2 x 2 Gauss points at +-1/sqrt(3) in
NumPy, with its own shape functions, Jacobians and the isotropic D from E and nu
(Hughes, The Finite Element Method, §3.6), for a distorted element, so every term (lambda,
mu, the Gauss abscissae, the Jacobian) counts; it shares nothing with kernels/fe/elasticity.py.
"""

import itertools

import numpy as np
import pytest

from hipwear.kernels.fe.elasticity import (
    centre_gradients,
    element_stiffness_values,
    pressure_load,
    shape_gradients,
)

pytestmark = pytest.mark.usefixtures("taichi_arch")

E_MPA, NU = 500.0, 0.4
#: Trilinear corner order: bottom face counter-clockwise, then the top face above it.
CORNERS = np.array(
    [
        [-1, -1, -1],
        [1, -1, -1],
        [1, 1, -1],
        [-1, 1, -1],
        [-1, -1, 1],
        [1, -1, 1],
        [1, 1, 1],
        [-1, 1, 1],
    ],
    dtype=float,
)


def reference_stiffness(x):
    """24 x 24 stiffness [N/mm] of the hexahedron with corners x (8, 3) [mm], in NumPy."""
    lam = E_MPA * NU / ((1 + NU) * (1 - 2 * NU))
    mu = E_MPA / (2 * (1 + NU))
    d = np.zeros((6, 6))  # Voigt order xx yy zz yz xz xy, engineering shear strains
    d[:3, :3] = lam
    d[np.arange(3), np.arange(3)] += 2 * mu
    d[np.arange(3, 6), np.arange(3, 6)] = mu
    k = np.zeros((24, 24))
    g = 1 / np.sqrt(3)
    for xi in itertools.product((-g, g), repeat=3):
        s = CORNERS
        dn = 0.125 * np.stack(
            [
                s[:, 0] * (1 + s[:, 1] * xi[1]) * (1 + s[:, 2] * xi[2]),
                s[:, 1] * (1 + s[:, 0] * xi[0]) * (1 + s[:, 2] * xi[2]),
                s[:, 2] * (1 + s[:, 0] * xi[0]) * (1 + s[:, 1] * xi[1]),
            ],
            axis=1,
        )  # dN_a / dxi_j, (8, 3)
        jac = x.T @ dn  # dx_i / dxi_j
        grad = dn @ np.linalg.inv(jac)  # dN_a / dx_i
        b = np.zeros((6, 24))
        for a in range(8):
            gx, gy, gz = grad[a]
            b[:, 3 * a : 3 * a + 3] = [
                [gx, 0, 0],
                [0, gy, 0],
                [0, 0, gz],
                [0, gz, gy],
                [gz, 0, gx],
                [gy, gx, 0],
            ]
        k += b.T @ d @ b * np.linalg.det(jac)
    return k


def test_element_stiffness_of_a_distorted_hexahedron_matches_the_numpy_integration():
    """Checked against reference_stiffness (above); agreement to round-off (1e-12 of the
    largest entry). A 5% slip in a Lame constant or a term, or Gauss points off 1/sqrt(3),
    changes entries by percent."""
    rng = np.random.default_rng(7)
    x = 0.5 * CORNERS * [1.0, 1.5, 0.8] + rng.uniform(-0.15, 0.15, size=(8, 3))
    got = element_stiffness_values(x, np.arange(8)[None, :], E_MPA, NU).reshape(24, 24)
    want = reference_stiffness(x)
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-12 * np.abs(want).max())


def test_centre_gradients_reproduce_affine_fields_and_lie_between_the_gauss_points():
    """``centre_gradients`` (the plasticity's centre bounds) on distorted hexahedra, against two
    identities of the trilinear element that hold at any point: the gradients sum to zero and
    sum_a x_a (x) grad N_a = I (an affine field's gradient is reproduced); and, at xi = 0, the
    mean of the 8 Gauss points' gradients is exact for a parallelepiped (J constant)."""
    rng = np.random.default_rng(11)
    x = np.stack(
        [0.5 * CORNERS * [1.0, 1.5, 0.8] + rng.uniform(-0.15, 0.15, size=(8, 3)) for _ in range(5)]
    )
    hexes = np.arange(40).reshape(5, 8)
    got = centre_gradients(x.reshape(-1, 3), hexes)
    np.testing.assert_allclose(got.sum(axis=1), 0.0, atol=1e-12)
    identity = np.einsum("eai,eaj->eij", x, got)
    np.testing.assert_allclose(identity, np.broadcast_to(np.eye(3), (5, 3, 3)), atol=1e-12)
    box = (0.5 * CORNERS * [1.0, 1.5, 0.8]) @ np.array([[1, 0.2, 0], [0, 1, 0.1], [0, 0, 1]])
    grad, _ = shape_gradients(box, np.arange(8)[None, :])
    np.testing.assert_allclose(
        centre_gradients(box, np.arange(8)[None, :])[0], grad[0].mean(axis=0), atol=1e-12
    )


def test_pressure_on_a_flat_square_face_gives_a_quarter_of_the_force_at_each_corner():
    """Checked against statics: 2 MPa on a 3 mm x 3 mm face is 18 N along its normal, and a
    bilinear face with straight edges shares it equally between its four corners."""
    points = np.array([[0, 0, 0], [3, 0, 0], [3, 3, 0], [0, 3, 0]], dtype=float)
    force = pressure_load(points, np.array([[0, 1, 2, 3]]), 2.0)
    np.testing.assert_allclose(force, np.tile([0.0, 0.0, 4.5], (4, 1)), rtol=0, atol=1e-12)
