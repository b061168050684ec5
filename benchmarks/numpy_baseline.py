"""The wear and creep loop as a researcher would write it in vectorised NumPy.

Same model, same mesh, gait and schedule as ``kernels.loop`` (elastic-foundation contact,
contact-area wear law, log-law creep, trapezoid interval rule), with every per-node step as
whole-array NumPy operations. It is the speed baseline of ``benchmarks/bench_solver.py`` and an
independent implementation the tests compare the Taichi kernels against.
"""

from __future__ import annotations

import math
import time

import numpy as np

from hipwear.kernels.contact import constrained_modulus_mpa
from hipwear.kernels.gait import interval_rotations, sample_cycle
from hipwear.kernels.mesh import build_hemisphere_mesh
from hipwear.kernels.schedule import schedule_for
from hipwear.schemas.kernel_inputs import KernelInputs


def solve_contact(normal, area, stiff, h, clearance, load, disp, tol, max_it=60):
    """Newton with backtracking on the foundation energy, all time points at once."""
    mag = np.linalg.norm(load, axis=1)
    reach = (clearance + h.max() + mag / (stiff.mean() * np.pi))[:, None] * load / mag[:, None]
    e = disp.copy()
    for _ in range(max_it):
        overlap = e @ normal.T - clearance - h[None, :]  # (n_t, n)
        p = stiff[None, :] * np.maximum(overlap, 0.0)
        force = (p * area[None, :]) @ normal
        grad = force - load
        if np.all(np.linalg.norm(grad, axis=1) <= tol * mag):
            return e, p
        ka = (overlap > 0) * (stiff * area)[None, :]
        hess = np.einsum("tn,ni,nj->tij", ka, normal, normal)
        trace = np.trace(hess, axis1=1, axis2=2)
        open_ = trace <= 0  # nothing in contact: move along the load until something is
        regular = hess + 1e-12 * trace[:, None, None] * np.eye(3)
        hess = np.where(open_[:, None, None], np.eye(3), regular)
        step = -np.linalg.solve(hess, grad[:, :, None])[:, :, 0]
        step[open_] = reach[open_]

        def energy_and_residual(x):
            o = np.maximum(x @ normal.T - clearance - h[None, :], 0.0)
            f = (stiff * area * o) @ normal
            energy = 0.5 * (stiff * area * o**2).sum(axis=1) - (load * x).sum(axis=1)
            return energy, np.linalg.norm(f - load, axis=1)

        e0, r0 = energy_and_residual(e)
        t = np.ones(len(e))
        for _ in range(40):
            trial_e, trial_r = energy_and_residual(e + t[:, None] * step)
            # Armijo on the energy, or (near convergence, where energy differences are
            # round-off) a smaller force residual
            bad = (trial_e > e0 + 1e-4 * t * (grad * step).sum(axis=1)) & (trial_r >= r0)
            if not bad.any():
                break
            t = np.where(bad, 0.5 * t, t)
        e = e + np.where(open_, 1.0, t)[:, None] * step
    raise ArithmeticError("NumPy baseline contact did not converge")


def run(inputs: KernelInputs) -> dict:
    """Run the loop; returns the final wear/creep volumes, depths and the loop wall time."""
    mesh = build_hemisphere_mesh(inputs.cup_radius_mm, inputs.bearing_nodes, inputs.thickness_mm)
    cycle = sample_cycle(inputs.gait, inputs.time_points_per_cycle, inputs.inclination_rad)
    axis, angle = interval_rotations(cycle)
    x, normal, area = mesh.points_mm, mesh.normals, mesh.node_area_mm2
    velocity = np.cross(axis[:, None, :], x[None, :, :])  # (n_t, n, 3)
    speed = np.linalg.norm(velocity, axis=2)
    slide = angle[:, None] * speed
    direction = np.where(speed[..., None] > 0, velocity / np.maximum(speed, 1e-300)[..., None], 0.0)
    ref = np.where(np.abs(normal[:, :1]) > 0.9, [[0.0, 1.0, 0.0]], [[1.0, 0.0, 0.0]])
    t1 = np.cross(normal, ref)
    t1 /= np.linalg.norm(t1, axis=1, keepdims=True)
    t2 = np.cross(normal, t1)
    a = np.einsum("tni,ni->tn", direction, t1)
    b = np.einsum("tni,ni->tn", direction, t2)
    modulus = constrained_modulus_mpa(inputs.elastic_modulus_mpa, inputs.poisson_ratio)
    n = mesh.n_nodes
    wear, creep, hist = np.zeros(n), np.zeros(n), np.zeros(n)
    load = cycle.load_cup_n
    disp = np.zeros_like(load)
    schedule = schedule_for(inputs)
    t0 = time.perf_counter()
    done = 0
    for upd in schedule:
        h = wear + creep
        stiff = modulus / (mesh.thickness_mm - h)
        disp, p = solve_contact(
            normal, area, stiff, h, inputs.radial_clearance_mm, load, disp, inputs.force_tolerance
        )
        p_int = 0.5 * (p + np.roll(p, -1, axis=0))
        on = (p > 0).astype(float)
        chi = 0.5 * (on + np.roll(on, -1, axis=0))
        w = p_int * slide
        txx, tyy, txy = (w * a * a).sum(0), (w * b * b).sum(0), (w * a * b).sum(0)
        tr = txx + tyy
        root = np.sqrt((txx - tyy) ** 2 + 4 * txy**2)
        csr = np.where(tr > 0, np.maximum(0.5 * (tr - root), 0) / np.where(tr > 0, tr, 1), 0.0)
        coeff = (
            inputs.csr_scale * (inputs.csr_offset + inputs.csr_slope * csr) ** inputs.csr_exponent
        )
        wear = wear + coeff * (chi * slide).sum(0) * upd.cycles_added
        hist = (p.mean(0) * upd.cycles_added + hist * done) / (done + upd.cycles_added)
        done = upd.cycles_end
        if inputs.creep:
            decades = max(math.log10(done / inputs.cycles_per_minute), 0.0)
            creep = inputs.creep_coefficient_per_mpa * hist * decades * mesh.thickness_mm
    wall = time.perf_counter() - t0
    return {
        "wear_volume_mm3": float(wear @ area),
        "creep_volume_mm3": float(creep @ area),
        "max_wear_depth_mm": float(wear.max()),
        "max_creep_mm": float(creep.max()),
        "wear_mm": wear,
        "creep_mm": creep,
        "loop_wall_s": wall,
    }
