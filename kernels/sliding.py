"""Sliding vectors of the head over the cup, per node and gait interval (MODEL.md §2).

Over interval k the head turns, relative to the cup, by the rotation Q_k = M_{k+1} M_k^T of
angle phi_k [rad] about the unit axis w_k. A cup surface point x [mm] sees the head surface pass
along a circular arc of length

    L_ik = phi_k |w_k x x_i|            [mm]

(the exact arc, not the chord), in the direction of the chord Q_k x_i - x_i projected on the
tangent plane, s_ik [-]. Sliding is computed once per run on the unworn geometry, as in the
paper ("based on the original FE model geometry").
"""


import taichi as ti

from .runtime import REAL


@ti.func
def rotated(x: ti.template(), axis: ti.template(), angle: REAL):
    """Rodrigues rotation of x about the unit axis by angle [rad]."""
    c, s = ti.cos(angle), ti.sin(angle)
    return x * c + axis.cross(x) * s + axis * axis.dot(x) * (1.0 - c)


@ti.kernel
def compute_sliding(
    point_mm: ti.template(),
    normal: ti.template(),
    axis: ti.types.ndarray(dtype=REAL, ndim=2),
    angle_rad: ti.types.ndarray(dtype=REAL, ndim=1),
    slide_mm: ti.template(),
    slide_dir: ti.template(),
):
    """Sliding distance and direction of every node over every interval.

    Reads: point_mm (n) [mm], normal (n) [-], axis (n_t, 3) [-], angle_rad (n_t) [rad].
    Writes: slide_mm (n_t, n) [mm], slide_dir (n_t, n) [-].
    """
    for k, i in slide_mm:
        x = point_mm[i]
        n = normal[i]
        w = ti.Vector([axis[k, 0], axis[k, 1], axis[k, 2]], dt=REAL)
        phi = angle_rad[k]
        arc = phi * w.cross(x).norm()
        chord = rotated(x, w, phi) - x
        tangential = chord - chord.dot(n) * n
        length = tangential.norm()
        direction = ti.Vector.zero(REAL, 3)
        if length > 1e-14 * x.norm():
            direction = tangential / length
        else:
            arc = 0.0
        slide_mm[k, i] = arc
        slide_dir[k, i] = direction
