"""hipwear.study: the samples follow their distributions, the statistics and Sobol indices are
right on cases known in closed form, the same seed gives the same study, and a study runs
through the API and the command line (short schedules, 300 nodes)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

import hipwear.study as hs
from hipwear.schemas.study import StudyCreate, StudyError
from hipwear.service.cli import main

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
SHORT_BASE = {
    "mesh": {"bearing_nodes": 300},
    "schedule": {
        "cycles": 200_000,
        "update_interval_cycles": 100_000,
        "time_points_per_cycle": 8,
        "creep": False,
    },
}
N = 4000


def _phi(x: float) -> float:
    return math.exp(-0.5 * x * x) / math.sqrt(2 * math.pi)


def _cdf(x: float) -> float:
    return 0.5 * (1 + math.erf(x / math.sqrt(2)))


def _draw(vary, **kw):
    return hs.draw(StudyCreate(vary=vary, **kw)).values


# Each distribution's mean and sd in closed form (the textbook moments, not scipy).
MOMENTS = [
    ("normal(45,5)", 45.0, 5.0),
    ("uniform(30,50)", 40.0, 20 / math.sqrt(12)),
    ("triangular(30,35,50)", (30 + 35 + 50) / 3,
     math.sqrt((30**2 + 35**2 + 50**2 - 30 * 35 - 30 * 50 - 35 * 50) / 18)),
    ("lognormal(3.7,0.1)", math.exp(3.7 + 0.005),
     math.sqrt((math.exp(0.01) - 1) * math.exp(7.4 + 0.01))),
    ("choice(30,40,45)", 115 / 3, math.sqrt((30**2 + 40**2 + 45**2) / 3 - (115 / 3) ** 2)),
]  # fmt: skip


@pytest.mark.parametrize("method", ["monte_carlo", "latin_hypercube", "sobol"])
@pytest.mark.parametrize(("dist", "mean", "sd"), MOMENTS)
def test_sample_moments_match_the_distribution_within_sampling_error(method, dist, mean, sd):
    """Mean within 4 standard errors, sd within 4 of its own (sd/sqrt(2N)) plus the 4th-moment
    slack of the non-normal laws (10% at most here)."""
    x = _draw({"bearing.inclination_deg": dist}, samples=N, method=method, seed=7)[:, 0]
    assert abs(x.mean() - mean) < 4 * sd / math.sqrt(N)
    assert abs(x.std(ddof=1) - sd) < 6 * sd / math.sqrt(2 * N)


def test_truncnorm_has_the_truncated_moments():
    """truncnorm(m, s, a, b): mean m + s (phi(al) - phi(be)) / Z, Z = Phi(be) - Phi(al)."""
    m, s, a, b = 1.0, 0.15, 0.8, 1.6
    al, be = (a - m) / s, (b - m) / s
    z = _cdf(be) - _cdf(al)
    mean = m + s * (_phi(al) - _phi(be)) / z
    var = s**2 * (1 + (al * _phi(al) - be * _phi(be)) / z - ((_phi(al) - _phi(be)) / z) ** 2)
    x = _draw({"gait.load_scale": f"truncnorm({m},{s},{a},{b})"}, samples=N, seed=3)[:, 0]
    assert x.min() >= a and x.max() <= b
    assert abs(x.mean() - mean) < 4 * math.sqrt(var / N)
    assert abs(x.var(ddof=1) - var) < 0.1 * var


def test_truncate_rule_restricts_to_the_field_range_and_reject_refuses():
    """normal(0.05, 0.05) on the clearance (0, 2]: truncated, its mean is that of the normal
    truncated at 0 (closed form); rejected, the study names the field and a sample."""
    m, s = 0.05, 0.05
    al = (0 - m) / s
    mean = m + s * _phi(al) / (1 - _cdf(al))
    vary = {"bearing.radial_clearance_mm": f"normal({m},{s})"}
    x = _draw(vary, samples=N, seed=1, out_of_range="truncate")[:, 0]
    assert x.min() > 0
    assert abs(x.mean() - mean) < 4 * x.std() / math.sqrt(N)
    with pytest.raises(StudyError, match=r"sample \d+ is -[0-9.e-]+, outside") as err:
        _draw(vary, samples=N, seed=1)
    assert err.value.loc == "vary.bearing.radial_clearance_mm"
    with pytest.raises(StudyError, match="no mass inside"):
        _draw({"bearing.radial_clearance_mm": "normal(-50,1)"}, out_of_range="truncate")


def test_a_calibration_samples_as_its_multivariate_normal():
    cal = {
        "estimates": {
            "wear_law.csr_scale": {"value": 1e-9, "stderr": 1e-10, "ci95": [0.8e-9, 1.2e-9]},
            "material.creep_coefficient_per_mpa": {"value": 8e-4, "stderr": 4e-5},
        },
        "correlation": {
            "paths": ["wear_law.csr_scale", "material.creep_coefficient_per_mpa"],
            "matrix": [[1, -0.7], [-0.7, 1]],
        },
    }
    x = hs.draw(StudyCreate(calibration=cal, samples=N, seed=5)).values
    r = np.corrcoef(x.T)[0, 1]
    assert abs(r + 0.7) < 4 * (1 - 0.49) / math.sqrt(N)  # sd of r: (1 - rho^2) / sqrt(N)
    assert abs(x[:, 0].mean() - 1e-9) < 4e-10 / math.sqrt(N) * 1.0
    assert abs(x[:, 1].std(ddof=1) - 4e-5) < 6 * 4e-5 / math.sqrt(2 * N)


def test_same_seed_same_samples_other_seed_other_samples():
    vary = {"bearing.inclination_deg": "normal(45,5)", "gait.load_scale": "uniform(0.8,1.2)"}
    for method in ("monte_carlo", "latin_hypercube", "sobol"):
        a = _draw(vary, samples=64, seed=11, method=method)
        assert np.array_equal(a, _draw(vary, samples=64, seed=11, method=method))
        assert not np.array_equal(a, _draw(vary, samples=64, seed=12, method=method))


def test_statistics_on_known_samples():
    """describe() against numpy on the same numbers; the bootstrap interval of the mean holds
    the true mean of a normal sample; the convergence table ends at the full sample."""
    body = StudyCreate(vary={"bearing.inclination_deg": "normal(45,5)"}, samples=2000, seed=2)
    d = hs.draw(body)
    y = d.values[:, 0] * 2.0 + 1.0  # an outcome: 2 x + 1, mean 91, sd 10
    st = hs.statistics(body, d, {"y": y})["outcomes"]["y"]
    assert st["mean"] == pytest.approx(float(np.mean(y)))
    assert st["p95"] == pytest.approx(float(np.percentile(y, 95)))
    lo, hi = st["mean_ci95"]
    assert lo < 91 < hi and hi - lo == pytest.approx(2 * 1.96 * 10 / math.sqrt(2000), rel=0.2)
    lo, hi = st["p95_ci95"]
    assert lo < 91 + 1.6449 * 10 < hi
    conv = st["convergence"]
    assert conv["n"][-1] == 2000 and conv["mean"][-1] == pytest.approx(st["mean"])


def test_sobol_indices_of_an_additive_two_factor_function():
    """Y = 3 X1 + X2 with X1 ~ U(0, 1), X2 ~ N(0, 0.5): V1 = 9/12, V2 = 0.25, so
    S1 = ST = 0.75 / 1.0 and 0.25 / 1.0 (additive: no interaction)."""
    body = StudyCreate(
        vary={"bearing.inclination_deg": "uniform(0,1)", "gait.load_scale": "normal(2,0.5)"},
        samples=1024,
        seed=4,
        indices=True,
    )
    d = hs.draw(body)
    y = 3 * d.values[:, 0] + (d.values[:, 1] - 2)
    sob = hs.statistics(body, d, {"y": y})["sobol"]["y"]
    for path, s in (("bearing.inclination_deg", 0.75), ("gait.load_scale", 0.25)):
        for key in ("S1", "ST"):
            lo, hi = sob[path][f"{key}_ci95"]
            assert lo <= s <= hi and hi - lo < 0.2, (path, key, sob[path])


def test_the_sobol_intervals_are_the_estimators_bootstrap_intervals():
    """The 95% half-widths against a bootstrap written here from the estimators (Saltelli 2010:
    S1_i = mean(f_B (f_ABi - f_A)) / V, Jansen: ST_i = mean((f_A - f_ABi)^2) / 2V, V the
    variance of f_A and f_B together, on the centred and scaled outcome; base points resampled
    1000 times, 1.96 sd of the estimates): equal within 20% (another set of resamples). On
    this smooth function QMC makes the errors far smaller than these iid intervals, so the
    intervals are conservative."""
    body = StudyCreate(
        vary={"bearing.inclination_deg": "uniform(0,1)", "gait.load_scale": "normal(2,0.5)"},
        samples=256,
        seed=8,
        indices=True,
    )
    d = hs.draw(body)
    y = 3 * d.values[:, 0] + (d.values[:, 1] - 2) + 0.5 * d.values[:, 0] * d.values[:, 1]
    sob = hs.statistics(body, d, {"y": y})["sobol"]["y"]
    k = 2
    y = (y - y.mean()) / y.std()  # centred: the S1 estimator's spread depends on the mean
    fa, fb = y[0 :: k + 2], y[k + 1 :: k + 2]
    rng = np.random.default_rng(0)
    idx = rng.integers(0, len(fa), size=(1000, len(fa)))
    for i, path in enumerate(("bearing.inclination_deg", "gait.load_scale")):
        fab = y[1 + i :: k + 2]
        v = np.var(np.concatenate([fa[idx], fb[idx]], axis=1), axis=1)
        s1 = np.mean(fb[idx] * (fab[idx] - fa[idx]), axis=1) / v
        st = 0.5 * np.mean((fa[idx] - fab[idx]) ** 2, axis=1) / v
        for key, boot in (("S1", s1), ("ST", st)):
            lo, hi = sob[path][f"{key}_ci95"]
            half = 1.959964 * np.std(boot, ddof=1)
            assert (hi - lo) / 2 == pytest.approx(half, rel=0.2), (path, key)


def test_statistics_of_a_saltelli_study_use_its_independent_a_and_b_rows():
    """Saltelli's rows per base point: A, then k rows AB_i (A with column i from B), then B.
    The statistics read the A and B rows only (2N independent draws): found here from that
    structure, not from the code's row list."""
    body = StudyCreate(
        vary={"bearing.inclination_deg": "uniform(30,50)", "gait.load_scale": "uniform(0.8,1.2)"},
        samples=64,
        seed=3,
        indices=True,
    )
    d = hs.draw(body)
    k = 2
    x = d.values
    ab_rows = []
    for start in range(0, len(x), k + 2):
        a, b = x[start], x[start + k + 1]
        for i in range(k):
            ab = x[start + 1 + i]
            assert ab[i] == b[i] and all(ab[j] == a[j] for j in range(k) if j != i)
        ab_rows += [start, start + k + 1]
    # an outcome that is the row's index tells which rows the statistics read
    rows = np.arange(len(x), dtype=float)
    st = hs.statistics(body, d, {"row": rows})
    assert st["inputs"]["gait.load_scale"]["n"] == 128
    assert st["outcomes"]["row"]["mean"] == pytest.approx(float(np.mean(rows[ab_rows])))
    assert st["outcomes"]["row"]["p95"] == pytest.approx(float(np.percentile(rows[ab_rows], 95)))


def test_wear_linear_in_the_wear_law_scale_has_first_order_index_one():
    """The C(CSR) scale multiplies every wear depth (docs/model.md §4), so the wear rate is
    linear in it (but for the worn geometry's small feedback on the contact); the creep
    constant with creep off moves nothing: S1(scale) = 1 within its interval, ST(creep
    constant) = 0 (exactly: A and AB rows give the same wear)."""
    res = hs.run_study(
        {
            "base": SHORT_BASE,
            "vary": {
                "wear_law.csr_scale": "uniform(0.5e-9,1.5e-9)",
                "material.creep_coefficient_per_mpa": "uniform(5e-4,1e-3)",
            },
            "samples": 16,
            "seed": 1,
            "indices": True,
        }
    )
    sob = res.stats["sobol"]["wear_rate_mm3_per_mc"]
    lo, hi = sob["wear_law.csr_scale"]["S1_ci95"]
    assert lo <= 1.0 <= hi
    assert abs(sob["material.creep_coefficient_per_mpa"]["ST"]) < 1e-9
    # the rate per unit scale, sample by sample: constant up to the worn geometry's feedback
    # on the contact (under 1% of the rate at 0.2 Mc), which is why S1 is 1 only within its
    # interval
    ratio = res.table["wear_rate_mm3_per_mc"] / res.draw.values[:, 0]
    assert np.ptp(ratio) < 0.01 * ratio.mean()


def test_a_study_runs_the_same_twice_and_writes_its_files(tmp_path):
    study = {
        "base": SHORT_BASE,
        "vary": {"bearing.inclination_deg": "normal(45,5)", "gait.load_scale": "uniform(0.8,1.2)"},
        "samples": 4,
        "seed": 9,
        "method": "latin_hypercube",
    }
    a, b = hs.run_study(study), hs.run_study(study)
    assert a.status == ["succeeded"] * 4
    for name in a.table:
        assert np.array_equal(a.table[name], b.table[name])
    files = {p.name for p in a.write(tmp_path)}
    assert {"samples.csv", "samples.parquet", "study.json", "report.html"} <= files
    import pandas as pd

    frame = pd.read_parquet(tmp_path / "samples.parquet")
    csv = pd.read_csv(tmp_path / "samples.csv")
    assert list(frame.columns) == list(csv.columns)
    assert list(frame.columns[:3]) == ["sample", "bearing.inclination_deg", "gait.load_scale"]
    assert "wear_rate_mm3_per_mc" in frame.columns and "peak_pressure_mpa" in frame.columns
    doc = json.loads((tmp_path / "study.json").read_text())
    assert doc["outcomes"]["wear_rate_mm3_per_mc"]["mean"] == pytest.approx(
        float(frame["wear_rate_mm3_per_mc"].mean())
    )
    assert "http" not in (tmp_path / "report.html").read_text().replace("http-equiv", "")


def test_load_scale_scales_the_contact_force():
    """A heavier patient (load x 1.2) presses harder: peak pressure rises (wear law aside)."""
    res = hs.run_study(
        {"base": SHORT_BASE, "vary": {"gait.load_scale": "choice(1,1.2)"}, "samples": 8}
    )
    by = {}
    for s, p in zip(res.draw.values[:, 0], res.table["peak_pressure_mpa"], strict=True):
        by.setdefault(float(s), set()).add(round(float(p), 9))
    assert len(by[1.0]) == 1 and len(by[1.2]) == 1 and by[1.2].pop() > by[1.0].pop()


def test_the_example_study_runs_on_the_command_line(tmp_path, capsys):
    study = json.loads((EXAMPLES / "study.json").read_text())
    study["base"] = SHORT_BASE
    study["samples"] = 3
    path = tmp_path / "study.json"
    path.write_text(json.dumps(study))
    out = tmp_path / "out"
    assert main(["study", str(path), "--out", str(out), "--quiet", "--seed", "2"]) == 0
    lines = (out / "samples.csv").read_text().splitlines()
    assert len(lines) == 4
    assert lines[0].split(",")[: 1 + len(study["vary"])] == ["sample", *study["vary"]]
    printed = capsys.readouterr().out
    assert "3 designs" in printed
    # the wear rate's mean and 5th-95th percentiles of the three samples, by NumPy from
    # samples.csv (not the study's statistics)
    head = lines[0].split(",")
    col = head.index("wear_rate_mm3_per_mc")
    y = np.array([float(row.split(",")[col]) for row in lines[1:]])
    mean, p5, p95 = y.mean(), np.percentile(y, 5), np.percentile(y, 95)
    assert f"wear rate mean {mean:.4g} mm^3/Mc, p5-p95 {p5:.4g}-{p95:.4g}" in printed


@pytest.mark.parametrize(
    ("args", "words"),
    [
        (["--vary", "bearing.inclinaton_deg~normal(45,5)"],
         "--vary bearing.inclinaton_deg: is not a numeric JobSpec field path"),
        (["--vary", "bearing.inclination_deg~normal(45,-5)"], "sd must be > 0, got -5"),
        (["--vary", "bearing.inclination_deg~uniform(80,90)"], "empty support"),
        (["--vary", "bearing.inclination_deg~normal(45,5)", "--samples", "200000"],
         "--samples: the study runs 200000 designs; at most 100000"),
        (["--vary", "bearing.inclination_deg"], "is not PATH~DIST"),
    ],
)  # fmt: skip
def test_bad_studies_exit_2_naming_the_field(tmp_path, capsys, args, words):
    assert main(["study", *args, "--out", str(tmp_path / "o"), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert words in err and "Traceback" not in err
    assert not (tmp_path / "o" / "samples.csv").exists()


def test_outcomes_of_a_hand_made_series():
    """A study's outcomes against values worked out here from a three-row series: the mean
    rate is the last wear volume over the last cycle count (6 mm^3 / 2 Mc = 3 mm^3/Mc), in mg
    by the spec's density (x 0.94 = 2.82 mg/Mc), end values from the last row, the peak
    pressure and the rim series as their largest over the run (not the last row's)."""
    from hipwear.schemas import JobSpec

    spec = JobSpec.model_validate({"material": {"density_g_per_cm3": 0.94}})
    series = {
        "cycles": [500_000.0, 1_000_000.0, 2_000_000.0],
        "wear_volume_mm3": [2.0, 3.5, 6.0],
        "max_linear_penetration_mm": [0.05, 0.08, 0.12],
        "max_creep_mm": [0.03, 0.04, 0.05],
        "creep_volume_mm3": [5.0, 6.0, 7.0],
        "peak_pressure_mpa": [30.0, 22.0, 18.0],
        "rim_contact_fraction": [0.1, 0.3, 0.2],
        "rim_peak_pressure_mpa": [0.0, 12.0, 9.0],
    }
    assert hs.outcomes(series, spec) == {
        "wear_rate_mm3_per_mc": pytest.approx(3.0, rel=1e-12),
        "wear_rate_mg_per_mc": pytest.approx(2.82, rel=1e-12),
        "wear_volume_mm3": 6.0,
        "max_linear_penetration_mm": 0.12,
        "max_creep_mm": 0.05,
        "creep_volume_mm3": 7.0,
        "peak_pressure_mpa": 30.0,
        "max_rim_contact_fraction": 0.3,
        "max_rim_peak_pressure_mpa": 12.0,
    }


def test_load_scale_multiplies_the_waveform_and_is_bounded():
    """gait.load_scale f: the sampled load is f times the unscaled one at every time point,
    preset and table alike, the motion unchanged; a table's peak x f over 50 kN is refused."""
    from hipwear.kernels.gait import sample_cycle
    from hipwear.schemas import JobSpec

    table = {
        "time_s": [0, 0.25, 0.5, 0.75],
        "load_n": [100, 3000, 500, 100],
        "flexion_deg": [20, 0, -10, 5],
        "rotation_deg": [0, 5, 0, -5],
    }
    for gait in ({}, {"table": table}):
        one = JobSpec.model_validate({"gait": gait}).to_kernel_inputs()
        more = JobSpec.model_validate({"gait": {**gait, "load_scale": 1.3}}).to_kernel_inputs()
        a = sample_cycle(one.gait, 16, one.inclination_rad)
        b = sample_cycle(more.gait, 16, more.inclination_rad)
        np.testing.assert_allclose(b.load_magnitude_n, 1.3 * a.load_magnitude_n, rtol=1e-12)
        np.testing.assert_allclose(b.head_in_cup, a.head_in_cup, rtol=0, atol=0)
    from pydantic import ValidationError

    heavy = {**table, "load_n": [100, 20_000, 500, 100]}
    with pytest.raises(ValidationError, match="above 50000 N"):
        JobSpec.model_validate({"gait": {"table": heavy, "load_scale": 3.0}})
    with pytest.raises(ValidationError, match="less than or equal to 5"):
        JobSpec.model_validate({"gait": {"load_scale": 6.0}})


# -- more refusals of ``hipwear study`` (in-process), and its run with the model replaced -----
HEAVY_TABLE = {
    "time_s": [0, 0.25, 0.5, 0.75],
    "load_n": [100, 20_000, 500, 100],
    "flexion_deg": [20, 0, -10, 5],
    "rotation_deg": [0, 5, 0, -5],
}
VARY = ["--vary", "bearing.inclination_deg~normal(45,5)"]


def _files(tmp_path) -> dict[str, str]:
    """Files the refusals below read: (name -> path), written here."""
    files = {
        "list": "[1, 2]",
        "cut": '{"vary": \n',
        "typo": json.dumps({"vary": {"bearing.inclination_deg": "normal(45,5)"}, "sampels": 3}),
        "cal": json.dumps({"estimates": {"wear_law.csr_scale": {"value": 1e-9, "stderr": -1e-10}}}),
        "heavy": json.dumps({"gait": {"table": HEAVY_TABLE}}),
    }
    out = {}
    for name, text in files.items():
        (tmp_path / f"{name}.json").write_text(text)
        out[name] = str(tmp_path / f"{name}.json")
    out["missing"] = str(tmp_path / "missing.json")
    return out


STUDY_REFUSALS = [
    (["{missing}"], "study file {missing}: cannot be read as JSON ([Errno 2] No such file"),
    (["{cut}"], "study file {cut}: cannot be read as JSON (Expecting value: line 2 column 1"),
    (["{list}"], "study file {list}: must be a JSON object"),
    ([*VARY, "--calibration", "{list}"], "calibration file {list}: must be a JSON object"),
    ([*VARY, "--calibration", "{missing}"], "calibration file {missing}: cannot be read as JSON"),
    ([*VARY, "--calibration", "{cal}"],
     "--calibration (calibration.estimates.wear_law.csr_scale): stderr must be > 0, got -1e-10"),
    (["{typo}"], "invalid study:\n  sampels: Extra inputs are not permitted (got 3)"),
    ([*VARY, "--samples", "1"],
     "invalid study:\n  samples: Input should be greater than or equal to 2 (got 1)"),
    ([*VARY, "--indices", "--samples", "48"],
     "--samples: must be a power of two with indices (Saltelli's scheme), got 48"),
    # N (k + 2) designs with indices: 32768 x (2 + 2) = 131072, over 100000
    ([*VARY, "--vary", "gait.load_scale~uniform(0.8,1.2)", "--indices", "--samples", "32768"],
     "--samples: the study runs 131072 designs; at most 100000 are allowed"),
    ([], "--vary: varies nothing; give at least one PATH~DIST"),
    # a load scale of 3.5 takes the table's 20 kN peak over 50 kN: the sample's spec is invalid
    (["{heavy}", "--vary", "gait.load_scale~uniform(1,5)"],
     "--vary (gait): sample 0 (gait.load_scale = 3.54785): load_scale=3.5478467492858172 takes "
     "the table's peak load 20000.0 N above 50000 N"),
    (["--vary", "bearing.radial_clearance_mm~normal(0.05,0.05)", "--out-of-range", "reject"],
     "--vary bearing.radial_clearance_mm: sample 2 is -0.0369749, outside the field's range "
     "(0, 2]"),
    # truncated, the same clearance study is valid and goes on to the batch size
    (["--vary", "bearing.radial_clearance_mm~normal(0.05,0.05)", "--out-of-range", "truncate"],
     "--batch must be at least 1, got 0"),
]  # fmt: skip


@pytest.mark.parametrize(("args", "words"), STUDY_REFUSALS)
def test_more_bad_studies_exit_2_naming_the_file_option_or_field(tmp_path, capsys, args, words):
    """Reference: the files and options built here (the file's name, the key or option that is
    wrong, the value given); the sample numbers are those of seed 0 (the default). Each case
    has --batch 0, refused after every check of the study: a study the checks let through
    stops there instead of running."""
    files = _files(tmp_path)
    argv = [a.format(**files) for a in args] + ["--batch", "0"]
    assert main(["study", *argv, "--out", str(tmp_path / "o"), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("hipwear: ") and words.format(**files) in err, err
    assert "Traceback" not in err and not (tmp_path / "o").exists()


def test_a_sample_over_the_cost_limits_exits_2_suggesting_no_limits(tmp_path, capsys, monkeypatch):
    """The service's limits apply on the command line too (HIPWEAR_MAX_JOB_MEMORY_MB, read by
    Settings): the paper's case on its default mesh needs more than 1 MB, so the first sample
    is refused, named with its value (seed 0's first draw), with the field, the limit, and
    --no-limits as the way out."""
    monkeypatch.setenv("HIPWEAR_MAX_JOB_MEMORY_MB", "1")
    out = tmp_path / "o"
    assert main(["study", *VARY, "--samples", "2", "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("hipwear: sample 0 ({'bearing.inclination_deg': 46.75174613628282}): ")
    assert "mesh.bearing_nodes: needs an estimated" in err and "allows 1.0 MB" in err
    assert err.endswith(" (or pass --no-limits)\n") and "Traceback" not in err
    assert not (out / "samples.csv").exists()


def _series(rate: float) -> dict[str, list[float]]:
    """A sample's final series at 0.2 Mc with a wear rate of ``rate`` mm^3/Mc."""
    return {
        "cycles": [100_000.0, 200_000.0],
        "wear_volume_mm3": [0.1 * rate, 0.2 * rate],
        "max_linear_penetration_mm": [0.01, 0.02],
        "max_creep_mm": [0.0, 0.0],
        "creep_volume_mm3": [0.0, 0.0],
        "peak_pressure_mpa": [20.0, 20.0],
        "rim_contact_fraction": [0.0, 0.0],
        "rim_peak_pressure_mpa": [0.0, 0.0],
    }


def test_the_study_command_shows_progress_and_summarises_the_run(tmp_path, capsys, monkeypatch):
    """The model is replaced by a run that reports each update and gives each sample a known
    wear rate (10, 20, 30 mm^3/Mc); the rest is the command's. Reference: the progress bar's
    total is every sample's updates, 12 each here (docs/model.md §8: 10 initial-phase steps
    up to 64,000 cycles, then updates at 100,000 and 200,000), so 3 samples end at 36/36; the
    summary's mean is 20 and its p5-p95 11-29 (numpy's linear percentiles of 10, 20, 30)."""
    calls = []

    def run(body, *, arch, batch_size, limits, on_update):
        calls.append((arch, batch_size))
        _, d, specs = hs.prepare(body)
        for _ in range(12 * len(specs)):
            on_update(None)
        series = [_series(r) for r in (10.0, 20.0, 30.0)]
        return hs.finish(body, d, specs, series, {"batch_size": 3, "wall_s": 0.25})

    from hipwear.reports import study_report

    def report(out, doc, table):  # the figures take seconds; tests/service/ test them
        reported.append(doc["n_runs"])
        (out / "report.html").write_text("")
        return [out / "report.html"]

    reported: list[int] = []
    monkeypatch.setattr(hs, "run_study", run)
    monkeypatch.setattr(study_report, "write", report)
    base = tmp_path / "base.json"
    base.write_text(json.dumps(SHORT_BASE))
    out = tmp_path / "out"
    args = ["study", str(base), *VARY, "--samples", "3", "--batch", "3", "--out", str(out)]
    assert main(args) == 0
    assert calls == [("cpu", 3)]
    captured = capsys.readouterr()
    assert "3 samples" in captured.err and "36/36" in captured.err
    assert captured.out == (
        "hipwear study: 3 designs in batches of at most 3 in 0.2 s, 0 failed; wear rate mean "
        f"20 mm^3/Mc, p5-p95 11-29; files in {out}/: samples.csv samples.parquet study.json "
        "report.html\n"
    )
    assert len((out / "samples.csv").read_text().splitlines()) == 4
    assert reported == [3]


def test_a_runtime_that_cannot_start_exits_1_with_its_reason(tmp_path, capsys, monkeypatch):
    """A Taichi runtime that cannot be (re)started as asked (RuntimeConfigError, as
    kernels.runtime raises it for a second arch in one process) is a failure (exit 1), not bad
    input, said on one line; nothing is written."""
    from hipwear.kernels.runtime import RuntimeConfigError

    def run(body, **kw):
        raise RuntimeConfigError("Taichi is running on cpu; cannot switch to cuda")

    monkeypatch.setattr(hs, "run_study", run)
    out = tmp_path / "out"
    args = ["study", *VARY, "--samples", "2", "--arch", "cuda", "--out", str(out), "--quiet"]
    assert main(args) == 1
    err = capsys.readouterr().err
    assert err == ("hipwear: Taichi is running on cpu; cannot switch to cuda\n")
    assert "Traceback" not in err and not (out / "samples.csv").exists()


def test_the_command_line_names_a_studys_fields_as_its_options():
    """Reference: the options of ``hipwear study --help``."""
    from hipwear.service.studies import _loc_for_cli

    assert _loc_for_cli("vary.gait.load_scale") == "--vary gait.load_scale"
    assert _loc_for_cli("vary") == "--vary"
    assert _loc_for_cli("vary (gait)") == "--vary (gait)"
    assert _loc_for_cli("samples") == "--samples"
    assert _loc_for_cli("seed") == "--seed"
    assert _loc_for_cli("indices") == "--indices"
    assert _loc_for_cli("calibration.correlation") == "--calibration (calibration.correlation)"
    assert _loc_for_cli("base") == "base"  # no option of its own: the study file's key
