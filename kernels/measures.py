"""Scalar measures of the nodal state for the time series: volumes and maxima.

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
    """Wear and creep volumes [mm^3], max penetration, wear, creep [mm], peak pressure [MPa].

    Reads: area_mm2, wear_mm, creep_mm (n); pressure_mpa (n_t, n). Writes: out (6).
    """
    for c in range(out.shape[0]):
        out[c] = 0.0
    n = area_mm2.shape[0]
    n_t = pressure_mpa.shape[0]
    n_blocks = (n + block - 1) // block
    for b in range(n_blocks):
        v_w, v_c, m_h, m_w, m_c = 0.0, 0.0, 0.0, 0.0, 0.0
        for j in range(block):
            i = b * block + j
            if i < n:
                w, c = wear_mm[i], creep_mm[i]
                v_w += w * area_mm2[i]
                v_c += c * area_mm2[i]
                m_h = ti.max(m_h, w + c)
                m_w = ti.max(m_w, w)
                m_c = ti.max(m_c, c)
        out[0] += v_w  # atomic sums and maxima: one per block
        out[1] += v_c
        ti.atomic_max(out[2], m_h)
        ti.atomic_max(out[3], m_w)
        ti.atomic_max(out[4], m_c)
    # peak pressure: along the rows of the (n_t, n) pressure, so reads are contiguous
    for k, b in ti.ndrange(n_t, n_blocks):
        m_p = 0.0
        for j in range(block):
            i = b * block + j
            if i < n:
                m_p = ti.max(m_p, pressure_mpa[k, i])
        ti.atomic_max(out[5], m_p)
