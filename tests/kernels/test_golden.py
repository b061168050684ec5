"""Golden regression: a short, coarse job compared with stored scalars (tests/reference/).

Not an independent check of the physics: the file is made by the code, so it only catches
unintended changes. Every number it guards is also pinned independently (issue 14), and
``benchmarks/mutation.py`` scores the suite without this test:

- all of them (wear and creep volumes, maximum penetration, wear and creep depths, initial
  peak pressure and mean contact area, the wear-volume series) against the independent NumPy
  implementation on its own mesh, to 1e-9 (test_numpy_baseline);
- the kernels' own mesh (areas, radius, thickness) against closed forms (test_mesh);
- peak pressure and contact area against the closed-form contact (test_contact, test_loop);
- wear depth and volume rate by hand (test_wear, test_loop), creep by hand (test_creep).

Regenerate on purpose only:
``HIPWEAR_REGEN_GOLDEN=1 python -m pytest tests/kernels/test_golden.py``.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np

from hipwear.kernels import run_simulation
from hipwear.schemas import JobSpec

GOLDEN = Path(__file__).parents[1] / "reference" / "golden_short_job.json"
SPEC = {
    "mesh": {"bearing_nodes": 600},
    "schedule": {"cycles": 10_000, "update_interval_cycles": 2_500},
}
KEYS = [
    "wear_volume_mm3",
    "creep_volume_mm3",
    "max_linear_penetration_mm",
    "max_wear_depth_mm",
    "max_creep_mm",
    "initial_peak_pressure_mpa",
    "initial_mean_contact_area_mm2",
]


def test_issue_2_short_job_matches_the_stored_reference():
    """Checked against tests/reference/golden_short_job.json (a regression guard, see above)."""
    result = run_simulation(JobSpec.model_validate(SPEC).to_kernel_inputs())
    got = {k: result.summary[k] for k in KEYS}
    got["series_wear_volume_mm3"] = result.series["wear_volume_mm3"].tolist()
    if os.environ.get("HIPWEAR_REGEN_GOLDEN") == "1":
        GOLDEN.write_text(json.dumps({"spec": SPEC, "values": got}, indent=1) + "\n")
    ref = json.loads(GOLDEN.read_text())
    assert ref["spec"] == SPEC
    for key in KEYS:
        np.testing.assert_allclose(got[key], ref["values"][key], rtol=1e-8, err_msg=key)
    np.testing.assert_allclose(
        got["series_wear_volume_mm3"], ref["values"]["series_wear_volume_mm3"], rtol=1e-8
    )
