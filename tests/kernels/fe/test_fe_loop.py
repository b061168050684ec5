"""Full 5 Mc wear runs with the finite-element contact (slow: CI runs them)."""

import pytest

from kernels.fe.contact import FiniteElementContact
from kernels.loop import run_simulation

from ..recording import recording
from .helpers import fe_inputs

pytestmark = pytest.mark.usefixtures("taichi_arch")


RecordingFiniteElementContact = recording(FiniteElementContact)


@pytest.mark.slow
def test_full_five_million_cycle_run_balances_the_load_at_every_time_point():
    inputs = fe_inputs(element_size_mm=2.0, layers=6)
    model = RecordingFiniteElementContact(inputs)
    result = run_simulation(inputs, contact_model=model)
    assert result.completed and result.summary["cycles"] == 5_000_000
    assert model.solves >= len(result.series["cycles"])  # every update, plus compile and final
    assert model.worst <= 1e-8
    assert model.min_pressure >= 0.0
    assert 30.0 < result.summary["wear_volume_mm3"] < 100.0
