"""The Taichi loop against an independent vectorised NumPy implementation of the same model."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest

from hipwear.kernels import run_simulation
from hipwear.schemas import JobSpec

_spec = importlib.util.spec_from_file_location(
    "numpy_baseline", Path(__file__).parents[2] / "benchmarks" / "numpy_baseline.py"
)
numpy_baseline = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(numpy_baseline)


@pytest.mark.parametrize("inclination", [0.0, 35.0])
def test_taichi_loop_matches_the_numpy_implementation(inclination):
    spec = JobSpec.model_validate(
        {
            "bearing": {"inclination_deg": inclination},
            "mesh": {"bearing_nodes": 1500},
            "schedule": {"cycles": 1_000_000},
        }
    )
    inputs = spec.to_kernel_inputs()
    ours = run_simulation(inputs)
    ref = numpy_baseline.run(inputs)
    for key in ("wear_volume_mm3", "creep_volume_mm3", "max_wear_depth_mm", "max_creep_mm"):
        assert ours.summary[key] == pytest.approx(ref[key], rel=1e-7), key
    np.testing.assert_allclose(ours.fields["wear_depth_mm"], ref["wear_mm"], rtol=1e-6, atol=1e-12)
