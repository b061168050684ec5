"""Sliding vectors of the head over the cup, per node and gait interval (MODEL.md §2).

Over interval k the head turns, relative to the cup, by the rotation Q_k = M_{k+1} M_k^T of
angle phi_k [rad] about the unit axis w_k (taken as fixed over the interval). At a fixed cup
surface point x [mm] the head surface then slides with velocity w_k x x throughout the interval,
so the sliding distance and unit direction are exactly

    L_ik = phi_k |w_k x x_i|            [mm]
    s_ik = (w_k x x_i) / |w_k x x_i|    [-]   (tangent to the sphere by construction)

MODEL.md's chord (Q_k - I) x follows a *material point of the head*, which leaves x: its length
is the chord, not the arc, and its direction is tilted by phi_k / 2. Sliding is computed once per
run on the unworn geometry, as in the paper ("based on the original FE model geometry").
"""

import taichi as ti

from .runtime import REAL, ScalarsKN, Vectors, VectorsKN


@ti.kernel
def compute_sliding(
    point_mm: Vectors,
    axis: ti.types.ndarray(dtype=REAL, ndim=2),
    angle_rad: ti.types.ndarray(dtype=REAL, ndim=1),
    slide_mm: ScalarsKN,
    slide_dir: VectorsKN,
):
    """Sliding distance and direction of every node over every interval.

    Reads: point_mm (n) [mm], axis (n_t, 3) [-], angle_rad (n_t) [rad].
    Writes: slide_mm (n_t, n) [mm], slide_dir (n_t, n) [-].
    """
    for k, i in ti.ndrange(slide_mm.shape[0], slide_mm.shape[1]):
        x = point_mm[i]
        w = ti.Vector([axis[k, 0], axis[k, 1], axis[k, 2]], dt=REAL)
        velocity = w.cross(x)
        speed = velocity.norm()
        arc = angle_rad[k] * speed
        direction = ti.Vector.zero(REAL, 3)
        if speed > 1e-14 * x.norm():
            direction = velocity / speed
        else:
            arc = 0.0
        slide_mm[k, i] = arc
        slide_dir[k, i] = direction
