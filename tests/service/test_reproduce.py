"""hipwear reproduce (service/reproduce.py, issue #11): the report's numbers are those of the
result files it was made from, its figures exist and are not blank, it references nothing
off the machine; the Fig. 9 chart and the sweep chart route."""

from __future__ import annotations

import csv
import html
import io
import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from conftest import ROOT, SMALL_JOB, wait_final
from matplotlib.image import imread

from hipwear.reports import plots
from hipwear.schemas import paper


@pytest.fixture(scope="module")
def report(tmp_path_factory) -> Path:
    """A tiny reproduce run: 300 nodes, 1 Mc, only the ends of Fig. 8 and 9."""
    out = tmp_path_factory.mktemp("reproduce")
    proc = subprocess.run(
        [sys.executable, "-m", "hipwear.service.cli", "reproduce", "--out", str(out)]
        + ["--nodes", "300", "--cycles", "1000000", "--quick", "--quiet"],
        capture_output=True,
        text=True,
        cwd=ROOT,
        timeout=600,
    )
    assert proc.returncode == 0, proc.stderr
    return out


def _cases(out: Path) -> dict[str, dict]:
    return {p.stem: json.loads(p.read_text()) for p in (out / "cases").glob("*.json")}


def test_report_numbers_are_those_of_the_result_files(report):
    cases = _cases(report)
    table = json.loads((report / "table.json").read_text())
    page = html.unescape((report / "report.html").read_text())

    def get(head=28.0, clearance=0.04, creep=True):
        (doc,) = [
            d
            for d in cases.values()
            if d["case"]["perturb"] is None
            and (d["case"]["head_diameter_mm"], d["case"]["radial_clearance_mm"])
            == (head, clearance)
            and d["case"]["creep"] == creep
        ]
        return doc["summary"]

    expected = paper.comparison_rows(get)
    assert [r["quantity"] for r in table["comparison"]] == [r.label for r in expected]
    for row, exp in zip(table["comparison"], expected, strict=True):
        assert row["model_values"] == [float(v) for v in exp.ours]
        assert row["model"] == exp.ours_text and row["deviation"] == exp.deviation
        assert f"<td>{row['model']}</td><td>{row['deviation']}</td>" in page
    base = cases["base"]["summary"]
    assert table["comparison"][0]["model_values"][0] == base["wear_volume_mm3"]
    # the case files are the run's: the series' last wear volume is the summary's
    assert cases["base"]["series"]["wear_volume_mm3"][-1] == pytest.approx(base["wear_volume_mm3"])
    for s in table["sensitivity"]:
        summary = cases[f"sens_{s['input']}_x{s['factor']:g}"]["summary"]
        assert s["wear_volume_mm3"] == summary["wear_volume_mm3"]
        assert s["wear_volume_mm3_change_pct"] == pytest.approx(
            (summary["wear_volume_mm3"] / base["wear_volume_mm3"] - 1) * 100
        )
    for p in table["fig9"]:
        summary = cases[p["case"]]["summary"]
        assert p["mean_wear_rate_mm3_per_mc"] == summary["mean_wear_rate_mm3_per_mc"]
    with (report / "table.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    assert [r["model"] for r in rows] == [r["model"] for r in table["comparison"]]
    assert table["meta"]["hipwear version"] in page and "run time [s]" in page


def test_sensitivity_moves_the_input_it_names(report):
    cases = _cases(report)
    base = cases["base"]["spec"]
    b = cases["sens_creep_b_x1.2"]["spec"]["material"]["creep_coefficient_per_mpa"]
    assert b == pytest.approx(1.2 * base["material"]["creep_coefficient_per_mpa"])
    assert cases["sens_cycles_per_minute_x1.875"]["spec"]["schedule"]["cycles_per_minute"] == 60
    load = cases["sens_load_x1.1"]["spec"]["gait"]["table"]["load_n"]
    assert max(load) == pytest.approx(1.1 * 2992.0, rel=0.02)  # the sampled ProSim peak


def test_each_sensitivity_case_moves_its_input_by_its_factor():
    """Every sensitivity case's spec, without running it: its input is the factor times the
    default (the spec's default, read from JobSpec, not from the case), and nothing else moves;
    the creep clock's 60 cycles per minute and the ProSim peak (2992 N sampled) by hand."""
    from hipwear.schemas import JobSpec
    from hipwear.service.reproduce import Case, case_spec

    d = JobSpec()
    read = {
        "creep_b": lambda s: s.material.creep_coefficient_per_mpa,
        "csr_scale": lambda s: s.wear_law.csr_scale,
        "cycles_per_minute": lambda s: s.schedule.cycles_per_minute,
        "load": lambda s: max(s.gait.table.load_n) if s.gait.table else None,
    }
    base = {"creep_b": d.material.creep_coefficient_per_mpa, "csr_scale": d.wear_law.csr_scale,
            "cycles_per_minute": 32.0, "load": 2992.0}  # fmt: skip
    for key, f in (("creep_b", 0.8), ("creep_b", 1.2), ("csr_scale", 0.8), ("csr_scale", 1.2),
                   ("cycles_per_minute", 60.0 / 32.0), ("load", 0.9), ("load", 1.1)):  # fmt: skip
        spec = JobSpec.model_validate(
            case_spec(Case(f"sens_{key}", perturb=(key, f)), "elastic_foundation", 300)
        )
        rel = 0.02 if key == "load" else 1e-12
        assert read[key](spec) == pytest.approx(f * base[key], rel=rel), (key, f)
        for other, value in base.items():
            if other not in (key, "load"):
                assert read[other](spec) == pytest.approx(value, rel=1e-12), (key, other)
    assert case_spec(Case("x", perturb=("cycles_per_minute", 60.0 / 32.0)), "elastic_foundation",
                     None)["schedule"]["cycles_per_minute"] == 60.0  # fmt: skip


def test_every_figure_of_the_report_exists_and_is_not_blank(report):
    page = (report / "report.html").read_text()
    sources = re.findall(r'src="([^"]+)"', page)
    assert len(sources) >= 5
    for src in sources:
        path = report / src
        assert path.parent == report and path.exists(), src
        assert imread(path).std() > 0.05, src


def test_report_references_nothing_off_the_machine(report):
    page = (report / "report.html").read_text()
    assert "http://" not in page and "https://" not in page
    assert "//" not in re.sub(r"<style>.*?</style>", "", page, flags=re.S).replace("://", "")


def test_default_case_list_is_the_papers():
    from hipwear.service.reproduce import paper_cases

    cases = paper_cases()
    pts = {(c.head, c.clearance) for c in cases if c.perturb is None and c.creep}
    assert {(28.0, c) for c in paper.FIG8_CLEARANCES} <= pts
    assert {(h, c) for h in paper.FIG9_HEADS for c in paper.FIG9_CLEARANCES} <= pts
    assert any(not c.creep for c in cases)


def test_fig9_chart_has_one_line_per_head_diameter():
    points = [(h, c, h / 4 - 20 * c) for h in (22.0, 28.0, 36.0) for c in (0.02, 0.1, 0.35)]
    fig = plots.clearance_figure(points, [(36.0, 0.02, 25.0), (36.0, 0.35, 10.0)], {22.0: (4, 6)})
    ax = fig.axes[0]
    model = [line for line in ax.get_lines() if line.get_gid() == "model"]
    assert [line.get_label() for line in model] == ["22 mm head", "28 mm head", "36 mm head"]
    np.testing.assert_allclose(model[2].get_xdata(), [0.02, 0.1, 0.35])
    np.testing.assert_allclose(model[2].get_ydata(), [9 - 0.4, 9 - 2, 9 - 7])
    assert len([line for line in ax.get_lines() if line.get_gid() == "paper"]) == 2
    assert "[mm]" in ax.get_xlabel() and "per million cycles" in ax.get_ylabel()
    assert imread(io.BytesIO(plots.figure_bytes(fig)), format="png").std() > 0.05


def test_sweep_plot_route_409_before_results_image_after_422_without_numeric_field(
    sqlite_backend, procs, make_client
):
    client = make_client(sqlite_backend.settings())
    body = {
        "base": SMALL_JOB,
        "grid": {
            "bearing.radial_clearance_mm": [0.04, 0.1],
            "bearing.head_diameter_mm": [28, 32],
        },
    }
    sweep = client.post("/sweeps", json=body).json()
    early = client.get(f"/sweeps/{sweep['id']}/plot")
    assert early.status_code == 409
    assert early.headers["content-type"].startswith("application/problem+json")
    assert client.get("/sweeps/nosuch/plot").status_code == 404
    no_numeric = client.post(
        "/sweeps", json={"base": SMALL_JOB, "grid": {"contact.model": ["elastic_foundation"]}}
    ).json()
    assert client.get(f"/sweeps/{no_numeric['id']}/plot").status_code == 422

    procs.worker(sqlite_backend)
    for p in sweep["points"]:
        assert wait_final(client, p["job_id"], timeout_s=180)["status"] == "succeeded"
    png = client.get(f"/sweeps/{sweep['id']}/plot", params={"format": "png"})
    assert png.status_code == 200 and png.headers["content-type"] == "image/png"
    assert imread(io.BytesIO(png.content), format="png").std() > 0.05
    svg = client.get(f"/sweeps/{sweep['id']}/plot", params={"format": "svg"})
    assert svg.status_code == 200 and b"<svg" in svg.content
    assert client.get(f"/sweeps/{sweep['id']}/plot", params={"format": "gif"}).status_code == 422


def test_sweep_plot_axes_pick_the_swept_numeric_field():
    from hipwear.service.routes.sweeps import plot_axes

    grid = {"contact.model": ["a", "b"], "bearing.head_diameter_mm": [28], "x.y_mm": [1, 2]}
    assert plot_axes(grid) == ("x.y_mm", ["contact.model", "bearing.head_diameter_mm"])
    assert plot_axes({"contact.model": ["a"]}) is None
    assert plot_axes({"schedule.creep": [True, False]}) is None
