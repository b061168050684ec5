"""Full 5 Mc wear runs with the finite-element contact (slow: CI runs them)."""

import dataclasses

import pytest

from hipwear.kernels.fe.contact import FiniteElementContact
from hipwear.kernels.loop import run_simulation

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
    """The FE model declaring no coupled creep solve (``couples_creep = False``): the loop then
    finds the implicit creep by Anderson-accelerated fixed-point iteration, one plain contact
    solve per evaluation."""

    couples_creep = False

    def __init__(self, model):
        self.model, self.mesh = model, model.mesh

    def solve(self, state):
        self.model.solve(state)

    def update_geometry(self, state):
        self.model.update_geometry(state)

    def equivalent_plastic_strain(self):
        return self.model.equivalent_plastic_strain()

    def plastic_state(self):
        return self.model.plastic_state()

    def restore_plastic_state(self, arrays):
        self.model.restore_plastic_state(arrays)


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


def test_coupled_creep_solve_equals_the_fixed_point_over_the_initial_phase():
    """Fast version of the test above, checked against the same independent route: the plain
    iteration of the creep law (kernels.creep.update_creep through Anderson acceleration, one
    FE contact solve per evaluation) against the coupled QP, whose creep compliance kappa the
    loop derives from that law. Four log-spaced updates to 2000 min at 2.0 mm and 4 layers,
    creep tolerance 1e-6: they agree to 1e-7 (measured 5e-8 creep volume, 2e-9 wear volume);
    tolerance 1e-5. A 5% error in kappa moves the creep volume by 0.12%, the largest creep by
    0.35% and the wear volume by 1%. On the cube-sphere: on the revolved layout the plain
    iteration stalls at |T(h) - h| = 6.6e-8 mm, 3x this tolerance (the contact solves'
    penetration tolerance, 4e-8 mm, is its noise floor), so it cannot reach 1e-6. For the
    same reason both routes solve the contact to 1e-6 c (4e-8 mm), 10x tighter than the
    default: the plain iteration's T(h) - h cannot fall below the contact solves' own error."""
    base = fe_inputs(element_size_mm=2.0, layers=4, layout="cube_sphere")
    inputs = dataclasses.replace(base, cycles=64_000, initial_phase_steps=4, creep_tolerance=1e-6)
    model = FiniteElementContact(inputs, penetration_tolerance_mm=1e-6 * inputs.radial_clearance_mm)
    coupled = run_simulation(inputs, contact_model=model).summary
    fixed = run_simulation(inputs, contact_model=FixedPointOnly(model)).summary
    assert coupled["creep_volume_mm3"] > 30.0  # creep dominates the first 2000 min
    for key in ("creep_volume_mm3", "max_creep_mm", "wear_volume_mm3", "max_wear_depth_mm"):
        assert coupled[key] == pytest.approx(fixed[key], rel=1e-5), key
