"""The numbers a study's report shows (``reports/study_report.py``, issue 31): each statistic
with its own 95% interval in report.html, and the ECDF figure's steps.

References: a study document written by hand with distinct numbers for every statistic and
interval (so a cell that shows the wrong one differs), and the ECDF of four samples by hand,
F(x_(k)) = k / n.
"""

from __future__ import annotations

import html

import numpy as np

from hipwear.reports import study_report

#: statistic -> (value, its 95% interval), all different
STATS = {
    "mean": (2.5, [2.25, 2.75]),
    "sd": (0.5, [0.375, 0.625]),
    "p5": (1.5, [1.25, 1.75]),
    "p50": (2.25, [2.125, 2.875]),
    "p95": (3.5, [3.25, 3.75]),
}


def _doc() -> dict:
    outcome = {"unit": "mm^3/Mc", "n": 4}
    for key, (value, ci) in STATS.items():
        outcome[key] = value
        outcome[f"{key}_ci95"] = ci
    outcome["convergence"] = {"n": [2, 4], "mean": [2.0, 2.5], "mean_ci95_half": [1.0, 0.5],
                              "p95": [3.0, 3.5]}  # fmt: skip
    return {
        "outcomes": {"wear_rate_mm3_per_mc": outcome},
        "inputs": {
            "bearing.inclination_deg": {"distribution": "normal(45,5)", "mean": 45.0, "sd": 5.0}
        },  # fmt: skip
        "request": {
            "samples": 4,
            "indices": False,
            "method": "monte_carlo",
            "seed": 0,
            "out_of_range": "reject",
            "name": "hand-made",
        },  # fmt: skip
        "n_runs": 4,
        "n_failed": 0,
    }


def test_each_statistic_shows_its_own_interval(tmp_path):
    """Hand-made document: the cell of each statistic is its value and its own interval."""
    table = {"wear_rate_mm3_per_mc": np.array([3.0, 1.0, 2.0, 4.0])}
    study_report.write(tmp_path, _doc(), table)
    page = html.unescape((tmp_path / "report.html").read_text())
    for key, (value, (lo, hi)) in STATS.items():
        assert f"<td>{value:.4g} [{lo:.4g}, {hi:.4g}]</td>" in page, key


def test_the_ecdf_steps_are_k_over_n_at_the_sorted_samples():
    """Four samples: the ECDF is 1/4, 2/4, 3/4, 1 at 1, 2, 3, 4 (by hand)."""
    conv = _doc()["outcomes"]["wear_rate_mm3_per_mc"]["convergence"]
    fig = study_report.outcome_figure("wear", "mm^3", np.array([3.0, 1.0, 2.0, 4.0]), conv)
    (step,) = fig.axes[1].get_lines()
    np.testing.assert_array_equal(step.get_xdata(), [1.0, 2.0, 3.0, 4.0])
    np.testing.assert_array_equal(step.get_ydata(), [0.25, 0.5, 0.75, 1.0])
