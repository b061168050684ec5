"""Full 5 Mc wear runs with the finite-element contact (slow: CI runs them)."""

import dataclasses

import pytest

from kernels.fe.contact import FiniteElementContact
from kernels.loop import run_simulation

from ..recording import recording
from .helpers import fe_inputs

pytestmark = pytest.mark.usefixtures("taichi_arch")


RecordingFiniteElementContact = recording(FiniteElementContact)


@pytest.mark.slow
def test_full_five_million_cycle_run_balances_the_load_at_every_time_point():
    """Checked against the load balance recomputed from the pressures after every solve, and
    the 5 Mc volumes against the elastic-foundation model of the same job (an independent
    contact model; explicit creep, its default): at 2.0 mm the FE wear is 67.79 mm^3 against
    68.03 (-0.36%) and its creep 58.07 against 58.17 mm^3 (-0.17%), tolerance 1% (finer FE
    meshes move further: -0.9% at 1.0 mm, -1.8% at 0.5 mm, docs/fe.md)."""
    inputs = fe_inputs(element_size_mm=2.0, layers=6)
    model = RecordingFiniteElementContact(inputs)
    result = run_simulation(inputs, contact_model=model)
    assert result.completed and result.summary["cycles"] == 5_000_000
    assert model.solves >= len(result.series["cycles"])  # every update, plus compile and final
    assert model.worst <= 1e-8
    assert model.min_pressure >= 0.0
    foundation = dataclasses.replace(
        inputs, contact_model="elastic_foundation", creep_update="explicit"
    )
    ef = run_simulation(foundation).summary
    for key in ("wear_volume_mm3", "creep_volume_mm3"):
        assert result.summary[key] == pytest.approx(ef[key], rel=0.01), key


class FixedPointOnly:
    """The FE model without ``solve_with_creep``: the loop then finds the implicit creep by
    Anderson-accelerated fixed-point iteration, one plain contact solve per evaluation."""

    def __init__(self, model):
        self.model, self.mesh = model, model.mesh

    def solve(self, state):
        self.model.solve(state)


@pytest.mark.slow
def test_coupled_creep_solve_equals_the_fixed_point_of_the_creep_law():
    """Two independent routes to the implicit creep of every update: the coupled QP (one
    solve per update) and the fixed point h = T(h) of plain contact solves agree on the 5 Mc
    run (2.0 mm: 67.79 vs 67.78 mm^3 wear, 58.07 vs 58.05 mm^3 creep; the fixed point stops
    at 1e-3 of the creep), with about one contact solve per update instead of ~4-5."""
    inputs = fe_inputs(element_size_mm=2.0, layers=6)
    assert inputs.creep_update == "implicit"  # the FE default
    model = FiniteElementContact(inputs)
    coupled = run_simulation(inputs, contact_model=model)
    fixed = run_simulation(inputs, contact_model=FixedPointOnly(model))
    for key in ("wear_volume_mm3", "creep_volume_mm3", "max_creep_mm", "max_wear_depth_mm"):
        assert fixed.summary[key] == pytest.approx(coupled.summary[key], rel=3e-3), key
    assert coupled.contact_solves < 0.5 * fixed.contact_solves
