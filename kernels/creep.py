"""Creep penetration from the pressure history (MODEL.md §5; Lee & Pienkowski's log law).

After an interval of dN cycles at cycle-mean pressure p_bar_i [MPa], the history-mean pressure is

    p'_i = (p_bar_i dN + p'_0,i N_0) / (N_0 + dN)                        [MPa]

and creep is recomputed from the whole history (not accumulated; recovery ignored):

    delta_cr,i = B p'_i log10(t) d_i,   t = (N_0 + dN) / (cycles per minute)   [mm]

with B [1/(MPa decade)] the creep constant (7.97e-4, reconstructed from the paper's garbled
text), t the loading time in minutes and d_i the unworn polyethylene thickness [mm] (creep is a
strain of the original layer). The law is fitted from 1 minute on: below 1 minute the creep
depth is zero (log10(t) < 0 would mean negative creep).
"""

import taichi as ti

from .runtime import REAL, Scalars


@ti.kernel
def update_creep(
    mean_pressure_mpa: Scalars,
    cycles_before: REAL,
    cycles_added: REAL,
    thickness_ref_mm: Scalars,
    creep_per_mpa: REAL,
    log10_minutes: REAL,
    creep_on: ti.i32,
    history_pressure_mpa: Scalars,
    creep_mm: Scalars,
):
    """Fold one interval into the history-mean pressure p' and recompute creep from it.

    Reads: mean_pressure_mpa (n) [MPa], thickness_ref_mm (n) [mm].
    Writes: history_pressure_mpa (n) [MPa]; creep_mm (n) [mm] when creep_on (else untouched).
    """
    total = cycles_before + cycles_added
    decades = ti.max(log10_minutes, 0.0)
    for i in range(creep_mm.shape[0]):
        if total > 0.0:
            history_pressure_mpa[i] = (
                mean_pressure_mpa[i] * cycles_added + history_pressure_mpa[i] * cycles_before
            ) / total
        if creep_on != 0:
            creep_mm[i] = creep_per_mpa * history_pressure_mpa[i] * decades * thickness_ref_mm[i]
