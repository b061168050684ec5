"""``hipwear calibrate``: the example runs through the command line and writes every file; bad
data and bad --fit arguments exit 2 with the row and column, before anything runs."""

from __future__ import annotations

import json
from pathlib import Path

from conftest import run_cli

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "calibration"
#: The example's base on a coarse mesh (the data were made at the default mesh: the fit is
#: a few percent off, which is all this test reads).
COARSE = {"mesh": {"bearing_nodes": 300}, "schedule": {"time_points_per_cycle": 8}}


def test_the_example_calibrates_through_the_command_line(tmp_path):
    base = json.loads((EXAMPLE / "base.json").read_text())
    base.update(COARSE)
    (tmp_path / "base.json").write_text(json.dumps(base))
    out = tmp_path / "out"
    proc = run_cli(
        "calibrate", str(EXAMPLE / "data.csv"), "--base", str(tmp_path / "base.json"),
        "--fit", "wear_law.csr_scale=1e-10:1e-8", "--bootstrap", "20", "--relative-errors",
        "--out", str(out),
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    assert "wear_law.csr_scale = " in proc.stdout
    doc = json.loads((out / "calibration.json").read_text())
    e = doc["estimates"]["wear_law.csr_scale"]
    # the printed line is the file's estimate, its interval lower end first
    lo, hi = e["ci95"]
    assert lo < e["value"] < hi
    assert f"wear_law.csr_scale = {e['value']:.5g} " in proc.stdout
    assert f"95% [{lo:.4g}, {hi:.4g}]" in proc.stdout
    # the example's data were made with 2e-9 (benchmarks/calibration_data.py)
    assert 1.8e-9 < e["value"] < 2.2e-9 and e["identifiable"]
    assert doc["data"]["density_g_per_cm3"] == 0.93 and doc["data"]["density_source"] == "data"
    assert len(doc["leave_one_design_out"]) == 2
    mset = json.loads((out / "calibrated_material.json").read_text())
    assert mset["wear_law"]["csr_scale"] == e["value"]
    assert mset["provenance"]["data_sha256"] == doc["data"]["sha256"]
    for name in ("fit.png", "residuals.png", "report.md"):
        assert (out / name).stat().st_size > 0


def test_bad_data_exit_2_naming_the_row_and_column(tmp_path):
    bad = tmp_path / "bad.csv"
    bad.write_text("station,cycles,mass_loss_mg\nA,500000,3.0\nA,400000,4.0\n")
    proc = run_cli("calibrate", str(bad), "--fit", "wear_law.csr_scale=1e-10:1e-8",
                   "--density", "0.93", "--out", str(tmp_path / "o"))  # fmt: skip
    assert proc.returncode == 2
    assert "line 3, column cycles: 400000 does not exceed 500000" in proc.stderr
    assert "Traceback" not in proc.stderr and not (tmp_path / "o").exists()


def test_a_bound_that_excludes_the_start_exits_2(tmp_path):
    proc = run_cli("calibrate", str(EXAMPLE / "data.csv"), "--fit",
                   "wear_law.csr_scale=2e-9:1e-8", "--out", str(tmp_path / "o"))  # fmt: skip
    assert proc.returncode == 2
    assert "--fit wear_law.csr_scale: the start 1e-09 lies outside the bounds" in proc.stderr


def test_fit_arguments_are_lower_upper_and_start():
    """``--fit PATH=LO:HI[:START]`` by hand: the numbers in the order the help gives them."""
    from hipwear.service.calibrations import parse_fit

    two, three = parse_fit(["wear_law.csr_scale=1e-10:1e-8", "material.creep_b=0.5:2:1.5"])
    assert (two.path, two.lower, two.upper, two.start) == ("wear_law.csr_scale", 1e-10, 1e-8, None)
    assert (three.path, three.lower, three.upper, three.start) == ("material.creep_b", 0.5, 2, 1.5)
