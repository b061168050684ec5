"""The elastic foundation with the head where it is: edge loading and microseparation
(docs/model.md §6.7).

A head that moves by millimetres in the cup (``gait.translation``) is no longer near the
concentric position the linearised gap of ``kernels.foundation`` assumes. Here node i, at its
worn position x_i [mm] (``state.point_mm``), overlaps a rigid head of radius R_h = R_c - c
[mm] and centre e [mm] by

    delta_i = R_h - |x_i - e|                                             [mm]

and the foundation answers with p_i = K_i max(0, delta_i) [MPa] (K_i = M / d_i, M the
constrained modulus of ``kernels.material``), along the head's normal m_i = (x_i - e)/|x_i - e|.
To first order in e and delta_i this is the foundation's gap (delta_i = e . n_i - c - h_i): the
concentric solve is its small-displacement limit. Only the nodes of the bearing surface carry
pressure: a head beyond the rim meets the rim edge, and nothing past it.

With the load F(t) [N] on the head and a translation along the unit direction u(t) (the lab
direction of the spec in the cup frame, which turns with the cup), the head centre minimises

    Pi(e) = sum_i 1/2 K_i A_i max(0, delta_i)^2 - F . e + V(e)

whose gradient is the force balance C(e) - F - f(e) (contact force C = sum_i p_i A_i m_i):

* spring: f(e) = u max(0, P_0 - k e . u), V = 1/2 k max(0, m - e . u)^2 with m = P_0 / k
  (V = -P_0 e . u for k = 0); 3 unknowns.
* imposed: e . u = s(t) is held and the two components across u are solved; the fixture's
  force f = u ((C - F) . u) closes the balance along u.

Damped (Gauss-)Newton as in ``kernels.foundation``, all time points at once. A time point whose
head touches nothing and has no force across it (a head that separated, in swing) is solved
with zero contact explicitly: contact 0 and load + spring (or fixture) = 0. A head that no
contact can hold (the applied force points out of the cup) raises ``ContactSolveError`` naming
the time points.
"""

from collections.abc import Sequence
from typing import Any

import numpy as np
import taichi as ti

from hipwear.schemas.kernel_inputs import KernelInputs, TranslationInputs
from hipwear.schemas.translation import LATERAL

from .contact_area import compute_contact_area
from .errors import ContactSolveError
from .foundation import N_SUMS as N_FOUNDATION_SUMS
from .foundation import ElasticFoundationContact, node_sums
from .gait import _waveforms, periodic_linear, rot_y, rot_z
from .mesh import BearingMesh
from .runtime import BLOCK, REAL, Scalars, ScalarsKN, Vectors
from .state import CupState

#: force (3), Gauss-Newton Hessian (6), energy (1), curvature term (6) per problem
N_SUMS = 16


@ti.func
def head_overlap(x: ti.template(), e: ti.template(), head_radius_mm: REAL):
    """(overlap R_h - |x - e| [mm], head normal (x - e)/|x - e| [-]) of one node."""
    r = x - e
    dist = r.norm()
    m = r / ti.max(dist, 1e-300)
    return head_radius_mm - dist, m


@ti.kernel
def accumulate_translated_forces(
    point_mm: Vectors,
    area_mm2: Scalars,
    thickness_mm: Scalars,
    head_disp_mm: ti.types.ndarray(dtype=REAL, ndim=2),
    active: ti.types.ndarray(dtype=ti.i32, ndim=1),
    head_radius_mm: ti.types.ndarray(dtype=REAL, ndim=1),
    modulus_mpa: ti.types.ndarray(dtype=REAL, ndim=1),
    block: ti.i32,
    sums: ti.types.ndarray(dtype=REAL, ndim=2),
):
    """Contact force, Hessian and strain energy per (design, time point).

    The Hessian of 1/2 K A delta^2 is K A (m m^T - delta (I - m m^T) / |x - e|): its
    Gauss-Newton part and the curvature part (the head's normal turns as it moves) are summed
    apart, so the solve can drop the second where it would make the sum indefinite.

    Reads: point_mm, area_mm2, thickness_mm (B n); head_disp_mm (B n_t, 3) [mm]; active
    (B n_t); head_radius_mm [mm], modulus_mpa [MPa] (B).
    Writes: sums (B n_t, 16) = C [N], sum K A m m^T (xx yy zz xy xz yz) [N/mm], energy
    [N mm], sum K A delta / |x - e| (I - m m^T) (same order) [N/mm].
    """
    for q, c in ti.ndrange(sums.shape[0], sums.shape[1]):
        sums[q, c] = 0.0
    n_t = sums.shape[0] // head_radius_mm.shape[0]
    n = point_mm.shape[0] // head_radius_mm.shape[0]
    n_blocks = (n + block - 1) // block
    for q, b in ti.ndrange(sums.shape[0], n_blocks):
        if active[q] != 0:
            d = q // n_t
            e = ti.Vector([head_disp_mm[q, 0], head_disp_mm[q, 1], head_disp_mm[q, 2]], dt=REAL)
            acc = ti.Vector.zero(REAL, N_FOUNDATION_SUMS)  # force, Gauss-Newton, energy
            curv = ti.Vector.zero(REAL, N_SUMS - N_FOUNDATION_SUMS)  # the curvature part
            for j in range(block):
                i = d * n + b * block + j
                if b * block + j < n:
                    overlap, m = head_overlap(point_mm[i], e, head_radius_mm[d])
                    if overlap > 0.0:
                        ka = modulus_mpa[d] / thickness_mm[i] * area_mm2[i]
                        fa = ka * overlap
                        cu = fa / (head_radius_mm[d] - overlap)
                        acc += node_sums(fa, ka, m, overlap)
                        curv += ti.Vector(
                            [
                                cu * (1.0 - m[0] * m[0]),
                                cu * (1.0 - m[1] * m[1]),
                                cu * (1.0 - m[2] * m[2]),
                                -cu * m[0] * m[1],
                                -cu * m[0] * m[2],
                                -cu * m[1] * m[2],
                            ]
                        )
            for c in ti.static(range(N_FOUNDATION_SUMS)):
                sums[q, c] += acc[c]  # atomic: one add per block
            for c in ti.static(range(N_SUMS - N_FOUNDATION_SUMS)):
                sums[q, N_FOUNDATION_SUMS + c] += curv[c]


@ti.kernel
def write_translated_fields(
    point_mm: Vectors,
    thickness_mm: Scalars,
    head_disp_mm: ti.types.ndarray(dtype=REAL, ndim=2),
    head_radius_mm: ti.types.ndarray(dtype=REAL, ndim=1),
    modulus_mpa: ti.types.ndarray(dtype=REAL, ndim=1),
    pressure_mpa: ScalarsKN,
    contact_level_mm: ScalarsKN,
):
    """Pressure and overlap of every (time point, node) at the solved head positions.

    Reads: point_mm, thickness_mm (B n); head_disp_mm (B n_t, 3) [mm]; head_radius_mm [mm],
    modulus_mpa [MPa] (B).
    Writes: pressure_mpa [MPa], contact_level_mm [mm] (n_t, B n).
    """
    n_t = pressure_mpa.shape[0]
    n_designs = head_radius_mm.shape[0]
    n = point_mm.shape[0] // n_designs
    for d, k, j in ti.ndrange(n_designs, n_t, n):
        i = d * n + j
        q = d * n_t + k
        e = ti.Vector([head_disp_mm[q, 0], head_disp_mm[q, 1], head_disp_mm[q, 2]], dt=REAL)
        overlap, _m = head_overlap(point_mm[i], e, head_radius_mm[d])
        contact_level_mm[k, i] = overlap
        pressure_mpa[k, i] = modulus_mpa[d] / thickness_mm[i] * ti.max(overlap, 0.0)


def separation_direction(inputs: KernelInputs, n_t: int) -> np.ndarray:
    """(n_t, 3) cup-frame unit vectors along which the separation is measured: the
    translation's direction, lateral (``schemas.translation.LATERAL``) without one."""
    if inputs.translation is not None:
        return translation_in_cup(inputs, n_t)[0]
    return _lab_to_cup(inputs, n_t, LATERAL)


def _lab_to_cup(inputs: KernelInputs, n_t: int, direction) -> np.ndarray:
    gait = inputs.gait
    period = 1.0 if gait.preset is not None else gait.period_s
    t = period * np.arange(n_t) / n_t
    _load, _fe, _aa, ie = _waveforms(gait, t)
    cup_to_lab = rot_z(ie) @ rot_y(np.full(n_t, inputs.inclination_rad))
    return np.einsum("kji,j->ki", cup_to_lab, np.asarray(direction, dtype=np.float64))


def translation_in_cup(inputs: KernelInputs, n_t: int) -> tuple[np.ndarray, np.ndarray | None]:
    """The translation direction in the cup frame and the imposed displacement at the n_t time
    points of ``kernels.gait.sample_cycle``.

    Returns:
        direction: (n_t, 3) unit vectors, cup frame [-].
        imposed_mm: (n_t,) displacement along them [mm], or None for the spring form.
    """
    tr = inputs.translation
    assert tr is not None
    direction = _lab_to_cup(inputs, n_t, tr.direction)
    if tr.kind == "spring":
        return direction, None
    period = 1.0 if inputs.gait.preset is not None else inputs.gait.period_s
    return direction, imposed_profile(tr, period * np.arange(n_t) / n_t)


def imposed_profile(tr: TranslationInputs, t: np.ndarray) -> np.ndarray:
    """s(t) [mm]: the imposed profile interpolated linearly and periodically (period
    ``tr.period_s``) at times t [s]."""
    return periodic_linear(
        np.asarray(tr.time_s, dtype=np.float64),
        np.asarray(tr.displacement_mm, dtype=np.float64),
        tr.period_s,
        t,
    )


def spring_force(
    disp: np.ndarray, direction: np.ndarray, stiffness: np.ndarray, preload: np.ndarray
) -> np.ndarray:
    """f = u max(0, P_0 - k e . u) [N] per problem: (q, 3) from (q, 3) displacements."""
    along = np.einsum("ki,ki->k", disp, direction)
    return direction * np.maximum(0.0, preload - stiffness * along)[:, None]


def _plane_basis(u: np.ndarray) -> np.ndarray:
    """(q, 3, 2): two unit vectors across each u, orthogonal to it and to each other."""
    trial = np.where(np.abs(u[:, 0:1]) < 0.9, [[1.0, 0.0, 0.0]], [[0.0, 1.0, 0.0]])
    a = np.cross(u, trial)
    a /= np.linalg.norm(a, axis=1)[:, None]
    b = np.cross(u, a)
    return np.stack([a, b], axis=2)


class TranslatedFoundationContact(ElasticFoundationContact):
    """The elastic foundation of designs whose head translates (``gait.translation``).

    Every design of a batch must have a translation (``kernels.batch`` groups on it). After
    each solve, ``spring_force_n`` (B n_t, 3) holds the spring's (or the fixture's) force on
    the head [N] and ``separation_mm`` (B n_t,) the head centre's displacement along the
    translation direction [mm].
    """

    def __init__(
        self,
        inputs: KernelInputs | Sequence[KernelInputs],
        mesh: BearingMesh | Sequence[BearingMesh] | None = None,
    ):
        super().__init__(inputs, mesh)
        for d, design in enumerate(self.designs):
            if design.translation is None:
                raise ValueError(f"design {d} has no gait.translation: use the foundation")
        n_t = self.designs[0].time_points_per_cycle
        parts = [translation_in_cup(i, n_t) for i in self.designs]
        self.direction = np.concatenate([p[0] for p in parts])
        self.imposed = self.designs[0].translation.kind == "imposed"  # type: ignore[union-attr]
        if any((p[1] is None) == self.imposed for p in parts):
            raise ValueError("a batch mixes imposed and spring translations")
        self.imposed_mm = np.concatenate([p[1] for p in parts]) if self.imposed else None
        tr = [i.translation for i in self.designs]
        self.stiffness = np.repeat([t.stiffness_n_per_mm for t in tr], n_t)  # type: ignore[union-attr]
        self.preload = np.repeat([t.preload_n for t in tr], n_t)  # type: ignore[union-attr]
        self.head_radius_mm = np.array(
            [i.cup_radius_mm - i.radial_clearance_mm for i in self.designs]
        )
        self.spring_force_n = np.zeros_like(self.direction)
        self.separation_mm = np.zeros(len(self.direction))
        #: (n_t, B n) overlap of the last solve [mm] (> 0 in contact), which its contact area
        #: reads (``kernels.contact_area``); the state holds no level
        self.contact_level_mm: Any = None

    def level_for(self, state: CupState):
        """``contact_level_mm``, made for the state's shape when it has another."""
        shape = (state.n_t, state.n_designs * state.n_nodes)
        if self.contact_level_mm is None or self.contact_level_mm.shape != shape:
            self.contact_level_mm = ti.ndarray(REAL, shape=shape)
        return self.contact_level_mm

    def select(self, designs: Sequence[int]) -> "TranslatedFoundationContact":
        return TranslatedFoundationContact(
            [self.designs[d] for d in designs], [self.meshes[d] for d in designs]
        )

    def _evaluate_at(self, state: CupState, disp: np.ndarray, active: np.ndarray) -> np.ndarray:
        sums = np.zeros((len(disp), N_SUMS))
        accumulate_translated_forces(
            state.point_mm,
            state.area_mm2,
            state.thickness_mm,
            np.ascontiguousarray(disp, dtype=np.float64),
            np.ascontiguousarray(active, dtype=np.int32),
            self.head_radius_mm,
            self.modulus_mpa,
            BLOCK,
            sums,
        )
        return sums

    def _to_first_contact(
        self,
        state: CupState,
        disp: np.ndarray,
        free: np.ndarray,
        applied: np.ndarray,
        basis: np.ndarray,
    ) -> np.ndarray:
        """Steps (in the unknowns) that carry each free head along its applied force (across
        u for the imposed form) to just past its first node: the smallest t >= 0 with
        |x_i - e - t v| = R_h over the nodes. NaN where no node lies ahead (the head leaves)."""
        points = state.point_mm.to_numpy()
        n, n_t = state.n_nodes, state.n_t
        nw = basis.shape[2] if self.imposed else 3
        out = np.zeros((len(disp), nw))
        for k in np.flatnonzero(free):
            v = applied[k]
            if self.imposed:
                v = basis[k] @ (basis[k].T @ v)
            norm = np.linalg.norm(v)
            if norm == 0.0:
                continue
            v = v / norm
            d = k // n_t
            r = points[d * n : (d + 1) * n] - disp[k]
            rv = r @ v
            disc = rv * rv - np.einsum("ij,ij->i", r, r) + self.head_radius_mm[d] ** 2
            t1 = np.where(disc > 0.0, rv - np.sqrt(np.maximum(disc, 0.0)), np.inf)
            ahead = t1[t1 > -1e-12]
            t = float(ahead.min()) if len(ahead) else np.inf
            if not np.isfinite(t):
                out[k] = np.nan
                continue
            # just past first touch: an overlap of a thousandth of the clearance
            t = max(t, 0.0) + 1e-3 * float(self.clearance_mm[d])
            out[k] = (basis[k].T @ v) * t if self.imposed else v * t
        return out

    def _applied(self, disp: np.ndarray, load: np.ndarray):
        """(applied force F + f [N], its potential -F . e + V [N mm], its stiffness [N/mm])
        of the spring form at the displacements ``disp``."""
        u, k, p0 = self.direction, self.stiffness, self.preload
        along = np.einsum("ki,ki->k", disp, u)
        f = spring_force(disp, u, k, p0)
        compressed = p0 - k * along > 0.0
        free = np.where(k > 0.0, p0 / np.where(k > 0.0, k, 1.0), 0.0)
        pot = np.where(
            k > 0.0, 0.5 * k * np.maximum(0.0, free - along) ** 2, -p0 * along
        ) - np.einsum("ki,ki->k", load, disp)
        stiff = np.where(compressed, k, 0.0)[:, None, None] * np.einsum("ki,kj->kij", u, u)
        return load + f, pot, stiff

    def solve(self, state: CupState) -> None:
        """Solve every (design, time point); see the module docstring.

        Raises:
            ContactSolveError: a time point not balanced to ``force_tolerance`` within
                ``max_iterations`` evaluations; the message says when no contact can hold
                the head (it leaves the cup).
        """
        load = state.load_n.to_numpy()
        q = len(load)
        u = self.direction
        tolerance = self._per_problem(state, self.tolerance)
        clearance = self._per_problem(state, self.clearance_mm)
        basis = _plane_basis(u)
        if self.imposed:
            assert self.imposed_mm is not None
            base = u * self.imposed_mm[:, None]
        else:
            base = np.zeros_like(load)
        # unknowns: w (q, 3) for the spring, (q, 2) across u for the imposed form
        nw = 2 if self.imposed else 3

        def position(w: np.ndarray) -> np.ndarray:
            return base + (np.einsum("kij,kj->ki", basis, w) if self.imposed else w)

        def balance(w: np.ndarray, active: np.ndarray):
            """(gradient, Hessian, energy, residual force, applied force, trace of the
            contact's Hessian: 0 where the head touches nothing) at w."""
            e = position(w)
            s = self._evaluate_at(state, e, active)
            c = s[:, 0:3]
            h = np.empty((q, 3, 3))
            h[:, 0, 0], h[:, 1, 1], h[:, 2, 2] = s[:, 3], s[:, 4], s[:, 5]
            h[:, 0, 1] = h[:, 1, 0] = s[:, 6]
            h[:, 0, 2] = h[:, 2, 0] = s[:, 7]
            h[:, 1, 2] = h[:, 2, 1] = s[:, 8]
            curv = np.empty((q, 3, 3))
            curv[:, 0, 0], curv[:, 1, 1], curv[:, 2, 2] = s[:, 10], s[:, 11], s[:, 12]
            curv[:, 0, 1] = curv[:, 1, 0] = s[:, 13]
            curv[:, 0, 2] = curv[:, 2, 0] = s[:, 14]
            curv[:, 1, 2] = curv[:, 2, 1] = s[:, 15]
            if self.imposed:
                grad = np.einsum("kij,ki->kj", basis, c - load)
                hess = np.einsum("kia,kij,kjb->kab", basis, h, basis)
                curv = np.einsum("kia,kij,kjb->kab", basis, curv, basis)
                energy = s[:, 9] - np.einsum("ki,ki->k", load, e)
                fixture = u * np.einsum("ki,ki->k", c - load, u)[:, None]
                residual = c - load - fixture
                applied = load + fixture
            else:
                applied, pot, stiff = self._applied(e, load)
                grad = c - applied
                hess = h + stiff
                energy = s[:, 9] + pot
                residual = grad
            # Newton's own Hessian where it stays positive definite, Gauss-Newton elsewhere
            exact = hess - curv
            definite = np.linalg.eigvalsh(exact)[:, 0] > 1e-9 * np.trace(hess, axis1=1, axis2=2)
            hess = np.where(definite[:, None, None], exact, hess)
            contact_trace = s[:, 3] + s[:, 4] + s[:, 5]
            return grad, hess, energy, residual, applied, contact_trace

        warm = state.head_disp_mm.to_numpy()
        w = np.einsum("kij,ki->kj", basis, warm - base) if self.imposed else warm.copy()
        grad, hess, energy, residual, applied, ctr = balance(w, np.ones(q, dtype=np.int32))
        scale = np.maximum(np.linalg.norm(applied, axis=1), np.linalg.norm(load, axis=1))
        scale = np.maximum(scale, 1e-12)
        done = np.linalg.norm(residual, axis=1) <= tolerance * scale
        eye = np.eye(nw)
        max_step = np.maximum(4.0 * clearance, 0.25)  # [mm]
        for it in range(1, self.max_iterations + 1):
            if done.all():
                break
            # a head touching nothing moves along the applied force to its first node (the
            # energy falls linearly until then); Newton steps are capped at ``max_step`` so
            # that a head on a few rim nodes slides along the rim instead of jumping off it
            free = ctr <= 0.0
            trace = np.trace(hess, axis1=1, axis2=2)
            reg = hess + (1e-12 * np.maximum(trace, 1e-300))[:, None, None] * eye
            safe = np.where((trace > 0.0)[:, None, None], reg, eye)
            step = -np.linalg.solve(safe, grad[:, :, None])[:, :, 0]
            length = np.linalg.norm(step, axis=1)
            step *= np.minimum(1.0, max_step / np.maximum(length, 1e-300))[:, None]
            if free.any():
                push = self._to_first_contact(state, position(w), free, applied, basis)
                if not self.imposed:
                    # a spring and a load both along u: the free head's balance is the
                    # spring's own, e . u = (P_0 + F . u) / k (the separated head of swing),
                    # unless a node lies nearer on the way (then the first-contact push)
                    g_u = np.einsum("ki,ki->k", grad, u)
                    across = grad - u * g_u[:, None]
                    k_on = self.stiffness * (np.trace(hess, axis1=1, axis2=2) > 0.0)
                    along = (np.linalg.norm(across, axis=1) <= tolerance * scale) & (k_on > 0)
                    spring_step = -u * (g_u / np.where(along, k_on, 1.0))[:, None]
                    reach = np.linalg.norm(push, axis=1)  # NaN: nothing ahead
                    shorter = ~(np.linalg.norm(spring_step, axis=1) > reach)
                    push = np.where((along & shorter)[:, None], spring_step, push)
                step = np.where(free[:, None], push, step)
            gone = ~np.all(np.isfinite(step), axis=1)  # nothing ahead of a free head
            step[gone] = 0.0
            t = np.ones(q)
            accepted = done | gone
            w_new = w.copy()
            for _ in range(30):  # backtracking on the energy (Armijo)
                trial = np.where(accepted[:, None], w, w + t[:, None] * step)
                g2, h2, en2, r2, a2, c2 = balance(trial, (~accepted).astype(np.int32))
                ok = (~accepted) & (
                    en2 <= energy + 1e-4 * t * np.einsum("ki,ki->k", grad, step) + 1e-12 * scale
                )
                w_new[ok] = trial[ok]
                for arr, new in ((grad, g2), (hess, h2), (energy, en2), (residual, r2),
                                 (applied, a2), (ctr, c2)):  # fmt: skip
                    arr[ok] = new[ok]
                accepted |= ok
                if accepted.all():
                    break
                t = np.where(accepted, t, 0.5 * t)
            w = w_new
            scale = np.maximum(np.linalg.norm(applied, axis=1), np.linalg.norm(load, axis=1))
            scale = np.maximum(scale, 1e-12)
            done = np.linalg.norm(residual, axis=1) <= tolerance * scale
            self.iterations = it
        e = position(w)
        if not done.all():
            bad = np.flatnonzero(~done)
            lost = bad[ctr[bad] <= 0.0]
            rel = float(np.max(np.linalg.norm(residual[bad], axis=1) / scale[bad]))
            what = (
                f"no contact can hold the head at time point(s) "
                f"{sorted({int(k) % state.n_t for k in lost})} "
                "(load and spring push it out of the cup)"
                if len(lost)
                else f"relative force residual {rel:.3g}"
            )
            err = ContactSolveError(
                f"elastic-foundation contact with a translating head did not balance the load "
                f"within {self.max_iterations} iterations: {what}"
            )
            err.designs = sorted({int(k) // state.n_t for k in bad})  # type: ignore[attr-defined]
            raise err
        write_translated_fields(
            state.point_mm,
            state.thickness_mm,
            np.ascontiguousarray(e),
            self.head_radius_mm,
            self.modulus_mpa,
            state.pressure_mpa,
            self.level_for(state),
        )
        compute_contact_area(
            state.triangle_area_mm2, state.triangles, self.contact_level_mm, BLOCK,
            state.contact_area_mm2,
        )  # fmt: skip
        self.spring_force_n = applied - load
        self.separation_mm = np.einsum("ki,ki->k", e, u)
        state.force_residual_n.from_numpy(np.ascontiguousarray(residual))
        state.head_disp_mm.from_numpy(np.ascontiguousarray(e))
