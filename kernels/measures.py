"""Scalar measures of the nodal state for the time series: volumes and maxima, per design.

Volumes integrate depth over the unworn bearing surface with the nodal areas,
V = sum_i delta_i A_i [mm^3] (the paper's "integrate depths over the bearing surface"; the
exact radial-shell volume differs by O(delta/R_c), about 1% at 0.2 mm on a 14 mm cup).
"""

import taichi as ti

from .runtime import REAL, Scalars, ScalarsKN

N_MEASURES = 6  # wear volume, creep volume, max penetration, max wear, max creep, peak pressure


@ti.kernel
def reduce_measures(
    area_mm2: Scalars,
    wear_mm: Scalars,
    creep_mm: Scalars,
    pressure_mpa: ScalarsKN,
    block: ti.i32,
    out: ti.types.ndarray(dtype=REAL, ndim=1),
):
    """Wear and creep volumes [mm^3], max penetration, wear, creep [mm], peak pressure [MPa]
    of each design of the batch.

    Reads: area_mm2, wear_mm, creep_mm (B n); pressure_mpa (n_t, B n).
    Writes: out (B 6): design d's six measures at 6 d ... 6 d + 5 (B = 1: the six).
    """
    for c in range(out.shape[0]):
        out[c] = 0.0
    n_designs = out.shape[0] // N_MEASURES
    n = area_mm2.shape[0] // n_designs  # nodes per design
    n_t = pressure_mpa.shape[0]
    n_blocks = (n + block - 1) // block
    for d, b in ti.ndrange(n_designs, n_blocks):
        v_w, v_c, m_h, m_w, m_c = 0.0, 0.0, 0.0, 0.0, 0.0
        for j in range(block):
            i = b * block + j
            if i < n:
                g = d * n + i
                w, c = wear_mm[g], creep_mm[g]
                v_w += w * area_mm2[g]
                v_c += c * area_mm2[g]
                m_h = ti.max(m_h, w + c)
                m_w = ti.max(m_w, w)
                m_c = ti.max(m_c, c)
        o = d * N_MEASURES
        out[o + 0] += v_w  # atomic sums and maxima: one per block
        out[o + 1] += v_c
        ti.atomic_max(out[o + 2], m_h)
        ti.atomic_max(out[o + 3], m_w)
        ti.atomic_max(out[o + 4], m_c)
    # peak pressure: along the rows of the (n_t, B n) pressure, so reads are contiguous
    for d, k, b in ti.ndrange(n_designs, n_t, n_blocks):
        m_p = 0.0
        for j in range(block):
            i = b * block + j
            if i < n:
                m_p = ti.max(m_p, pressure_mpa[k, d * n + i])
        ti.atomic_max(out[d * N_MEASURES + 5], m_p)
