"""The structured hex mesh of the PE shell and its bearing-surface ``BearingMesh``."""

import numpy as np
import pytest

from hipwear.kernels.fe.hexmesh import bearing_mesh_from_shell, build_hex_shell, layer_radii

pytestmark = pytest.mark.usefixtures("taichi_arch")


def test_layer_radii_are_graded_from_bearing_to_outer_surface():
    r = layer_radii(14.04, 22.0, 4, 1.5)
    t = np.diff(r)
    assert r[0] == 14.04 and np.isclose(r[-1], 22.0)
    assert np.isclose(t[-1] / t[0], 1.5) and np.all(np.diff(t) > 0)


def test_bearing_surface_covers_the_hemisphere_with_outward_quads():
    shell = build_hex_shell(14.04, 22.0, 0.5, 4, 1.5)
    mesh = bearing_mesh_from_shell(shell)
    r = np.linalg.norm(mesh.points_mm, axis=1)
    np.testing.assert_allclose(r, 14.04, rtol=1e-12)
    assert mesh.points_mm[:, 2].min() == 0.0
    # faceted area converges to 2 pi R^2 from below at second order
    assert abs(mesh.node_area_mm2.sum() / (2 * np.pi * 14.04**2) - 1.0) < 2e-3
    p = mesh.points_mm[mesh.triangles]
    nrm = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    assert np.all(np.einsum("ij,ij->i", nrm, p.sum(axis=1)) > 0.0)
    corners = mesh.points_mm[shell.quads]
    edges = np.linalg.norm(np.diff(corners, axis=1, append=corners[:, :1]), axis=2)
    assert edges.max() <= 0.5 * 1.05 and edges.max() / edges.min() < 1.5
    assert shell.n_elements == 4 * len(shell.quads)
