"""Material sets (schemas/material_sets.py, docs/model.md §4.9): the library is whole and
cited, the default set is the paper's material with unchanged numbers, a spec overrides single
constants, a user's file is read by path only where files are allowed."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

import hipwear
from hipwear.schemas import JobSpec
from hipwear.schemas.material import Material, WearLaw
from hipwear.schemas.material_sets import DEFAULT_SET, LIBRARY_DIR, MaterialSet, library
from hipwear.service.sweeps import expand_grid

MODEL_MD = (Path(__file__).parents[2] / "docs" / "model.md").read_text()


def test_the_library_ships_as_files_and_every_set_is_whole_cited_and_documented():
    sets = library()
    assert DEFAULT_SET in sets
    assert sorted(p.stem for p in LIBRARY_DIR.glob("*.json")) == sorted(sets)
    for name, item in sets.items():
        assert set(item.material) == set(Material.model_fields), name
        for section, values in (("material", item.material), ("wear_law", item.wear_law)):
            for field in values:
                assert item.sources[f"{section}.{field}"].strip(), (name, field)
        assert f"`{name}`" in MODEL_MD, f"docs/model.md §4.9 does not list {name}"


def test_the_default_set_holds_the_papers_numbers_unchanged():
    """The paper's case computes exactly as before: the default set's values are the spec's
    defaults (Liu, Fisher & Jin 2012: E 500 MPa, nu 0.4, yield 10.8 MPa, B 7.97e-4,
    C(CSR) = 1e-9 (8.5e-5 + 9.3 CSR)^0.15), and a spec naming it has the same kernel inputs."""
    item = library()[DEFAULT_SET]
    assert item.material == {
        "elastic_modulus_mpa": 500.0,
        "poisson_ratio": 0.4,
        "yield_stress_mpa": 10.8,
        "hardening_modulus_mpa": 0.0,
        "creep_coefficient_per_mpa": 7.97e-4,
        "density_g_per_cm3": 0.93,
    }
    assert Material.model_validate(item.material) == Material()
    assert WearLaw.model_validate(item.wear_law) == WearLaw()
    named = JobSpec.model_validate({"material_set": DEFAULT_SET})
    assert named.to_kernel_inputs() == JobSpec().to_kernel_inputs()


def test_a_spec_overrides_single_constants_of_its_set():
    spec = JobSpec.model_validate(
        {
            "material_set": "gur1050_conventional_archard_pod",
            "material": {"elastic_modulus_mpa": 650.0},
            "wear_law": {"archard_factor_mm3_per_nm": 2.0e-6},
        }
    )
    assert spec.material.elastic_modulus_mpa == 650.0  # the override
    assert spec.material.poisson_ratio == 0.4  # the set's
    assert spec.wear_law.kind == "archard"  # the set's law
    assert spec.wear_law.archard_factor_mm3_per_nm == 2.0e-6
    # a stored spec reads back as it was computed (its values are explicit now)
    again = JobSpec.from_stored_json(spec.model_dump_json())
    assert again == spec


def test_a_spec_that_chooses_another_law_keeps_only_its_own_wear_law():
    spec = JobSpec.model_validate(
        {"material_set": "gur1050_conventional_archard_pod", "wear_law": {"kind": "contact_area"}}
    )
    assert spec.wear_law == WearLaw()


def _write(tmp_path: Path, **changes) -> Path:
    data = library()[DEFAULT_SET].model_dump(mode="json")
    data.update(name="lab_batch_7", version="2", **changes)
    path = tmp_path / "lab.json"
    path.write_text(json.dumps(data))
    return path


def test_a_user_set_file_is_read_by_path_locally_and_refused_by_the_service(tmp_path):
    material = {**library()[DEFAULT_SET].material, "elastic_modulus_mpa": 720.0}
    path = _write(tmp_path, material=material)
    spec = hipwear.api.load_spec({"material_set": str(path)})
    assert spec.material.elastic_modulus_mpa == 720.0
    # the service validates without files: a path is a 422 naming the field
    with pytest.raises(ValueError, match="material_set .* names a file"):
        JobSpec.model_validate({"material_set": str(path)})


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"sources": {}}, "without a source"),
        ({"material": {"elastic_modulus_mpa": 500.0}}, "a set is a whole material"),
        ({"wear_law": {"kind": "archard_csr"}}, "k_csr_scale_mm3_per_nm"),
        ({"wear_law": {"kind": "linear"}}, "wear_law.kind 'linear'"),
    ],
)
def test_a_bad_set_file_is_refused_naming_what_is_wrong(tmp_path, change, message):
    path = _write(tmp_path, **change)
    with pytest.raises(hipwear.SpecError, match=message):
        hipwear.api.load_spec({"material_set": str(path)})


def test_an_unknown_set_or_an_unreadable_file_is_refused(tmp_path):
    with pytest.raises(ValueError, match="'nope' is not in the library"):
        JobSpec.model_validate({"material_set": "nope"})
    with pytest.raises(hipwear.SpecError, match="cannot be read"):
        hipwear.api.load_spec({"material_set": str(tmp_path / "missing.json")})
    (tmp_path / "bad.json").write_text("{not json")
    with pytest.raises(hipwear.SpecError, match="is not JSON"):
        hipwear.api.load_spec({"material_set": str(tmp_path / "bad.json")})


def test_a_set_file_written_by_a_calibration_reads_with_its_provenance(tmp_path):
    path = _write(tmp_path, provenance={"calibration": "calibration.json", "points": 12})
    item = MaterialSet.model_validate_json(path.read_text())
    assert item.provenance == {"calibration": "calibration.json", "points": 12}


def test_a_sweep_over_material_set_takes_each_set_whole():
    """The base's material (the defaults, explicit after validation) must not override the
    swept set's values: each point is its set, with the grid's own material fields on top."""
    from hipwear.schemas.api import SweepCreate

    body = SweepCreate.model_validate(
        {"grid": {"material_set": list(library()), "material.poisson_ratio": [0.45]}}
    )
    points = dict((p["material_set"], spec) for p, spec in expand_grid(body, 10))
    pod = points["gur1050_conventional_archard_pod"]
    assert pod.wear_law.kind == "archard" and pod.wear_law.archard_factor_mm3_per_nm == 3.64e-6
    assert pod.material.poisson_ratio == 0.45
    assert points[DEFAULT_SET].wear_law.kind == "contact_area"


def test_a_local_sweep_over_a_set_file_takes_the_files_material(tmp_path):
    """The library's sets share the default material, so only a set of its own shows whether
    the base's material overrides the set's: a file with E = 720 MPa (written here) swept
    locally gives 720, with the grid's own poisson ratio on top."""
    from hipwear.schemas.api import SweepCreate

    material = {**library()[DEFAULT_SET].material, "elastic_modulus_mpa": 720.0}
    path = str(_write(tmp_path, material=material))
    body = SweepCreate.model_validate(
        {"grid": {"material_set": [path], "material.poisson_ratio": [0.45]}}
    )
    ((_, spec),) = expand_grid(body, 10, allow_files=True)
    assert spec.material.elastic_modulus_mpa == 720.0 and spec.material.poisson_ratio == 0.45


def test_a_set_with_a_whole_wear_law_dump_needs_sources_only_for_what_its_law_reads(tmp_path):
    """A calibration writes spec.wear_law whole (every law's fields): only the chosen law's
    constants need a source; the others are not read."""
    data = library()[DEFAULT_SET].model_dump(mode="json")
    data["wear_law"] = JobSpec().wear_law.model_dump(mode="json")  # archard's k, k_csr_*: None
    item = MaterialSet.model_validate(data)
    spec = JobSpec.model_validate({"material": item.material, "wear_law": item.wear_law})
    assert spec.to_kernel_inputs() == JobSpec().to_kernel_inputs()
