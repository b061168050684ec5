"""``hipwear calibrate``: the example runs through the command line and writes every file; bad
data and bad --fit arguments exit 2 with the row and column, before anything runs."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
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


# -- the refusals, in-process (``main([...])``: no subprocess, and coverage sees them) --------
# Each refusal exits 2 before anything runs, with one line that names the option (or the data
# file's row and column) and the bad value, and no traceback.
FIT = ["--fit", "wear_law.csr_scale=1e-10:1e-8"]


def _refused(capsys, args: list[str]) -> str:
    from hipwear.service.cli import main

    assert main(["calibrate", *args]) == 2
    err = capsys.readouterr().err
    assert err.startswith("hipwear calibrate: ") and "Traceback" not in err
    return err


FIT_FORMS = "give PATH=LOWER:UPPER or PATH=LOWER:UPPER:START, e.g. wear_law.csr_scale=1e-10:1e-8"


@pytest.mark.parametrize(
    ("fit", "says"),
    [
        ("wear_law.csr_scale=1e-10", f"--fit 'wear_law.csr_scale=1e-10': {FIT_FORMS}"),
        ("wear_law.csr_scale", f"--fit 'wear_law.csr_scale': {FIT_FORMS}"),
        (" =1e-10:1e-8", f"--fit ' =1e-10:1e-8': {FIT_FORMS}"),
        ("wear_law.csr_scale=1:2:3:4", f"--fit 'wear_law.csr_scale=1:2:3:4': {FIT_FORMS}"),
        ("wear_law.csr_scale=low:1e-8",
         "--fit 'wear_law.csr_scale=low:1e-8': the bounds 'low:1e-8' are not numbers"),
    ],
)  # fmt: skip
def test_a_bad_fit_argument_exits_2_quoting_it(tmp_path, capsys, fit, says):
    """Reference: the --fit syntax of ``hipwear calibrate --help`` (PATH=LO:HI[:START])."""
    err = _refused(capsys, [str(EXAMPLE / "data.csv"), "--fit", fit, "--out", str(tmp_path)])
    assert err == f"hipwear calibrate: {says}\n"


@pytest.mark.parametrize(
    ("option", "says"),
    [
        (["--fd-step", "0.5"], "--fd-step: Input should be less than or equal to 0.2 (got 0.5)"),
        (["--bootstrap", "-1"],
         "--bootstrap: Input should be greater than or equal to 0 (got -1)"),
        (["--max-evaluations", "1"],
         "--max-evaluations: Input should be greater than or equal to 2 (got 1)"),
        (["--seed", "-3"], "--seed: Input should be greater than or equal to 0 (got -3)"),
        (["--density", "30"], "--density: Input should be less than or equal to 25 (got 30.0)"),
    ],
)  # fmt: skip
def test_an_option_out_of_its_range_exits_2_naming_the_option_and_value(
    tmp_path, capsys, option, says
):
    """Reference: the options' ranges in docs/calibration.md (CalibrationOptions) and the
    option names of ``hipwear calibrate --help`` (--density, not the field's name)."""
    err = _refused(capsys, [str(EXAMPLE / "data.csv"), *FIT, *option, "--out", str(tmp_path)])
    assert err == f"hipwear calibrate: {says}\n"


def test_a_bad_base_spec_exits_2_naming_the_file_and_the_field(tmp_path, capsys):
    base = tmp_path / "base.json"
    base.write_text(json.dumps({"mesh": {"bearing_nodes": -5}}))
    data = str(EXAMPLE / "data.csv")
    err = _refused(capsys, [data, "--base", str(base), *FIT, "--out", str(tmp_path / "o")])
    assert err.startswith(f"hipwear calibrate: --base {base}: ")
    assert "mesh.bearing_nodes" in err and "-5" in err
    missing = tmp_path / "nosuch.json"
    err = _refused(capsys, [data, "--base", str(missing), *FIT, "--out", str(tmp_path / "o")])
    assert err.startswith(f"hipwear calibrate: --base {missing}: ") and "nosuch.json" in err
    assert not (tmp_path / "o").exists()


def test_fit_fields_the_base_leaves_unset_exit_2_naming_the_fit_or_the_base(tmp_path, capsys):
    """The example's base has no hood: fitting its extent without a start names --fit (no
    start to begin from), with a start names what the base then lacks (the hood's height);
    an invalid start names --fit and the start, not the base. Reference: Hood's required
    fields (schemas/cup.py) and csr_scale > 0."""
    data, out = str(EXAMPLE / "data.csv"), str(tmp_path / "o")
    err = _refused(capsys, [data, "--fit", "cup.hood.extent_deg=1:90", "--out", out])
    assert err == (
        "hipwear calibrate: --fit cup.hood.extent_deg: the base spec leaves it null; give a start\n"
    )
    err = _refused(capsys, [data, "--fit", "cup.hood.extent_deg=1:90:30", "--out", out])
    assert err == (
        "hipwear calibrate: --base cup.hood.height_deg (station 'D1S1'): cup.hood.height_deg: "
        "Field required\n"
    )
    err = _refused(capsys, [data, "--fit", "wear_law.csr_scale=-1e-8:1e-8:-1e-9", "--out", out])
    assert err == (
        "hipwear calibrate: --fit wear_law.csr_scale: the start -1e-09 is not a valid value "
        "(station 'D1S1': Input should be greater than 0)\n"
    )


def test_an_output_directory_that_cannot_be_made_exits_2(tmp_path, capsys):
    """--out under a plain file: the OS's reason (ENOTDIR), after the data were checked."""
    (tmp_path / "file").write_text("")
    out = tmp_path / "file" / "out"
    err = _refused(capsys, [str(EXAMPLE / "data.csv"), *FIT, "--out", str(out)])
    assert err == f"hipwear calibrate: cannot create output directory {out}: Not a directory\n"


def test_a_fit_that_fails_exits_1_with_its_reason_and_writes_nothing(tmp_path, capsys, monkeypatch):
    """The fit itself is replaced by one that fails as a model failure does (CalibrationError,
    as KernelModel raises it): the command exits 1 (a failure, not bad input), says why on
    stderr without a traceback, and writes no result file. The progress bar is on (no
    --quiet) and closed."""
    import hipwear.calibration as hc
    from hipwear.service.cli import main

    why = "the model failed for design {} at wear_law.csr_scale = 1e-09: boom"

    def failing(prepared, *, arch, on_progress):
        assert [fp.path for fp in prepared.params] == ["wear_law.csr_scale"]
        on_progress({"phase": "fit", "designs_run": 2})
        raise hc.CalibrationError(why)

    monkeypatch.setattr(hc, "calibrate", failing)
    out = tmp_path / "o"
    assert main(["calibrate", str(EXAMPLE / "data.csv"), *FIT, "--out", str(out)]) == 1
    err = capsys.readouterr().err
    assert f"hipwear calibrate: {why}\n" in err and "Traceback" not in err
    assert "calibrate" in err and "fit, 2 designs" in err  # the bar, with its one update
    assert list(out.iterdir()) == []
