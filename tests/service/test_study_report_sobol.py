"""The Sobol part of a study's report (``reports/study_report.py``): the figure's bars and error
bars read back from the matplotlib Figure, and the report table's rows, against indices and
intervals written here by hand (issue 31; before this no test wrote the report of a Sobol
study).

The document is a real one for everything but its indices: a Saltelli draw of two factors
(``hipwear.study.draw``, no model run) with made-up outcomes through ``hipwear.study.statistics``
and ``StudyResult.document``; its ``sobol`` part is then replaced by the numbers below, distinct
per factor and per index, with intervals not centred on the estimate, so that a swapped S1/ST,
a swapped factor or an interval drawn as a half-width shows.
"""

from __future__ import annotations

import re

import numpy as np
import pytest

import hipwear.study as hs
from hipwear.reports import study_report
from hipwear.schemas.study import StudyCreate

PATHS = ["bearing.inclination_deg", "gait.load_scale"]
#: factor -> (S1, its 95% interval, ST, its 95% interval)
INDICES = {
    "bearing.inclination_deg": (0.62, [0.55, 0.71], 0.68, [0.6, 0.77]),
    "gait.load_scale": (0.25, [0.2, 0.3], 0.31, [0.27, 0.36]),
}
#: the report's Sobol rows, written out by hand: S1 and ST to 3 decimals, intervals to 4
#: significant digits (as the outcome table's)
ROWS = [
    ["wear_rate_mm3_per_mc", "bearing.inclination_deg", "0.620 [0.55, 0.71]", "0.680 [0.6, 0.77]"],
    ["wear_rate_mm3_per_mc", "gait.load_scale", "0.250 [0.2, 0.3]", "0.310 [0.27, 0.36]"],
]


def _document() -> tuple[dict, dict]:
    body = StudyCreate(
        vary={"bearing.inclination_deg": "uniform(30,50)", "gait.load_scale": "uniform(0.8,1.2)"},
        samples=8,
        seed=1,
        indices=True,
    )
    d = hs.draw(body)
    x = d.values
    table = {
        "wear_rate_mm3_per_mc": 20.0 + 0.5 * x[:, 0] + 10.0 * x[:, 1],
        "peak_pressure_mpa": 15.0 + x[:, 1],
    }
    status = ["succeeded"] * len(x)
    doc = hs.StudyResult(body, d, table, status, hs.statistics(body, d, table)).document()
    doc["sobol"] = {
        "wear_rate_mm3_per_mc": {
            p: {"S1": s1, "S1_ci95": c1, "ST": st, "ST_ci95": ct}
            for p, (s1, c1, st, ct) in INDICES.items()
        },
        "peak_pressure_mpa": None,  # an outcome with a failed sample has no indices
    }
    return doc, table


def _bars(fig) -> dict[str, dict]:
    """label -> the bars' widths, centres and error-bar ends, read from the Figure."""
    (ax,) = fig.axes
    out = {}
    for c in ax.containers:
        if not hasattr(c, "errorbar"):
            continue
        (segments,) = [lc.get_segments() for lc in c.errorbar.lines[2]]
        out[c.get_label()] = {
            "width": [r.get_width() for r in c.patches],
            "y": [r.get_y() + r.get_height() / 2 for r in c.patches],
            "x0": [float(s[0][0]) for s in segments],
            "x1": [float(s[1][0]) for s in segments],
            "color": [r.get_facecolor() for r in c.patches],
        }
    return out


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    """The report written once for the tests below: (out dir, files written, the Sobol
    figures drawn, as (outcome, Figure))."""
    doc, table = _document()
    out = tmp_path_factory.mktemp("report")
    drawn = []
    real = study_report.sobol_figure

    def keep(name, idx):
        fig = real(name, idx)
        drawn.append((name, fig))
        return fig

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(study_report, "sobol_figure", keep)
        written = {p.name for p in study_report.write(out, doc, table)}
    return out, written, drawn


def test_the_sobol_figure_draws_each_index_with_its_95_percent_interval(report):
    """Reference: INDICES. One bar per factor for S1 and one for ST, the bar's length the
    index, its error bar running from the interval's lower to its upper end (not the estimate
    plus or minus a half-width); factors on the y axis in the document's order, S1 below ST."""
    out, written, drawn = report
    # one figure, of the outcome that has indices; none for the one without
    assert [name for name, _ in drawn] == ["wear_rate_mm3_per_mc"]
    assert "sobol_wear_rate_mm3_per_mc.png" in written
    assert "sobol_peak_pressure_mpa.png" not in written
    assert (out / "sobol_wear_rate_mm3_per_mc.png").read_bytes()[:4] == b"\x89PNG"
    (_, fig) = drawn[0]
    bars = _bars(fig)
    assert set(bars) == {"S1", "ST"}
    for key, value, ci in (("S1", 0, 1), ("ST", 2, 3)):
        b = bars[key]
        assert b["width"] == pytest.approx([INDICES[p][value] for p in PATHS], abs=1e-12)
        assert b["x0"] == pytest.approx([INDICES[p][ci][0] for p in PATHS], abs=1e-12)
        assert b["x1"] == pytest.approx([INDICES[p][ci][1] for p in PATHS], abs=1e-12)
        assert len({tuple(c) for c in b["color"]}) == 1  # one colour per index
    assert bars["S1"]["color"][0] != bars["ST"]["color"][0]
    # factor i at y = i, S1 just below and ST just above it
    assert np.all(np.array(bars["S1"]["y"]) < np.array(bars["ST"]["y"]))
    assert np.round(np.array(bars["S1"]["y"]) + np.array(bars["ST"]["y"]), 12) == pytest.approx(
        [0.0, 2.0]
    )
    (ax,) = fig.axes
    assert [t.get_text() for t in ax.get_yticklabels()] == PATHS
    assert list(ax.get_yticks()) == [0, 1]
    assert ax.get_xlabel() == "Sobol index of wear rate mm3 per mc [-]"


def test_the_report_table_holds_each_index_and_interval(report):
    """Reference: ROWS, the table written out by hand from INDICES; the figure is shown with
    its caption, and the outcome without indices has no rows."""
    text = (report[0] / "report.html").read_text()
    part = text.split("<h2>Sobol indices</h2>", 1)[1].split("</table>", 1)[0]
    rows = [re.findall(r"<td>(.*?)</td>", r) for r in re.findall(r"<tr>(.*?)</tr>", part)]
    assert re.findall(r"<th>(.*?)</th>", part) == ["outcome", "field", "S1 [95%]", "ST [95%]"]
    assert [r for r in rows if r] == ROWS
    assert '<img src="sobol_wear_rate_mm3_per_mc.png"' in text
    assert "wear_rate_mm3_per_mc: first-order (S1) and total (ST) Sobol indices" in text
    assert "<td>method</td><td>Saltelli (SALib)</td>" in text
