"""The wear and creep loop of the paper's Fig. 3 (Python driver; all per-node work in kernels).

For every geometry update of the schedule (``kernels.schedule``):

1. contact at every time point of one cycle on the current geometry (``kernels.contact``),
2. cross-shear ratio per node (``kernels.cross_shear``) and the wear coefficient C(CSR),
3. wear depth of one cycle times the interval's cycles, accumulated (``kernels.wear``),
4. history-mean pressure and creep from it (``kernels.creep``): explicit (the paper's, from the
   pressure of step 1) or implicit (creep and the pressure it produces solved together, see
   ``_Loop.creep_implicit``),
5. total penetration = wear + creep along the normals: the new geometry (``kernels.geometry``).

Python loops over updates (about 30 for 5 Mc) and over Newton iterations of the 3-unknown head
displacement; data crosses between NumPy and Taichi once per update.
"""

from __future__ import annotations

import functools
import logging
import math
import time
from collections.abc import Callable
from typing import cast

import numpy as np

from hipwear.schemas.kernel_inputs import KernelInputs
from hipwear.schemas.results import SERIES_UNITS

from .contact import (
    BLOCK,
    ContactModel,
    CreepCoupledContactModel,
    compute_contact_area,
    make_contact_model,
)
from .creep import compute_mean_pressure, solve_creep_fixed_point, update_creep
from .cross_shear import INTERVAL_RULES, compute_cross_shear
from .errors import SimulationDivergedError, SimulationError, StopRequested
from .gait import interval_rotations, sample_cycle
from .geometry import update_geometry
from .measures import N_MEASURES, reduce_measures
from .results import Checkpoint, SimulationResult, UpdateReport
from .runtime import active_arch
from .schedule import Update, schedule_for
from .sliding import compute_sliding
from .state import CupState
from .wear import accumulate_wear, wear_law

logger = logging.getLogger(__name__)

MILLION = 1.0e6


class _Loop:
    """State and kernel launches of one run; ``run_simulation`` is its public face."""

    def __init__(
        self,
        inputs: KernelInputs,
        model: ContactModel,
        should_stop: Callable[[], bool] | None = None,
    ):
        self.inputs = inputs
        self.model = model
        self.should_stop = should_stop
        self.cycle = sample_cycle(inputs.gait, inputs.time_points_per_cycle, inputs.inclination_rad)
        self.state = CupState(model.mesh, self.cycle.n_t)
        self.state.load_n.from_numpy(self.cycle.load_cup_n)
        axis, angle = interval_rotations(self.cycle)
        s = self.state
        compute_sliding(s.point_ref_mm, s.normal, axis, angle, s.slide_mm, s.slide_dir)
        self.rule = INTERVAL_RULES[inputs.interval_pressure]
        self.law = wear_law(inputs.wear_law)
        self.implicit_creep = inputs.creep and inputs.creep_update == "implicit"
        #: True while state's contact fields belong to the current geometry (the implicit creep
        #: solve ends on it), so the next update need not solve it again.
        self.contact_current = False
        self.contact_solves = 0

    def check_stop(self) -> None:
        """Between the stages of an update: a stop asked for lands within one stage."""
        if self.should_stop is not None and self.should_stop():
            raise StopRequested

    # -- one step of the paper's loop each -------------------------------------------------
    def solve_contact(self) -> None:
        self.model.solve(self.state)
        self.contact_solves += 1
        self.check_stop()

    def wear_rate(self) -> None:
        """Step 2: the cross-shear ratio and the wear depth of one cycle of this contact."""
        s = self.state
        compute_cross_shear(s.pressure_mpa, s.slide_mm, s.slide_dir, self.rule, s.cross_shear)
        self.law(s, self.inputs, self.rule)

    def wear(self, cycles_added: int) -> None:
        """Steps 2-3: the wear rate of this contact, and ``cycles_added`` cycles of it."""
        self.wear_rate()
        accumulate_wear(self.state.wear_per_cycle_mm, float(cycles_added), self.state.wear_mm)

    def mean_pressure(self) -> None:
        """The cycle-mean pressure p_bar of this contact, which creep reads."""
        compute_mean_pressure(self.state.pressure_mpa, self.state.mean_pressure_mpa)

    def creep(self, cycles_before: int, cycles_added: int) -> None:
        """Step 4: history-mean pressure and the creep depth after ``cycles_added`` more."""
        s, i = self.state, self.inputs
        update_creep(
            s.mean_pressure_mpa,
            float(cycles_before),
            float(cycles_added),
            s.thickness_ref_mm,
            i.creep_coefficient_per_mpa,
            self.log10_minutes(cycles_before + cycles_added),
            int(i.creep),
            s.history_pressure_mpa,
            s.creep_mm,
        )

    def creep_implicit(self, cycles_before: int, cycles_added: int) -> None:
        """Step 4, implicit: creep at the end of the interval consistent with its own pressure.

        Solves h = T(h) = B log10(t) d [w p_bar(wear + h) + (1 - w) p'_0] (``kernels.creep``).
        A contact model that ``couples_creep`` solves it in one coupled contact problem;
        otherwise T is iterated with Anderson acceleration, one contact solve per evaluation.
        Ends with the contact fields of geometry wear + creep in the state; the caller's
        ``update_geometry`` (step 5) then applies that geometry.
        """
        s, i = self.state, self.inputs
        history0 = s.history_pressure_mpa.to_numpy()

        def creep_of_mean_pressure() -> np.ndarray:
            """The creep law on the interval's p_bar (state.mean_pressure_mpa), from p'_0."""
            s.history_pressure_mpa.from_numpy(history0)
            self.creep(cycles_before, cycles_added)
            return s.creep_mm.to_numpy()

        if self.model.couples_creep:
            # T is affine in p_bar = sum_k P_k / (n_t A): T = T(p_bar = 0) + kappa sum_k P_k,
            # both read off the creep kernel itself (p_bar = 0 and 1 MPa), so the law stays in
            # one place; kappa = B log10(t) d w / (n_t A) [mm/N]
            creep_at = {}
            for p_bar in (0.0, 1.0):
                s.mean_pressure_mpa.fill(p_bar)
                creep_at[p_bar] = creep_of_mean_pressure()
            kappa = (creep_at[1.0] - creep_at[0.0]) / (s.n_t * s.area_mm2.to_numpy())
            coupled = cast(CreepCoupledContactModel, self.model)
            coupled.solve_with_creep(s, s.wear_mm.to_numpy() + creep_at[0.0], kappa)
            self.contact_solves += 1
            self.mean_pressure()  # p_bar of the coupled solution
            creep_of_mean_pressure()
        else:

            def creep_law(h: np.ndarray) -> np.ndarray:
                s.creep_mm.from_numpy(h)
                self.update_geometry()
                self.solve_contact()
                self.mean_pressure()  # p_bar on geometry wear + h
                return creep_of_mean_pressure()

            fixed = solve_creep_fixed_point(
                creep_law, s.creep_mm.to_numpy(), i.creep_tolerance, i.creep_max_iterations
            )
            # keep the iterate the last contact solve saw: geometry, contact and p' agree, and
            # the creep law holds to the tolerance
            s.creep_mm.from_numpy(fixed.creep_mm)
        # the contact in the state is that of wear + creep, the geometry the caller applies next
        self.contact_current = True

    def update_geometry(self) -> None:
        s = self.state
        update_geometry(
            s.wear_mm,
            s.creep_mm,
            s.point_ref_mm,
            s.normal,
            s.thickness_ref_mm,
            s.penetration_mm,
            s.point_mm,
            s.thickness_mm,
        )
        self.model.update_geometry(s)

    def peak_plastic_strain(self) -> float:
        """Largest nodal equivalent plastic strain of the last contact solve [-] (0 when the
        model has no plasticity)."""
        eps_p = self.model.equivalent_plastic_strain()
        return 0.0 if eps_p is None or len(eps_p) == 0 else float(np.max(eps_p))

    def measure(self) -> tuple[np.ndarray, float]:
        s = self.state
        area = np.zeros(s.n_t)
        compute_contact_area(s.triangle_area_mm2, s.triangles, s.contact_level_mm, BLOCK, area)
        out = np.zeros(N_MEASURES)
        reduce_measures(s.area_mm2, s.wear_mm, s.creep_mm, s.pressure_mpa, BLOCK, out)
        return out, float(area.mean())

    def log10_minutes(self, cycles: int) -> float:
        minutes = cycles / self.inputs.cycles_per_minute
        return math.log10(minutes) if minutes > 0.0 else 0.0

    # -- state in and out ------------------------------------------------------------------
    def restore(self, cp: Checkpoint) -> None:
        s = self.state
        n = s.n_nodes
        for name in ("wear_mm", "creep_mm", "history_pressure_mpa"):
            arr = getattr(cp, name)
            if arr.shape != (n,):
                raise ValueError(f"checkpoint field {name} has shape {arr.shape}, expected ({n},)")
            if not np.all(np.isfinite(arr)):
                raise ValueError(f"checkpoint field {name} holds non-finite values")
        if cp.head_displacement_mm.shape != (s.n_t, 3):
            raise ValueError(
                f"checkpoint head_displacement_mm has shape {cp.head_displacement_mm.shape}, "
                f"expected ({s.n_t}, 3)"
            )
        s.wear_mm.from_numpy(cp.wear_mm)
        s.creep_mm.from_numpy(cp.creep_mm)
        s.history_pressure_mpa.from_numpy(cp.history_pressure_mpa)
        s.head_disp_mm.from_numpy(cp.head_displacement_mm)
        self.model.restore_plastic_state(cp.plastic)
        self.update_geometry()

    def checkpoint(
        self, updates_done: int, cycles_done: int, series: dict, with_series: bool = True
    ) -> Checkpoint:
        s = self.state
        return Checkpoint(
            updates_done=updates_done,
            cycles_done=cycles_done,
            wear_mm=s.wear_mm.to_numpy(),
            creep_mm=s.creep_mm.to_numpy(),
            history_pressure_mpa=s.history_pressure_mpa.to_numpy(),
            head_displacement_mm=s.head_disp_mm.to_numpy(),
            series={k: list(v) for k, v in series.items()} if with_series else {},
            plastic={k: v.copy() for k, v in self.model.plastic_state().items()},
        )

    def compile_kernels(self, cycles_done: int) -> None:
        """Launch every kernel once on the current state without changing it, so that the
        timed loop excludes compilation. The solver's warm start is put back afterwards."""
        s = self.state
        warm = s.head_disp_mm.to_numpy()
        self.solve_contact()
        self.wear(0)
        self.mean_pressure()
        self.creep(cycles_done, 0)
        self.measure()
        self.update_geometry()
        s.head_disp_mm.from_numpy(warm)

    def final_fields(self) -> dict[str, np.ndarray]:
        """Contact, CSR and pressures on the final geometry, with the accumulated depths."""
        s = self.state
        if not self.contact_current:  # the implicit creep solve ends on the final geometry
            self.solve_contact()
        self.wear_rate()
        self.mean_pressure()
        wear = s.wear_mm.to_numpy()
        creep = s.creep_mm.to_numpy()
        eps_p = self.model.equivalent_plastic_strain()
        return {
            "wear_depth_mm": wear,
            "creep_depth_mm": creep,
            "total_penetration_mm": wear + creep,
            "pressure_at_peak_load_mpa": s.pressure_mpa.to_numpy()[self.cycle.peak_index],
            "cycle_mean_pressure_mpa": s.mean_pressure_mpa.to_numpy(),
            "cross_shear_ratio": s.cross_shear.to_numpy(),
            "equivalent_plastic_strain": np.zeros(s.n_nodes) if eps_p is None else eps_p,
        }


def run_simulation(
    inputs: KernelInputs,
    *,
    on_update: Callable[[UpdateReport], None] | None = None,
    resume: Checkpoint | None = None,
    should_stop: Callable[[], bool] | None = None,
    contact_model: ContactModel | None = None,
) -> SimulationResult:
    """Run the wear and creep simulation of one bearing.

    Args:
        inputs: the job in kernel units (``JobSpec.to_kernel_inputs()``).
        on_update: called after every geometry update with progress and a checkpoint; an
            exception it raises aborts the run.
        resume: a checkpoint of an earlier run of the same inputs to continue from.
        should_stop: polled after every update and between the stages of one (each contact
            solve, each implicit-creep iteration); True stops the run early
            (``completed=False``) with the state of the last completed update.
        contact_model: a prepared contact model (default: the one ``inputs`` asks for).

    Returns:
        The time series, the nodal fields and the summary.

    Raises:
        SimulationError: contact not balanced, or a non-finite state; carries the cycle.
        RuntimeError: ``init_runtime`` was not called.
        StopRequested: ``should_stop`` was True before the first update completed.
    """
    arch = active_arch()
    if arch is None:
        raise RuntimeError("call kernels.init_runtime() before run_simulation()")
    model = contact_model or make_contact_model(inputs)
    loop = _Loop(inputs, model, should_stop)
    schedule = schedule_for(inputs)
    series: dict[str, list[float]] = {name: [] for name in SERIES_UNITS}
    start_index, cycles_done = 0, 0
    if resume is not None:
        if resume.updates_done > len(schedule):
            raise ValueError(
                f"checkpoint has {resume.updates_done} updates but the schedule has {len(schedule)}"
            )
        loop.restore(resume)
        start_index, cycles_done = resume.updates_done, resume.cycles_done
        series = {name: list(resume.series.get(name, [])) for name in SERIES_UNITS}
        # a column added since the checkpoint (peak_equivalent_plastic_strain, 0.3): its
        # earlier rows were computed linear elastic, so they are 0
        done = len(series["cycles"])
        for values in series.values():
            if not values and done:
                values.extend([0.0] * done)

    loop.compile_kernels(cycles_done)
    completed = True
    t0 = time.perf_counter()
    for index in range(start_index, len(schedule)):
        upd = schedule[index]
        before = loop.checkpoint(index, cycles_done, {}, False) if should_stop else None
        try:
            row = _advance(loop, upd, cycles_done, series)
        except SimulationError as err:
            err.cycle = cycles_done if err.cycle is None else err.cycle
            raise
        except StopRequested:
            if index == start_index and resume is None:
                raise
            assert before is not None  # only a should_stop raises it
            loop.restore(before)  # the interrupted update leaves no trace
            loop.contact_current = False
            completed = False
            break
        cycles_done = upd.cycles_end
        if on_update is not None:
            on_update(
                UpdateReport(
                    updates_done=index + 1,
                    updates_total=len(schedule),
                    cycles_done=cycles_done,
                    cycles_total=inputs.cycles,
                    phase=upd.phase,
                    elapsed_s=time.perf_counter() - t0,
                    latest=row,
                    make_checkpoint=functools.partial(
                        loop.checkpoint, index + 1, cycles_done, series
                    ),
                )
            )
        if should_stop is not None and index + 1 < len(schedule) and should_stop():
            completed = False
            break
    loop_wall_s = time.perf_counter() - t0
    loop.should_stop = None  # the final fields are computed whatever was asked
    fields = loop.final_fields()
    final_cp = loop.checkpoint(
        start_index if not series["cycles"] else len(series["cycles"]), cycles_done, series
    )
    arrays = {k: np.asarray(v, dtype=np.float64) for k, v in series.items()}
    return SimulationResult(
        series=arrays,
        fields=fields,
        points_mm=loop.state.point_mm.to_numpy(),
        triangles=model.mesh.triangles.copy(),
        summary=summarise(arrays, model.mesh.n_nodes, loop.cycle.n_t),
        completed=completed,
        arch=arch,
        loop_wall_s=loop_wall_s,
        checkpoint=final_cp,
        contact_solves=loop.contact_solves,
    )


def _advance(loop: _Loop, upd: Update, cycles_before: int, series: dict) -> dict[str, float]:
    """One geometry update: contact, wear, creep, geometry; appends and returns the series row."""
    if not loop.contact_current:
        loop.solve_contact()  # a ContactSolveError gets its cycle in run_simulation
    loop.contact_current = False
    loop.wear(upd.cycles_added)
    loop.mean_pressure()
    if loop.implicit_creep:
        loop.creep_implicit(cycles_before, upd.cycles_added)
    else:
        loop.creep(cycles_before, upd.cycles_added)
    (v_w, v_c, m_h, m_w, m_c, p_max), area = loop.measure()
    loop.update_geometry()
    if not all(math.isfinite(v) for v in (v_w, v_c, m_h, p_max, area)):
        raise SimulationDivergedError("wear or creep became non-finite", cycle=upd.cycles_end)
    prev_w = series["wear_volume_mm3"][-1] if series["wear_volume_mm3"] else 0.0
    row = {
        "cycles": float(upd.cycles_end),
        "wear_volume_mm3": v_w,
        "creep_volume_mm3": v_c,
        "total_volume_change_mm3": v_w + v_c,
        "max_linear_penetration_mm": m_h,
        "max_wear_depth_mm": m_w,
        "max_creep_mm": m_c,
        "peak_pressure_mpa": p_max,
        "mean_contact_area_mm2": area,
        "wear_rate_mm3_per_mc": (v_w - prev_w) / upd.cycles_added * MILLION,
        "peak_equivalent_plastic_strain": loop.peak_plastic_strain(),
    }
    for name, value in row.items():
        series[name].append(float(value))
    return row


def summarise(series: dict[str, np.ndarray], n_nodes: int, n_t: int) -> dict:
    """Headline numbers of a run: final volumes and depths, and wear rates per million cycles."""
    if len(series["cycles"]) == 0:
        return {"cycles": 0, "n_nodes": n_nodes, "time_points_per_cycle": n_t}
    cyc = series["cycles"]
    wear = series["wear_volume_mm3"]
    total = series["total_volume_change_mm3"]
    creep = series["creep_volume_mm3"]
    n_end = float(cyc[-1])

    def at(col: np.ndarray, n: float) -> float:
        return float(np.interp(n, np.concatenate([[0.0], cyc]), np.concatenate([[0.0], col])))

    n_mc = int(n_end // MILLION)
    per_mc = [at(wear, (m + 1) * MILLION) - at(wear, m * MILLION) for m in range(n_mc)]
    out = {
        "cycles": int(n_end),
        "n_nodes": n_nodes,
        "time_points_per_cycle": n_t,
        "wear_volume_mm3": float(wear[-1]),
        "creep_volume_mm3": float(creep[-1]),
        "total_volume_change_mm3": float(total[-1]),
        "max_linear_penetration_mm": float(series["max_linear_penetration_mm"][-1]),
        "max_wear_depth_mm": float(series["max_wear_depth_mm"][-1]),
        "max_creep_mm": float(series["max_creep_mm"][-1]),
        "wear_rate_mm3_per_mc": float(wear[-1]) / n_end * MILLION,
        "wear_rate_per_million_mm3": per_mc,
        "initial_peak_pressure_mpa": float(series["peak_pressure_mpa"][0]),
        "initial_mean_contact_area_mm2": float(series["mean_contact_area_mm2"][0]),
    }
    if n_end >= MILLION:
        c1, t1 = at(creep, MILLION), at(total, MILLION)
        out["creep_share_at_1mc"] = c1 / t1 if t1 > 0 else 0.0
    return out
