"""The contact's plastic iteration made faster (kernels/fe/anderson.py, plasticity.py) against
references that do without the speed-ups.

1. Anderson mixing on a linear contraction x = A x + b (spectral radius 0.95): it reaches the
   fixed point (I - A)^-1 b, solved here by LAPACK, in far fewer iterations than the plain
   iteration, and a rider C x mixed along equals C applied to the mixed iterate.
2. The thin steep cup that yields (4 mm, 60 deg): the accelerated iteration stops at the fixed
   point the plain one reaches with a 1000x tighter tolerance, within the default tolerance's
   own error, in fewer iterations.
3. The return map restricted to the hexes that can flow (plastic ones and those whose centre
   bound reaches sigma_y) returns the same state as the return map over every hex: for one
   time point from the committed state, and over solves that yield and go on yielding (the
   chained time points, k from the new state of k - 1) against a run whose cycle step uses the
   full return map.
"""

import dataclasses

import numpy as np
import pytest

from hipwear.kernels.fe.anderson import AndersonMixing
from hipwear.kernels.fe.contact import FiniteElementContact

from .helpers import fe_inputs, twin_peak_load_n

SY_MPA = 10.8


def _contraction(n=40, radius=0.95, seed=3):
    rng = np.random.default_rng(seed)
    q, _ = np.linalg.qr(rng.standard_normal((n, n)))
    a = q @ np.diag(radius * np.linspace(-1.0, 1.0, n)) @ q.T
    return a, rng.standard_normal(n)


def _iterate(a, b, depth, tol=1e-10, limit=2000):
    mixing = AndersonMixing(depth)
    c = np.arange(len(b), dtype=float)[None, :]  # a rider: the linear functional c . x
    x, rider = np.zeros(len(b)), np.zeros(1)
    for it in range(1, limit + 1):
        g = a @ x + b
        if np.linalg.norm(g - x) <= tol:
            return g, it, rider, c @ x
        x, (rider,) = mixing.mix(x, g, (c @ g,))
    raise AssertionError("no convergence")


def test_anderson_reaches_the_fixed_point_of_a_linear_contraction_sooner():
    a, b = _contraction()
    exact = np.linalg.solve(np.eye(len(b)) - a, b)
    plain, it_plain, _, _ = _iterate(a, b, 0)
    mixed, it_mixed, rider, c_x = _iterate(a, b, 5)
    np.testing.assert_allclose(plain, exact, atol=1e-8)
    np.testing.assert_allclose(mixed, exact, atol=1e-8)
    assert it_mixed < it_plain / 2  # measured: 189 against 458 (depth 8: 98)
    np.testing.assert_allclose(rider, c_x, rtol=1e-12)  # the rider is c . (mixed iterate)


def test_anderson_rejects_a_negative_depth():
    with pytest.raises(ValueError, match="depth"):
        AndersonMixing(-1)


def _thin_cup(depth, tolerance=None):
    inputs = dataclasses.replace(fe_inputs(2.0, 4, outer_mm=36.0), yield_stress_mpa=SY_MPA)
    model = FiniteElementContact(inputs)
    model.plastic.anderson_depth = depth
    if tolerance is not None:
        model.plastic.tolerance = tolerance
    return model


@pytest.mark.usefixtures("taichi_arch")
def test_the_accelerated_plastic_iteration_reaches_the_plain_ones_fixed_point():
    load = twin_peak_load_n(16, 60.0)
    runs = {}
    for name, depth, tol in (("tight", 0, 1e-9), ("plain", 0, None), ("anderson", 5, None)):
        model = _thin_cup(depth, tol)
        force, _, _ = model.solve_arrays(np.zeros(model.mesh.n_nodes), load)
        runs[name] = (force, model.plastic.state.equivalent, model.plastic.stats["iterations"])
    ref_force, ref_alpha, _ = runs["tight"]
    assert ref_alpha.max() > 1e-4  # it yields (5.4e-4)
    for name in ("plain", "anderson"):
        force, alpha, _ = runs[name]
        # the default tolerance's own error (plain: 2e-6 of the force, 6e-5 of alpha)
        np.testing.assert_allclose(force, ref_force, atol=1e-5 * ref_force.max())
        np.testing.assert_allclose(alpha, ref_alpha, atol=1e-3 * ref_alpha.max())
    assert runs["anderson"][2] < runs["plain"][2]


@pytest.mark.usefixtures("taichi_arch")
def test_the_return_map_on_the_hexes_that_can_flow_equals_the_full_one():
    load = twin_peak_load_n(16, 60.0)
    model = _thin_cup(5)
    h = np.zeros(model.mesh.n_nodes)
    model.solve_arrays(h, load)  # a committed state with plastic strain
    force, _, _ = model.solve_arrays(h, 1.2 * load)  # a solve that flows from it
    pl = model.plastic
    u = pl.stiffness.solve_surface_normal(force, model.mesh.normals)
    u += pl.state_displacements([pl.state] * len(load))[0]
    excess, _ = pl.trial_yield(u, pl.state)
    upper = pl._last_trial[0]
    k = int(np.argmax(excess))
    assert excess[k] > 0.0
    full, _ = pl.return_map(u[:, k], pl.state)
    can_flow = pl.state.plastic_hexes | (upper[:, k] >= SY_MPA * (1.0 - 1e-9))
    hexes = np.flatnonzero(can_flow)
    assert len(hexes) < 0.5 * model.shell.n_elements  # it is a restriction
    part, _ = pl._return_map_hexes(u[:, k], pl.state, hexes)
    np.testing.assert_array_equal(part.plastic_strain, full.plastic_strain)
    np.testing.assert_array_equal(part.equivalent, full.equivalent)


@pytest.mark.usefixtures("taichi_arch")
def test_cycle_steps_on_the_hexes_that_can_flow_equal_full_return_maps(monkeypatch):
    from hipwear.kernels.fe.plasticity import ElasticPlasticShell

    load = twin_peak_load_n(16, 60.0)

    def run():
        model = _thin_cup(5)
        h = np.zeros(model.mesh.n_nodes)
        out = []
        for scale in (1.0, 1.2, 1.4):  # each solve flows further from the last one's state
            force, _, _ = model.solve_arrays(h, scale * load)
            out.append((force, model.plastic.state.equivalent.copy()))
        return out

    restricted = run()

    def full(self, u_mm, start, hexes):  # the return map over every hex, as before
        cand, vm = self.return_map(u_mm, start)
        return (None if np.array_equal(cand.equivalent, start.equivalent) else cand), vm

    monkeypatch.setattr(ElasticPlasticShell, "_return_map_hexes", full)
    reference = run()
    assert reference[-1][1].max() > reference[0][1].max() > 0.0  # it went on yielding
    for (f_r, a_r), (f_f, a_f) in zip(restricted, reference, strict=True):
        # equal to the round-off of the plastic load's parallel sums (their order varies)
        np.testing.assert_allclose(f_r, f_f, rtol=0.0, atol=1e-9 * f_f.max())
        np.testing.assert_allclose(a_r, a_f, rtol=0.0, atol=1e-9 * a_f.max())
