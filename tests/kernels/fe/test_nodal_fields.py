"""How Gauss-point values reach the nodes: the FE plasticity's nodal output fields (issue 31).

``ElasticPlasticShell.nodal_values`` extrapolates each hex's 8 Gauss-point values to its corners
by the trilinear interpolant through the Gauss points (at +-1/sqrt(3) in the element's
coordinates) and averages, at each node, over the hexes that share it;
``nodal_equivalent_plastic_strain`` (the ``equivalent_plastic_strain`` field of a result) clips
the extrapolation's undershoot at 0. Checked on two unit cubes side by side (12 nodes, the
shared face at x = 1) against hand-computed numbers:

1. a value constant in each hex (1 and 3): 1 and 3 at the unshared nodes, their average 2 on
   the shared face;
2. a unit value at one Gauss point only: the trilinear interpolant through the Gauss points is
   prod_d (1 + s_d t_d sqrt(3)) / 8 at the corner of signs t for the point of signs s, so
   ((1 + sqrt 3) / 2)^3 = 2.549 at the nearest corner, ((1 + sqrt 3)/2)^2 (1 - sqrt 3)/2 =
   -0.2732 along an edge, ((1 - sqrt 3) / 2)^3 = -0.0490 at the far corner (on the shared face
   here, so halved by the average with the other hex's 0), and the clip at 0 of the negative
   ones;
3. the strain of the bilinear displacement u = (1e-3 (y z + 2 z) x, 0, 0), which the trilinear
   elements hold exactly: eps_xx = 1e-3 (y z + 2 z) at every Gauss point (computed by the
   Gauss-point strain kernel, so the Gauss points' order is the one the return map uses), and,
   being bilinear, extrapolated to the exact nodal values 1e-3 (y z + 2 z).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from hipwear.kernels.fe.elasticity import CORNER_SIGNS
from hipwear.kernels.fe.hexmesh import HexShellMesh
from hipwear.kernels.fe.plasticity import ElasticPlasticShell, PlasticState, compute_gauss_strain
from hipwear.kernels.fe.solver import ShellStiffness

pytestmark = pytest.mark.usefixtures("taichi_arch")

E_MPA, NU, SY_MPA = 500.0, 0.4, 10.8
S3 = math.sqrt(3.0)


def _two_cubes():
    """Nodes on x in {0, 1, 2}, y, z in {0, 1}; hex corners in the trilinear order."""
    points = np.array([[x, y, z] for z in (0, 1) for y in (0, 1) for x in (0, 1, 2)], float)

    def node(x, y, z):
        return int(np.flatnonzero((points == [x, y, z]).all(axis=1))[0])

    hexes = np.array(
        [
            [node(x0 + (s[0] > 0), int(s[1] > 0), int(s[2] > 0)) for s in CORNER_SIGNS]
            for x0 in (0, 1)
        ]
    )
    mesh = HexShellMesh(
        points_mm=points,
        hexes=hexes,
        quads=np.zeros((0, 4), dtype=np.int64),
        directions=np.zeros((0, 3)),
        radii_mm=np.array([0.0, 1.0]),
        n_surf=0,
    )
    fixed = np.zeros(3 * len(points), dtype=bool)
    for i in np.flatnonzero(points[:, 0] == 0.0):
        fixed[3 * i : 3 * i + 3] = True
    shell = ElasticPlasticShell(ShellStiffness(mesh, E_MPA, NU, fixed), E_MPA, NU, SY_MPA)
    return points, hexes, shell


def _state(equivalent: np.ndarray) -> PlasticState:
    return PlasticState(np.zeros((*equivalent.shape, 6)), equivalent)


def test_values_constant_per_hex_average_on_the_shared_face():
    points, _, shell = _two_cubes()
    alpha = np.repeat([[1e-3], [3e-3]], 8, axis=1)
    expected = np.select([points[:, 0] == 0, points[:, 0] == 1], [1e-3, 2e-3], 3e-3)
    np.testing.assert_allclose(shell.nodal_equivalent_plastic_strain(_state(alpha)), expected,
                               rtol=1e-12)  # fmt: skip
    np.testing.assert_allclose(shell.nodal_values(alpha), expected, rtol=1e-12)


def test_one_gauss_point_extrapolates_with_the_trilinear_weights_and_clips_at_zero():
    points, hexes, shell = _two_cubes()
    values = np.zeros((2, 8))
    g = 6  # signs (+, +, +): the Gauss point nearest the corner (2, 1, 1) of the second hex
    values[1, g] = 1.0
    near, far = (1 + S3) / 2, (1 - S3) / 2
    expected = np.zeros(len(points))
    for a, node in enumerate(hexes[1]):
        n_plus = int(np.sum(CORNER_SIGNS[a] == CORNER_SIGNS[g]))  # axes on the point's side
        expected[node] = near**n_plus * far ** (3 - n_plus)
    expected[points[:, 0] == 1] /= 2.0  # shared with the first hex, which contributes 0
    nodal = shell.nodal_values(values)
    np.testing.assert_allclose(nodal, expected, rtol=1e-12, atol=1e-15)
    assert nodal[np.flatnonzero((points == [2, 1, 1]).all(axis=1))[0]] == pytest.approx(
        ((1 + S3) / 2) ** 3, rel=1e-12
    )
    assert nodal.min() < 0.0  # the undershoot exists, and the plastic-strain field clips it
    eq = shell.nodal_equivalent_plastic_strain(_state(values))
    np.testing.assert_allclose(eq, np.maximum(expected, 0.0), rtol=1e-12, atol=1e-15)


def test_the_strain_of_a_bilinear_displacement_reaches_the_nodes_exactly():
    points, hexes, shell = _two_cubes()
    x, y, z = points.T
    u = np.zeros((len(points), 3))
    u[:, 0] = 1e-3 * (y * z + 2 * z) * x  # eps_xx = d u_x / d x = 1e-3 (y z + 2 z)
    strain = np.zeros((2, 8, 6))
    compute_gauss_strain(u, shell._hexes, shell._grad, strain)
    nodal = shell.nodal_values(strain[:, :, 0])
    np.testing.assert_allclose(nodal, 1e-3 * (y * z + 2 * z), rtol=1e-10, atol=1e-16)
