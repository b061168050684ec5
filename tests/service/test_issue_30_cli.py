"""Issue #30, the words of the command line: ``hipwear sweep`` takes a sweep file (the body of
POST /sweeps, as examples/sweep.json), ``hipwear run`` names the command for one, a misspelt
key or grid path gets a "did you mean", bad grid values are said without HTTP or Python
internals, the sweep says "succeeded" as the service does, ``--help`` has no reST markup, and
the progress bar shows an ETA only once a rate is measured.
"""

from __future__ import annotations

import csv
import json

import pytest
from conftest import ROOT, run_cli

from hipwear.schemas.fields import did_you_mean, spec_field_paths

TINY = {
    "mesh": {"bearing_nodes": 200},
    "schedule": {"cycles": 100_000, "update_interval_cycles": 50_000, "time_points_per_cycle": 8},
}


def _main(capsys, *args):
    """The CLI in this process (bad input exits before Taichi starts)."""
    from hipwear.service.cli import main

    code = main(list(args))
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def test_issue_30_sweep_runs_a_sweep_file_and_a_grid_option_replaces_its_values(tmp_path):
    sweep = tmp_path / "sweep.json"
    body = {
        "name": "two clearances",
        "base": TINY,
        "grid": {"bearing.radial_clearance_mm": [0.04, 0.1], "bearing.head_diameter_mm": [28]},
    }
    sweep.write_text(json.dumps(body))
    out = tmp_path / "out"
    proc = run_cli(
        "sweep", str(sweep), "--grid", "bearing.head_diameter_mm=32", "--quiet", "--out", str(out)
    )
    assert proc.returncode == 0, proc.stderr
    assert "2 designs in batches of at most" in proc.stdout and "2 succeeded" in proc.stdout
    with open(out / "sweep.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert [(r["bearing.radial_clearance_mm"], r["bearing.head_diameter_mm"]) for r in rows] == [
        ("0.04", "32"),
        ("0.1", "32"),
    ]
    assert {r["status"] for r in rows} == {"succeeded"}
    doc = json.loads((out / "sweep.json").read_text())
    assert doc["name"] == "two clearances" and doc["base"]["mesh"]["bearing_nodes"] == 200


def test_issue_30_run_of_a_sweep_file_names_the_sweep_command(capsys, tmp_path):
    example = ROOT / "examples" / "sweep.json"
    code, _, err = _main(capsys, "run", str(example), "--out", str(tmp_path / "o"))
    assert code == 2 and f"hipwear sweep {example}" in err, err
    code, _, err = _main(capsys, "sweep", "--out", str(tmp_path / "o"))
    assert code == 2 and "examples/sweep.json" in err and "--grid" in err, err


@pytest.mark.parametrize(
    ("args", "wanted"),
    [
        (
            ["--grid", "bearing.radial_clearence_mm=0.04"],
            "did you mean bearing.radial_clearance_mm?",
        ),
        (["--grid", "schedule.cylces=1000"], "did you mean schedule.cycles?"),
    ],
)
def test_issue_30_a_misspelt_grid_path_gets_a_suggestion(capsys, tmp_path, args, wanted):
    code, _, err = _main(capsys, "sweep", *args, "--out", str(tmp_path / "o"))
    assert code == 2 and wanted in err, err


def test_issue_30_a_misspelt_spec_key_gets_a_suggestion(capsys, tmp_path):
    spec = tmp_path / "spec.json"
    spec.write_text(json.dumps({"bearing": {"head_diameter": 28}}))
    code, _, err = _main(capsys, "run", str(spec), "--out", str(tmp_path / "o"))
    assert code == 2 and "did you mean bearing.head_diameter_mm?" in err, err


def test_issue_30_a_bad_grid_value_is_said_without_http_or_python_internals(capsys, tmp_path):
    code, _, err = _main(
        capsys, "sweep", "--grid", "bearing.radial_clearance_mm=0.04,-1", "--out", str(tmp_path)
    )
    assert code == 2, err
    assert "bearing.radial_clearance_mm" in err and "= -1" in err, err
    for internal in ("body.", "{", "}", "'"):
        assert internal not in err, (internal, err)


def test_issue_30_suggestions_come_from_the_spec_model():
    paths = spec_field_paths()
    # every section's fields, the optional ones (the gait table) included
    assert {"bearing.head_diameter_mm", "contact.fe.element_size_mm", "gait.table.load_n"} <= set(
        paths
    )
    assert did_you_mean("bearing.head_diameter_mm") is None  # a right path needs none
    assert did_you_mean("no.such.thing") is None  # and a far one gets none


def test_issue_30_help_has_no_restructuredtext_markup(capsys):
    with pytest.raises(SystemExit):
        _main(capsys, "--help")
    text = capsys.readouterr().out
    assert "``" not in text and "run" in text and "sweep" in text


def test_issue_30_the_eta_waits_for_a_measured_rate():
    from hipwear.api import ETA_MIN_S, ETA_MIN_UPDATES, UpdateETA

    now = [0.0]
    eta = UpdateETA(clock=lambda: now[0])
    assert eta(1, 31) is None  # the first update: compile time, no rate
    now[0] = 10.0
    assert eta(ETA_MIN_UPDATES, 31) is None  # two updates after it: not yet
    now[0] = 10.0 + ETA_MIN_S
    # 3 updates in 10.5 s after the first: 3.5 s each, 27 left (hand-computed)
    assert eta(1 + ETA_MIN_UPDATES, 31) == pytest.approx(3.5 * 27)


def test_issue_30_serve_smoke_prints_the_dashboard_first_and_the_smoke_jobs_wear(
    sqlite_backend, tmp_path
):
    """stdout of `serve --smoke`: the dashboard link first, no Taichi banner, and a line with
    the wear when the smoke job (the paper's case) ends."""
    import os
    import signal
    import subprocess
    import sys
    import threading

    from tests.polling import free_port, wait_until

    port = free_port()
    env = {**sqlite_backend.env(), "HIPWEAR_PORT": str(port)}
    proc = subprocess.Popen(
        [sys.executable, "-m", "hipwear.service.cli", "serve", "--smoke", "--port", str(port)],
        cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True,
        start_new_session=True,
    )  # fmt: skip
    lines: list[str] = []
    reader = threading.Thread(target=lambda: lines.extend(iter(proc.stdout.readline, "")))
    reader.start()
    try:
        wait_until(lambda: any(t.startswith("smoke job succeeded") for t in lines), 600, "the end")
    finally:
        os.killpg(proc.pid, signal.SIGTERM)
        proc.wait(timeout=60)
        reader.join(timeout=10)
    assert lines[0].startswith(f"dashboard: http://127.0.0.1:{port}/ (watch the smoke job at")
    assert not any("[Taichi]" in t for t in lines), lines
    end = next(t for t in lines if t.startswith("smoke job succeeded"))
    assert "wear volume" in end and "mm^3" in end and "5,000,000 cycles" in end, end
