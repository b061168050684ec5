"""Calibration data and requests: a lab's simulator measurements read, checked and converted.

``hipwear calibrate`` (``hipwear.calibration``) fits spec fields to gravimetric (or volumetric)
wear measured on a hip simulator. This module holds what needs no solver: the data file forms
(CSV and JSON, docs/calibration.md), the ISO 14242-2 soak-control correction, the mass to
volume conversion, the fitted parameters with their bounds, and every check of the data and the
parameters against the base spec, so that bad input is refused, naming the row and the column,
before anything runs.

The data, one row per measurement::

    station,cycles,mass_loss_mg,bearing.radial_clearance_mm
    A1,500000,14.2,0.04

* ``station`` (text) and ``cycles`` (a positive integer count, increasing strictly within a
  station);
* the measured quantity, one of: ``mass_loss_mg`` (soak-control corrected), ``volume_mm3``,
  or the raw weighings ``specimen_mass_mg`` plus one or more ``soak_mass_mg*`` columns (the
  load-soak controls weighed at the same time), with a row at ``cycles = 0`` for each station
  (the weighings before the test), from which hipwear applies the correction
  (``soak_corrected_loss_mg``);
* optionally ``sd_mg`` / ``sd_mm3``: the standard deviation of each measurement (the fit then
  weights each residual by 1/sd^2), and ``density_g_per_cm3`` (one value for the file);
* any further column is a dotted JobSpec field path (``bearing.radial_clearance_mm``) giving
  that station's design; it must be the same on every row of a station.
"""

from __future__ import annotations

import csv
import io
import json
import math
import types
import typing
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, Literal

from pydantic import BaseModel, Field, ValidationError, model_validator

from .base import SpecModel
from .fields import models_of, spec_field_paths, suggestion
from .job import JobSpec

#: The measured quantity a data set gives (after the soak correction of raw weighings).
QUANTITIES = ("mass_loss_mg", "volume_mm3", "specimen_mass_mg")

#: Columns with a meaning of their own; every other column is a spec field path.
RESERVED = ("station", "cycles", "sd_mg", "sd_mm3", "density_g_per_cm3", *QUANTITIES)
SOAK_PREFIX = "soak_mass_mg"

#: 1 mm^3 of a material of 1 g/cm^3 weighs 1 mg (1 cm^3 = 1000 mm^3, 1 g = 1000 mg).
MG_PER_MM3_PER_G_PER_CM3 = 1.0

#: Most rows a data set may hold (a simulator test has tens to a few hundred).
MAX_ROWS = 10_000
#: Most parameters one fit may have.
MAX_FIT_PARAMETERS = 8


class CalibrationDataError(ValueError):
    """Data or fit parameters that cannot be used. ``problems`` lists each as ``{"loc", "msg",
    "value"}`` (``loc``: where, as ``line 5, column cycles`` or ``fit[0].lower``); the message
    is one line per problem."""

    def __init__(self, problems: list[dict[str, Any]]):
        self.problems = problems
        super().__init__("\n".join(f"{p['loc']}: {p['msg']}" for p in problems))

    def __reduce__(self):  # pickles with its problems (a worker sends it to the store)
        return (type(self), (self.problems,))


def _fail(loc: str, msg: str, value: Any = None) -> CalibrationDataError:
    return CalibrationDataError([{"loc": loc, "msg": msg, "value": value}])


# -- the ISO 14242-2 correction and the units ---------------------------------------------
def soak_corrected_loss_mg(
    specimen_mg: Sequence[float], soak_mg: Sequence[Sequence[float]]
) -> list[float]:
    """The wear mass loss after each weighing, corrected for fluid sorption (ISO 14242-2:2016,
    clause 4, gravimetric method; docs/calibration.md):

        W_n = (W_a0 - W_an) + S_n,    S_n = mean over the soak controls j of (W_bj,n - W_bj,0)

    with W_a the test specimen's weighings and W_bj those of soak control j (loaded and soaked
    like the specimen but not articulated): the specimen's loss plus the mass the controls
    gained in the same time, the fluid the specimen took up too. Index 0 is the weighing before
    the test (cycles = 0).

    Args:
        specimen_mg: the specimen's mass at each weighing, the first before the test [mg].
        soak_mg: per soak control, its mass at the same weighings [mg].
    """
    if not soak_mg:
        raise ValueError("the soak correction needs at least one soak control")
    n = len(specimen_mg)
    for j, control in enumerate(soak_mg):
        if len(control) != n:
            raise ValueError(f"soak control {j} has {len(control)} weighings, the specimen {n}")
    out = []
    for k in range(n):
        gain = sum(control[k] - control[0] for control in soak_mg) / len(soak_mg)
        out.append((specimen_mg[0] - specimen_mg[k]) + gain)
    return out


def mass_to_volume_mm3(mass_mg: float, density_g_per_cm3: float) -> float:
    """A mass [mg] as the volume [mm^3] of a material of the given density [g/cm^3]."""
    return mass_mg / (density_g_per_cm3 * MG_PER_MM3_PER_G_PER_CM3)


def volume_to_mass_mg(volume_mm3: float, density_g_per_cm3: float) -> float:
    """A volume [mm^3] as the mass [mg] of a material of the given density [g/cm^3]."""
    return volume_mm3 * density_g_per_cm3 * MG_PER_MM3_PER_G_PER_CM3


# -- the data ---------------------------------------------------------------------------
@dataclass
class Station:
    """One simulator station: its design (spec overrides) and its measurements."""

    name: str
    design: dict[str, Any]
    cycles: list[int]
    volume_mm3: list[float]
    sd_mm3: list[float] | None
    locs: list[str]  # where each point is in the file ("line 5", "rows[3]")


@dataclass
class CalibrationData:
    """A validated data set, in volume (mass / density) with the fit's points only.

    Attributes:
        stations: in file order.
        quantity: the file's measured column (``mass_loss_mg``, ``volume_mm3``, or
            ``specimen_mass_mg`` for raw weighings hipwear corrected).
        density_g_per_cm3: the density that converts mass and volume (None for volume data
            without one).
        density_source: where the density came from ("argument", "data", "material").
        design_paths: the spec field paths the file sets per station.
    """

    stations: list[Station]
    quantity: str
    density_g_per_cm3: float | None
    density_source: str | None
    design_paths: list[str] = field(default_factory=list)

    @property
    def weighted(self) -> bool:
        return all(s.sd_mm3 is not None for s in self.stations)

    @property
    def n_points(self) -> int:
        return sum(len(s.cycles) for s in self.stations)

    def designs(self) -> list[dict[str, Any]]:
        """The distinct designs, in first-seen order."""
        out: list[dict[str, Any]] = []
        for s in self.stations:
            if s.design not in out:
                out.append(s.design)
        return out

    def design_index(self) -> list[int]:
        """Per station, the index of its design in ``designs()``."""
        designs = self.designs()
        return [designs.index(s.design) for s in self.stations]

    @property
    def max_cycles(self) -> int:
        return max(c for s in self.stations for c in s.cycles)


def _parse_value(text: str) -> Any:
    """A CSV cell of a design column as JSON would give it: a number, true/false, or text."""
    t = text.strip()
    low = t.lower()
    if low in ("true", "false"):
        return low == "true"
    try:
        return int(t)
    except ValueError:
        pass
    try:
        return float(t)
    except ValueError:
        return t


def _shown(value: Any) -> str:
    """A cell that is not text as the file gives it: a JSON value as JSON (true, null); what
    JSON has no form for (rows passed from Python) as Python shows it."""
    try:
        return json.dumps(value)
    except (TypeError, ValueError):
        return repr(value)


def _number(value: Any, loc: str, col: str) -> float:
    if isinstance(value, bool):
        raise _fail(f"{loc}, column {col}", f"{_shown(value)} is not a number", value)
    if isinstance(value, str):
        text = value.strip()
        if not text:
            raise _fail(f"{loc}, column {col}", "is empty; a number is required", value)
        try:
            value = float(text)
        except ValueError:
            raise _fail(
                f"{loc}, column {col}",
                f"{value!r} is not a number (give the value in the column's unit, without one)",
                value,
            ) from None
    if not isinstance(value, int | float):
        raise _fail(f"{loc}, column {col}", f"{_shown(value)} is not a number", value)
    v = float(value)
    if not math.isfinite(v):
        raise _fail(f"{loc}, column {col}", f"{value!r} is not a finite number", value)
    return v


def _cycles(value: Any, loc: str) -> int:
    v = _number(value, loc, "cycles")
    if v != math.floor(v):
        raise _fail(f"{loc}, column cycles", f"{value!r} is not a whole number of cycles", value)
    if v < 0:
        raise _fail(f"{loc}, column cycles", f"{value!r} is negative", value)
    if v > 100_000_000:
        raise _fail(f"{loc}, column cycles", f"{value!r} exceeds 100,000,000 cycles", value)
    return int(v)


def _check_columns(columns: Sequence[str], where: str) -> tuple[str, list[str], list[str]]:
    """(the quantity column, soak columns, design paths) of a header; refused when a required
    column is missing or a column is neither reserved nor a spec field path."""
    cols = [c.strip() for c in columns]
    for name in ("station", "cycles"):
        if name not in cols:
            raise _fail(f"{where}", f"the column {name!r} is missing (columns: {cols})", cols)
    dup = sorted({c for c in cols if cols.count(c) > 1})
    if dup:
        raise _fail(f"{where}, column {dup[0]}", "appears more than once", dup[0])
    given = [q for q in QUANTITIES if q in cols]
    soak = [c for c in cols if c.startswith(SOAK_PREFIX)]
    if not given:
        raise _fail(
            where,
            "no measurement column: give mass_loss_mg (soak-control corrected), volume_mm3, or "
            "specimen_mass_mg with soak_mass_mg* columns (the raw weighings)",
            cols,
        )
    if len(given) > 1:
        raise _fail(f"{where}, column {given[1]}", f"give one of {given}, not both", given)
    quantity = given[0]
    if quantity == "specimen_mass_mg" and not soak:
        raise _fail(
            f"{where}, column specimen_mass_mg",
            "raw weighings need at least one soak_mass_mg* column (the load-soak controls)",
            cols,
        )
    if soak and quantity != "specimen_mass_mg":
        raise _fail(
            f"{where}, column {soak[0]}",
            f"soak controls go with the raw weighings specimen_mass_mg, not with {quantity}",
            soak[0],
        )
    sd = [c for c in ("sd_mg", "sd_mm3") if c in cols]
    if sd:
        want = "sd_mm3" if quantity == "volume_mm3" else "sd_mg"
        wrong = [c for c in sd if c != want]
        if wrong:  # named: the other one (both given, the right one is sd[0])
            raise _fail(
                f"{where}, column {wrong[0]}", f"with {quantity} the sd column is {want}", wrong[0]
            )
    paths = spec_field_paths()
    design = []
    for c in cols:
        if c in RESERVED or c.startswith(SOAK_PREFIX):
            continue
        if c not in paths:
            raise _fail(
                f"{where}, column {c}",
                "is neither a data column (station, cycles, mass_loss_mg, volume_mm3, "
                "specimen_mass_mg, soak_mass_mg*, sd_mg, sd_mm3, density_g_per_cm3) nor a "
                "JobSpec field path" + suggestion(c),
                c,
            )
        design.append(c)
    return quantity, soak, design


def parse_rows(
    rows: Sequence[tuple[str, Mapping[str, Any]]],
    columns: Sequence[str],
    *,
    where: str = "header",
    density_g_per_cm3: float | None = None,
    material_density_g_per_cm3: float | None = None,
) -> CalibrationData:
    """Validate rows (each with its location, ``line 5`` or ``rows[3]``) into stations.

    Args:
        rows: (location, row) pairs; a row maps column -> value (text or JSON value).
        columns: the header (every row has these keys; absent values are missing cells).
        density_g_per_cm3: a density given by the caller (overrides the file's).
        material_density_g_per_cm3: the base spec material's density, used when neither the
            caller nor the file gives one.

    Raises:
        CalibrationDataError: naming the row and the column.
    """
    quantity, soak, design_paths = _check_columns(columns, where)
    if not rows:
        raise _fail(where, "the data has no rows")
    if len(rows) > MAX_ROWS:
        raise _fail(where, f"the data has {len(rows)} rows; at most {MAX_ROWS} are allowed")
    sd_col = next((c for c in ("sd_mg", "sd_mm3") if c in columns), None)
    file_density: float | None = None
    by_station: dict[str, list[tuple[str, int, float, float | None, dict, list[float]]]] = {}
    for loc, row in rows:
        name_raw = row.get("station")
        name = "" if name_raw is None else str(name_raw).strip()
        if not name:
            raise _fail(f"{loc}, column station", "is empty; every row names its station", None)
        cyc = _cycles(row.get("cycles", ""), loc)
        value = _number(row.get(quantity, ""), loc, quantity)
        if quantity == "specimen_mass_mg" and value <= 0:
            raise _fail(f"{loc}, column {quantity}", f"{value!r} is not a positive mass", value)
        soak_values = [_number(row.get(c, ""), loc, c) for c in soak]
        sd = None
        if sd_col is not None:
            sd = _number(row.get(sd_col, ""), loc, sd_col)
            if sd <= 0:
                raise _fail(f"{loc}, column {sd_col}", f"{sd!r} is not a positive sd", sd)
        if "density_g_per_cm3" in columns:
            d = _number(row.get("density_g_per_cm3", ""), loc, "density_g_per_cm3")
            if not 0.1 <= d <= 25.0:
                raise _fail(
                    f"{loc}, column density_g_per_cm3",
                    f"{d!r} is outside 0.1-25 g/cm^3",
                    d,
                )
            if file_density is not None and d != file_density:
                raise _fail(
                    f"{loc}, column density_g_per_cm3",
                    f"{d!r} differs from {file_density!r} on an earlier row; give one density",
                    d,
                )
            file_density = d
        design = {}
        for p in design_paths:
            raw = row.get(p)
            if raw is None or (isinstance(raw, str) and not raw.strip()):
                raise _fail(f"{loc}, column {p}", "is empty; give the station's value", raw)
            design[p] = _parse_value(raw) if isinstance(raw, str) else raw
        by_station.setdefault(name, []).append((loc, cyc, value, sd, design, soak_values))
    density, source = None, None
    if density_g_per_cm3 is not None:
        density, source = density_g_per_cm3, "argument"
    elif file_density is not None:
        density, source = file_density, "data"
    elif material_density_g_per_cm3 is not None:
        density, source = material_density_g_per_cm3, "material"
    if density is not None and not 0.1 <= density <= 25.0:
        raise _fail("density_g_per_cm3", f"{density!r} is outside 0.1-25 g/cm^3", density)
    if quantity != "volume_mm3" and density is None:
        raise _fail(
            f"{where}, column {quantity}",
            "mass data need the polyethylene's density to be compared with the model's wear "
            "volume: give it (--density, density_g_per_cm3 in the data, or "
            "material.density_g_per_cm3 in the base spec)",
            None,
        )
    stations = []
    for name, points in by_station.items():
        first_loc, design = points[0][0], points[0][4]
        for point in points[1:]:
            loc, other = point[0], point[4]
            for p in design_paths:
                if other[p] != design[p]:
                    raise _fail(
                        f"{loc}, column {p}",
                        f"station {name!r} has {p} = {json.dumps(design[p])} on {first_loc}; "
                        "a station's design is the same on every row",
                        other[p],
                    )
        for (loc_a, c_a, *_), (loc_b, c_b, *_) in zip(points, points[1:], strict=False):
            if c_b <= c_a:
                raise _fail(
                    f"{loc_b}, column cycles",
                    f"{c_b} does not exceed {c_a} ({loc_a}); a station's cycles increase "
                    "strictly, row by row",
                    c_b,
                )
        values = [p[2] for p in points]
        sds = [p[3] for p in points]
        if quantity == "specimen_mass_mg":
            if points[0][1] != 0:
                raise _fail(
                    f"{points[0][0]}, column cycles",
                    f"station {name!r} starts at {points[0][1]} cycles; raw weighings need a "
                    "row at cycles = 0 (the weighing before the test) for the soak correction",
                    points[0][1],
                )
            soak_series = [[p[5][j] for p in points] for j in range(len(soak))]
            values = soak_corrected_loss_mg(values, soak_series)
        keep = [k for k, pt in enumerate(points) if pt[1] > 0]
        if quantity == "specimen_mass_mg" or any(pt[1] == 0 for pt in points):
            # the test's start: a loss of zero by definition, not a measurement of the model
            for k, pt in enumerate(points):
                if pt[1] == 0 and quantity != "specimen_mass_mg" and values[k] != 0:
                    raise _fail(
                        f"{pt[0]}, column {quantity}",
                        f"{values[k]!r} at cycles = 0; the loss before the test is 0",
                        values[k],
                    )
        if len(keep) < 2:
            raise _fail(
                f"{points[0][0]}, column cycles",
                f"station {name!r} has {len(keep)} measurement point(s) after the start; a "
                "station needs at least 2",
                len(keep),
            )
        rho = 1.0 if quantity == "volume_mm3" or density is None else density
        vol = [mass_to_volume_mm3(values[k], rho) for k in keep]
        sd_vol = None
        if sd_col is not None:
            sd_vol = [mass_to_volume_mm3(float(sds[k] or 0.0), rho) for k in keep]
        stations.append(
            Station(
                name=name,
                design=design,
                cycles=[points[k][1] for k in keep],
                volume_mm3=vol,
                sd_mm3=sd_vol,
                locs=[points[k][0] for k in keep],
            )
        )
    return CalibrationData(
        stations=stations,
        quantity=quantity,
        density_g_per_cm3=density,
        density_source=source,
        design_paths=design_paths,
    )


def parse_csv(text: str, **kw: Any) -> CalibrationData:
    """The CSV form (module docstring); lines starting with ``#`` are comments. Locations are
    the file's line numbers (the header is the first non-comment line)."""
    lines = text.splitlines()
    numbered = [(j + 1, line) for j, line in enumerate(lines) if line.strip()]
    numbered = [(n, line) for n, line in numbered if not line.lstrip().startswith("#")]
    if not numbered:
        raise _fail("line 1", "the file holds no header and no rows")
    reader = csv.reader(io.StringIO("\n".join(line for _, line in numbered)))
    table: list[list[str]] = []
    while len(table) < len(numbered):  # one row per line: a row's location is its line
        n = numbered[len(table)][0]
        try:
            cells = next(reader)
        except csv.Error as err:
            raise _fail(f"line {n}", f"is not valid CSV: {err}") from None
        if reader.line_num != len(table) + 1:
            raise _fail(f"line {n}", "has a quoted cell that goes on past the end of the line; "
                        "a cell is on one line")  # fmt: skip
        table.append(cells)
    header_line, header = numbered[0][0], [c.strip() for c in table[0]]
    rows = []
    for (n, _), cells in zip(numbered[1:], table[1:], strict=True):
        if len(cells) != len(header):
            raise _fail(
                f"line {n}", f"has {len(cells)} cells; the header has {len(header)}", len(cells)
            )
        rows.append((f"line {n}", dict(zip(header, cells, strict=True))))
    return parse_rows(rows, header, where=f"line {header_line} (header)", **kw)


def parse_json(doc: Any, **kw: Any) -> CalibrationData:
    """The JSON form: ``{"density_g_per_cm3": optional, "rows": [{column: value, ...}]}`` (the
    CSV's rows as objects) or ``{"stations": [{"station", "design": {path: value}, "points":
    [{"cycles", "mass_loss_mg" | "volume_mm3" | ..., "sd_mg"?}]}]}``."""
    if not isinstance(doc, dict):
        raise _fail("data", f"must be a JSON object, not {type(doc).__name__}")
    unknown = sorted(set(doc) - {"rows", "stations", "density_g_per_cm3", "description"})
    if unknown:
        raise _fail(f"data.{unknown[0]}", "is not a key of a data file (rows, stations, "
                    "density_g_per_cm3, description)")  # fmt: skip
    rows: list[tuple[str, Mapping[str, Any]]] = []
    if ("rows" in doc) == ("stations" in doc):
        raise _fail("data", "give either 'rows' or 'stations'")
    if "rows" in doc:
        if not isinstance(doc["rows"], list):
            raise _fail("data.rows", "must be a list of objects")
        for j, row in enumerate(doc["rows"]):
            if not isinstance(row, dict):
                raise _fail(f"rows[{j}]", "must be an object of column -> value")
            rows.append((f"rows[{j}]", row))
    else:
        if not isinstance(doc["stations"], list):
            raise _fail("data.stations", "must be a list of objects")
        for i, st in enumerate(doc["stations"]):
            if not isinstance(st, dict) or not isinstance(st.get("points"), list):
                raise _fail(f"stations[{i}]", "must be an object with 'station' and 'points'")
            design = st.get("design") or {}
            if not isinstance(design, dict):
                raise _fail(f"stations[{i}].design", "must be an object of field path -> value")
            for j, pt in enumerate(st["points"]):
                if not isinstance(pt, dict):
                    raise _fail(f"stations[{i}].points[{j}]", "must be an object")
                rows.append(
                    (f"stations[{i}].points[{j}]", {"station": st.get("station"), **design, **pt})
                )
    columns: list[str] = []
    for _, row in rows:
        for key in row:
            if key not in columns:
                columns.append(key)
    if "density_g_per_cm3" in doc:
        if "density_g_per_cm3" in columns:
            raise _fail("data.density_g_per_cm3", "is given both per row and for the file")
        d = _number(doc["density_g_per_cm3"], "data", "density_g_per_cm3")
        rows = [(loc, {**row, "density_g_per_cm3": d}) for loc, row in rows]
        columns.append("density_g_per_cm3")
    return parse_rows(rows, columns, where="data", **kw)


def parse_data(text: str, name: str = "data", **kw: Any) -> CalibrationData:
    """A data file's text, JSON when it starts with ``{`` (or the name ends in .json), else
    CSV."""
    stripped = text.lstrip()
    if name.lower().endswith(".json") or stripped.startswith("{"):
        try:
            doc = json.loads(text)
        except json.JSONDecodeError as err:
            raise _fail(f"line {err.lineno}", f"{name} is not valid JSON: {err.msg}") from None
        return parse_json(doc, **kw)
    return parse_csv(text, **kw)


# -- the fitted parameters ---------------------------------------------------------------
class FitParameter(SpecModel):
    """One spec field the fit adjusts, within its bounds."""

    path: str = Field(description="Dotted JobSpec field path of a float field, e.g. "
                      "wear_law.csr_scale.")  # fmt: skip
    lower: float = Field(description="Lower bound, in the field's unit.")
    upper: float = Field(description="Upper bound, in the field's unit.")
    start: float | None = Field(
        None, description="Starting value (default: the base spec's value)."
    )


class CalibrationOptions(SpecModel):
    """How the fit and its uncertainty are computed."""

    fd_step: float = Field(
        0.02,
        gt=1.0e-6,
        le=0.2,
        description=(
            "Finite-difference step of the Jacobian, relative to each parameter's "
            "scale [-]. The model's wear volume carries a relative noise near 1e-5 (nodes "
            "entering and leaving contact), so steps much below 1e-2 give noisy slopes."
        ),
    )
    fd_scheme: Literal["forward", "central"] = Field(
        "central",
        description=(
            "Finite differences: 'central' (2p perturbations per design in each batch, all in "
            "it; the default since 0.5, whose error near the optimum is below the model's "
            "roughness) or 'forward' (p; its O(h) error biases the estimate of a weakly "
            "identified parameter: docs/calibration.md compares them)."
        ),
    )
    bootstrap: int = Field(
        200, ge=0, le=5000, description="Bootstrap replicates over stations (0: none) [-]."
    )
    bootstrap_refit: bool = Field(
        False,
        description=(
            "Refit every bootstrap replicate with the model (slow: a full fit each); false: "
            "the one-step (linearised) bootstrap from the fit's Jacobian."
        ),
    )
    relative_errors: bool = Field(
        False,
        description=(
            "Weight each point by 1/observed^2 (errors proportional to the wear measured, "
            "sd_k = s V_k with s fitted); false: equal weights, or 1/sd^2 where the data give "
            "sd columns (which this option cannot be combined with)."
        ),
    )
    leave_one_design_out: bool = Field(
        True, description="Refit without each design and predict it (when >1 design)."
    )
    seed: int = Field(0, ge=0, description="Seed of the bootstrap's resampling [-].")
    max_evaluations: int = Field(
        40, ge=2, le=500, description="Most model evaluations (batches) of one fit [-]."
    )
    density_g_per_cm3: float | None = Field(
        None,
        gt=0.1,
        le=25.0,
        description="Density that converts the data's mass to volume (overrides the "
        "file's and the material's) [g/cm^3].",
    )


class CalibrationCreate(SpecModel):
    """The body of POST /calibrations: a base spec, the data and the fields to fit."""

    name: str | None = Field(None, max_length=200, description="Label of the calibration.")
    base: JobSpec = Field(default_factory=JobSpec, description="The spec every station "
                          "starts from; each station's data columns override it.")  # fmt: skip
    data_csv: str | None = Field(
        None, max_length=2_000_000, description="The data as CSV text (docs/calibration.md)."
    )
    data: dict[str, Any] | None = Field(None, description="The data as JSON (rows or stations).")
    fit: list[FitParameter] = Field(min_length=1, max_length=MAX_FIT_PARAMETERS)
    options: CalibrationOptions = Field(default_factory=CalibrationOptions)

    @model_validator(mode="after")
    def _one_data_form(self) -> CalibrationCreate:
        if (self.data_csv is None) == (self.data is None):
            raise ValueError("give the data once: data_csv (CSV text) or data (JSON)")
        return self


def _leaf_annotation(path: str) -> Any:
    """The annotation of a spec field path's leaf, through optional and annotated sub-models
    (``cup.rim_edge`` is a discriminated union: the first of its models that has the leaf)."""
    models: list[type[BaseModel]] = [JobSpec]
    *parents, leaf = path.split(".")
    for p in parents:
        models = [s for m in models if p in m.model_fields
                  for s in models_of(m.model_fields[p].annotation)]  # fmt: skip
    return next(m.model_fields[leaf].annotation for m in models if leaf in m.model_fields)


def _args(annotation: Any) -> tuple[Any, ...]:
    origin = typing.get_origin(annotation)
    if origin in (typing.Union, types.UnionType):
        return typing.get_args(annotation)
    return (annotation,)


def get_path(spec: Mapping[str, Any], path: str) -> Any:
    """A dotted path's value in a spec's JSON dict; None under a null sub-object (``cup.hood``
    unset)."""
    node: Any = spec
    for key in path.split("."):
        if node is None:
            return None
        node = node[key]
    return node


def set_path(tree: dict[str, Any], path: str, value: Any) -> None:
    """Set a dotted path in a spec's JSON dict, creating the sub-objects it needs."""
    *parents, leaf = path.split(".")
    node = tree
    for key in parents:
        if not isinstance(node.get(key), dict):  # absent or null (cup.hood unset)
            node[key] = {}
        node = node[key]
    node[leaf] = value


def station_spec(base: JobSpec, design: Mapping[str, Any], params: Mapping[str, float]) -> dict:
    """A station's spec as a JSON dict: the base, its design, the parameter values."""
    tree = base.model_dump(mode="json")
    for p, v in design.items():
        set_path(tree, p, v)
    for p, v in params.items():
        set_path(tree, p, v)
    return tree


def check_fit(
    base: JobSpec, fit: Sequence[FitParameter], data: CalibrationData
) -> list[FitParameter]:
    """The fit parameters with their start filled in, checked against the base and the data:
    float fields only, each once, lower < upper, the start within the bounds, and every
    station's spec valid at the start and at both bounds.

    Raises:
        CalibrationDataError: naming the parameter (``fit[0].lower``) or the station's row
            and column.
    """
    if not fit:
        raise _fail("fit", "name at least one field to fit")
    if len(fit) > MAX_FIT_PARAMETERS:
        raise _fail("fit", f"{len(fit)} fields; at most {MAX_FIT_PARAMETERS}")
    paths = spec_field_paths()
    base_json = base.model_dump(mode="json")
    out = []
    seen: set[str] = set()
    for j, fp in enumerate(fit):
        loc, name = f"fit[{j}]", fp.path
        if fp.path not in paths:
            raise _fail(loc, f"{name} is not a JobSpec field path" + suggestion(name), name)
        if fp.path in seen:
            raise _fail(loc, f"{name} is fitted twice", name)
        seen.add(fp.path)
        if fp.path in data.design_paths:
            raise _fail(loc, f"{name} is a design column of the data; a fitted field is "
                        "shared by every station", name)  # fmt: skip
        kinds = [a for a in _args(_leaf_annotation(fp.path)) if a is not type(None)]
        if kinds != [float]:
            shown = " | ".join(getattr(a, "__name__", str(a)) for a in kinds)
            raise _fail(loc, f"{name} is not a numeric (float) field: its type is {shown}", name)
        start = fp.start if fp.start is not None else get_path(base_json, fp.path)
        if start is None:
            raise _fail(f"{loc}.start", f"{name}: the base spec leaves it null; give a start")
        if not fp.lower < fp.upper:
            raise _fail(f"{loc}.lower", f"{name}: the lower bound {fp.lower} is not below the "
                        f"upper bound {fp.upper}", fp.lower)  # fmt: skip
        if not fp.lower <= start <= fp.upper:
            raise _fail(f"{loc}.start", f"{name}: the start {start} lies outside the bounds "
                        f"[{fp.lower}, {fp.upper}]", start)  # fmt: skip
        out.append(FitParameter(path=fp.path, lower=fp.lower, upper=fp.upper, start=start))
    starts = {fp.path: fp.start for fp in out}
    trials: list[tuple[str | None, str, dict[str, Any]]] = [(None, "", starts)]
    for j, fp in enumerate(out):
        for bound in ("lower", "upper"):
            value = getattr(fp, bound)
            trials.append((f"fit[{j}].{bound}", f"{fp.path}: the {bound} bound {value} is "
                           "not a valid value", {**starts, fp.path: value}))  # fmt: skip
    for station in data.stations:
        for bound_loc, what, values in trials:
            try:
                JobSpec.model_validate(station_spec(base, station.design, values))
            except ValidationError as err:
                first = err.errors()[0]
                where = ".".join(str(p) for p in first["loc"])
                msg = first["msg"].removeprefix("Value error, ")
                if bound_loc is not None:
                    raise _fail(bound_loc, f"{what} (station {station.name!r}: {where}: {msg})",
                                first.get("input")) from None  # fmt: skip
                if where in starts:  # a fitted field's start, not the base, is the bad value
                    j = list(starts).index(where)
                    raise _fail(f"fit[{j}].start", f"{where}: the start {starts[where]} is not a "
                                f"valid value (station {station.name!r}: {msg})",
                                starts[where]) from None  # fmt: skip
                if where in station.design:
                    loc = f"{station.locs[0]}, column {where}"
                else:
                    loc = f"base spec {where} (station {station.name!r})"
                raise _fail(loc, f"{where}: {msg}", first.get("input")) from None
    return out


class CalibrationPublic(BaseModel):
    """A calibration as GET /calibrations/{id} shows it."""

    id: str = Field(description="The calibration's id (its job's, 32 hex digits).")
    name: str | None = None
    status: str = Field(description="queued | running | succeeded | failed | cancelled.")
    phase: str | None = Field(
        None, description="fit | bootstrap | leave_one_design_out while running."
    )
    batches: int = Field(0, description="Model batches run so far [-].")
    elapsed_s: float | None = Field(None, description="Wall time so far [s].")
    error: str | None = Field(None, description="Why it failed.")
    created_at: float = Field(description="Submission time, seconds since the epoch (UTC).")
    finished_at: float | None = None
    cancel_requested: bool = False
    result: dict[str, Any] | None = Field(
        None, description="The calibration.json document (docs/calibration.md) once done."
    )
    links: dict[str, str] = Field(default_factory=dict)
