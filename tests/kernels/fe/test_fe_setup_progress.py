"""Progress through the FE set-up (issue #12): the phases in order, the compliance's columns
counted up to the solved columns, an ETA that is the rate so far times the columns left, and
the same reports in the CLI bar and the worker's job columns."""

import pytest

from hipwear.kernels.loop import SetupReport, run_simulation
from hipwear.schemas import JobSpec

pytestmark = pytest.mark.usefixtures("taichi_arch")


def _short_fe(layout):
    return {
        "contact": {
            "model": "finite_element",
            "fe": {"element_size_mm": 2.0, "layers": 2, "layout": layout},
        },
        "schedule": {"cycles": 100_000, "time_points_per_cycle": 4, "initial_phase_steps": 2},
    }


def _setup_reports(layout):
    seen: list[SetupReport] = []
    inputs = JobSpec.model_validate(_short_fe(layout)).to_kernel_inputs()
    result = run_simulation(inputs, on_setup=seen.append)
    assert result.completed
    return seen


@pytest.fixture(scope="module")
def reports():
    """The cube-sphere's set-up, whose compliance is solved column by column."""
    return _setup_reports("cube_sphere")


def test_the_revolved_setup_reports_each_phase_once_started_and_once_done():
    """The default mesh: the sector's element stiffness and harmonic factors ("assembly"),
    no separate factorisation, and the harmonic compliance as one unit of work."""
    reports = _setup_reports("revolved")
    assert [(r.phase, r.done, r.total) for r in reports] == [
        ("assembly", 0, 1),
        ("assembly", 1, 1),
        ("factorization", 0, 1),
        ("factorization", 1, 1),
        ("compliance", 0, 1),
        ("compliance", 1, 1),
    ]
    assert [r.eta_s for r in reports] == [None, 0.0, None, 0.0, None, 0.0]


def test_setup_reports_the_phases_in_order_with_columns_and_eta(reports):
    phases = [r.phase for r in reports]
    first = {p: phases.index(p) for p in ("assembly", "factorization", "compliance")}
    assert first["assembly"] < first["factorization"] < first["compliance"]
    # assembly and factorisation: a start (no ETA) and an end (nothing left)
    for p in ("assembly", "factorization"):
        rs = [r for r in reports if r.phase == p]
        assert (rs[0].done, rs[0].eta_s) == (0, None) and (rs[-1].done, rs[-1].eta_s) == (1, 0.0)
    comp = [r for r in reports if r.phase == "compliance"]
    total = comp[0].total
    # one report per block of solved columns, counting up to the solved columns: one per
    # symmetry orbit of the candidate nodes (457 bearing nodes at 2 mm, 8 symmetries; the
    # candidates are most of them)
    assert [r.done for r in comp] == sorted({r.done for r in comp})
    assert comp[-1].done == total and 457 / 8 < total < 457 / 4
    for r in comp[1:]:
        # ETA = the time per column so far times the columns left (recomputed here)
        assert r.eta_s == pytest.approx(r.elapsed_s / r.done * (total - r.done), rel=1e-9)
    assert comp[-1].eta_s == 0.0


def test_the_cli_bar_shows_the_setup_phase(capsys):
    from hipwear.api import _progress_callback

    on_update, close, on_setup = _progress_callback(True)
    on_setup(SetupReport("compliance", 40, 100, 2.0, 3.0))
    close()
    err = capsys.readouterr().err
    assert "set-up: compliance" in err and "40/100 columns" in err and "ETA 3 s" in err
    # a user's own callback gets the updates only
    assert _progress_callback(print)[2] is None


def test_the_worker_stores_the_phase_and_its_eta():
    from hipwear.service.worker import _setup_progress

    assert _setup_progress(SetupReport("factorization", 0, 1, 0.0, None)) == {
        "phase": "factorization",
        "eta_s": None,
    }
    assert _setup_progress(SetupReport("compliance", 5, 10, 1.0, 1.0))["eta_s"] == 1.0
