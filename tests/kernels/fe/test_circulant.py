"""The revolved mesh and its harmonic-by-harmonic solver (kernels/fe/circulant.py, issue #12).

Every check compares with something computed without the circulant code: SuperLU on the
assembled stiffness (K x = b to round-off, the same compliance columns), the geometry of the
sphere (areas, node positions), the Lame closed form and the cube-sphere mesh's own answer.
"""

import numpy as np
import pytest

from hipwear.kernels.fe.circulant import CirculantShell, NotRevolvedError, SurfaceCompliance
from hipwear.kernels.fe.hexmesh import (
    bearing_mesh_from_shell,
    build_hex_shell,
    contact_patches,
)
from hipwear.kernels.fe.solver import ShellStiffness

pytestmark = pytest.mark.usefixtures("taichi_arch")

A_MM, B_MM, E_MPA, NU = 14.04, 22.0, 500.0, 0.4


def _outer_fixed(shell):
    fixed = np.zeros(3 * shell.n_nodes, dtype=bool)
    fixed[(3 * shell.layer_nodes(shell.layers)[:, None] + np.arange(3)).ravel()] = True
    return fixed


@pytest.fixture(scope="module")
def shell():
    return build_hex_shell(A_MM, B_MM, 2.0, 2, 1.5, layout="revolved")


def test_the_revolved_layout_is_the_sphere_and_maps_onto_itself_under_the_rotation(shell):
    """Nodes on the sphere at the ring angles r (pi/2) / rings, the rim in z = 0; a rotation by
    2 pi / M maps the node set onto itself (the symmetry the solver uses); the consistent nodal
    areas sum to the faceted area, within 0.4% of 2 pi R^2 at 2 mm (0.03% at 0.5 mm)."""
    pts = shell.points_mm[: shell.n_surf]
    assert np.allclose(np.linalg.norm(pts, axis=1), A_MM, rtol=1e-12)
    rings, m_az = shell.rings, shell.azimuthal
    assert (rings, m_az) == (12, 48) and shell.n_surf == 1 + rings * m_az
    theta = np.arccos(np.clip(pts[1:, 2] / A_MM, -1.0, 1.0)).reshape(rings, m_az)
    assert np.allclose(theta, (np.arange(1, rings + 1) * 0.5 * np.pi / rings)[:, None])
    assert np.all(pts[-m_az:, 2] == 0.0)
    c, s = np.cos(2 * np.pi / m_az), np.sin(2 * np.pi / m_az)
    rot = pts @ np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]).T
    nearest = np.min(np.linalg.norm(rot[:, None] - pts[None], axis=2), axis=1)
    assert nearest.max() < 1e-9
    area = bearing_mesh_from_shell(shell).node_area_mm2.sum()
    assert area == pytest.approx(2 * np.pi * A_MM**2, rel=4e-3) and area < 2 * np.pi * A_MM**2
    tris = bearing_mesh_from_shell(shell).triangles
    assert np.all((tris[:, 0] != tris[:, 1]) & (tris[:, 1] != tris[:, 2]))  # no degenerate


@pytest.mark.parametrize("rim_symmetry", [False, True])
def test_harmonic_solve_equals_superlu_on_the_assembled_stiffness(shell, rim_symmetry):
    """The same K x = b through the harmonics and through SuperLU on the assembled matrix:
    equal to 1e-10, residual at round-off; also with u_z = 0 on the rim (the Lame test's)."""
    fixed = _outer_fixed(shell)
    if rim_symmetry:
        fixed[3 * shell.rim_nodes() + 2] = True
    ref = ShellStiffness(shell, E_MPA, NU, fixed, backend="superlu")
    circ = CirculantShell(shell, E_MPA, NU, fixed)
    assert circ.n_free == ref.n_free
    b = np.random.default_rng(3).standard_normal((ref.n_free, 4))
    x = circ.solve(b)
    x_ref = ref._lu.solve(b)
    assert np.abs(x - x_ref).max() <= 1e-10 * np.abs(x_ref).max()
    assert np.abs(ref.matrix @ x - b).max() <= 1e-10 * np.abs(b).max()
    assert np.allclose(circ.solve(b[:, 0]), x[:, 0], rtol=0.0, atol=1e-14 * np.abs(x).max())
    # the nodal path (ShellStiffness.solve_many): nodal forces, those on constrained dofs
    # ignored, zero displacement there, the same free-dof answer as SuperLU
    f = np.random.default_rng(4).standard_normal((3, shell.n_nodes, 3))
    u = circ.solve_nodal(f)
    free = ref.dof_index >= 0
    u_ref = ref._lu.solve(f.reshape(3, -1)[:, free].T).T
    assert np.abs(u.reshape(3, -1)[:, free] - u_ref).max() <= 1e-10 * np.abs(u_ref).max()
    assert np.all(u.reshape(3, -1)[:, ~free] == 0.0)
    assert circ.solve_nodal(f[:0]).shape == (0, shell.n_nodes, 3)


def test_the_surface_normal_solve_equals_superlu_on_the_nodal_forces(shell):
    """``solve_surface_normal`` (normal forces P_i n_i on the bearing surface, taken into the
    harmonics from the rings' rfft, no e_phi part, the pole through the axis, the displacements
    node-major) against SuperLU
    on the assembled K with the nodal forces f_i = P_i n_i: equal to 1e-10, the pole's force
    included; the sparse back end's version (nodal forces through ``solve_many``) too."""
    fixed = _outer_fixed(shell)
    ref = ShellStiffness(shell, E_MPA, NU, fixed, backend="superlu")
    circ = ShellStiffness(shell, E_MPA, NU, fixed)
    assert circ.backend == "circulant"
    normals = bearing_mesh_from_shell(shell).normals
    p = np.random.default_rng(5).random((3, shell.n_surf))
    f = np.zeros((3, shell.n_nodes, 3))
    f[:, : shell.n_surf] = p[:, :, None] * normals[None]
    free = ref.dof_index >= 0
    u_ref = ref._lu.solve(f.reshape(3, -1)[:, free].T).T
    for stiff in (circ, ref):
        u = stiff.solve_surface_normal(p, normals)  # node-major (n_nodes, m, 3)
        assert u.shape == (shell.n_nodes, 3, 3)
        u = u.transpose(1, 0, 2).reshape(3, -1)
        assert np.abs(u[:, free] - u_ref).max() <= 1e-10 * np.abs(u_ref).max()
    assert circ.solve_surface_normal(p[:0], normals).shape == (shell.n_nodes, 0, 3)


def test_a_constraint_that_breaks_the_symmetry_is_refused(shell):
    fixed = _outer_fixed(shell)
    on_plane = np.flatnonzero(np.abs(shell.points_mm[:, 0]) < 1e-9)
    fixed[3 * on_plane] = True  # u_x = 0 on x = 0: not the same around a ring
    with pytest.raises(NotRevolvedError, match="ring"):
        CirculantShell(shell, E_MPA, NU, fixed)
    with pytest.raises(NotRevolvedError, match="revolved"):
        CirculantShell(build_hex_shell(A_MM, B_MM, 2.0, 2, 1.5), E_MPA, NU, fixed)
    # an axis term with azimuthal harmonics above 1, which the products on harmonics 0 and 1
    # could not represent, is refused rather than applied wrongly
    op = CirculantShell(shell, E_MPA, NU, _outer_fixed(shell)).surface_compliance(
        bearing_mesh_from_shell(shell).normals
    )
    phi = 2.0 * np.pi * np.arange(op.azimuthal) / op.azimuthal
    bad = op.y + np.tile(np.cos(2.0 * phi), op.rings)[:, None] * np.abs(op.y).max()
    with pytest.raises(NotRevolvedError, match="harmonics 0 and 1"):
        SurfaceCompliance(op.g_m, bad, op.pole, op.s_inv, op.azimuthal)


def test_surface_compliance_equals_the_columns_of_the_sparse_solve(shell):
    """G from the harmonics (with the axis correction) against G_ij = n_i . K^-1 n_j solved
    column by column with SuperLU; symmetric; diagonal() is its diagonal; the float32 product
    is within 1e-6."""
    fixed = _outer_fixed(shell)
    op = CirculantShell(shell, E_MPA, NU, fixed).surface_compliance(shell.directions)
    nodes = np.arange(shell.n_surf)
    ref = ShellStiffness(shell, E_MPA, NU, fixed, backend="superlu").normal_compliance(
        nodes, shell.directions, nodes, shell.directions
    )
    g = op.dense()
    assert np.abs(g - ref).max() <= 1e-10 * np.abs(ref).max()
    assert np.abs(g - g.T).max() <= 1e-12 * np.abs(g).max()
    assert np.allclose(op.diagonal(), np.diag(ref), rtol=1e-10)
    p = np.random.default_rng(4).random((shell.n_surf, 3))
    assert np.allclose(
        op.apply(p, single=True), ref @ p, rtol=0.0, atol=1e-6 * np.abs(ref @ p).max()
    )


def test_contact_patches_are_at_most_an_element_wide_and_the_same_around_each_ring(shell):
    """Patch k_r consecutive nodes of ring r with k_r | M and k_r * (2 pi R sin theta_r / M)
    <= h = 2 pi R / M, k_r as large as that allows; the pole alone."""
    patch = contact_patches(shell)
    m_az = shell.azimuthal
    assert patch[0] == 0 and np.sum(patch == 0) == 1
    divisors = [k for k in range(1, m_az + 1) if m_az % k == 0]
    for r in range(shell.rings):
        ring = patch[1 + r * m_az : 1 + (r + 1) * m_az]
        k = m_az // len(np.unique(ring))
        sin_t = np.sin(0.5 * np.pi * (r + 1) / shell.rings)
        assert k in divisors and k * sin_t <= 1.0 + 1e-9
        assert all(d * sin_t > 1.0 + 1e-9 for d in divisors if d > k)
        assert np.all(np.bincount(ring - ring.min()) == k)
    cube = build_hex_shell(A_MM, B_MM, 2.0, 2, 1.5)
    assert np.array_equal(contact_patches(cube), np.arange(cube.n_surf))


def test_lame_closed_form_on_the_revolved_mesh():
    """The thick sphere under internal pressure (closed form in test_lame) on the revolved
    mesh: the mean bearing-surface displacement within 1.2% at 1 mm / 4 layers, where the
    cube-sphere is within 1.6% (a mesh-independent check of the wedges at the pole too)."""
    from hipwear.kernels.fe.elasticity import pressure_load
    from tests.kernels.fe.test_lame import P_MPA, exact_inner_displacement_mm

    for layout, tol in (("revolved", 0.012), ("cube_sphere", 0.016)):
        sh = build_hex_shell(A_MM, B_MM, 1.0, 4, 1.5, layout=layout)
        fixed = _outer_fixed(sh)
        fixed[3 * sh.rim_nodes() + 2] = True
        stiff = ShellStiffness(sh, E_MPA, NU, fixed)
        assert stiff.backend == ("circulant" if layout == "revolved" else stiff.backend)
        u = stiff.solve(pressure_load(sh.points_mm, sh.quads, P_MPA))
        ur = np.einsum("ij,ij->i", u[: sh.n_surf], sh.directions)
        assert ur.mean() == pytest.approx(exact_inner_displacement_mm(), rel=tol), layout
