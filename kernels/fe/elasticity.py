"""Taichi kernels of the linear-elastic trilinear hexahedron (small strain, isotropic).

Element stiffness K^e_{ai,bj} = sum_g w_g det J_g [lambda dN_a/dx_i dN_b/dx_j
+ mu (dN_a/dx_j dN_b/dx_i + delta_ij grad N_a . grad N_b)], 2x2x2 Gauss, with the Lame constants
lambda = E nu / ((1 + nu)(1 - 2 nu)) and mu = E / (2 (1 + nu)) [MPa] from Young's modulus E [MPa]
and Poisson's ratio nu [-]. Node coordinates in [mm], so K is in [N/mm].

Consistent pressure load on a bilinear face: f_a = integral of p N_a n dA, with p [MPa] and the
face's area vector from the cross product of its tangents (2x2 Gauss), giving nodal forces [N].

Reference: Hughes, The Finite Element Method (2000), §3.6 (the B-matrix form written out).
"""

import numpy as np
import taichi as ti

from hipwear.kernels.material import lame_constants
from hipwear.kernels.runtime import REAL

_GAUSS = 1.0 / np.sqrt(3.0)


#: corner signs of the 8 hex nodes in the trilinear ordering, one row per axis (xi, eta,
#: zeta): ``trilinear_sign`` in the kernels, ``CORNER_SIGNS`` (8, 3) in NumPy
_CORNER_SIGNS = (
    (-1, 1, 1, -1, -1, 1, 1, -1),
    (-1, -1, 1, 1, -1, -1, 1, 1),
    (-1, -1, -1, -1, 1, 1, 1, 1),
)
CORNER_SIGNS = np.array(_CORNER_SIGNS, dtype=np.float64).T


@ti.func
def trilinear_sign(a: ti.i32) -> ti.types.vector(3, ti.i32):
    """Corner signs (xi, eta, zeta) of hex node a in the trilinear ordering."""
    sx = ti.Vector(_CORNER_SIGNS[0])
    sy = ti.Vector(_CORNER_SIGNS[1])
    sz = ti.Vector(_CORNER_SIGNS[2])
    return ti.Vector([sx[a], sy[a], sz[a]])


@ti.kernel
def compute_shape_gradients(
    points_mm: ti.template(),
    hexes: ti.template(),
    gauss: REAL,
    grad_per_mm: ti.template(),
    weight_mm3: ti.template(),
):
    """Physical shape-function gradients and Gauss weights of every hexahedron.

    Reads: points_mm (n_nodes) [mm], hexes (n_e) 8 node indices.
    Writes: grad_per_mm (n_e, 8 Gauss points, 8 nodes) dN_a/dx [1/mm],
        weight_mm3 (n_e, 8) w_g det J_g [mm^3] (negative flags an inverted element).
    """
    for e, g in ti.ndrange(hexes.shape[0], 8):
        sg = trilinear_sign(g)
        xi = ti.Vector([sg[0] * gauss, sg[1] * gauss, sg[2] * gauss])
        jac = ti.Matrix.zero(REAL, 3, 3)
        dn = ti.Matrix.zero(REAL, 8, 3)
        for a in ti.static(range(8)):
            s = trilinear_sign(a)
            fx = 1.0 + s[0] * xi[0]
            fy = 1.0 + s[1] * xi[1]
            fz = 1.0 + s[2] * xi[2]
            d = ti.Vector([s[0] * fy * fz, s[1] * fx * fz, s[2] * fx * fy]) * 0.125
            x = points_mm[hexes[e][a]]
            for i in ti.static(range(3)):
                dn[a, i] = d[i]
                for j in ti.static(range(3)):
                    jac[i, j] += x[i] * d[j]
        det = jac.determinant()
        inv = jac.inverse()
        for a in ti.static(range(8)):
            for i in ti.static(range(3)):
                v = 0.0
                for j in ti.static(range(3)):
                    v += dn[a, j] * inv[j, i]
                grad_per_mm[e, g, a][i] = v
        weight_mm3[e, g] = det


@ti.kernel
def compute_element_stiffness(
    grad_per_mm: ti.template(),
    weight_mm3: ti.template(),
    lame_lambda_mpa: REAL,
    lame_mu_mpa: REAL,
    stiffness_n_per_mm: ti.template(),
):
    """24 x 24 element stiffness of every hexahedron, one 3 x 3 node-pair block per thread.

    Reads: grad_per_mm, weight_mm3 (from ``compute_shape_gradients``).
    Writes: stiffness_n_per_mm (n_e * 576) [N/mm], entry e*576 + (3a+i)*24 + 3b+j.
    """
    for e, a, b in ti.ndrange(grad_per_mm.shape[0], 8, 8):
        blk = ti.Matrix.zero(REAL, 3, 3)
        for g in range(8):
            ga = grad_per_mm[e, g, a]
            gb = grad_per_mm[e, g, b]
            w = weight_mm3[e, g]
            dot = ga.dot(gb)
            for i in ti.static(range(3)):
                for j in ti.static(range(3)):
                    v = lame_lambda_mpa * ga[i] * gb[j] + lame_mu_mpa * ga[j] * gb[i]
                    if i == j:
                        v += lame_mu_mpa * dot
                    blk[i, j] += w * v
        base = e * 576 + (3 * a) * 24 + 3 * b
        for i in ti.static(range(3)):
            for j in ti.static(range(3)):
                stiffness_n_per_mm[base + i * 24 + j] = blk[i, j]


@ti.kernel
def compute_pressure_load(
    points_mm: ti.template(),
    quads: ti.template(),
    pressure_mpa: REAL,
    gauss: REAL,
    force_n: ti.template(),
):
    """Consistent nodal forces of a uniform pressure on oriented bilinear faces.

    The force acts along each face's orientation normal (t_xi x t_eta), i.e. for the outward-
    oriented bearing-surface quads it pushes the polyethylene away from the head.

    Reads: points_mm [mm], quads (4 node indices), pressure_mpa [MPa].
    Writes: force_n (n_nodes) [N], cleared then scattered with atomic += (faces share nodes).
    """
    for i in force_n:
        force_n[i] = ti.Vector.zero(REAL, 3)
    for q, g in ti.ndrange(quads.shape[0], 4):
        sxi = ti.Vector([-1.0, 1.0, 1.0, -1.0])
        seta = ti.Vector([-1.0, -1.0, 1.0, 1.0])
        xi = gauss * (1.0 if g % 2 else -1.0)
        eta = gauss * (1.0 if g // 2 else -1.0)
        t1 = ti.Vector.zero(REAL, 3)
        t2 = ti.Vector.zero(REAL, 3)
        for a in ti.static(range(4)):
            x = points_mm[quads[q][a]]
            t1 += 0.25 * sxi[a] * (1.0 + eta * seta[a]) * x
            t2 += 0.25 * seta[a] * (1.0 + xi * sxi[a]) * x
        area_vec = t1.cross(t2)
        for a in ti.static(range(4)):
            shape = 0.25 * (1.0 + xi * sxi[a]) * (1.0 + eta * seta[a])
            force_n[quads[q][a]] += pressure_mpa * shape * area_vec  # atomic: shared nodes


class _Scratch:
    """Temporary fields in their own SNode tree, destroyed on exit (set-up work only)."""

    def __enter__(self):
        self._fb = ti.FieldsBuilder()
        self._tree = None
        return self

    def vector(self, n: int, dtype, shape):
        f = ti.Vector.field(n, dtype)
        self._fb.dense(_axes(len(shape)), shape).place(f)
        return f

    def scalar(self, dtype, shape):
        f = ti.field(dtype)
        self._fb.dense(_axes(len(shape)), shape).place(f)
        return f

    def finalize(self):
        self._tree = self._fb.finalize()

    def __exit__(self, *exc):
        if self._tree is not None:
            self._tree.destroy()
        return False


def _axes(n: int):
    return (ti.i, ti.ij, ti.ijk, ti.ijkl)[n - 1]


def element_stiffness_values(
    points_mm: np.ndarray, hexes: np.ndarray, elastic_modulus_mpa: float, poisson_ratio: float
) -> np.ndarray:
    """All element stiffness matrices, flattened (n_e * 576) [N/mm], computed by Taichi.

    Raises:
        ValueError: an element has a non-positive Jacobian at a Gauss point.
    """
    with _Scratch() as s:
        vals = s.scalar(REAL, (len(hexes) * 576,))
        grad, wts = _gradients(s, points_mm, hexes)
        lam, mu = lame_constants(elastic_modulus_mpa, poisson_ratio)
        compute_element_stiffness(grad, wts, lam, mu, vals)
        return vals.to_numpy()


def shape_gradients(points_mm: np.ndarray, hexes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Physical shape-function gradients (n_e, 8 Gauss points, 8 nodes, 3) [1/mm] and Gauss
    weights w_g det J_g (n_e, 8) [mm^3] of every hexahedron (``compute_shape_gradients``),
    for the Gauss-point work of ``kernels.fe.plasticity``.

    Raises:
        ValueError: an element has a non-positive Jacobian at a Gauss point.
    """
    with _Scratch() as s:
        grad, wts = _gradients(s, points_mm, hexes)
        return grad.to_numpy(), wts.to_numpy()


def centre_gradients(points_mm: np.ndarray, hexes: np.ndarray) -> np.ndarray:
    """dN_a/dx (n_e, 8 nodes, 3) [1/mm] at each hexahedron's centre (xi = 0), in NumPy: there
    dN_a/dxi = s_a / 8, J = sum_a x_a (x) s_a / 8 and grad N_a = J^-T s_a / 8."""
    dxi = CORNER_SIGNS / 8.0  # (8, 3)
    jac = np.einsum("eai,aj->eij", points_mm[hexes], dxi)  # dx_i / dxi_j
    return np.linalg.solve(
        np.swapaxes(jac, 1, 2)[:, None], np.broadcast_to(dxi, (len(hexes), 8, 3))[..., None]
    )[..., 0]


def _gradients(s: _Scratch, points_mm: np.ndarray, hexes: np.ndarray):
    """Shape gradients and Gauss weights in ndarrays of the scratch ``s`` (finalised here),
    with every element's Jacobian checked positive."""
    n_e = len(hexes)
    pts = s.vector(3, REAL, (len(points_mm),))
    hx = s.vector(8, ti.i32, (n_e,))
    grad = s.vector(3, REAL, (n_e, 8, 8))
    wts = s.scalar(REAL, (n_e, 8))
    s.finalize()
    pts.from_numpy(np.ascontiguousarray(points_mm, dtype=np.float64))
    hx.from_numpy(np.ascontiguousarray(hexes, dtype=np.int32))
    compute_shape_gradients(pts, hx, _GAUSS, grad, wts)
    det = wts.to_numpy()
    if not np.all(det > 0.0):
        bad = int(np.argmin(det.min(axis=1)))
        raise ValueError(f"hexahedron {bad} has a non-positive Jacobian {det[bad].min():.3g}")
    return grad, wts


def pressure_load(points_mm: np.ndarray, quads: np.ndarray, pressure_mpa: float) -> np.ndarray:
    """(n_nodes, 3) consistent nodal forces of uniform pressure on oriented quads [N]."""
    with _Scratch() as s:
        pts = s.vector(3, REAL, (len(points_mm),))
        qd = s.vector(4, ti.i32, (len(quads),))
        force = s.vector(3, REAL, (len(points_mm),))
        s.finalize()
        pts.from_numpy(np.ascontiguousarray(points_mm, dtype=np.float64))
        qd.from_numpy(np.ascontiguousarray(quads, dtype=np.int32))
        compute_pressure_load(pts, qd, float(pressure_mpa), _GAUSS, force)
        return force.to_numpy()
