"""Full 5 Mc wear runs with the finite-element contact (slow: CI runs them)."""

import numpy as np
import pytest

from kernels.fe.contact import FiniteElementContact
from kernels.loop import run_simulation

from .helpers import fe_inputs

pytestmark = pytest.mark.usefixtures("taichi_arch")


class RecordingFiniteElementContact(FiniteElementContact):
    """The FE model, recording the independent load balance after every solve."""

    def __init__(self, inputs):
        super().__init__(inputs)
        self.worst = 0.0
        self.calls = 0
        self.min_pressure = np.inf

    def solve(self, state):
        super().solve(state)
        p = state.pressure_mpa.to_numpy()
        load = state.load_n.to_numpy()
        force = np.einsum("ti,i,ij->tj", p, self.mesh.node_area_mm2, self.mesh.normals)
        rel = np.linalg.norm(force - load, axis=1) / np.linalg.norm(load, axis=1)
        self.worst = max(self.worst, float(rel.max()))
        self.min_pressure = min(self.min_pressure, float(p.min()))
        self.calls += 1


@pytest.mark.slow
def test_full_five_million_cycle_run_balances_the_load_at_every_time_point():
    inputs = fe_inputs(element_size_mm=2.0, layers=6)
    model = RecordingFiniteElementContact(inputs)
    result = run_simulation(inputs, contact_model=model)
    assert result.completed and result.summary["cycles"] == 5_000_000
    assert model.calls >= len(result.series["cycles"])  # every update, plus compile and final
    assert model.worst <= 1e-8
    assert model.min_pressure >= 0.0
    assert 30.0 < result.summary["wear_volume_mm3"] < 100.0
