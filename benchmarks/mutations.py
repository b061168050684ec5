"""The curated mutations of ``benchmarks/mutation.py``: small slips in physics and reporting lines.

Each entry replaces one exact snippet of one file (it must occur exactly once:
tests/benchmarks/test_mutations.py fails when the code moves on, and the script reports such a
mutation as stale and runs the others) by a deliberately wrong version: a constant off by 5%, a
wrong denominator, a cumulative instead of a per-interval value, an off-by-one index, a sign.
``equivalent`` is set, with the reason, for a mutant that cannot change any reported number
(the report lists it apart; it must survive, or the reason is wrong). ``tests`` names the test
paths that run against a mutant outside the kernels and schemas (the service's export, plots,
API and worker bookkeeping: their tests live in tests/service and tests/api, outside the fast
selection); empty, the fast selection runs.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Mutation:
    id: str
    path: str
    original: str
    mutated: str
    description: str
    equivalent: str = ""
    tests: tuple[str, ...] = ()


M = Mutation

#: the calibration's tests without its slow one (40 solver calibrations, about a minute)
CALIBRATION_FAST = tuple(
    f"tests/api/test_calibration.py::{name}"
    for name in (
        "test_intervals_cover_at_95_percent_over_noise_draws",
        "test_the_jacobian_stderr_matches_the_spread_of_the_estimates",
        "test_the_bootstrap_over_stations_agrees_with_the_jacobian",
        "test_data_made_by_the_default_material_return_the_default",
        "test_synthetic_data_are_recovered_within_their_intervals",
        "test_the_fit_and_its_bootstrap_equal_weighted_least_squares_by_hand",
    )
)

MUTATIONS: list[Mutation] = [
    # -- kernels/material.py, kernels/foundation.py, kernels/contact_area.py --------------
    M(
        "contact-modulus-5pc",
        "kernels/material.py",
        "return (1.0 - nu) * elastic_modulus_mpa / ((1.0 + nu) * (1.0 - 2.0 * nu))",
        "return 1.05 * (1.0 - nu) * elastic_modulus_mpa / ((1.0 + nu) * (1.0 - 2.0 * nu))",
        "constrained modulus 5% too large",
    ),
    M(
        "contact-modulus-denominator",
        "kernels/material.py",
        "return (1.0 - nu) * elastic_modulus_mpa / ((1.0 + nu) * (1.0 - 2.0 * nu))",
        "return (1.0 - nu) * elastic_modulus_mpa / ((1.0 + nu) * (1.0 - nu))",
        "constrained modulus with (1 - nu) for (1 - 2 nu)",
    ),
    M(
        "contact-gap-sign",
        "kernels/foundation.py",
        "return e.dot(nv) - clearance_mm - penetration_mm\n",
        "return e.dot(nv) - clearance_mm + penetration_mm\n",
        "wear and creep close the gap instead of opening it",
    ),
    M(
        "contact-stiffness-first-design",
        "kernels/foundation.py",
        "k_i = foundation_stiffness(modulus_mpa[i // n], thickness_mm[i])",
        "k_i = foundation_stiffness(modulus_mpa[0], thickness_mm[i])",
        "every design of a batch stiffened by the first design's modulus (issue 27's third "
        "round dropped the penetration from this kernel, and with it the unworn-thickness slip)",
    ),
    M(
        "contact-newton-weight-off-contact",
        "kernels/foundation.py",
        "w = ti.select(overlap > 0.0, stiffness_area[i], 0.0)",
        "w = ti.select(overlap > -1e-3, stiffness_area[i], 0.0)",
        "the Newton sums count nodes within 1 um of contact as touching",
    ),
    M(
        "contact-area-cut",
        "kernels/contact_area.py",
        "corner = a * a / ((a - b) * (a - c))",
        "corner = a * a / ((a - b) * (a - b))",
        "contact-area cut of a triangle with the wrong edge",
    ),
    M(
        "contact-area-full-triangle",
        "kernels/contact_area.py",
        "    if n_pos == 3:\n        frac = 1.0",
        "    if n_pos == 3:\n        frac = 0.95",
        "a triangle fully in contact counts 95%",
    ),
    M(
        "contact-area-foundation-corner-normal",
        "kernels/foundation.py",
        "l0 = foundation_overlap(e, normal[tri[0]], clearance_mm, penetration_mm[tri[0]])",
        "l0 = foundation_overlap(e, normal[tri[1]], clearance_mm, penetration_mm[tri[0]])",
        "the foundation's contact area cuts a triangle with a neighbour's normal at a corner "
        "(the level it recomputes on the contact edge)",
    ),
    M(
        "contact-area-foundation-full-triangle",
        "kernels/foundation.py",
        "frac = ti.select(n_pos == 3, 1.0, 0.0)",
        "frac = ti.select(n_pos == 3, 0.95, 0.0)",
        "the foundation's contact area counts a triangle wholly in contact at 95%",
    ),
    # -- kernels/wear.py --------------------------------------------------------------------
    M(
        "wear-coefficient-exponent",
        "kernels/wear_laws/_common.py",
        "return scale * ti.pow(offset + slope * csr, exponent)",
        "return scale * ti.pow(offset + slope * csr, 1.05 * exponent)",
        "C(CSR) exponent 5% too large (every law that reads C: both paths share the ti.func)",
    ),
    M(
        "wear-coefficient-scale-0.05pc",
        "kernels/wear_laws/_common.py",
        "return scale * ti.pow(offset + slope * csr, exponent)",
        "return 1.0005 * scale * ti.pow(offset + slope * csr, exponent)",
        "C(CSR) 0.05% too large (inside pytest.approx's default absolute 1e-12 on 1e-10)",
    ),
    M(
        "wear-ignores-contact",
        "kernels/wear_laws/_common.py",
        "return chi * slide, interval_value(rule, p0, p1) * slide",
        "return slide, interval_value(rule, p0, p1) * slide",
        "contact-area law counts sliding out of contact too",
    ),
    M(
        "wear-contact-start-rule",
        "kernels/wear_laws/_common.py",
        "chi = interval_value(rule, ti.cast(p0 > 0.0, REAL), ti.cast(p1 > 0.0, REAL))\n"
        "    return chi * slide",
        "chi = ti.cast(p0 > 0.0, REAL)\n    return chi * slide",
        "contact state of an interval always from its start (trapezoid ignored)",
    ),
    M(
        "wear-next-point-index",
        "kernels/wear_laws/_common.py",
        "p1 = pressure_mpa[next_time_point(k, n_t), i]\n        # an interval",
        "p1 = pressure_mpa[k, i]\n        # an interval",
        "end of interval k read at time point k instead of k + 1",
    ),
    M(
        "wear-archard-start",
        "kernels/wear_laws/_common.py",
        "return chi * slide, interval_value(rule, p0, p1) * slide",
        "return chi * slide, p0 * slide",
        "Archard work always with the start pressure",
    ),
    M(
        "wear-mean-pressure-denominator",
        "kernels/creep.py",
        "return p_sum / n_t",
        "return p_sum / (n_t - 1)",
        "cycle-mean pressure divided by n_t - 1 (node_mean_pressure: both paths)",
    ),
    M(
        "wear-not-accumulated",
        "kernels/wear.py",
        "return wear_mm + depth_per_cycle_mm * cycles",
        "return depth_per_cycle_mm * cycles",
        "wear depth of the interval instead of the accumulated depth (both paths)",
    ),
    M(
        "wear-mean-pressure-end-point",
        "kernels/creep.py",
        "p_sum += p0",
        "p_sum += pressure_mpa[(k + 1) % n_t, i]",
        "cycle-mean pressure summed over interval ends",
        equivalent="the cycle is periodic: sum_k p[(k+1) % n_t] = sum_k p[k] (round-off only)",
    ),
    # -- kernels/cross_shear.py --------------------------------------------------------------
    M(
        "csr-trapezoid-is-start",
        "kernels/cross_shear.py",
        "out = 0.5 * (start + end)",
        "out = 0.5 * (start + start)",
        "trapezoid interval value equals the start value",
    ),
    M(
        "csr-rule-ignored",
        "kernels/cross_shear.py",
        "    if rule == 0:\n        out = 0.5 * (start + end)",
        "    if rule <= 1:\n        out = 0.5 * (start + end)",
        "the start rule gives the trapezoid value",
    ),
    M(
        "csr-denominator",
        "kernels/cross_shear.py",
        "csr = lam_min / trace",
        "csr = lam_min / (trace - lam_min)",
        "CSR = lambda_min / lambda_max instead of lambda_min / (lambda_min + lambda_max)",
    ),
    M(
        "csr-eigenvalue-root",
        "kernels/cross_shear.py",
        "root = ti.sqrt((txx - tyy) * (txx - tyy) + 4.0 * txy * txy)",
        "root = ti.sqrt((txx - tyy) * (txx - tyy) + 2.0 * txy * txy)",
        "eigenvalues of the work tensor with 2 txy^2 for 4 txy^2",
    ),
    M(
        "csr-work-without-distance",
        "kernels/cross_shear.py",
        "w = p_interval * slide",
        "w = p_interval",
        "frictional work without the sliding distance",
    ),
    # -- kernels/sliding.py -------------------------------------------------------------------
    M(
        "sliding-chord",
        "kernels/sliding.py",
        "arc = angle_rad[q] * speed",
        "arc = 2.0 * ti.sin(0.5 * angle_rad[q]) * speed",
        "sliding distance as the chord instead of the arc",
    ),
    M(
        "sliding-direction-not-unit",
        "kernels/sliding.py",
        "direction = ti.Vector([velocity.dot(t1), velocity.dot(t2)], dt=REAL) / speed",
        "direction = ti.Vector([velocity.dot(t1), velocity.dot(t2)], dt=REAL) / x.norm()",
        "sliding direction scaled by |w x x| / |x| (not a unit vector)",
    ),
    M(
        "sliding-direction-sign",
        "kernels/sliding.py",
        "velocity = w.cross(x)",
        "velocity = x.cross(w)",
        "sliding direction reversed",
        equivalent="CSR uses s s^T, even in s, and the distance |w x x| does not change (the "
        "sliding test kills it all the same: it pins the direction itself)",
    ),
    # -- kernels/geometry.py -----------------------------------------------------------------
    M(
        "geometry-creep-not-applied",
        "kernels/geometry.py",
        "h = wear_mm + creep_mm",
        "h = wear_mm + 0.95 * creep_mm",
        "only 95% of the creep moves the surface (move_node: both paths)",
    ),
    M(
        "geometry-thickness-sign",
        "kernels/geometry.py",
        "thickness_mm[i] = thickness_ref_mm[i] - h",
        "thickness_mm[i] = thickness_ref_mm[i] + h",
        "the layer thickens as it wears",
    ),
    M(
        "geometry-point-sign",
        "kernels/geometry.py",
        "point_mm[i] = point_ref_mm[i] + h * normal[i]",
        "point_mm[i] = point_ref_mm[i] - h * normal[i]",
        "worn surface moves towards the head",
    ),
    # -- kernels/measures.py -----------------------------------------------------------------
    M(
        "measures-wear-volume-5pc",
        "kernels/measures.py",
        "v_w += w * area_mm2[g]",
        "v_w += 1.05 * w * area_mm2[g]",
        "wear volume 5% too large",
    ),
    M(
        "measures-creep-volume-of-wear",
        "kernels/measures.py",
        "acc[1] += partials[d, b, 1]",
        "acc[1] += partials[d, b, 0]",
        "creep volume column holds the wear volume (combine_block_measures: both paths)",
    ),
    M(
        "measures-penetration-is-wear",
        "kernels/measures.py",
        "m_h = ti.max(m_h, w + c)",
        "m_h = ti.max(m_h, w)",
        "max linear penetration without creep",
    ),
    M(
        "measures-peak-first-time-point",
        "kernels/measures.py",
        "m_p = ti.max(m_p, pressure_mpa[k, first + j])",
        "m_p = ti.max(m_p, pressure_mpa[0, first + j])",
        "peak pressure of the first time point only (the separate kernels' path)",
    ),
    M(
        "step-peak-first-time-point",
        "kernels/step.py",
        "m_p = ti.max(m_p, pressure_mpa[k, i])",
        "m_p = ti.max(m_p, pressure_mpa[0, i])",
        "peak pressure of the first time point only (the fused step's path)",
    ),
    # -- kernels/creep.py --------------------------------------------------------------------
    M(
        "creep-history-weight",
        "kernels/creep.py",
        "history_mpa * cycles_before) / (",
        "history_mpa * cycles_added) / (",
        "history mean weighted by the interval instead of the cycles before it (both paths)",
    ),
    M(
        "creep-uses-cycle-mean",
        "kernels/creep.py",
        "creep_per_mpa[d], history_pressure_mpa[i], decades, thickness_ref_mm[i]",
        "creep_per_mpa[d], mean_pressure_mpa[i], decades, thickness_ref_mm[i]",
        "creep from the interval's mean pressure instead of the history mean (the separate "
        "kernels' path: implicit creep)",
    ),
    M(
        "step-creep-uses-cycle-mean",
        "kernels/step.py",
        "creep_per_mpa[d], history_pressure_mpa[i], decades, thickness_ref_mm[i]",
        "creep_per_mpa[d], p_bar, decades, thickness_ref_mm[i]",
        "creep from the interval's mean pressure instead of the history mean (the fused step: "
        "explicit creep)",
    ),
    M(
        "creep-coefficient-5pc",
        "kernels/creep.py",
        "return creep_per_mpa * history_mpa * decades * thickness_ref_mm",
        "return 1.05 * creep_per_mpa * history_mpa * decades * thickness_ref_mm",
        "creep constant B 5% too large (creep_depth: both paths)",
    ),
    M(
        "creep-negative-before-one-minute",
        "kernels/creep.py",
        "decades = ti.max(log10_minutes, 0.0)",
        "decades = log10_minutes",
        "negative creep before one minute of loading",
    ),
    # -- kernels/schedule.py -----------------------------------------------------------------
    M(
        "schedule-initial-exponent",
        "kernels/schedule.py",
        "initial_phase_minutes ** (j / initial_phase_steps)",
        "initial_phase_minutes ** ((j - 1) / initial_phase_steps)",
        "initial phase one log step late",
    ),
    M(
        "schedule-steady-not-on-multiples",
        "kernels/schedule.py",
        "nxt = (last // update_interval_cycles + 1) * update_interval_cycles",
        "nxt = last + update_interval_cycles",
        "steady updates counted from the end of the initial phase",
    ),
    M(
        "schedule-cumulative-interval",
        "kernels/schedule.py",
        "cycles_added=end - prev",
        "cycles_added=end",
        "each update simulates all cycles so far instead of its interval",
    ),
    # -- kernels/loop.py, and what left it for kernels/creep.py and kernels/assembly.py ---
    M(
        "loop-creep-clock",
        "kernels/loop.py",
        "minutes = cycles / self.inputs.cycles_per_minute",
        "minutes = cycles / 60.0",
        "creep clock ignores schedule.cycles_per_minute",
    ),
    M(
        "loop-fe-creep-compliance",
        "kernels/creep.py",
        "kappa = (creep_at[1.0] - creep_at[0.0]) / (s.n_t * s.area_mm2.to_numpy())",
        "kappa = 1.05 * (creep_at[1.0] - creep_at[0.0]) / (s.n_t * s.area_mm2.to_numpy())",
        "FE implicit creep: creep compliance kappa 5% too large",
    ),
    M(
        "loop-rate-cumulative",
        "kernels/assembly.py",
        '"interval_wear_rate_mm3_per_mc": (v_w - prev_w) / upd.cycles_added * MILLION',
        '"interval_wear_rate_mm3_per_mc": v_w / upd.cycles_added * MILLION',
        "series wear rate from the cumulative volume",
    ),
    M(
        "loop-rate-denominator",
        "kernels/assembly.py",
        '"interval_wear_rate_mm3_per_mc": (v_w - prev_w) / upd.cycles_added * MILLION',
        '"interval_wear_rate_mm3_per_mc": (v_w - prev_w) / upd.cycles_end * MILLION',
        "series wear rate divided by the cycles so far",
    ),
    M(
        "loop-rate-previous-row",
        "kernels/assembly.py",
        'prev_w = series[d]["wear_volume_mm3"][-1] if',
        'prev_w = series[d]["wear_volume_mm3"][0] if',
        "series wear rate against the first row instead of the previous one",
    ),
    M(
        "loop-total-is-wear",
        "kernels/assembly.py",
        '"total_volume_change_mm3": v_w + v_c,',
        '"total_volume_change_mm3": v_w + 0.95 * v_c,',
        "total volume change with 95% of the creep",
    ),
    M(
        "loop-mean-area-is-max",
        "kernels/loop.py",
        "area.reshape(s.n_designs, s.n_t).mean(axis=1)",
        "area.reshape(s.n_designs, s.n_t).max(axis=1)",
        "mean contact area is the largest of the cycle",
    ),
    M(
        "loop-peak-load-index",
        "kernels/assembly.py",
        "s.nodes_of(pressure, d)[cycle.peak_index]",
        "s.nodes_of(pressure, d)[cycle.peak_index - 1]",
        "pressure at peak load from the time point before the peak",
    ),
    M(
        "loop-cycle-mean-is-history",
        "kernels/assembly.py",
        '"cycle_mean_pressure_mpa": s.nodes_of(mean_p, d)',
        '"cycle_mean_pressure_mpa": s.nodes_of(s.history_pressure_mpa.to_numpy(), d)',
        "cycle-mean pressure field holds the history mean",
    ),
    M(
        "summary-per-mc-cumulative",
        "kernels/assembly.py",
        "per_mc = [at(wear, (m + 1) * MILLION) - at(wear, m * MILLION) for m in range(n_mc)]",
        "per_mc = [at(wear, (m + 1) * MILLION) for m in range(n_mc)]",
        "wear of each million cycles is the cumulative volume",
    ),
    M(
        "summary-per-mc-index",
        "kernels/assembly.py",
        "per_mc = [at(wear, (m + 1) * MILLION) - at(wear, m * MILLION) for m in range(n_mc)]",
        "per_mc = [at(wear, (m + 1) * MILLION) - at(wear, m * MILLION) for m in range(1, n_mc)]",
        "the first million cycles left out",
    ),
    M(
        "summary-creep-share-at-end",
        "kernels/assembly.py",
        "c1, t1 = at(creep, MILLION), at(total, MILLION)",
        "c1, t1 = at(creep, n_end), at(total, n_end)",
        "creep share of the final, not the 1 Mc, volume change",
    ),
    M(
        "summary-mean-rate-denominator",
        "kernels/assembly.py",
        '"mean_wear_rate_mm3_per_mc": float(wear[-1]) / n_end * MILLION',
        '"mean_wear_rate_mm3_per_mc": float(wear[-1] - wear[0]) / n_end * MILLION',
        "mean wear rate leaves out the first update's wear",
    ),
    M(
        "summary-initial-peak-index",
        "kernels/assembly.py",
        'float(series["peak_pressure_mpa"][0])',
        'float(series["peak_pressure_mpa"][1])',
        "initial peak pressure from the second update",
    ),
    # -- kernels/gait.py ---------------------------------------------------------------------
    M(
        "gait-flexion-amplitude-5pc",
        "kernels/gait.py",
        "fe = (7.5 + 22.5 * np.cos(2 * np.pi * t)) * DEG",
        "fe = (7.5 + 21.4 * np.cos(2 * np.pi * t)) * DEG",
        "ProSim flexion amplitude 5% too small",
    ),
    M(
        "gait-rotation-sign",
        "kernels/gait.py",
        "ie = 10.0 * np.sin(2 * np.pi * t) * DEG",
        "ie = -10.0 * np.sin(2 * np.pi * t) * DEG",
        "ProSim internal/external rotation reversed",
    ),
    M(
        "gait-inclination-sign",
        "kernels/gait.py",
        "cup_to_lab = rot_z(ie) @ rot_y(np.full(n_t, inclination_rad))",
        "cup_to_lab = rot_z(ie) @ rot_y(np.full(n_t, -inclination_rad))",
        "cup inclined the other way",
    ),
    M(
        "gait-load-knot-5pc",
        "kernels/gait.py",
        "[0.13, 3000.0],",
        "[0.13, 3150.0],",
        "first ProSim load peak 5% too high",
    ),
    M(
        "gait-sample-times",
        "kernels/gait.py",
        "t = period * np.arange(n_t) / n_t",
        "t = period * np.arange(n_t) / (n_t - 1)",
        "time points spread over n_t - 1 intervals (t = period sampled twice)",
    ),
    M(
        "gait-interval-index",
        "kernels/gait.py",
        "q = np.roll(m, -1, axis=0) @ np.transpose(m, (0, 2, 1))",
        "q = np.roll(m, 1, axis=0) @ np.transpose(m, (0, 2, 1))",
        "relative rotation of interval k taken from k - 1 to k",
    ),
    M(
        "gait-peak-index",
        "kernels/gait.py",
        "return int(np.argmax(self.load_magnitude_n))",
        "return int(np.argmax(self.load_magnitude_n[1:]))",
        "peak-load time point off by one",
    ),
    # -- kernels/mesh.py ---------------------------------------------------------------------
    M(
        "mesh-nodal-area-share",
        "kernels/mesh.py",
        "np.add.at(area, triangles[:, k], tri_area / 3.0)",
        "np.add.at(area, triangles[:, k], tri_area / 3.15)",
        "nodal area 5% too small",
    ),
    M(
        "mesh-triangle-area",
        "kernels/mesh.py",
        "return 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1)",
        "return 0.525 * np.linalg.norm(np.cross(b - a, c - a), axis=1)",
        "triangle area 5% too large",
    ),
    M(
        "mesh-thickness",
        "kernels/mesh.py",
        "thickness_mm=np.full(len(points), float(thickness_mm)),",
        "thickness_mm=np.full(len(points), 1.05 * float(thickness_mm)),",
        "polyethylene thickness 5% too large",
    ),
    M(
        "mesh-area-scaled-by-radius",
        "kernels/mesh.py",
        "node_area_mm2=radius_mm**2 * _unit_nodal_areas(n_target),",
        "node_area_mm2=radius_mm * _unit_nodal_areas(n_target),",
        "the hemisphere's nodal areas scaled by R, not R^2, from the unit layout",
    ),
    # -- kernels/fe/elasticity.py ------------------------------------------------------------
    M(
        "fe-lame-mu",
        "kernels/material.py",
        "return e * nu / ((1.0 + nu) * (1.0 - 2.0 * nu)), e / (2.0 * (1.0 + nu))",
        "return e * nu / ((1.0 + nu) * (1.0 - 2.0 * nu)), 1.05 * e / (2.0 * (1.0 + nu))",
        "shear modulus mu 5% too large",
    ),
    M(
        "fe-lame-lambda",
        "kernels/material.py",
        "return e * nu / ((1.0 + nu) * (1.0 - 2.0 * nu)), e / (2.0 * (1.0 + nu))",
        "return e * nu / ((1.0 + nu) * (1.0 - nu)), e / (2.0 * (1.0 + nu))",
        "lambda with (1 - nu) for (1 - 2 nu)",
    ),
    M(
        "fe-stiffness-mu-term",
        "kernels/fe/elasticity.py",
        "v += lame_mu_mpa * dot",
        "v += 0.95 * lame_mu_mpa * dot",
        "element stiffness: the mu grad.grad term 5% too small",
    ),
    M(
        "fe-pressure-load-5pc",
        "kernels/fe/elasticity.py",
        "force_n[quads[q][a]] += pressure_mpa * shape * area_vec",
        "force_n[quads[q][a]] += 1.05 * pressure_mpa * shape * area_vec",
        "consistent pressure load 5% too large",
    ),
    M(
        "fe-gauss-point",
        "kernels/fe/elasticity.py",
        "_GAUSS = 1.0 / np.sqrt(3.0)",
        "_GAUSS = 1.0 / np.sqrt(2.7)",
        "Gauss points off their 1/sqrt(3) abscissae",
    ),
    # -- schemas/job.py ----------------------------------------------------------------------
    M(
        "job-archard-factor",
        "schemas/job.py",
        "archard_factor_mm3_per_nmm=w.archard_factor_mm3_per_nm * MM3_PER_NM_TO_MM3_PER_NMM,",
        "archard_factor_mm3_per_nmm=w.archard_factor_mm3_per_nm,",
        "Archard factor passed in mm^3/(N m) to the kernels",
    ),
    M(
        "job-deg-to-rad",
        "schemas/job.py",
        "DEG_TO_RAD = math.pi / 180.0",
        "DEG_TO_RAD = math.pi / 189.0",
        "degree-to-radian factor 5% too small",
    ),
    M(
        "job-head-radius",
        "schemas/job.py",
        "head_radius_mm=b.head_diameter_mm / 2.0,",
        "head_radius_mm=b.head_diameter_mm / 2.1,",
        "head radius 5% too small",
    ),
    M(
        "job-outer-radius",
        "schemas/job.py",
        "cup_outer_radius_mm=b.cup_outer_diameter_mm / 2.0,",
        "cup_outer_radius_mm=b.cup_outer_diameter_mm / 2.1,",
        "cup outer radius 5% too small",
    ),
    M(
        "job-table-rotation-from-flexion",
        "schemas/job.py",
        "rotation_rad=tuple(v * DEG_TO_RAD for v in table.rotation_deg),",
        "rotation_rad=tuple(v * DEG_TO_RAD for v in table.flexion_deg),",
        "gait table rotation read from the flexion column",
    ),
    # -- kernels/duty_cycle.py (issue 25: the activity mix) ----------------------------------
    M(
        "mix-wear-unweighted",
        "kernels/duty_cycle.py",
        "wear_per_cycle += f * s.wear_per_cycle_mm.to_numpy()",
        "wear_per_cycle += s.wear_per_cycle_mm.to_numpy()",
        "a mix's wear adds every activity's full wear rate, not its fraction's",
    ),
    M(
        "mix-creep-pressure-unweighted",
        "kernels/duty_cycle.py",
        "mean_pressure += f * s.mean_pressure_mpa.to_numpy()",
        "mean_pressure += s.mean_pressure_mpa.to_numpy()",
        "creep reads the sum of the activities' mean pressures, not the weighted mean",
    ),
    M(
        "mix-peak-of-last-activity",
        "kernels/duty_cycle.py",
        "peak_pressure = np.maximum(peak_pressure, measured[:, 5])",
        "peak_pressure = measured[:, 5]",
        "a mixed update's peak pressure is the last solved activity's, not the largest",
    ),
    M(
        "mix-first-activity-not-last",
        "kernels/duty_cycle.py",
        "order = list(range(1, len(mix.activities))) + [0]",
        "order = list(range(len(mix.activities)))",
        "the state ends an update holding the last activity, not the first (final fields)",
    ),
    # -- kernels/batch.py (issue 31) ---------------------------------------------------------
    M(
        "batch-key-mix",
        "kernels/batch.py",
        "        inputs.activity_mix,\n",
        "",
        "designs of different duty-cycle mixes share a batch (the first design's mix runs all)",
    ),
    M(
        "batch-key-clock",
        "kernels/batch.py",
        "        inputs.cycles_per_minute,\n",
        "",
        "designs of another creep clock (cycles per minute) share a batch",
    ),
    M(
        "batch-key-interval-rule",
        "kernels/batch.py",
        "        inputs.interval_pressure,\n",
        "",
        "designs of another interval rule share a batch",
    ),
    # -- kernels/fe/j2.py, plasticity.py: the return map and the nodal fields -----------------
    M(
        "fe-return-map-denominator",
        "kernels/fe/j2.py",
        "dgamma = f / (3.0 * lame_mu_mpa + hardening_mpa)",
        "dgamma = f / (2.0 * lame_mu_mpa + hardening_mpa)",
        "radial return: plastic multiplier over 2 mu + H instead of 3 mu + H",
    ),
    M(
        "fe-nodal-no-extrapolation",
        "kernels/fe/plasticity.py",
        "w *= 1.0 + sg[d] * sa[d] / gauss",
        "w *= 1.0 + sg[d] * sa[d] * gauss",
        "Gauss-point values interpolated at +-1/3 instead of extrapolated to the corners",
    ),
    M(
        "fe-nodal-sum-not-average",
        "kernels/fe/plasticity.py",
        "return self._node_sum / np.maximum(self._node_count, 1.0)",
        "return self._node_sum / np.maximum(self._node_count - 1.0, 1.0)",
        "a shared node's value: the elements' sum over one fewer than their count",
    ),
    M(
        "fe-nodal-no-clip",
        "kernels/fe/plasticity.py",
        "return np.maximum(self.nodal_values(alpha), 0.0)",
        "return self.nodal_values(alpha)",
        "nodal equivalent plastic strain keeps the extrapolation's negative undershoot",
    ),
    # -- kernels/fe/anderson.py, yield_screen.py, projected_cg.py, circulant.py, hexmesh.py --
    M(
        "anderson-rider-sign",
        "kernels/fe/anderson.py",
        "rider -= c * (self._riders[j + 1][k] - self._riders[j][k])",
        "rider += c * (self._riders[j + 1][k] - self._riders[j][k])",
        "riders combined with the opposite coefficients",
    ),
    M(
        "anderson-restart-inverted",
        "kernels/fe/anderson.py",
        "if self._r and float(r @ r) > float(self._r[-1] @ self._r[-1]):",
        "if self._r and float(r @ r) < float(self._r[-1] @ self._r[-1]):",
        "history restarted whenever the residual shrinks (no acceleration)",
    ),
    M(
        "yield-screen-signed-change",
        "kernels/fe/yield_screen.py",
        "dp = np.abs(np.asarray(force_change_n, dtype=np.float64))",
        "dp = np.asarray(force_change_n, dtype=np.float64)",
        "stress bound from the signed force change instead of its magnitude",
    ),
    M(
        "pcg-balance-partial",
        "kernels/fe/projected_cg.py",
        "p *= 1.0 + mu @ nrm.T",
        "p *= 1.0 + 0.95 * mu @ nrm.T",
        "contact forces balanced to 95% of the load correction",
    ),
    M(
        "circulant-axis-term-sign",
        "kernels/fe/circulant.py",
        "w_hat[:, 1] -= self._y_hat[:, 1] @ a",
        "w_hat[:, 1] += self._y_hat[:, 1] @ a",
        "surface compliance: the pole's axis correction on harmonic 1 added, not subtracted",
    ),
    M(
        "fe-contact-pressure-area",
        "kernels/fe/contact.py",
        "p = force_n[k, i] / area_mm2[i]",
        "p = 1.05 * force_n[k, i] / area_mm2[i]",
        "FE nodal pressure 5% too large for its force",
    ),
    # -- schemas/paper.py ---------------------------------------------------------------------
    M(
        "paper-range-top-is-above",
        "schemas/paper.py",
        "if v > hi:",
        "if v >= hi:",
        "a value at the top of the paper's range reported above it",
    ),
    M(
        "paper-deviation-of-ours",
        "schemas/paper.py",
        'f"{(o / p - 1) * 100:+.0f}%"',
        'f"{(1 - p / o) * 100:+.0f}%"',
        "deviation relative to our value instead of the paper's",
    ),
    M(
        "paper-fig8-second-million",
        "schemas/paper.py",
        "return [float(per_mc[0]), float(per_mc[-1])]",
        "return [float(per_mc[1]), float(per_mc[-1])]",
        "Fig. 8's first-million rate from the second million",
    ),
    # -- kernels/step.py (issue 27): the fused step's own copies of the measures -------------
    M(
        "step-wear-volume-5pc",
        "kernels/step.py",
        "v_w += w * area_mm2[i]",
        "v_w += 1.05 * w * area_mm2[i]",
        "wear volume 5% too large (the fused step's path)",
    ),
    M(
        "step-creep-volume-of-wear",
        "kernels/step.py",
        "v_c += c * area_mm2[i]",
        "v_c += w * area_mm2[i]",
        "creep volume summed from the wear depths (the fused step's path)",
    ),
    M(
        "step-penetration-is-wear",
        "kernels/step.py",
        "m_h = ti.max(m_h, w + c)",
        "m_h = ti.max(m_h, w)",
        "max linear penetration without creep (the fused step's path)",
    ),
    M(
        "step-geometry-before-creep",
        "kernels/step.py",
        "move_node(i, w, c, point_ref_mm",
        "move_node(i, w, 0.0, point_ref_mm",
        "the new geometry moves by the wear only (the fused step's path)",
    ),
    M(
        "step-interval-start-first-pressure",
        "kernels/step.py",
        "        p0 = p1  # interval k starts",
        "        p0 = pressure_mpa[0, i]  # interval k starts",
        "every interval starts at the first time point's pressure (the fused step's path)",
    ),
    M(
        "cup-boundary-edge-code",
        "kernels/cup.py",
        "code = key[:, 0] * (int(key.max(initial=0)) + 1) + key[:, 1]",
        "code = key[:, 0] + key[:, 1]",
        "edges told apart by the sum of their nodes: inner edges counted as boundary (rim band)",
    ),
    M(
        "cup-rim-distance-unscaled",
        "kernels/cup.py",
        "rim = radius_mm * _unit_rim_distance(n_target)",
        "rim = _unit_rim_distance(n_target)",
        "the hemisphere's rim distances those of the unit sphere, not scaled by its radius",
    ),
    # -- kernels/wear_laws/* and schemas/material*.py (issue 25) ------------------------------
    M(
        "wearlaw-archard-csr-no-factor",
        "kernels/wear_laws/archard_csr.py",
        "return k * work",
        "return params[d, 3] * work",
        "Archard with k(CSR): the scale k_s without its cross-shear factor",
    ),
    M(
        "wearlaw-pressure-ratio-inverted",
        "kernels/wear_laws/contact_area_pressure.py",
        "depth += c * ti.pow(p / p_ref, m) * chi * length",
        "depth += c * ti.pow(p_ref / p, m) * chi * length",
        "pressure-dependent contact-area law with (p_ref / p)^m for (p / p_ref)^m",
    ),
    M(
        "wearlaw-table-segment-fraction",
        "kernels/wear_laws/table.py",
        "t = (x - g0) / (g1 - g0)",
        "t = (x - g0) / g1",
        "tabulated law: the fraction within a grid segment over the upper grid point",
    ),
    M(
        "material-per-nmm-inverted",
        "schemas/material.py",
        "per_nmm = 1.0e-3  # a metre of sliding is 1000 mm",
        "per_nmm = 1.0e3  # a metre of sliding is 1000 mm",
        "mm^3/(N m) -> mm^3/(N mm) multiplied by 1000 instead of divided",
    ),
    M(
        "material-set-overrides-the-spec",
        "schemas/material_sets.py",
        'out["material"] = {**item.material, **given_material}',
        'out["material"] = {**given_material, **item.material}',
        "a material set's values override the constants the spec gives explicitly",
    ),
    M(
        "material-set-default-exponent-5pc",
        "schemas/materials/gur1050_conventional.json",
        '"csr_exponent": 0.15,',
        '"csr_exponent": 0.1575,',
        "the default material set's C(CSR) exponent 5% off the paper's 0.15",
    ),
    # -- schemas/units.py (mg/Mc, mm/year) ----------------------------------------------------
    M(
        "units-mg-as-grams",
        "schemas/units.py",
        "return volume_mm3 * density_g_per_cm3\n",
        "return volume_mm3 * density_g_per_cm3 / 1000.0\n",
        "mass of a volume in g instead of mg (1 mm^3 x 1 g/cm^3 = 1 mg)",
    ),
    M(
        "units-per-year-inverted",
        "schemas/units.py",
        "return per_mc * cycles_per_year / MILLION",
        "return per_mc * MILLION / cycles_per_year",
        "mm/Mc -> mm/year divided by the cycles per year instead of multiplied",
    ),
    M(
        "units-penetration-rate-of-wear",
        "schemas/units.py",
        'rate = float(out["max_linear_penetration_mm"]) / n_end * MILLION',
        'rate = float(out["max_wear_depth_mm"]) / n_end * MILLION',
        "linear penetration rate from the wear depth only (creep left out)",
    ),
    M(
        "units-load-line-sign",
        "schemas/units.py",
        "return (-math.sin(a), 0.0, math.cos(a))",
        "return (math.sin(a), 0.0, math.cos(a))",
        "the load line in the cup frame inclined the other way",
    ),
    # -- kernels/cup.py, schemas/cup.py (issue 24) --------------------------------------------
    M(
        "cup-backing-centre-sign",
        "kernels/cup.py",
        "backing_centre = np.array([0.0, 0.0, cup.centre_offset_mm])\n    return BearingMesh(",
        "backing_centre = np.array([0.0, 0.0, -cup.centre_offset_mm])\n    return BearingMesh(",
        "revolved cup: the backing centre offset the other way (thickness)",
    ),
    M(
        "cup-normal-by-sphere-radius",
        "kernels/cup.py",
        "normals=points / dist[:, None],",
        "normals=points / radius_mm,",
        "revolved cup: the contact direction x / R_c (not a unit vector off the sphere)",
    ),
    M(
        "cup-chamfer-z-sign",
        "schemas/cup.py",
        "z = z - beyond * math.sin(chamfer_angle_rad)",
        "z = z + beyond * math.sin(chamfer_angle_rad)",
        "the chamfer turns back over the sphere instead of away from it",
    ),
    M(
        "cup-fillet-arc-angle",
        "schemas/cup.py",
        "phi = tm - beyond / rho",
        "phi = tm - beyond / (2.0 * rho)",
        "the fillet's angle along its arc halved (arc length over the diameter)",
    ),
    M(
        "cup-placement-anteversion-transposed",
        "schemas/cup.py",
        "r_x = np.array([[1.0, 0.0, 0.0], [0.0, ca, -sa], [0.0, sa, ca]])",
        "r_x = np.array([[1.0, 0.0, 0.0], [0.0, ca, sa], [0.0, -sa, ca]])",
        "placement: anteversion turned the other way (R_x transposed)",
    ),
    M(
        "surface-inch-factor",
        "schemas/surface_file.py",
        '"in": 25.4}',
        '"in": 2.54}',
        "a surface file in inches scaled by 2.54 mm per inch",
    ),
    M(
        "surface-outward-sign",
        "schemas/surface_file.py",
        'return face_normal, np.einsum("ij,ij->i", face_normal, a + b + c) > 0.0',
        'return face_normal, np.einsum("ij,ij->i", face_normal, a + b + c) < 0.0',
        "a surface file's faces taken as outward when they point toward the head",
    ),
    # -- kernels/translation.py, schemas/translation.py (issue 26) -----------------------------
    M(
        "translation-spring-sign",
        "kernels/translation.py",
        "return direction * np.maximum(0.0, preload - stiffness * along)[:, None]",
        "return direction * np.maximum(0.0, preload + stiffness * along)[:, None]",
        "the spring pushes harder as the head separates",
    ),
    M(
        "translation-pressure-5pc",
        "kernels/translation.py",
        "pressure_mpa[k, i] = modulus_mpa[d] / thickness_mm[i] * ti.max(overlap, 0.0)",
        "pressure_mpa[k, i] = 1.05 * modulus_mpa[d] / thickness_mm[i] * ti.max(overlap, 0.0)",
        "translated head: the written pressure 5% above the solve's foundation law",
    ),
    M(
        "translation-imposed-sample-times",
        "kernels/translation.py",
        "return direction, imposed_profile(tr, period * np.arange(n_t) / n_t)",
        "return direction, imposed_profile(tr, period * np.arange(n_t) / (n_t - 1))",
        "imposed displacement sampled over n_t - 1 intervals (off the gait's time points)",
    ),
    M(
        "translation-direction-inclination-sign",
        "kernels/translation.py",
        "cup_to_lab = rot_z(ie) @ rot_y(np.full(n_t, inputs.inclination_rad))",
        "cup_to_lab = rot_z(ie) @ rot_y(np.full(n_t, -inputs.inclination_rad))",
        "the translation direction turned into the cup frame with the inclination reversed",
    ),
    M(
        "translation-free-offset-inverted",
        "schemas/translation.py",
        "else self.preload_n / self.stiffness_n_per_mm",
        "else self.stiffness_n_per_mm / self.preload_n",
        "the spring's free offset k / P_0 instead of P_0 / k (the out-of-cup check)",
    ),
    # -- schemas/calibration.py, hipwear/calibration.py (issue 28) ----------------------------
    M(
        "calibration-soak-sum-not-mean",
        "schemas/calibration.py",
        "gain = sum(control[k] - control[0] for control in soak_mg) / len(soak_mg)",
        "gain = sum(control[k] - control[0] for control in soak_mg)",
        "ISO 14242-2 soak correction: the controls' gains summed, not averaged",
    ),
    M(
        "calibration-soak-sign",
        "schemas/calibration.py",
        "out.append((specimen_mg[0] - specimen_mg[k]) + gain)",
        "out.append((specimen_mg[0] - specimen_mg[k]) - gain)",
        "ISO 14242-2 soak correction: the soak gain subtracted instead of added",
    ),
    M(
        "calibration-cov-without-residual-variance",
        "hipwear/calibration.py",
        "cov = s2 * inv_n / np.outer(safe, safe)",
        "cov = inv_n / np.outer(safe, safe)",
        "parameter covariance (J^T W J)^-1 without the residual variance s^2",
        tests=(
            "tests/api/test_calibration.py::test_the_jacobian_stderr_matches_the_spread_of_the_estimates",
        ),
    ),
    M(
        "calibration-90pc-quantile",
        "hipwear/calibration.py",
        "return float(t.ppf(0.975, dof))",
        "return float(t.ppf(0.95, dof))",
        "the 95% interval from the one-sided 95% t quantile (a 90% interval)",
        tests=(
            "tests/api/test_calibration.py::test_intervals_cover_at_95_percent_over_noise_draws",
        ),
    ),
    # -- hipwear/study.py, schemas/study.py (issue 29) ----------------------------------------
    M(
        "study-lognormal-scale",
        "hipwear/study.py",
        "return stats.lognorm(s=p[1], scale=math.exp(p[0]))",
        "return stats.lognorm(s=p[1], scale=p[0])",
        "lognormal(mu, sigma) with mu taken as the median instead of its log",
        tests=(
            "tests/api/test_study.py::test_sample_moments_match_the_distribution_within_sampling_error",
        ),
    ),
    M(
        "study-truncate-from-zero",
        "hipwear/study.py",
        "return dist.ppf(lo + u * (hi - lo))",
        "return dist.ppf(u * (hi - lo))",
        "truncated draw: the unit points not shifted to the field's lower CDF value",
        tests=(
            "tests/api/test_study.py::test_truncate_rule_restricts_to_the_field_range_and_reject_refuses",
        ),
    ),
    M(
        "study-copula-untransposed",
        "hipwear/study.py",
        "z = stats.norm.ppf(u[:, cal]) @ _cholesky(plan.correlation).T",
        "z = stats.norm.ppf(u[:, cal]) @ _cholesky(plan.correlation)",
        "calibrated factors correlated by L instead of L^T (wrong correlation and variances)",
        tests=("tests/api/test_study.py::test_a_calibration_samples_as_its_multivariate_normal",),
    ),
    M(
        "study-outcome-mg-divided",
        "hipwear/study.py",
        'out["wear_rate_mg_per_mc"] = rate * float(density)',
        'out["wear_rate_mg_per_mc"] = rate / float(density)',
        "a study's gravimetric rate: the volumetric rate divided by the density",
        tests=("tests/api/test_study.py::test_outcomes_of_a_hand_made_series",),
    ),
    M(
        "study-outcome-peak-last",
        "hipwear/study.py",
        'peak_pressure_mpa=float(np.max(series["peak_pressure_mpa"])),',
        'peak_pressure_mpa=float(series["peak_pressure_mpa"][-1]),',
        "a study's peak pressure: the last update's instead of the run's largest",
        tests=("tests/api/test_study.py::test_outcomes_of_a_hand_made_series",),
    ),
    M(
        "study-outcome-rim-last",
        "hipwear/study.py",
        "else name] = float(np.max(values))",
        "else name] = float(values[-1])",
        "a study's rim outcomes: the last update's instead of the run's largest",
        tests=("tests/api/test_study.py::test_outcomes_of_a_hand_made_series",),
    ),
    M(
        "study-calibration-ci-halfwidth",
        "schemas/study.py",
        'd = Distribution("normal", (e.value, e.stderr))',
        'd = Distribution("normal", (e.value, 1.96 * e.stderr))',
        "a calibrated factor drawn with the 95% half-width as its sd",
        tests=("tests/api/test_study.py::test_a_calibration_samples_as_its_multivariate_normal",),
    ),
    # -- service and API modules: their own tests (outside the fast selection) ---------------
    M(
        "export-colour-scale-from-zero",
        "reports/export.py",
        "(v - lo) / (hi - lo)",
        "v / hi",
        "OBJ colour scale from 0 instead of the field's minimum",
        tests=("tests/api/test_result_files.py",),
    ),
    M(
        "export-obj-zero-based-faces",
        "reports/export.py",
        'np.savetxt(buf, np.asarray(triangles) + 1, fmt="f %d %d %d")',
        'np.savetxt(buf, np.asarray(triangles), fmt="f %d %d %d")',
        "OBJ faces 0-based",
        tests=("tests/api/test_result_files.py",),
    ),
    M(
        "export-csv-sorted-columns",
        "reports/export.py",
        "names = [n for n in (*SERIES_UNITS, *DERIVED_SERIES_UNITS) if n in series]",
        "names = sorted(n for n in (*SERIES_UNITS, *DERIVED_SERIES_UNITS) if n in series)",
        "CSV columns in alphabetical order (the header still names them)",
        tests=("tests/api/test_result_files.py",),
    ),
    M(
        "api-obj-default-field",
        "hipwear/api.py",
        "self.fields[field], field)",
        'self.fields["total_penetration_mm"], field)',
        "Result.to_obj colours by the total penetration whatever field is asked",
        tests=("tests/api/test_result_files.py",),
    ),
    M(
        "plots-bars-on-the-million-mark",
        "reports/plots.py",
        "centres = np.arange(per_million.size) + 0.5",
        "centres = np.arange(per_million.size) + 1.0",
        "wear-rate bar m drawn at m + 1 Mc instead of the middle of its million",
        tests=("tests/service/test_plot_values.py",),
    ),
    M(
        "plots-cumulative-without-origin",
        "reports/plots.py",
        "np.r_[0.0, mc], np.r_[0.0, wear]",
        "np.r_[0.0, mc], np.r_[wear[0], wear]",
        "cumulative wear line starts at the first update's volume instead of 0",
        tests=("tests/service/test_plot_values.py",),
    ),
    M(
        "plots-projection-axes-swapped",
        "reports/plots.py",
        "return np.column_stack([theta_deg * np.cos(phi), theta_deg * np.sin(phi)])",
        "return np.column_stack([theta_deg * np.sin(phi), theta_deg * np.cos(phi)])",
        "map: cup x and y swapped",
        tests=("tests/service/test_plot_values.py",),
    ),
    M(
        "cli-sweep-area-max",
        "service/cli.py",
        '"mean_contact_area_mm2": np.mean(series["mean_contact_area_mm2"]),',
        '"mean_contact_area_mm2": np.max(series["mean_contact_area_mm2"]),',
        "sweep.csv contact area: the largest of the updates instead of their mean",
        tests=("tests/service/test_sweep_metrics.py",),
    ),
    M(
        "sweeps-5mc-is-last",
        "service/routes/sweeps.py",
        "at_5mc = float(np.interp(FIVE_MC, cycles, wear))",
        "at_5mc = float(wear[-1])",
        "the 5 Mc wear volume is the last row's, not interpolated at 5 Mc",
        tests=("tests/service/test_sweep_metrics.py",),
    ),
    M(
        "worker-resume-mark-updates",
        "service/worker.py",
        "resumed_from_cycle=resume.cycles_done",
        "resumed_from_cycle=resume.updates_done",
        "a resumed job's restart point recorded as an update count, not a cycle",
        tests=(
            "tests/service/test_crash_resume.py::test_kill_9_mid_run_resumes_from_checkpoint_to_the_same_result",
        ),
    ),
    # -- kernels/cost.py (the admission estimate) and the counters it asks (issue 22: the
    # schedule's and the meshes' counts have one home each, beside their builders; the copy's
    # own slip "foundation node count without the pole" is gone with the copy) -------------
    M(
        "cost-update-count-repeats",
        "kernels/schedule.py",
        '        if n >= 1 and n > last:\n            yield n, "initial"',
        '        if n >= 1:\n            yield n, "initial"',
        "schedule: an initial-phase step that rounds to the previous one is an update again",
    ),
    M(
        "cost-steady-off-multiples",
        "kernels/schedule.py",
        "nxt = (last // update_interval_cycles + 1) * update_interval_cycles",
        "nxt = last + update_interval_cycles",
        "schedule: the steady updates counted from the initial phase's end, not on multiples",
    ),
    M(
        "cost-fe-revolved-surface-without-pole",
        "kernels/fe/hexmesh.py",
        "surface, quads = 1 + 4 * rings * rings, 4 * rings * rings",
        "surface, quads = 4 * rings * rings, 4 * rings * rings",
        "revolved FE mesh: bearing nodes counted without the pole",
    ),
    M(
        "cost-ef-memory-without-time-points",
        "kernels/cost.py",
        "memory = EF_BYTES_PER_NODE_TIME_POINT * n * n_t + EF_BYTES_PER_NODE * n + JOB_FIXED_BYTES",
        "memory = EF_BYTES_PER_NODE_TIME_POINT * n + EF_BYTES_PER_NODE * n + JOB_FIXED_BYTES",
        "foundation memory estimate without the time points",
    ),
    M(
        "cost-batch-without-copy-factor",
        "kernels/cost.py",
        "return int(JOB_FIXED_BYTES + BATCH_COPY_FACTOR * batch_size * per_design)",
        "return int(JOB_FIXED_BYTES + batch_size * per_design)",
        "a batch's memory without the copy factor (the largest batch admitted twice too big)",
    ),
    M(
        "cost-fe-revolved-cg-without-time-points",
        "kernels/cost.py",
        "cg_steps * (FE_REVOLVED_CPU_S_PER_NODE_POINT_STEP * n * n_t + FE_CPU_S_PER_CG_STEP)",
        "cg_steps * (FE_REVOLVED_CPU_S_PER_NODE_POINT_STEP * n + FE_CPU_S_PER_CG_STEP)",
        "revolved FE CPU estimate: a CG step's cost without the time points",
    ),
    # -- hipwear/calibration.py: the fit loop and the bootstrap (issue 31) --------------------
    M(
        "calibration-weights-by-variance",
        "hipwear/calibration.py",
        "    w = 1.0 / problem.sd_mm3[rows]\n",
        "    w = 1.0 / problem.sd_mm3[rows] ** 2\n",
        "fit loop: residuals weighted by 1 / sd^2 instead of 1 / sd (the squares by 1 / sd^4)",
        tests=CALIBRATION_FAST,
    ),
    M(
        "calibration-jacobian-unscaled",
        "hipwear/calibration.py",
        "return ev.jac_theta[rows] * scaling.scale[None, :] * w[:, None]",
        "return ev.jac_theta[rows] * w[:, None]",
        "fit loop: the Jacobian in units of theta while the optimiser steps in units of the start",
        tests=CALIBRATION_FAST,
    ),
    M(
        "calibration-bootstrap-without-replacement",
        "hipwear/calibration.py",
        "rng.choice(g, size=len(g), replace=True)",
        "rng.choice(g, size=len(g), replace=False)",
        "bootstrap: stations drawn without replacement (every replicate the data itself)",
        tests=CALIBRATION_FAST,
    ),
    M(
        "calibration-bootstrap-step-sign",
        "hipwear/calibration.py",
        "step = np.linalg.lstsq(jb, -(resid * w)[rows], rcond=None)[0]",
        "step = np.linalg.lstsq(jb, (resid * w)[rows], rcond=None)[0]",
        "bootstrap one-step refit: the Gauss-Newton step taken uphill",
        tests=CALIBRATION_FAST,
    ),
    M(
        "calibration-bootstrap-90pc",
        "hipwear/calibration.py",
        "float(np.percentile(boot_arr[:, i], 2.5)),",
        "float(np.percentile(boot_arr[:, i], 5.0)),",
        "bootstrap interval's lower end at the 5th percentile instead of the 2.5th",
        tests=CALIBRATION_FAST,
    ),
    # -- hipwear/study.py: the Sobol indices (issue 31) --------------------------------------
    M(
        "study-sobol-half-interval",
        "hipwear/study.py",
        '"S1_ci95": [s1 - c1, s1 + c1]',
        '"S1_ci95": [s1 - c1 / 2, s1 + c1 / 2]',
        "first-order index's 95% interval half as wide as SALib's confidence",
        tests=("tests/api/test_study.py",),
    ),
    M(
        "study-sobol-s1-st-swapped",
        "hipwear/study.py",
        'for k in ("S1", "S1_conf", "ST", "ST_conf")',
        'for k in ("ST", "ST_conf", "S1", "S1_conf")',
        "first-order and total indices reported under each other's names",
        tests=("tests/api/test_study.py",),
    ),
    M(
        "study-saltelli-b-row",
        "hipwear/study.py",
        "return np.sort(np.concatenate([starts, starts + step - 1]))",
        "return np.sort(np.concatenate([starts, starts + step - 2]))",
        "Saltelli's independent rows: the last A_B row taken for the B row",
        tests=("tests/api/test_study.py",),
    ),
    # -- this round's routes and the calibration figures (issue 31) --------------------------
    M(
        "route-calibration-plot-kind",
        "service/routes/calibrations.py",
        'if kind == "fit":',
        'if kind == "residuals":',
        "/calibrations/{id}/plot?kind=fit serves the residuals and kind=residuals the fit",
        tests=("tests/service/test_calibrations.py",),
    ),
    M(
        "route-study-samples-index-column",
        "service/routes/studies.py",
        "frame.to_csv(index=False),",
        "frame.to_csv(),",
        "samples.csv with pandas' row index as an unnamed first column",
        tests=("tests/service/test_studies.py",),
    ),
    M(
        "calibration-figure-points-are-fitted",
        "reports/calibration.py",
        '                    st["observed_mm3"],\n                    "o",',
        '                    np.add(st["observed_mm3"], st["residual_mm3"]),\n'
        '                    "o",',
        "fit figure: the stations' points drawn at the fitted values instead of the measured",
        tests=("tests/service/test_calibration_figure_values.py",),
    ),
    M(
        "calibration-figure-band-doubled",
        "reports/calibration.py",
        "ax.fill_between(x, wear - band, wear + band,",
        "ax.fill_between(x, wear - 2 * band, wear + 2 * band,",
        "fit figure: the band twice the 95% half-width",
        tests=("tests/service/test_calibration_figure_values.py",),
    ),
    M(
        "calibration-figure-residual-cycles",
        "reports/calibration.py",
        '                np.asarray(st["cycles"]) / MILLION,\n                st["residual_mm3"],',
        '                np.asarray(st["cycles"]),\n                st["residual_mm3"],',
        "residual figure: cycles, not millions of cycles, on the axis labelled Mc",
        tests=("tests/service/test_calibration_figure_values.py",),
    ),
    # -- kernels/rollback.py, kernels/membership.py, kernels/results.py (split out of
    #    kernels/loop.py this round; issue 31) ----------------------------------------------
    M(
        "rollback-restore-creep-of-wear",
        "kernels/rollback.py",
        "s.creep_mm.from_numpy(np.concatenate([cp.creep_mm for cp in cps]))",
        "s.creep_mm.from_numpy(np.concatenate([cp.wear_mm for cp in cps]))",
        "a resumed run's creep depths restored from the checkpoint's wear depths",
    ),
    M(
        "rollback-checkpoint-history-of-design-0",
        "kernels/rollback.py",
        'history_pressure_mpa=s.nodes_of(snap["history_pressure_mpa"], design).copy(),',
        'history_pressure_mpa=s.nodes_of(snap["history_pressure_mpa"], 0).copy(),',
        "a batch design's checkpoint holds the first design's history-mean pressure",
    ),
    M(
        "rollback-drops-two-rows",
        "kernels/rollback.py",
        'kept = len(series["cycles"]) - 1',
        'kept = len(series["cycles"]) - 2',
        "a stop inside an update takes the last completed update's row out too",
    ),
    M(
        "membership-checkpoint-one-update-behind",
        "kernels/membership.py",
        "loop.checkpoint, pos, index + 1, upd.cycles_end, entry.series",
        "loop.checkpoint, pos, index, upd.cycles_end, entry.series",
        "an update's checkpoint counts one update fewer than it holds (a resume repeats one)",
    ),
    M(
        "results-checkpoint-cycles-from-updates",
        "kernels/results.py",
        'cycles_done=int(z["cycles_done"]),',
        'cycles_done=int(z["updates_done"]),',
        "a checkpoint read back with its update count as its cycles",
    ),
    # -- kernels/duty_cycle.py (issue 25's activity mix; issue 31) ---------------------------
    M(
        "mix-mean-pressure-of-one-activity",
        "kernels/duty_cycle.py",
        "mean_pressure += f * s.mean_pressure_mpa.to_numpy()",
        "mean_pressure = s.mean_pressure_mpa.to_numpy()",
        "activity mix: creep from the last activity's cycle-mean pressure only",
    ),
    M(
        "mix-area-largest",
        "kernels/duty_cycle.py",
        "areas += f * area",
        "areas = np.maximum(areas, area)",
        "activity mix: contact area the largest of the activities, not fraction-weighted",
    ),
    M(
        "mix-rim-fraction-unweighted",
        "kernels/duty_cycle.py",
        "rim_fraction += f * fraction",
        "rim_fraction += fraction",
        "activity mix: rim contact fractions summed, not fraction-weighted",
    ),
    # -- kernels/fe/compliance.py (issue 31) -------------------------------------------------
    M(
        "fe-compliance-orbit-column-unpermuted",
        "kernels/fe/compliance.py",
        "out[:, sel] = stack[np.ix_(self.symmetry[qk], slot[sel])]",
        "out[:, sel] = stack[np.ix_(self.symmetry[0], slot[sel])]",
        "dense compliance: a column copied from its orbit representative without the "
        "symmetry's row map",
    ),
    M(
        "fe-compliance-eta-all-columns",
        "kernels/fe/compliance.py",
        'report("compliance", done, total, el, el / done * (total - done))',
        'report("compliance", done, total, el, el / done * total)',
        "set-up ETA of the compliance: the time per column times all columns, not those left",
    ),
    # -- kernels/fe/solver.py (issue 31) -----------------------------------------------------
    M(
        "fe-solver-unit-force-without-z",
        "kernels/fe/solver.py",
        "            for i in range(3):\n                rhs[col_dofs[cs, i], np.arange(nb)]",
        "            for i in range(2):\n                rhs[col_dofs[cs, i], np.arange(nb)]",
        "normal compliance: the unit normal force loses its z component",
    ),
    M(
        "fe-solver-surface-force-sign",
        "kernels/fe/solver.py",
        "f[:, : p.shape[1]] = p[:, :, None] * normals[None, :, :]",
        "f[:, : p.shape[1]] = -p[:, :, None] * normals[None, :, :]",
        "sparse back ends: the surface's normal contact forces pull instead of push",
    ),
    # -- kernels/fe/unknowns.py (issue 31) ---------------------------------------------------
    M(
        "fe-unknowns-creep-weight-not-squared",
        "kernels/fe/unknowns.py",
        "weights=self.w**2 * x",
        "weights=self.w * x",
        "a patch's creep compliance sum w_i x_i, not sum w_i^2 x_i",
    ),
    M(
        "fe-unknowns-patch-weight-by-count",
        "kernels/fe/unknowns.py",
        "total = np.bincount(patch, weights=area, minlength=self.n)",
        "total = np.bincount(patch, minlength=self.n)",
        "a patch's force spread by node area over the node count, not the patch area (the "
        "weights do not sum to 1)",
    ),
    # -- kernels/state.py (issue 31) ---------------------------------------------------------
    M(
        "state-batch-triangles-of-design-0",
        "kernels/state.py",
        "[mesh.triangles + d * self.n_nodes for d, mesh in enumerate(meshes)]",
        "[mesh.triangles for d, mesh in enumerate(meshes)]",
        "a batch's triangles all index the first design's nodes",
    ),
    M(
        "state-small-vectors-two-components",
        "kernels/state.py",
        "        for c in ti.static(range(3)):\n            out[q, c] = src[q][c]",
        "        for c in ti.static(range(2)):\n            out[q, c] = src[q][c]",
        "the load and head displacement copied to NumPy without their z component",
    ),
    # -- kernels/wear_laws/archard.py, contact_area.py (issue 31) ----------------------------
    M(
        "archard-sliding-for-work",
        "kernels/wear_laws/archard.py",
        "return params[d, 0] * work",
        "return params[d, 0] * sliding_in_contact",
        "Archard's law: the factor times the sliding in contact, not the frictional work",
    ),
    M(
        "archard-factor-5pc",
        "kernels/wear_laws/archard.py",
        "return params[d, 0] * work",
        "return 1.05 * params[d, 0] * work",
        "Archard's law: the factor k 5% too large",
    ),
    M(
        "contact-area-law-offset-slope-swapped",
        "kernels/wear_laws/contact_area.py",
        "wear_coefficient(csr, params[d, 0], params[d, 1], params[d, 2], params[d, 3])",
        "wear_coefficient(csr, params[d, 1], params[d, 0], params[d, 2], params[d, 3])",
        "contact-area law: C(CSR) with the offset and the slope swapped",
    ),
    M(
        "contact-area-law-work-for-sliding",
        "kernels/wear_laws/contact_area.py",
        "return c * sliding_in_contact",
        "return c * work",
        "contact-area law: C(CSR) times the frictional work, not the sliding in contact",
    ),
    # -- reports/study_report.py (issue 31) --------------------------------------------------
    M(
        "study-report-interval-upper-is-lower",
        "reports/study_report.py",
        'return f"[{v[0]:.4g}, {v[1]:.4g}]"',
        'return f"[{v[0]:.4g}, {v[0]:.4g}]"',
        "study report: every 95% interval shows its lower end twice",
        tests=("tests/service/test_study_report_values.py",),
    ),
    M(
        "study-report-sd-interval-of-mean",
        "reports/study_report.py",
        "f\"{s['sd']:.4g} {_ci(s['sd_ci95'])}\"",
        "f\"{s['sd']:.4g} {_ci(s['mean_ci95'])}\"",
        "study report: the sd's interval is the mean's",
        tests=("tests/service/test_study_report_values.py",),
    ),
    M(
        "study-report-ecdf-from-zero",
        "reports/study_report.py",
        "np.arange(1, len(s) + 1) / len(s)",
        "np.arange(len(s)) / len(s)",
        "study figure: the ECDF one sample low (0 at the smallest, never 1)",
        tests=("tests/service/test_study_report_values.py",),
    ),
    # -- schemas/geometry.py (issue 31) ------------------------------------------------------
    M(
        "geometry-cup-radius-without-clearance",
        "schemas/geometry.py",
        "return self.head_diameter_mm / 2.0 + self.radial_clearance_mm",
        "return self.head_diameter_mm / 2.0",
        "spec: the cup radius without the clearance (the thickness check, the surface files)",
    ),
    M(
        "geometry-min-thickness-5pc",
        "schemas/geometry.py",
        "MIN_THICKNESS_MM = 0.5\n",
        "MIN_THICKNESS_MM = 0.525\n",
        "spec: the thinnest accepted polyethylene 5% thicker",
    ),
    # -- schemas/kernel_inputs.py (issue 31) -------------------------------------------------
    M(
        "kernel-inputs-cup-radius-without-clearance",
        "schemas/kernel_inputs.py",
        "return self.head_radius_mm + self.radial_clearance_mm",
        "return self.head_radius_mm",
        "kernel inputs: the cup radius is the head's (no clearance)",
    ),
    M(
        "kernel-inputs-thickness-to-head",
        "schemas/kernel_inputs.py",
        "return self.cup_outer_radius_mm - self.cup_radius_mm",
        "return self.cup_outer_radius_mm - self.head_radius_mm",
        "kernel inputs: the polyethylene thickness measured to the head, not the cup surface",
    ),
    # -- schemas/loading.py (issue 31) -------------------------------------------------------
    M(
        "loading-period-end-refused",
        "schemas/loading.py",
        "if self.time_s[-1] > self.period_s:",
        "if self.time_s[-1] >= self.period_s:",
        "a gait table whose last sample is at the period is refused",
    ),
    M(
        "loading-scaled-peak-unchecked",
        "schemas/loading.py",
        "if self.table is not None and max(self.table.load_n) * self.load_scale > 50_000.0:",
        "if self.table is not None and max(self.table.load_n) > 50_000.0:",
        "a table's peak load checked against 50 kN without load_scale",
        tests=("tests/api/test_study.py::test_load_scale_multiplies_the_waveform_and_is_bounded",),
    ),
    M(
        "loading-mix-fraction-one-refused",
        "schemas/loading.py",
        "not 0.0 < self.fraction <= 1.0",
        "not 0.0 < self.fraction < 1.0",
        "a mix activity of fraction 1 is refused",
    ),
    # -- schemas/results.py (issue 31) -------------------------------------------------------
    M(
        "results-plastic-fields-for-any-yield",
        "schemas/results.py",
        'return contact.get("model") == "finite_element" and material.get("yield_stress_mpa")',
        'return contact.get("model") == "finite_element" or material.get("yield_stress_mpa")',
        "plastic strain shown for every FE run, and a foundation run with a yield stress",
        tests=(
            "tests/service/test_issue_30_shown.py::"
            "test_issue_30_only_an_elastic_plastic_fe_run_shows_plastic_strain",
        ),
    ),
    M(
        "results-peak-pressure-unit",
        "schemas/results.py",
        '"peak_pressure_mpa": "MPa",',
        '"peak_pressure_mpa": "kPa",',
        "the series' peak pressure labelled kPa",
    ),
    # -- schemas/solver.py (issue 31) --------------------------------------------------------
    M(
        "schedule-cycles-per-year-5pc",
        "schemas/solver.py",
        "DEFAULT_CYCLES_PER_YEAR = 2.24e6",
        "DEFAULT_CYCLES_PER_YEAR = 2.352e6",
        "default walking cycles per year 5% high (every mm/year)",
    ),
    M(
        "schedule-update-limit-off-by-one",
        "schemas/solver.py",
        "if after > 20_000:",
        "if after >= 20_000:",
        "a schedule of exactly 20000 geometry updates is refused",
    ),
    M(
        "schedule-creep-clock-default",
        "schemas/solver.py",
        "    cycles_per_minute: float = Field(\n        32.0,",
        "    cycles_per_minute: float = Field(\n        30.0,",
        "default creep clock 30 cycles per minute, not the paper's 32",
    ),
    # -- service/calibrations.py (issue 31) --------------------------------------------------
    M(
        "calibrate-cli-upper-from-start",
        "service/calibrations.py",
        "upper=values[1],",
        "upper=values[-1],",
        "--fit PATH=LO:HI:START reads START as the upper bound",
        tests=(
            "tests/service/test_cli_calibrate.py::test_fit_arguments_are_lower_upper_and_start",
        ),
    ),
    M(
        "calibrate-cli-interval-reversed",
        "service/calibrations.py",
        'lo, hi = e["ci95"]',
        'hi, lo = e["ci95"]',
        "hipwear calibrate prints each 95% interval upper end first",
        tests=(
            "tests/service/test_cli_calibrate.py::"
            "test_the_example_calibrates_through_the_command_line",
        ),
    ),
    # -- service/limits.py (issue 31) --------------------------------------------------------
    M(
        "limits-body-at-the-limit-refused",
        "service/limits.py",
        "too_big = int(length) > self.max_bytes",
        "too_big = int(length) >= self.max_bytes",
        "a body of exactly max_request_bytes is refused 413",
        tests=("tests/service/test_routes.py::test_a_body_of_exactly_the_limit_is_taken",),
    ),
    M(
        "limits-chunks-counted-one-at-a-time",
        "service/limits.py",
        "seen += len(chunk)",
        "seen = len(chunk)",
        "a chunked body measured by its last chunk, not its length",
        tests=("tests/service/test_request_guard.py",),
    ),
    M(
        "limits-depth-off-by-one",
        "service/limits.py",
        "if _depth(tree) > MAX_DEPTH:",
        "if _depth(tree) >= MAX_DEPTH:",
        "a body nested exactly MAX_DEPTH levels is refused",
        tests=(
            "tests/service/test_edge_guard.py::"
            "test_every_nesting_depth_gets_a_4xx_and_the_service_answers_after",
        ),
    ),
    # -- service/reported.py (issue 31) ------------------------------------------------------
    M(
        "reported-rates-wear-of-previous-row",
        "service/reported.py",
        '"wear_volume_mm3": series["wear_volume_mm3"][-1],',
        '"wear_volume_mm3": series["wear_volume_mm3"][-2],',
        "the series' rates from the wear volume of the row before the last",
        tests=("tests/service/test_reported_rates.py",),
    ),
    M(
        "reported-rates-first-penetration",
        "service/reported.py",
        "return values[-1] if values is not None and len(values) else None",
        "return values[0] if values is not None and len(values) else None",
        "the series' penetration rate from the first row's penetration",
        tests=("tests/service/test_reported_rates.py",),
    ),
    # -- service/reproduce.py (issue 31) -----------------------------------------------------
    M(
        "reproduce-csr-scale-unperturbed",
        "service/reproduce.py",
        'spec["wear_law"] = {"csr_scale": f * defaults.wear_law.csr_scale}',
        'spec["wear_law"] = {"csr_scale": defaults.wear_law.csr_scale}',
        "reproduce: the C(CSR) scale sensitivity cases run the base scale",
        tests=(
            "tests/service/test_reproduce.py::test_each_sensitivity_case_moves_its_input_by_its_factor",
        ),
    ),
    M(
        "reproduce-sensitivity-change-of-perturbed",
        "service/reproduce.py",
        'entry[f"{metric}_change_pct"] = (s[metric] / base[metric] - 1) * 100',
        'entry[f"{metric}_change_pct"] = (1 - base[metric] / s[metric]) * 100',
        "reproduce: the sensitivity's change in percent of the perturbed case, not the base",
        tests=(
            "tests/service/test_reproduce.py::test_report_numbers_are_those_of_the_result_files",
        ),
    ),
    # -- service/routes/jobs.py (issue 31) ---------------------------------------------------
    M(
        "route-job-eta-after-the-run",
        "service/routes/jobs.py",
        "eta_s=job.eta_s if running else None,",
        "eta_s=job.eta_s,",
        "a finished job still shows its last ETA",
        tests=("tests/service/test_job_public.py",),
    ),
    M(
        "route-job-fraction-of-updates",
        "service/routes/jobs.py",
        "fraction=min(1.0, done / total) if total else 0.0,",
        "fraction=min(1.0, job.updates_done / total) if total else 0.0,",
        "a job's progress fraction from its update count over its cycles",
        tests=("tests/service/test_job_public.py",),
    ),
    # -- service/studies.py (issue 31) -------------------------------------------------------
    M(
        "studies-sample-index-from-one",
        "service/studies.py",
        "({SAMPLE_KEY: i, **hs.sample_point(d, i)}",
        "({SAMPLE_KEY: i + 1, **hs.sample_point(d, i)}",
        "a served study numbers its samples from 1 (its result looks for sample 0)",
        tests=(
            "tests/service/test_studies.py::"
            "test_a_study_runs_as_sweep_points_cancels_resumes_and_matches_the_local_run",
        ),
    ),
    M(
        "studies-cli-p95-is-median",
        "service/studies.py",
        "{wear['p5']:.4g}-{wear['p95']:.4g}",
        "{wear['p5']:.4g}-{wear['p50']:.4g}",
        "hipwear study prints the median as the wear rate's 95th percentile",
        tests=("tests/api/test_study.py::test_the_example_study_runs_on_the_command_line",),
    ),
    # -- service/sweeps.py (issue 31) --------------------------------------------------------
    M(
        "sweeps-grid-at-the-limit-refused",
        "service/sweeps.py",
        "if n_points > max_points:",
        "if n_points >= max_points:",
        "a sweep of exactly the service's most grid points is refused",
        tests=("tests/service/test_sweep_grid.py",),
    ),
    M(
        "sweeps-set-under-base-material",
        "service/sweeps.py",
        'for section in ("material", "wear_law"):',
        'for section in ("wear_law",):',
        "a material_set sweep point keeps the base's material over its set's",
        tests=(
            "tests/schemas/test_material_sets.py::"
            "test_a_local_sweep_over_a_set_file_takes_the_files_material",
        ),
    ),
]

#: Modules of the package with no curated slip yet, each with why (issue 31: the list must
#: follow the code: tests/benchmarks/test_mutations.py fails on a module that is in neither
#: MUTATIONS nor here, and on one listed here that has a slip or is gone).
_PLUMBING = (
    "process, store or HTTP plumbing with no number of its own; the service tests check its "
    "behaviour (states, codes, messages), which a one-line slip list does not fit"
)
NOT_YET_MUTATED: dict[str, str] = {
    **{
        path: _PLUMBING
        for path in (
            "hipwear/client.py",
            "hipwear/precompile.py",  # Taichi's offline cache: what it caches is checked by
            # tests/test_precompile.py (a later process compiles nothing)
            "kernels/contact.py",  # the ContactModel interface and the factory (issue 27 moved
            # the contact area, and its two slips, to kernels/contact_area.py)
            "kernels/errors.py",
            "kernels/fe/threads.py",
            "kernels/runtime.py",
            "reports/plot_kinds.py",
            "schemas/api.py",
            "schemas/base.py",
            "schemas/fields.py",
            "schemas/limits.py",
            "service/admission.py",
            "service/commands.py",
            "service/config.py",
            "service/deps.py",
            "service/errors.py",
            "service/http_protocol.py",
            "service/lifecycle.py",
            "service/main.py",
            "service/problems.py",
            "service/queue.py",
            "service/routes/health.py",
            "service/routes/materials.py",
            "service/routes/ui.py",
            "service/store/calibrations.py",
            "service/store/engine.py",
            "service/store/faults.py",
            "service/store/jobs.py",
            "service/store/keys.py",
            "service/store/leases.py",
            "service/store/migrate.py",
            "service/store/progress.py",
            "service/store/reaper.py",
            "service/store/records.py",
            "service/store/sweeps.py",
            "service/store/tables.py",
            "service/store/workers.py",
        )
    },
}
