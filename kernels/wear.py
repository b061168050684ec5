"""Wear depth per cycle and its accumulation (docs/model.md §4.2-4.5, the paper's Eqs. 4 and 8).

Contact-area law (default): the wear coefficient depends on cross-shear only,

    C(CSR) = scale (a + b CSR)^n,   a = 8.5e-5, b = 9.3, n = 0.15, scale = 1e-9     [-]

and the wear depth per cycle is C times the sliding distance while in contact,

    delta_w,i = C(CSR_i) sum_k chi~_ik L_ik                                       [mm]

where chi~_ik is the interval's contact state (1 in contact, 0 open; trapezoid or start value).
Pressure decides only *where* there is contact. Archard law (Bevill et al. 2005 style):

    delta_w,i = k sum_k p~_ik L_ik,   k [mm^3/(N mm)]                              [mm]

The depth of one representative cycle is multiplied by the cycles of the update interval, so a
5 Mc run adds ~30 increments, never 5e6 (STYLE.md §2.8).
"""

import taichi as ti

from .cross_shear import interval_value, node_cross_shear
from .runtime import REAL, Scalars, ScalarsKN, ScalarsNK, TangentsNK

WEAR_LAWS = {"contact_area": 0, "archard": 1}


@ti.func
def wear_coefficient(csr: REAL, offset: REAL, slope: REAL, exponent: REAL, scale: REAL) -> REAL:
    """C(CSR) = scale (offset + slope CSR)^exponent [-]."""
    return scale * ti.pow(offset + slope * csr, exponent)


@ti.kernel
def compute_wear(
    pressure_mpa: ScalarsKN,
    slide_mm: ScalarsNK,
    slide_dir: TangentsNK,
    rule: ti.i32,
    law: ti.i32,
    csr_offset: REAL,
    csr_slope: REAL,
    csr_exponent: REAL,
    csr_scale: REAL,
    archard_mm3_per_nmm: REAL,
    cycles: REAL,
    cross_shear: Scalars,
    wear_per_cycle_mm: Scalars,
    mean_pressure_mpa: Scalars,
    wear_mm: Scalars,
):
    """Cross-shear, wear depth of one cycle, and ``cycles`` cycles of it accumulated.

    Reads: pressure_mpa (n_t, n); slide_mm, slide_dir (n, n_t).
    Writes: cross_shear (n) [-], wear_per_cycle_mm (n) [mm/cycle], mean_pressure_mpa (n)
    [MPa] (for creep); adds wear_per_cycle_mm * cycles to wear_mm (n) [mm].
    """
    n_t = pressure_mpa.shape[0]
    for i in range(wear_mm.shape[0]):
        csr = node_cross_shear(i, pressure_mpa, slide_mm, slide_dir, rule)
        sliding_in_contact = 0.0
        work = 0.0
        p_sum = 0.0
        for k in range(n_t):
            p0 = pressure_mpa[k, i]
            p1 = pressure_mpa[(k + 1) % n_t, i]
            chi = interval_value(rule, ti.cast(p0 > 0.0, REAL), ti.cast(p1 > 0.0, REAL))
            sliding_in_contact += chi * slide_mm[i, k]
            work += interval_value(rule, p0, p1) * slide_mm[i, k]
            p_sum += p0
        depth = 0.0
        if law == 0:
            c = wear_coefficient(csr, csr_offset, csr_slope, csr_exponent, csr_scale)
            depth = c * sliding_in_contact
        else:
            depth = archard_mm3_per_nmm * work
        cross_shear[i] = csr
        wear_per_cycle_mm[i] = depth
        mean_pressure_mpa[i] = p_sum / n_t
        wear_mm[i] += depth * cycles
