"""Taichi kernels of the linear-elastic trilinear hexahedron (small strain, isotropic).

Element stiffness K^e_{ai,bj} = sum_g w_g det J_g [lambda dN_a/dx_i dN_b/dx_j
+ mu (dN_a/dx_j dN_b/dx_i + delta_ij grad N_a . grad N_b)], 2x2x2 Gauss, with the Lame constants
lambda = E nu / ((1 + nu)(1 - 2 nu)) and mu = E / (2 (1 + nu)) [MPa] from Young's modulus E [MPa]
and Poisson's ratio nu [-]. Node coordinates in [mm], so K is in [N/mm].

Consistent pressure load on a bilinear face: f_a = integral of p N_a n dA, with p [MPa] and the
face's area vector from the cross product of its tangents (2x2 Gauss), giving nodal forces [N].

Reference: Hughes, The Finite Element Method (2000), §3.6 (the B-matrix form written out).
"""

from typing import Any

import numpy as np
import taichi as ti

from hipwear.kernels.material import lame_constants
from hipwear.kernels.runtime import REAL

_GAUSS = 1.0 / np.sqrt(3.0)

# NumPy arrays passed to the kernels as external arrays: one compiled kernel per process (a
# template field argument compiles once per field, i.e. once per mesh); Any to mypy, which
# cannot read Taichi's type objects as types
_POINTS: Any = ti.types.ndarray(dtype=ti.types.vector(3, REAL), ndim=1)
_HEXES: Any = ti.types.ndarray(dtype=ti.types.vector(8, ti.i32), ndim=1)
_QUADS: Any = ti.types.ndarray(dtype=ti.types.vector(4, ti.i32), ndim=1)
_GRADS: Any = ti.types.ndarray(dtype=ti.types.vector(3, REAL), ndim=3)
_WEIGHTS: Any = ti.types.ndarray(dtype=REAL, ndim=2)
_VALUES: Any = ti.types.ndarray(dtype=REAL, ndim=1)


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
    points_mm: _POINTS,
    hexes: _HEXES,
    gauss: REAL,
    grad_per_mm: _GRADS,
    weight_mm3: _WEIGHTS,
):
    """Physical shape-function gradients and Gauss weights of every hexahedron.

    Reads: points_mm (n_nodes) [mm], hexes (n_e) 8 node indices.
    Writes: grad_per_mm (n_e, 8 Gauss points, 8 nodes) dN_a/dx [1/mm],
        weight_mm3 (n_e, 8) w_g det J_g [mm^3] (negative flags an inverted element).
    """
    for e, g in ti.ndrange(hexes.shape[0], 8):
        xi = trilinear_sign(g) * gauss
        jac = ti.Matrix.zero(REAL, 3, 3)
        for a in range(8):  # loops, not unrolled: compiled in a fraction of the time
            jac += points_mm[hexes[e][a]].outer_product(trilinear_derivative(a, xi))
        inv = jac.inverse()
        for a in range(8):
            grad_per_mm[e, g, a] = inv.transpose() @ trilinear_derivative(a, xi)
        weight_mm3[e, g] = jac.determinant()


@ti.func
def trilinear_derivative(a: ti.i32, xi: ti.template()) -> ti.types.vector(3, REAL):
    """dN_a/dxi (3,) of the trilinear shape function of node a at the local point xi."""
    s = trilinear_sign(a)
    fx = 1.0 + s[0] * xi[0]
    fy = 1.0 + s[1] * xi[1]
    fz = 1.0 + s[2] * xi[2]
    return ti.Vector([s[0] * fy * fz, s[1] * fx * fz, s[2] * fx * fy], REAL) * 0.125


@ti.kernel
def compute_element_stiffness(
    grad_per_mm: _GRADS,
    weight_mm3: _WEIGHTS,
    lame_lambda_mpa: REAL,
    lame_mu_mpa: REAL,
    stiffness_n_per_mm: _VALUES,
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
    points_mm: _POINTS,
    quads: _QUADS,
    pressure_mpa: REAL,
    gauss: REAL,
    force_n: _POINTS,
):
    """Consistent nodal forces of a uniform pressure on oriented bilinear faces.

    The force acts along each face's orientation normal (t_xi x t_eta), i.e. for the outward-
    oriented bearing-surface quads it pushes the polyethylene away from the head.

    Reads: points_mm [mm], quads (4 node indices), pressure_mpa [MPa].
    Writes: force_n (n_nodes) [N], cleared then scattered with atomic += (faces share nodes).
    """
    for i in range(force_n.shape[0]):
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


def element_stiffness_values(
    points_mm: np.ndarray, hexes: np.ndarray, elastic_modulus_mpa: float, poisson_ratio: float
) -> np.ndarray:
    """All element stiffness matrices, flattened (n_e * 576) [N/mm], computed by Taichi.

    Raises:
        ValueError: an element has a non-positive Jacobian at a Gauss point.
    """
    grad, wts = shape_gradients(points_mm, hexes)
    vals = np.empty(len(hexes) * 576)
    lam, mu = lame_constants(elastic_modulus_mpa, poisson_ratio)
    compute_element_stiffness(grad, wts, lam, mu, vals)
    return vals


def shape_gradients(points_mm: np.ndarray, hexes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Physical shape-function gradients (n_e, 8 Gauss points, 8 nodes, 3) [1/mm] and Gauss
    weights w_g det J_g (n_e, 8) [mm^3] of every hexahedron (``compute_shape_gradients``),
    for the Gauss-point work of ``kernels.fe.plasticity``.

    Raises:
        ValueError: an element has a non-positive Jacobian at a Gauss point.
    """
    n_e = len(hexes)
    grad, wts = np.empty((n_e, 8, 8, 3)), np.empty((n_e, 8))
    compute_shape_gradients(
        np.ascontiguousarray(points_mm, dtype=np.float64),
        np.ascontiguousarray(hexes, dtype=np.int32),
        _GAUSS,
        grad,
        wts,
    )
    if not np.all(wts > 0.0):
        bad = int(np.argmin(wts.min(axis=1)))
        raise ValueError(f"hexahedron {bad} has a non-positive Jacobian {wts[bad].min():.3g}")
    return grad, wts


def centre_gradients(points_mm: np.ndarray, hexes: np.ndarray) -> np.ndarray:
    """dN_a/dx (n_e, 8 nodes, 3) [1/mm] at each hexahedron's centre (xi = 0), in NumPy: there
    dN_a/dxi = s_a / 8, J = sum_a x_a (x) s_a / 8 and grad N_a = J^-T s_a / 8."""
    dxi = CORNER_SIGNS / 8.0  # (8, 3)
    jac = np.einsum("eai,aj->eij", points_mm[hexes], dxi)  # dx_i / dxi_j
    return np.linalg.solve(
        np.swapaxes(jac, 1, 2)[:, None], np.broadcast_to(dxi, (len(hexes), 8, 3))[..., None]
    )[..., 0]


def pressure_load(points_mm: np.ndarray, quads: np.ndarray, pressure_mpa: float) -> np.ndarray:
    """(n_nodes, 3) consistent nodal forces of uniform pressure on oriented quads [N]."""
    force = np.empty((len(points_mm), 3))
    compute_pressure_load(
        np.ascontiguousarray(points_mm, dtype=np.float64),
        np.ascontiguousarray(quads, dtype=np.int32),
        float(pressure_mpa),
        _GAUSS,
        force,
    )
    return force
