"""Wear depth per cycle and its accumulation (docs/model.md §4.2-4.5, the paper's Eqs. 4 and 8).

Contact-area law (default): the wear coefficient depends on cross-shear only,

    C(CSR) = scale (a + b CSR)^n,   a = 8.5e-5, b = 9.3, n = 0.15, scale = 1e-9     [-]

and the wear depth per cycle is C times the sliding distance while in contact,

    delta_w,i = C(CSR_i) sum_k chi~_ik L_ik                                       [mm]

where chi~_ik is the interval's contact state (1 in contact, 0 open; trapezoid or start value).
Pressure decides only *where* there is contact. Archard law (Bevill et al. 2005 style):

    delta_w,i = k sum_k p~_ik L_ik,   k [mm^3/(N mm)]                              [mm]

The depth of one representative cycle is multiplied by the cycles of the update interval, so a
5 Mc run adds ~30 increments, never 5e6: in float32, 5e6 adds of 1e-7 mm give 0.4765 mm, not
0.5 mm (docs/model.md §4.5).

One kernel per step: each law's ``compute_wear_rate_*`` writes the depth of one cycle, and
``accumulate_wear`` adds an interval's cycles of it. ``WEAR_LAWS`` maps ``wear_law.kind`` to the
function that launches a law; to add a law, write its kernel and register it there (and add the
name to ``schemas.material.WearLaw.kind``).
"""

from collections.abc import Callable

import taichi as ti

from hipwear.schemas.kernel_inputs import KernelInputs

from .cross_shear import interval_value
from .runtime import REAL, Scalars, ScalarsKN, ScalarsNK
from .state import CupState


@ti.func
def wear_coefficient(csr: REAL, offset: REAL, slope: REAL, exponent: REAL, scale: REAL) -> REAL:
    """C(CSR) = scale (offset + slope CSR)^exponent [-]."""
    return scale * ti.pow(offset + slope * csr, exponent)


@ti.func
def interval_sums(i: ti.i32, pressure_mpa: ti.template(), slide_mm: ti.template(), rule: ti.i32):
    """(sliding in contact [mm], work sum p~ L [N/mm]) of node i over one cycle."""
    n_t = pressure_mpa.shape[0]
    sliding_in_contact = 0.0
    work = 0.0
    for k in range(n_t):
        p0 = pressure_mpa[k, i]
        p1 = pressure_mpa[(k + 1) % n_t, i]
        chi = interval_value(rule, ti.cast(p0 > 0.0, REAL), ti.cast(p1 > 0.0, REAL))
        sliding_in_contact += chi * slide_mm[i, k]
        work += interval_value(rule, p0, p1) * slide_mm[i, k]
    return sliding_in_contact, work


@ti.kernel
def compute_wear_rate_contact_area(
    pressure_mpa: ScalarsKN,
    slide_mm: ScalarsNK,
    rule: ti.i32,
    cross_shear: Scalars,
    csr_offset: REAL,
    csr_slope: REAL,
    csr_exponent: REAL,
    csr_scale: REAL,
    wear_per_cycle_mm: Scalars,
):
    """Contact-area law: C(CSR) times the sliding in contact, per cycle.

    Reads: pressure_mpa (n_t, n); slide_mm (n, n_t); cross_shear (n) [-].
    Writes: wear_per_cycle_mm (n) [mm/cycle].
    """
    for i in range(wear_per_cycle_mm.shape[0]):
        sliding_in_contact, _ = interval_sums(i, pressure_mpa, slide_mm, rule)
        c = wear_coefficient(cross_shear[i], csr_offset, csr_slope, csr_exponent, csr_scale)
        wear_per_cycle_mm[i] = c * sliding_in_contact


@ti.kernel
def compute_wear_rate_archard(
    pressure_mpa: ScalarsKN,
    slide_mm: ScalarsNK,
    rule: ti.i32,
    archard_mm3_per_nmm: REAL,
    wear_per_cycle_mm: Scalars,
):
    """Archard law: k times the work sum p~ L, per cycle.

    Reads: pressure_mpa (n_t, n); slide_mm (n, n_t).
    Writes: wear_per_cycle_mm (n) [mm/cycle].
    """
    for i in range(wear_per_cycle_mm.shape[0]):
        _, work = interval_sums(i, pressure_mpa, slide_mm, rule)
        wear_per_cycle_mm[i] = archard_mm3_per_nmm * work


@ti.kernel
def accumulate_wear(wear_per_cycle_mm: Scalars, cycles: REAL, wear_mm: Scalars):
    """Adds ``cycles`` cycles of the wear rate to the accumulated wear depth.

    Reads: wear_per_cycle_mm (n) [mm/cycle]. Writes: wear_mm (n) [mm].
    """
    for i in range(wear_mm.shape[0]):
        depth = wear_per_cycle_mm[i]
        wear_mm[i] += depth * cycles


def _contact_area(state: CupState, inputs: KernelInputs, rule: int) -> None:
    compute_wear_rate_contact_area(
        state.pressure_mpa,
        state.slide_mm,
        rule,
        state.cross_shear,
        inputs.csr_offset,
        inputs.csr_slope,
        inputs.csr_exponent,
        inputs.csr_scale,
        state.wear_per_cycle_mm,
    )


def _archard(state: CupState, inputs: KernelInputs, rule: int) -> None:
    compute_wear_rate_archard(
        state.pressure_mpa,
        state.slide_mm,
        rule,
        inputs.archard_factor_mm3_per_nmm,
        state.wear_per_cycle_mm,
    )


#: ``wear_law.kind`` -> the function that writes ``state.wear_per_cycle_mm`` from the state's
#: pressure, sliding and cross-shear ratio.
WEAR_LAWS: dict[str, Callable[[CupState, KernelInputs, int], None]] = {
    "contact_area": _contact_area,
    "archard": _archard,
}


def wear_law(kind: str) -> Callable[[CupState, KernelInputs, int], None]:
    """The law ``kind`` names; a name without a law is an error, never another law."""
    try:
        return WEAR_LAWS[kind]
    except KeyError:
        raise ValueError(
            f"wear law {kind!r} is not known; the laws are {sorted(WEAR_LAWS)}"
        ) from None
