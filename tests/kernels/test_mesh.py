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
    """Checked against 2 pi R^2: measured errors -3.1e-3, -7.7e-4, -1.9e-4, -4.8e-5 at 500 to
    32000 nodes (order 2.0); a 5% slip in a triangle or nodal area fails both assertions."""
    exact = 2 * np.pi * R**2
    errors, spacings = [], []
    for n in (500, 2000, 8000, 32000):
        mesh = build_hemisphere_mesh(R, n, 8.0)
        errors.append(abs(mesh.node_area_mm2.sum() - exact) / exact)
        spacings.append(np.sqrt(exact / mesh.n_nodes))
    order = np.polyfit(np.log(spacings), np.log(errors), 1)[0]
    assert order == pytest.approx(2.0, abs=0.25)
    assert errors[2] < 2e-4


def test_every_node_carries_the_cups_thickness_and_lies_on_its_radius():
    """Checked against the job: a 28 mm head with 0.04 mm clearance in a 44 mm cup gives
    R_c = 14.04 mm and d = 22 - 14.04 = 7.96 mm behind every node (docs/model.md §2)."""
    from hipwear.schemas import JobSpec

    inputs = JobSpec().to_kernel_inputs()
    mesh = build_hemisphere_mesh(inputs.cup_radius_mm, 500, inputs.thickness_mm)
    np.testing.assert_allclose(mesh.thickness_mm, 22.0 - 14.04, rtol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(mesh.points_mm, axis=1), 14.04, rtol=1e-12)
    assert mesh.radius_mm == pytest.approx(14.04, rel=1e-12)
    assert mesh.points_mm[:, 2].min() == pytest.approx(0.0, abs=1e-12)  # rim at z = 0
