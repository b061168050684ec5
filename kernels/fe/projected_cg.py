"""The Polonsky-Keer projected conjugate gradient for the FE contact QP (docs/fe.md, docs/model.md
§6.5), generalised to a load vector and to the implicit creep coupling. NumPy only.

    min 1/2 P^T G P + phi^T P   s.t.  P >= 0,  sum_i P_i n_i = F        (per time point)

Every iterate has P >= 0 (negative forces clipped, penetrating free nodes re-entered within the
iteration) and sum P n = F (restored multiplicatively, P_i (1 + n_i . mu), which keeps the
sign), so force balance holds to round-off and contact-set changes happen inside one CG
sequence, which cannot cycle. The time points share each compliance product (one BLAS-3 call
or one set of harmonic products per step). Reference: Polonsky & Keer, Wear 231 (1999) 206.
"""

import numpy as np

from hipwear.kernels.errors import ContactSolveError


class ContactNotConvergedError(ContactSolveError):
    """The contact iteration did not converge; records the time point (and, once the loop has
    seen it, the cycle), so a job fails with the loop's own error type."""

    def __init__(self, message: str, time_point: int, cycle: int | None = None):
        super().__init__(message, cycle)
        self.time_point = time_point

    def __str__(self) -> str:
        return f"{super().__str__()} [time point {self.time_point}]"

    def __reduce__(self):
        return (type(self), (self.message, self.time_point, self.cycle))


def outer_normals(nrm):
    """(n_c, 9) n_i n_j per node, so that sum_c w_tc n_c n_c^T is one matrix product."""
    return (nrm[:, :, None] * nrm[:, None, :]).reshape(len(nrm), 9)


def balance_multiplicative(p, nrm, load, loaded, nn=None):
    """P_i (1 + n_i . mu) with mu such that sum P n = F; keeps the sign of P while the
    correction is small (1 + n_i . mu > 0).

    Args: p (n_c, n_t) [N]; nrm (n_c, 3); load (n_t, 3) [N]; loaded (n_t,) bool;
    nn: ``outer_normals(nrm)`` if already computed. Returns a new (n_c, n_t) array.
    """
    rows = np.array(np.asarray(p, dtype=np.float64).T, order="C")
    return _balance_rows(rows, nrm, load, loaded, nn).T


def _balance_rows(p, nrm, load, loaded, nn=None):
    """``balance_multiplicative`` of the time-major p (n_t, n_c), in place; returns p."""
    nn = outer_normals(nrm) if nn is None else nn
    m = (p @ nn).reshape(-1, 3, 3)
    m[~loaded] = np.eye(3)
    resid = load - p @ nrm
    mu = np.linalg.solve(m, resid[:, :, None])[:, :, 0]
    p *= 1.0 + mu @ nrm.T
    p[~loaded] = 0.0
    return p


class RigidFit:
    """The least-squares rigid approach over a contact set: e minimising sum over the contact
    of (u_i - n_i . e)^2 per time point. The normal matrices sum_c n_c n_c^T of the set are
    factorised once, for every field fitted on the same set (a CG step fits two).

    Time-major, as the CG keeps its arrays (``polonsky_keer``): contact (n_t, n_c) bool;
    nrm (n_c, 3); loaded (n_t,) bool; nn: ``outer_normals``.
    """

    def __init__(self, nrm, contact, loaded, nn=None):
        nn = outer_normals(nrm) if nn is None else nn
        self.nrm = nrm
        self.weight = contact.astype(np.float64)
        s_mat = (self.weight @ nn).reshape(-1, 3, 3)
        # trace = the number of contact nodes (unit normals): under 3 the fit is not unique
        s_mat[~loaded | (np.trace(s_mat, axis1=1, axis2=2) < 2.5)] = np.eye(3)
        self._s_inv = np.linalg.inv(s_mat)

    def __call__(self, u):
        """e (n_t, 3) [mm] of the field u (n_t, n_c) [mm]."""
        rhs = (self.weight * u) @ self.nrm
        return np.einsum("tij,tj->ti", self._s_inv, rhs)


def kkt_check(u, fit, loaded, tolerance_mm):
    """(done (n_t,), e, gap, gap on the contact set) of displacement-plus-gap u = G P + phi
    (n_t, n_c) [mm], time-major, with ``fit`` the ``RigidFit`` of the contact set P > 0: a time
    point is done when its gap is within the tolerance on the contact set and no free node
    penetrates beyond it (e by least squares over the contact set). The gap is made in u's
    memory (u is not needed after)."""
    e = fit(u)
    gap = u
    gap -= e @ fit.nrm.T
    g_in = fit.weight * gap  # the gap on the contact set, 0 off it
    pen = np.maximum(g_in.max(axis=1), -g_in.min(axis=1))
    free_pen = np.minimum((gap - g_in).min(axis=1), 0.0)
    return ~loaded | ((pen <= tolerance_mm) & (free_pen >= -tolerance_mm)), e, gap, g_in


def polonsky_keer(
    apply,
    apply_dir,
    nrm,
    phi,
    load,
    loaded,
    p,
    *,
    tolerance_mm,
    max_steps,
    kappa=None,
    precondition=None,
    reentry=None,
):
    """Projected CG over all time points; returns (P (n_c, n_t) [N], e (n_t, 3) [mm], steps).

    Without ``kappa`` the time points are independent problems that share each dense product
    (per-time-point CG scalars). With ``kappa`` (n_c,) [mm/N] the displacement gains
    kappa_i sum_k P_ik (the implicit creep): one CG over all time points, scalars summed over
    them, so the coupling enters every search direction.

    The iteration keeps its arrays time-major, (n_t, n_c): its per-time-point sums then run
    along contiguous rows (NumPy reduces a (4709, 16) array along its first axis ~10x slower
    than its transpose along the second); only the products see the candidate-major layout.

    Args:
        apply: x (n_c, n_t) [N] -> G x (n_c, n_t) [mm], the compliance of the candidates
            (a dense matrix product or ``circulant.SurfaceCompliance``); apply_dir: the same,
            possibly in single precision, for the direction products (they only set the step
            length tau; u = G P + phi, whose gaps decide convergence, stays in double).
        nrm: (n_c, 3) normals; phi: (n_c, 1) or (n_c, n_t) c + h [mm]; load: (n_t, 3) [N];
            loaded: (n_t,).
        p: (n_c, n_t) a feasible start (P >= 0, balanced).
        tolerance_mm: accepted penetration on the contact set [mm]; max_steps: CG steps.
        precondition: (g, contact) -> z = M^-1 g for gaps g (n_t, n_c), time-major, that
            vanish off the contact set ``contact`` (n_t, n_c) bool, M^-1 symmetric positive
            definite on it (None: z = g, the plain Polonsky-Keer CG); the search direction is
            z on the contact set. ``reentry`` (n_c,) [-] scales the step a penetrating free
            node re-enters with, -tau * reentry * gap (None: 1); it should be the diagonal of
            M^-1. The stopping test and the answer are those of the problem in P whatever the
            preconditioner.

    Raises:
        ContactNotConvergedError: not converged in ``max_steps`` (names the first time point).
    """
    n_t = p.shape[1]
    coupled = kappa is not None
    every_loaded = bool(loaded.all())
    kappa_row = None if kappa is None else np.asarray(kappa, np.float64)[None, :]

    def hessian(x, op=apply):
        out = np.array(op(x.T).T, order="C")
        if coupled:
            out += kappa_row * x.sum(axis=0, keepdims=True)
        return out

    def dot(a, b):
        per_t = np.einsum("tc,tc->t", a, b)
        return np.full(n_t, per_t.sum()) if coupled else per_t

    d = 1.0 if reentry is None else np.asarray(reentry, np.float64)[None, :]
    if precondition is None:
        precondition = lambda g, contact: g  # noqa: E731
    nn = outer_normals(nrm)
    phi_t = np.ascontiguousarray(np.asarray(phi, np.float64).T)
    p = np.array(p.T, dtype=np.float64, order="C")
    t = np.zeros_like(p)
    g_old = np.ones(n_t)
    delta = np.zeros(n_t)
    e = np.zeros((n_t, 3))
    done = np.zeros(n_t, dtype=bool)
    for step in range(1, max_steps + 1):
        u = hessian(p)
        u += phi_t
        contact = p > 0.0
        if not every_loaded:
            contact &= loaded[:, None]
        fit = RigidFit(nrm, contact, loaded, nn)  # one factorisation for both fits below
        done, e, gap, g_in = kkt_check(u, fit, loaded, tolerance_mm)
        if done.all():
            return np.ascontiguousarray(p.T), np.where(loaded[:, None], e, 0.0), step
        if coupled:
            done = ~loaded  # one CG: every loaded time point moves until all are done
        z = precondition(g_in, contact)
        g_norm = dot(g_in, z)
        t *= (delta * g_norm / g_old)[:, None]
        t += z
        t *= fit.weight  # the direction lives on the contact set
        g_old = np.where(g_norm > 0.0, g_norm, 1.0)
        r = hessian(t, apply_dir)
        r -= fit(r) @ nrm.T
        rt = dot(r, t)  # t vanishes off the contact set
        tau = np.where(done | (rt <= 0.0), 0.0, dot(g_in, t) / np.where(rt > 0.0, rt, 1.0))
        p -= tau[:, None] * t
        np.maximum(p, 0.0, out=p)
        overlap = (p == 0.0) & (gap < 0.0)
        if not (coupled and every_loaded):  # (coupled, all loaded: no time point is done)
            overlap &= (~done & loaded)[:, None]
        moved = overlap.any(axis=1)
        delta = np.where(moved, 0.0, 1.0)
        if coupled:
            delta = np.full(n_t, 0.0 if moved.any() else 1.0)
        if moved.any():
            np.copyto(p, -tau[:, None] * d * gap, where=overlap)
        _balance_rows(p, nrm, load, loaded, nn)
    raise ContactNotConvergedError(
        "Polonsky-Keer contact iteration did not converge", int(np.argmin(done))
    )
