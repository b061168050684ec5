"""Sliding vectors of the head over the cup, per node and gait interval (docs/model.md §3.6).

Over interval k the head turns, relative to the cup, by the rotation Q_k = M_{k+1} M_k^T of
angle phi_k [rad] about the unit axis w_k (taken as fixed over the interval). At a fixed cup
surface point x [mm] the head surface then slides with velocity w_k x x throughout the interval,
so the sliding distance and unit direction are exactly

    L_ik = phi_k |w_k x x_i|            [mm]
    s_ik = (w_k x x_i) / |w_k x x_i|    [-]   (tangent to the sphere by construction)

The chord (Q_k - I) x (docs/model.md §10.5) follows a *material point of the head*, which
leaves x: its length is the chord, not the arc, and its direction is tilted by phi_k / 2.
Sliding is computed once per run on the unworn geometry, as in the paper ("based on the
original FE model geometry").
"""

import taichi as ti

from .runtime import REAL, ScalarsNK, TangentsNK, Vectors


@ti.func
def tangent_basis(n: ti.template()):
    """Two unit vectors spanning the tangent plane of the unit normal n (t1, t2, n right-handed)."""
    ref = ti.Vector([1.0, 0.0, 0.0], dt=REAL)
    if ti.abs(n[0]) > 0.9:
        ref = ti.Vector([0.0, 1.0, 0.0], dt=REAL)
    t1 = n.cross(ref).normalized()
    t2 = n.cross(t1)
    return t1, t2


@ti.kernel
def compute_sliding(
    point_mm: Vectors,
    normal: Vectors,
    axis: ti.types.ndarray(dtype=REAL, ndim=2),
    angle_rad: ti.types.ndarray(dtype=REAL, ndim=1),
    slide_mm: ScalarsNK,
    slide_dir: TangentsNK,
):
    """Sliding distance and direction of every node over every interval.

    Reads: point_mm, normal (B n) [mm], [-]; axis (B n_t, 3) [-]; angle_rad (B n_t) [rad]:
    each design's own kinematics, design d's interval k at d n_t + k.
    Writes: slide_mm (B n, n_t) [mm]; slide_dir (B n, n_t): the unit direction's components on
    the node's tangent basis (t1, t2) [-].
    """
    n_t = slide_mm.shape[1]
    n = slide_mm.shape[0] // (angle_rad.shape[0] // n_t)  # nodes per design
    for i, k in ti.ndrange(slide_mm.shape[0], n_t):
        x = point_mm[i]
        t1, t2 = tangent_basis(normal[i])
        q = (i // n) * n_t + k
        w = ti.Vector([axis[q, 0], axis[q, 1], axis[q, 2]], dt=REAL)
        velocity = w.cross(x)
        speed = velocity.norm()
        arc = angle_rad[q] * speed
        direction = ti.Vector.zero(REAL, 2)
        if speed > 1e-14 * x.norm():
            direction = ti.Vector([velocity.dot(t1), velocity.dot(t2)], dt=REAL) / speed
        else:
            arc = 0.0
        slide_mm[i, k] = arc
        slide_dir[i, k] = direction
