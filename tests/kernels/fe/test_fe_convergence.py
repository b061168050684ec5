"""Mesh convergence of the FE contact (slow: CI runs them, about three minutes in all).

Element sizes 2.0 -> 1.0 -> 0.5 mm on the bearing surface (6 layers, the default). 0.25 mm
(25.7k bearing nodes, ~16k candidate columns, a 3 GB compliance) is out of reach on two
cores, so the 0.5 -> 0.25 change is estimated by Richardson extrapolation from the observed
order (docs/fe.md states the gap).
"""

import dataclasses
import functools

import numpy as np
import pytest

from hipwear.kernels.fe.contact import FiniteElementContact
from hipwear.kernels.gait import sample_cycle
from hipwear.kernels.loop import run_simulation

from .helpers import fe_inputs

pytestmark = pytest.mark.usefixtures("taichi_arch")

SIZES_MM = (2.0, 1.0, 0.5)


@functools.cache
def fe_model(element_size_mm, layout="revolved"):
    """One model per mesh for the whole module."""
    return FiniteElementContact(fe_inputs(element_size_mm=element_size_mm, layers=6, layout=layout))


@pytest.fixture(autouse=True, scope="module")
def _free_models():
    yield
    fe_model.cache_clear()


def unworn_peak_and_area(element_size_mm):
    """Peak pressure [MPa] and node-counted contact area [mm^2] at the peak load, unworn."""
    inputs = fe_inputs(element_size_mm=element_size_mm, layers=6)
    cycle = sample_cycle(inputs.gait, inputs.time_points_per_cycle, inputs.inclination_rad)
    model = fe_model(element_size_mm)
    force, _, _ = model.solve_arrays(np.zeros(model.mesh.n_nodes), cycle.load_cup_n)
    a = model.mesh.node_area_mm2
    k = int(np.argmax(np.linalg.norm(cycle.load_cup_n, axis=1)))
    return float((force[k] / a).max()), float(a[force[k] > 0.0].sum())


def observed_order_and_next_change(q):
    """Order p from three values at h, h/2, h/4, and the Richardson estimate of |q(h/8) -
    q(h/4)| / q(h/4), i.e. the last change divided by 2^p [-]."""
    d1, d2 = abs(q[1] - q[0]), abs(q[2] - q[1])
    order = np.log2(d1 / d2) if d2 > 0 else np.inf
    return order, (d2 / 2.0**order) / abs(q[2])


@pytest.mark.slow
def test_unworn_peak_pressure_and_area_converge_to_two_percent():
    values = np.array([unworn_peak_and_area(h) for h in SIZES_MM])  # (3, 2)
    for j in range(2):
        q = values[:, j]
        assert abs(q[2] / q[1] - 1.0) < 0.02  # default mesh vs the one coarser
        order, next_change = observed_order_and_next_change(q)
        assert next_change < 0.02  # estimated default (0.5) vs refined-twice (0.25) change


def five_million_cycle_wear_mm3(element_size_mm, creep, layout="revolved"):
    inputs = fe_inputs(element_size_mm=element_size_mm, layers=6, layout=layout)
    inputs = dataclasses.replace(inputs, creep=creep)
    return run_simulation(inputs, contact_model=fe_model(element_size_mm, layout)).summary[
        "wear_volume_mm3"
    ]


@pytest.mark.slow
def test_five_million_cycle_wear_without_creep_changes_less_than_two_percent_from_2_to_1_mm():
    """Cube-sphere 52.4 -> 51.6 mm^3 (-1.6%); the revolved layout gives 52.15 -> 50.90
    (-2.4%), and the two layouts agree within 1.5% at 1 mm (independent discretisations).
    Without creep the wear is not mesh-converged at 0.5 mm in either layout (cube-sphere
    49.78, -3.5%; revolved 48.60, -4.5%; docs/fe.md): the contact-area law counts the
    contact edge, which only creep smooths."""
    w2, w1 = (five_million_cycle_wear_mm3(h, creep=False, layout="cube_sphere") for h in (2.0, 1.0))
    assert abs(w1 / w2 - 1.0) < 0.02
    revolved = five_million_cycle_wear_mm3(1.0, creep=False)
    assert abs(revolved / w1 - 1.0) < 0.015


@pytest.mark.slow
def test_five_million_cycle_wear_with_creep_changes_less_than_two_percent_down_to_the_default():
    """With creep (the FE default, implicit update), revolved layout: 67.72 -> 67.42 -> 66.81
    mm^3 at 2.0 -> 1.0 -> 0.5 mm (-0.4%, -0.9%; the cube-sphere: 67.79 -> 67.44 -> 66.81).
    The paper's explicit update is not mesh-converged with the FE (63.4 -> 49.8 mm^3 at 2.0 ->
    1.0 mm): it amplifies pressure ripples whose stiffness ~E / wavelength grows under
    refinement (docs/fe.md)."""
    w = [five_million_cycle_wear_mm3(h, creep=True) for h in SIZES_MM]
    assert abs(w[1] / w[0] - 1.0) < 0.02
    assert abs(w[2] / w[1] - 1.0) < 0.02  # the default mesh against the one coarser
