"""The yield screen (kernels/fe/yield_screen.py): its bound against the stresses it bounds, and
runs with the screen against the same runs with the check at every solve.

1. One nodal force: the screen's bound of a single unit normal force at any node is, by the
   rotational symmetry it relies on, exactly the von Mises stress of that force's elastic
   field, which the test computes directly (a volume solve of that force and every hex's Gauss
   points), without the influence or the convolution. A wrong rotation sense, azimuth offset
   or ring order in the convolution breaks the equality.
2. Many forces: for random force changes dP around a contact solution, the exact largest
   von Mises stress of the new forces never exceeds the reference's exact one plus the bound
   (the triangle inequality the screen rests on), and the bound is not vacuous.
3. Runs: a sequence of contact solves with growing wear on the paper's cup (never yields) and
   on a thin steep cup (yields on the first solve, then shakes down) gives the same forces,
   gaps and plastic state with the screen as with the check at every solve. The screen skips
   checks on the paper's cup; on the yielding one it cannot: its yielded Gauss points are back
   on the yield surface (f = 0) at every peak, which no bound can clear.
"""

import dataclasses

import numpy as np
import pytest

from hipwear.kernels.fe.contact import FiniteElementContact
from hipwear.kernels.fe.plasticity import PlasticState

from .helpers import fe_inputs, twin_peak_load_n

pytestmark = pytest.mark.usefixtures("taichi_arch")

SY_MPA = 10.8


def _contact(outer_mm=44.0, screen=True, size_mm=2.0):
    inputs = dataclasses.replace(fe_inputs(size_mm, 4, outer_mm=outer_mm), yield_stress_mpa=SY_MPA)
    model = FiniteElementContact(inputs)
    model.plastic._screen_wanted = screen
    return model


def _von_mises(model, force):
    """(n_e, m) largest von Mises stress per hex of the elastic field of ``force`` (m, n)."""
    pl = model.plastic
    return pl.elastic_von_mises(pl.stiffness.solve_surface_normal(force, model.mesh.normals))


def _assert_same(x, y):
    """Equal to the round-off of the plastic load's parallel sums, whose order varies from run
    to run (two runs of the check alone differ by ~1e-12 N, ~1e-15 in alpha)."""
    np.testing.assert_allclose(x, y, rtol=1e-9, atol=1e-9 * max(np.abs(y).max(), 1e-12))


def _hex_order(screen, conv):
    """The screen's (azimuth, layer row, m) back to hex order (n_e, m)."""
    return np.swapaxes(conv, 0, 1).reshape(screen.n_elements, -1)


def test_the_bound_of_one_nodal_force_is_its_von_mises_stress():
    model = _contact()
    screen = model.plastic.yield_screen(model.mesh.normals)
    shell = model.shell
    m_az = shell.azimuthal
    # the pole, and nodes on a low, a middle and the rim ring at azimuths other than 0
    nodes = [0, 1 + 0 * m_az + 5, 1 + (shell.rings // 2) * m_az + m_az // 3, shell.n_surf - 2]
    unit = np.zeros((len(nodes), shell.n_surf))
    unit[np.arange(len(nodes)), nodes] = 1.0
    bound = _hex_order(screen, screen.bound_mpa(unit))
    exact = _von_mises(model, unit)
    assert exact.max() > 0.1  # a unit force makes a measurable stress in the cup
    np.testing.assert_allclose(bound, exact, rtol=1e-9, atol=1e-9 * exact.max())


def test_the_bound_encloses_the_exact_stress_of_random_force_changes():
    model = _contact()
    load = twin_peak_load_n(16, 35.0)
    force, _, _ = model.solve_arrays(np.zeros(model.mesh.n_nodes), load)
    screen = model.plastic.yield_screen(model.mesh.normals)
    rng = np.random.default_rng(7)
    ref = _von_mises(model, force)
    for scale in (0.01, 0.1):
        change = scale * force.max() * rng.standard_normal(force.shape)
        new = _von_mises(model, force + change)
        rise = _hex_order(screen, screen.bound_mpa(change))
        assert np.all(new <= ref + rise + 1e-9 * SY_MPA)
        # and not vacuous: its largest rise within 5x of the largest actual one (2.2-3.1x)
        assert rise.max() < 5.0 * (new - ref).max()


@pytest.mark.parametrize(
    "outer_mm, inclination_deg, yields", [(44.0, 35.0, False), (36.0, 60.0, True)], ids=str
)
def test_screened_solves_equal_checked_solves(outer_mm, inclination_deg, yields):
    load = twin_peak_load_n(16, inclination_deg)
    runs = {}
    for screen in (True, False):
        model = _contact(outer_mm, screen)
        wear = 1e-3 * np.clip(model.mesh.normals @ load[3] / np.linalg.norm(load[3]), 0, 1)
        out = []
        for k in range(6):  # growing wear, as the loop's cycle steps
            force, e, gap = model.solve_arrays(k * wear, load)
            out.append((force, e, gap, model.plastic.state.equivalent.copy()))
        runs[screen] = (out, dict(model.plastic.stats))
    (screened, s_stats), (checked, c_stats) = runs[True], runs[False]
    for a, b in zip(screened, checked, strict=True):
        for x, y in zip(a, b, strict=True):
            _assert_same(x, y)
    assert c_stats["screened_passes"] == 0
    if not yields:
        assert s_stats["screened_passes"] >= 4  # measured 5: every solve after the first
    assert (s_stats["plastic_passes"] > 0) == yields
    assert (checked[-1][3].max() > 0.0) == yields


def test_the_reference_excess_bounds_every_hex_and_is_exact_where_evaluated():
    """The check's per-(hex, time point) excess E, the screen's reference: >= the exact
    largest q - sigma_y over each hex's Gauss points (virgin state), equal to it on the
    hexes the check evaluated (the others are below its threshold, so below sigma_y)."""
    model = _contact()
    load = twin_peak_load_n(16, 35.0)
    force, _, _ = model.solve_arrays(np.zeros(model.mesh.n_nodes), load)
    excess = model.plastic.last_excess_bound_mpa()
    exact = _von_mises(model, force) - SY_MPA
    evaluated = model.plastic._last_trial[1]
    assert np.all(excess >= exact - 1e-9 * SY_MPA)
    assert np.all(excess < 0.0)  # the paper's cup: elastic everywhere
    i, t = evaluated[:, 0], evaluated[:, 1]
    np.testing.assert_allclose(excess[i, t], exact[i, t], rtol=0.0, atol=1e-9 * SY_MPA)
    assert 0 < len(evaluated) < excess.size


def test_the_screen_needs_the_state_of_its_reference():
    """A reference check from one committed state proves nothing for another."""
    model = _contact()
    load = twin_peak_load_n(16, 35.0)
    force, _, _ = model.solve_arrays(np.zeros(model.mesh.n_nodes), load)
    screen = model.plastic.yield_screen(model.mesh.normals)
    assert screen.clears(model.plastic.state, force)
    other = PlasticState.zero(model.shell.n_elements)
    assert not screen.clears(other, force)
    assert not screen.clears(model.plastic.state, force[:8])


def test_a_solve_that_yields_is_not_screened():
    """After an elastic reference, a load 1.8x as large yields (von Mises 12.3 MPa trial): the
    bound (27.7 MPa of rise against 3.7 MPa of margin) must not clear it, so the plastic
    strain appears as it does with the check at every solve."""
    load = twin_peak_load_n(16, 35.0)
    states = {}
    for screen in (True, False):
        model = _contact(44.0, screen)
        h = np.zeros(model.mesh.n_nodes)
        model.solve_arrays(h, load)
        force, _, _ = model.solve_arrays(h, 1.8 * load)
        states[screen] = (force, model.plastic.state.equivalent, dict(model.plastic.stats))
    (f_s, eq_s, st_s), (f_c, eq_c, _) = states[True], states[False]
    assert eq_c.max() > 0.0  # the check finds flow
    assert st_s["screened_passes"] == 0 and st_s["plastic_passes"] == 1
    _assert_same(eq_s, eq_c)
    _assert_same(f_s, f_c)
