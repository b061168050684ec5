"""Every refusal of the calibration data parser (CSV and JSON) and of the fit parameters: the
bad input is built here, and each case names the location (row or key, and column) and the
bad value the user must be shown, worked out from the input by hand, not from the code. Also
the few branches that accept something (JSON-like design cells, sd columns) and the ones a
worker needs (the error pickles with its problems)."""

from __future__ import annotations

import json
import math
import pickle

import pytest

from hipwear.schemas import JobSpec
from hipwear.schemas.calibration import (
    MAX_FIT_PARAMETERS,
    MAX_ROWS,
    CalibrationCreate,
    CalibrationDataError,
    FitParameter,
    check_fit,
    parse_csv,
    parse_data,
    soak_corrected_loss_mg,
    station_spec,
)

HEAD = "station,cycles,mass_loss_mg,bearing.radial_clearance_mm"
GOOD = f"""{HEAD}
A,500000,10.0,0.04
A,1000000,19.0,0.04
B,500000,11.0,0.1
B,1000000,21.0,0.1
"""
RAW = """station,cycles,specimen_mass_mg,soak_mass_mg_1
A,0,1000.0,500.0
A,500000,999.0,500.3
A,1000000,998.2,500.5
"""
DENSITY = """station,cycles,mass_loss_mg,density_g_per_cm3
A,500000,10.0,0.93
A,1000000,19.0,0.93
"""
ROWS = [
    {"station": "A", "cycles": 500000, "mass_loss_mg": 10.0},
    {"station": "A", "cycles": 1000000, "mass_loss_mg": 19.0},
]


def _problem(fn, *args, **kw) -> dict:
    with pytest.raises(CalibrationDataError) as err:
        fn(*args, **kw)
    (problem,) = err.value.problems
    # the message a user sees is "loc: msg", one line per problem
    assert str(err.value) == f"{problem['loc']}: {problem['msg']}"
    return problem


def _check(problem: dict, loc: str, says: str, value) -> None:
    assert problem["loc"] == loc, problem
    assert says in problem["msg"], problem
    if isinstance(value, float) and math.isnan(value):
        assert math.isnan(problem["value"])
    else:
        assert problem["value"] == value, problem


# (CSV text, density argument, location, words of the message, the bad value); the line numbers
# count the file's lines, the header being line 1.
CSV_CASES = [
    pytest.param(GOOD.replace("A,1000000,19.0", "A,1000000,inf"), 0.93,
                 "line 3, column mass_loss_mg", "inf is not a finite number", math.inf, id="inf"),
    pytest.param(GOOD.replace("A,1000000,19.0", "A,1000000,nan"), 0.93,
                 "line 3, column mass_loss_mg", "nan is not a finite number", math.nan, id="nan"),
    pytest.param(GOOD.replace("A,1000000,", "A,200000000,"), 0.93, "line 3, column cycles",
                 "'200000000' exceeds 100,000,000 cycles", "200000000", id="too-many-cycles"),
    pytest.param(GOOD.replace(HEAD, HEAD.replace("mass_loss_mg,", "cycles,")), 0.93,
                 "line 1 (header), column cycles", "appears more than once", "cycles",
                 id="duplicate-column"),
    pytest.param(GOOD.replace(HEAD, HEAD.replace("bearing.radial_clearance_mm", "volume_mm3")),
                 0.93, "line 1 (header), column volume_mm3",
                 "give one of ['mass_loss_mg', 'volume_mm3'], not both",
                 ["mass_loss_mg", "volume_mm3"], id="two-quantities"),
    pytest.param("station,cycles,specimen_mass_mg\nA,0,1000.0\nA,500000,999.0\n", 0.93,
                 "line 1 (header), column specimen_mass_mg", "need at least one soak_mass_mg*",
                 ["station", "cycles", "specimen_mass_mg"], id="raw-without-soak"),
    pytest.param(RAW.replace("specimen_mass_mg", "mass_loss_mg"), 0.93,
                 "line 1 (header), column soak_mass_mg_1",
                 "soak controls go with the raw weighings specimen_mass_mg, not with mass_loss_mg",
                 "soak_mass_mg_1", id="soak-with-corrected-loss"),
    pytest.param("station,cycles,volume_mm3,sd_mg\nA,500000,1,0.1\nA,1000000,2,0.1\n", None,
                 "line 1 (header), column sd_mg", "with volume_mm3 the sd column is sd_mm3",
                 "sd_mg", id="sd-unit-of-volume"),
    pytest.param("station,cycles,mass_loss_mg,sd_mg,sd_mm3\nA,500000,1,0.1,0.1\n", 0.93,
                 "line 1 (header), column sd_mm3", "with mass_loss_mg the sd column is sd_mg",
                 "sd_mm3", id="both-sd-columns"),
    pytest.param(HEAD + "\n", 0.93, "line 1 (header)", "the data has no rows", None,
                 id="no-rows"),
    pytest.param(GOOD.replace("A,1000000,", ",1000000,"), 0.93, "line 3, column station",
                 "is empty; every row names its station", None, id="no-station"),
    pytest.param(RAW.replace("999.0", "-1.0"), 0.93, "line 3, column specimen_mass_mg",
                 "-1.0 is not a positive mass", -1.0, id="negative-weighing"),
    pytest.param(GOOD.replace(HEAD, HEAD + ",sd_mg").replace("0.04\n", "0.04,0.5\n")
                 .replace("0.1\n", "0.1,0.5\n").replace("19.0,0.04,0.5", "19.0,0.04,0"),
                 0.93, "line 3, column sd_mg", "0.0 is not a positive sd", 0.0, id="zero-sd"),
    pytest.param(DENSITY.replace("10.0,0.93", "10.0,30"), None,
                 "line 2, column density_g_per_cm3", "30.0 is outside 0.1-25 g/cm^3", 30.0,
                 id="row-density-out-of-range"),
    pytest.param(DENSITY.replace("19.0,0.93", "19.0,0.94"), None,
                 "line 3, column density_g_per_cm3", "0.94 differs from 0.93 on an earlier row",
                 0.94, id="two-densities"),
    pytest.param(GOOD.replace("A,1000000,19.0,0.04", "A,1000000,19.0, "), 0.93,
                 "line 3, column bearing.radial_clearance_mm", "is empty; give the station's value",
                 " ", id="empty-design-cell"),
    pytest.param(GOOD, 30.0, "density_g_per_cm3", "30.0 is outside 0.1-25 g/cm^3", 30.0,
                 id="argument-density-out-of-range"),
    pytest.param(RAW.replace("A,0,1000.0,500.0\n", ""), 0.93, "line 2, column cycles",
                 "station 'A' starts at 500000 cycles; raw weighings need a row at cycles = 0",
                 500000, id="raw-without-start"),
    pytest.param(GOOD.replace(f"{HEAD}\n", f"{HEAD}\nA,0,1.5,0.04\n"), 0.93,
                 "line 2, column mass_loss_mg", "1.5 at cycles = 0; the loss before the test is 0",
                 1.5, id="loss-at-the-start"),
    pytest.param("# a comment\n\n   \n", 0.93, "line 1", "the file holds no header and no rows",
                 None, id="nothing"),
    pytest.param(GOOD.replace("A,1000000,19.0", "A,1000000," + "9" * 140_000), 0.93, "line 3",
                 "is not valid CSV: field larger than field limit", None, id="huge-cell"),
    pytest.param(f'# lab X\n{HEAD}\n"A\nA",500000,10.0,0.04\nA,1000000,19.0,0.04\n', 0.93,
                 "line 3", "has a quoted cell that goes on past the end of the line", None,
                 id="cell-over-two-lines"),
]  # fmt: skip


@pytest.mark.parametrize(("text", "density", "loc", "says", "value"), CSV_CASES)
def test_bad_csv_names_the_row_the_column_and_the_value(text, density, loc, says, value):
    """Reference: the row (file line) and column each edit above put the bad cell in, and
    the cell as written there (as text where the check reads the text, as a number where it
    reads the number)."""
    _check(_problem(parse_csv, text, density_g_per_cm3=density), loc, says, value)


def test_too_many_rows_are_refused_before_any_row_is_read():
    """MAX_ROWS + 1 rows (all of station A at cycles 1, 2, ...): refused at the header, with
    the count; the rows themselves are fine."""
    rows = "".join(f"A,{c},{c * 1e-3},0.04\n" for c in range(1, MAX_ROWS + 2))
    problem = _problem(parse_csv, f"{HEAD}\n{rows}", density_g_per_cm3=0.93)
    _check(problem, "line 1 (header)", f"the data has {MAX_ROWS + 1} rows; at most {MAX_ROWS}",
           None)  # fmt: skip


def _rows_doc(**change) -> dict:
    rows = [dict(r) for r in ROWS]
    for key, value in change.items():
        rows[1][key] = value
    return {"rows": rows}


def _stations_doc(station) -> dict:
    return {"stations": [station]}


POINTS = [{"cycles": 500000, "mass_loss_mg": 10.0}, {"cycles": 1000000, "mass_loss_mg": 19.0}]

# (the JSON document, or its text; location; words; the bad value)
JSON_CASES = [
    pytest.param([1, 2], "data", "must be a JSON object, not list", None, id="a-list"),
    pytest.param({**_rows_doc(), "density": 0.93}, "data.density",
                 "is not a key of a data file", None, id="unknown-key"),
    pytest.param({"description": "no data"}, "data", "give either 'rows' or 'stations'", None,
                 id="neither-form"),
    pytest.param({**_rows_doc(), "stations": []}, "data", "give either 'rows' or 'stations'",
                 None, id="both-forms"),
    pytest.param({"rows": {"station": "A"}}, "data.rows", "must be a list of objects", None,
                 id="rows-not-a-list"),
    pytest.param({"rows": [ROWS[0], [1, 2]]}, "rows[1]", "must be an object of column -> value",
                 None, id="row-not-an-object"),
    pytest.param({"stations": {"A": POINTS}}, "data.stations", "must be a list of objects", None,
                 id="stations-not-a-list"),
    pytest.param(_stations_doc({"station": "A", "points": {"cycles": 1}}), "stations[0]",
                 "must be an object with 'station' and 'points'", None, id="points-not-a-list"),
    pytest.param(_stations_doc("A"), "stations[0]",
                 "must be an object with 'station' and 'points'", None, id="station-a-string"),
    pytest.param(_stations_doc({"station": "A", "design": ["bearing"], "points": POINTS}),
                 "stations[0].design", "must be an object of field path -> value", None,
                 id="design-not-an-object"),
    pytest.param(_stations_doc({"station": "A", "points": [POINTS[0], 19.0]}),
                 "stations[0].points[1]", "must be an object", None, id="point-not-an-object"),
    pytest.param({"rows": [{**r, "density_g_per_cm3": 0.93} for r in ROWS],
                  "density_g_per_cm3": 0.93}, "data.density_g_per_cm3",
                 "is given both per row and for the file", None, id="density-twice"),
    pytest.param({**_rows_doc(), "density_g_per_cm3": "heavy"}, "data, column density_g_per_cm3",
                 "'heavy' is not a number", "heavy", id="file-density-text"),
    pytest.param(_rows_doc(mass_loss_mg=True), "rows[1], column mass_loss_mg",
                 "true is not a number", True, id="true"),
    pytest.param(_rows_doc(mass_loss_mg=None), "rows[1], column mass_loss_mg",
                 "null is not a number", None, id="null"),
    pytest.param(_rows_doc(mass_loss_mg=[19.0]), "rows[1], column mass_loss_mg",
                 "[19.0] is not a number", [19.0], id="a-list-cell"),
    pytest.param(_rows_doc(cycles={"n": 1000000}), "rows[1], column cycles",
                 '{"n": 1000000} is not a number', {"n": 1000000}, id="an-object-cell"),
    pytest.param(_stations_doc({"station": "A", "points": [POINTS[0], {**POINTS[1],
                 "cycles": 400000}]}), "stations[0].points[1], column cycles",
                 "400000 does not exceed 500000 (stations[0].points[0])", 400000,
                 id="stations-form-row-names-the-point"),
    pytest.param('{"rows": [\n  {"station": "A",\n', "line 3", "data.json is not valid JSON",
                 None, id="truncated-text"),
]  # fmt: skip


@pytest.mark.parametrize(("doc", "loc", "says", "value"), JSON_CASES)
def test_bad_json_names_the_key_the_column_and_the_value(doc, loc, says, value):
    """Reference: the key path of the bad part as the document above is built (rows[1] is the
    second row, stations[0].points[1] the first station's second point) and the value put
    there, shown as JSON (true, null), as the user wrote it."""
    text = doc if isinstance(doc, str) else json.dumps(doc)
    _check(_problem(parse_data, text, "data.json", density_g_per_cm3=0.93), loc, says, value)


def test_a_value_json_has_no_form_for_is_shown_as_python_shows_it():
    """Rows passed from Python (parse_rows) may hold what no file can: a Decimal is refused
    like any non-number, shown as repr gives it."""
    from decimal import Decimal

    from hipwear.schemas.calibration import parse_rows

    rows = [(f"rows[{j}]", dict(r)) for j, r in enumerate(ROWS)]
    rows[1][1]["mass_loss_mg"] = Decimal("19.0")
    problem = _problem(parse_rows, rows, ["station", "cycles", "mass_loss_mg"],
                       density_g_per_cm3=0.93)  # fmt: skip
    _check(problem, "rows[1], column mass_loss_mg", "Decimal('19.0') is not a number",
           Decimal("19.0"))  # fmt: skip


def test_design_cells_read_as_json_would_give_them():
    """A CSV design cell is a JSON scalar: true/false in any case a bool, a whole number an
    int, a decimal a float, anything else text; the JSON rows form with those values gives the
    same designs."""
    text = """station,cycles,volume_mm3,schedule.creep,gait.preset,mesh.bearing_nodes
A,500000,1.0,FALSE,prosim_walking,300
A,1000000,2.0,FALSE,prosim_walking,300
B,500000,1.5,true,iso_14242_1,400
B,1000000,3.0,true,iso_14242_1,400
"""
    data = parse_csv(text)
    want = [
        {"schedule.creep": False, "gait.preset": "prosim_walking", "mesh.bearing_nodes": 300},
        {"schedule.creep": True, "gait.preset": "iso_14242_1", "mesh.bearing_nodes": 400},
    ]
    assert data.designs() == want
    assert [type(v) for v in data.designs()[0].values()] == [bool, str, int]
    rows = [
        {"station": s, "cycles": c, "volume_mm3": v, **want[s == "B"]}
        for s, c, v in (("A", 500000, 1.0), ("A", 1000000, 2.0), ("B", 500000, 1.5),
                        ("B", 1000000, 3.0))
    ]  # fmt: skip
    assert parse_data(json.dumps({"rows": rows})).designs() == want


def test_sd_columns_convert_with_the_measurements():
    """sd_mg at a density of 0.93 g/cm^3: 0.93 mg is 1 mm^3 (1 mm^3 of 1 g/cm^3 weighs 1 mg),
    as the losses 9.3 and 18.6 mg are 10 and 20 mm^3; the data are then weighted."""
    text = "station,cycles,mass_loss_mg,sd_mg\nA,500000,9.3,0.93\nA,1000000,18.6,1.86\n"
    data = parse_csv(text, density_g_per_cm3=0.93)
    (st,) = data.stations
    assert st.volume_mm3 == pytest.approx([10.0, 20.0])
    assert st.sd_mm3 == pytest.approx([1.0, 2.0])
    assert data.weighted


def test_the_soak_correction_refuses_no_controls_and_unequal_weighings():
    with pytest.raises(ValueError, match="at least one soak control"):
        soak_corrected_loss_mg([1000.0, 999.0], [])
    with pytest.raises(ValueError, match="soak control 1 has 1 weighings, the specimen 2"):
        soak_corrected_loss_mg([1000.0, 999.0], [[500.0, 500.1], [600.0]])


def test_the_error_pickles_with_its_problems():
    """A worker process sends the error to the store: it must come back with its problems,
    not as a bare ValueError of its message."""
    problems = [{"loc": "line 3, column cycles", "msg": "is negative", "value": -5}]
    back = pickle.loads(pickle.dumps(CalibrationDataError(problems)))
    assert type(back) is CalibrationDataError and back.problems == problems
    assert str(back) == "line 3, column cycles: is negative"


@pytest.mark.parametrize("forms", [{}, {"data_csv": GOOD, "data": {"rows": ROWS}}])
def test_a_request_gives_its_data_in_exactly_one_form(forms):
    from pydantic import ValidationError

    fit = [{"path": "wear_law.csr_scale", "lower": 1e-10, "upper": 1e-8}]
    with pytest.raises(ValidationError, match="give the data once: data_csv"):
        CalibrationCreate.model_validate({"fit": fit, **forms})


def _fit(path: str, lower: float = 1e-10, upper: float = 1e-8, start=None) -> FitParameter:
    return FitParameter(path=path, lower=lower, upper=upper, start=start)


HOOD = {"height_deg": 10.0, "extent_deg": 60.0, "transition_deg": 10.0}

# (fit parameters, base spec, location, words, the bad value)
FIT_CASES = [
    pytest.param([], {}, "fit", "name at least one field to fit", None, id="none"),
    pytest.param([_fit("wear_law.csr_scale")] * (MAX_FIT_PARAMETERS + 1), {}, "fit",
                 f"{MAX_FIT_PARAMETERS + 1} fields; at most {MAX_FIT_PARAMETERS}", None,
                 id="too-many"),
    pytest.param([_fit("wear_law.csr_scale"), _fit("wear_law.csr_scale")], {}, "fit[1]",
                 "wear_law.csr_scale is fitted twice", "wear_law.csr_scale", id="twice"),
    pytest.param([_fit("wear_law.k_csr_scale_mm3_per_nm")], {}, "fit[0].start",
                 "wear_law.k_csr_scale_mm3_per_nm: the base spec leaves it null; give a start",
                 None, id="null-in-the-base"),
    pytest.param([_fit("cup.hood.extent_deg", 1.0, 90.0)], {}, "fit[0].start",
                 "cup.hood.extent_deg: the base spec leaves it null; give a start", None,
                 id="under-an-unset-sub-object"),
    pytest.param([_fit("gait.translation.stiffness_n_per_mm", 1.0, 1e4)], {}, "fit[0].start",
                 "gait.translation.stiffness_n_per_mm: the base spec leaves it null", None,
                 id="under-a-discriminated-union"),
    pytest.param([_fit("cup.rim_edge.kind", 0.0, 1.0, 0.5)], {}, "fit[0]",
                 "cup.rim_edge.kind is not a numeric (float) field: its type is Literal",
                 "cup.rim_edge.kind", id="a-literal-under-a-union"),
    pytest.param([_fit("wear_law.csr_scale", -1e-8, 1e-8, -1e-9)], {}, "fit[0].start",
                 "wear_law.csr_scale: the start -1e-09 is not a valid value (station 'A': Input "
                 "should be greater than 0)", -1e-9, id="an-invalid-start"),
    pytest.param([_fit("wear_law.csr_scale"), _fit("cup.hood.extent_deg", 1.0, 90.0, 30.0)], {},
                 "base spec cup.hood.height_deg (station 'A')",
                 "cup.hood.height_deg: Field required", {"extent_deg": 30.0},
                 id="the-base-lacks-the-rest-of-the-sub-object"),
]  # fmt: skip


@pytest.mark.parametrize(("fit", "base", "loc", "says", "value"), FIT_CASES)
def test_bad_fit_parameters_name_the_parameter_and_the_value(fit, base, loc, says, value):
    """Reference: the index of the offending parameter in the list above (or the base spec's
    field where the base, not the parameter, lacks something), and its value."""
    data = parse_csv(GOOD, density_g_per_cm3=0.93)
    problem = _problem(check_fit, JobSpec.model_validate(base), fit, data)
    _check(problem, loc, says, value)


def test_a_field_of_an_optional_sub_object_the_base_sets_is_fitted():
    """With the base's hood set, its extent is a float field like any other: the start defaults
    to the base's 60 deg, and a station's spec at a trial value keeps the hood's other fields."""
    data = parse_csv(GOOD, density_g_per_cm3=0.93)
    base = JobSpec.model_validate({"cup": {"hood": HOOD}})
    (fp,) = check_fit(base, [_fit("cup.hood.extent_deg", 10.0, 120.0)], data)
    assert fp.start == 60.0
    tree = station_spec(base, data.stations[1].design, {"cup.hood.extent_deg": 45.0})
    assert tree["cup"]["hood"] == {**HOOD, "extent_deg": 45.0}
    assert tree["bearing"]["radial_clearance_mm"] == 0.1
