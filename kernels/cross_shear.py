"""Cross-shear ratio (CSR) per node over one gait cycle (MODEL.md §4, the paper's Eq. 3).

Frictional work of interval k at node i is w_ik = p~_ik L_ik (pressure [MPa] times sliding
distance [mm]; the paper drops the friction coefficient, which cancels in the ratio). With the
unit sliding direction s_ik in the tangent plane, the work tensor is

    T_i = sum_k w_ik s_ik s_ik^T          (2 x 2 in the tangent plane)

The principal molecular orientation (PMO) is its top eigenvector; work resolved along it is
lambda_max and across it lambda_min (cos^2/sin^2 resolution), so

    CSR_i = lambda_min / (lambda_min + lambda_max)     in [0, 1/2]   [-]

Linear sliding gives 0, circular sliding 1/2. ``interval_value`` gives the interval pressure p~:
the mean of both ends (trapezoid) or the start value. ``node_cross_shear`` is called by the wear
kernel (``kernels.wear.compute_wear``), which needs the CSR of the same node and cycle, so the
pressure and sliding of a node are read in one pass.
"""

import taichi as ti

from .runtime import REAL

#: Codes of ``schedule.interval_pressure`` inside kernels.
INTERVAL_RULES = {"trapezoid": 0, "start": 1}


@ti.func
def interval_value(rule: ti.i32, start: REAL, end: REAL) -> REAL:
    """Value over an interval from its two ends: trapezoid (rule 0) or start (rule 1)."""
    out = start
    if rule == 0:
        out = 0.5 * (start + end)
    return out


@ti.func
def tangent_basis(n: ti.template()):
    """Two unit vectors spanning the tangent plane of the unit normal n."""
    ref = ti.Vector([1.0, 0.0, 0.0], dt=REAL)
    if ti.abs(n[0]) > 0.9:
        ref = ti.Vector([0.0, 1.0, 0.0], dt=REAL)
    t1 = n.cross(ref).normalized()
    t2 = n.cross(t1)
    return t1, t2


@ti.func
def cross_shear_ratio(txx: REAL, tyy: REAL, txy: REAL) -> REAL:
    """lambda_min / (lambda_min + lambda_max) of the 2x2 tensor [[txx, txy], [txy, tyy]]."""
    trace = txx + tyy
    csr = 0.0
    if trace > 0.0:
        root = ti.sqrt((txx - tyy) * (txx - tyy) + 4.0 * txy * txy)
        lam_min = ti.max(0.5 * (trace - root), 0.0)
        csr = lam_min / trace
    return csr


@ti.func
def node_cross_shear(
    i: ti.i32,
    normal: ti.template(),
    pressure_mpa: ti.template(),
    slide_mm: ti.template(),
    slide_dir: ti.template(),
    rule: ti.i32,
) -> REAL:
    """CSR of node i from one cycle of its pressure and sliding [-]."""
    n_t = pressure_mpa.shape[0]
    t1, t2 = tangent_basis(normal[i])
    txx, tyy, txy = 0.0, 0.0, 0.0
    for k in range(n_t):
        p = interval_value(rule, pressure_mpa[k, i], pressure_mpa[(k + 1) % n_t, i])
        w = p * slide_mm[k, i]
        a = slide_dir[k, i].dot(t1)
        b = slide_dir[k, i].dot(t2)
        txx += w * a * a
        tyy += w * b * b
        txy += w * a * b
    return cross_shear_ratio(txx, tyy, txy)
