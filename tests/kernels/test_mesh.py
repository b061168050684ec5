"""Bearing-surface mesh: node count, topology, orientation, and area convergence."""

from __future__ import annotations

import numpy as np
import pytest

from hipwear.kernels.mesh import build_hemisphere_mesh

R = 14.04


def min_angle_deg(mesh):
    p, t = mesh.points_mm, mesh.triangles
    a, b, c = p[t[:, 0]], p[t[:, 1]], p[t[:, 2]]
    angles = []
    for u, v, w in ((a, b, c), (b, c, a), (c, a, b)):
        e1, e2 = v - u, w - u
        cos = (
            np.einsum("ij,ij->i", e1, e2) / np.linalg.norm(e1, axis=1) / np.linalg.norm(e2, axis=1)
        )
        angles.append(np.degrees(np.arccos(np.clip(cos, -1, 1))))
    return float(np.min(angles))


@pytest.mark.parametrize("n", [50, 500, 5000, 20000])
def test_node_count_is_close_to_the_target(n):
    mesh = build_hemisphere_mesh(R, n, 8.0)
    assert abs(mesh.n_nodes - n) <= 0.06 * n


def test_mesh_is_a_disc_with_outward_triangles():
    mesh = build_hemisphere_mesh(R, 3000, 8.0)
    edges = np.sort(mesh.triangles[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1)
    n_edges = len(np.unique(edges, axis=0))
    assert mesh.n_nodes - n_edges + mesh.n_triangles == 1  # Euler characteristic of a disc
    p, t = mesh.points_mm, mesh.triangles
    face_normal = np.cross(p[t[:, 1]] - p[t[:, 0]], p[t[:, 2]] - p[t[:, 0]])
    assert np.all(np.einsum("ij,ij->i", face_normal, p[t].mean(axis=1)) > 0)
    np.testing.assert_allclose(np.linalg.norm(p, axis=1), R, rtol=1e-12)
    np.testing.assert_allclose(mesh.normals, p / R, atol=1e-12)


def test_no_sliver_triangles_at_the_pole_under_refinement():
    """Quasi-uniform: the smallest angle stays bounded as the mesh is refined (a latitude-
    longitude grid would give slivers at the pole)."""
    for n in (500, 5000, 50000):
        assert min_angle_deg(build_hemisphere_mesh(R, n, 8.0)) > 20.0


def test_nodal_areas_converge_to_the_hemisphere_area_at_second_order():
    exact = 2 * np.pi * R**2
    errors, spacings = [], []
    for n in (500, 2000, 8000, 32000):
        mesh = build_hemisphere_mesh(R, n, 8.0)
        errors.append(abs(mesh.node_area_mm2.sum() - exact) / exact)
        spacings.append(np.sqrt(exact / mesh.n_nodes))
    order = np.polyfit(np.log(spacings), np.log(errors), 1)[0]
    assert order == pytest.approx(2.0, abs=0.25)
    assert errors[2] < 2e-4
