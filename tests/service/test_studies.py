"""``/studies``: a study's samples run as the points of a sweep (claimed by the workers in
batches, as sweep points are: tests/service/test_sweep_batches.py kills a worker mid-batch);
cancel and resume; the result equals the same study run locally by ``hipwear.study`` (the
same seed draws the same samples), to 1e-9. A bad study is a 422 naming the field with
nothing stored. On SQLite + SqliteHuey and on Redis + PostgreSQL."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
from conftest import SMALL_JOB, wait_until

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def _study() -> dict:
    study = json.loads((EXAMPLES / "study.json").read_text())
    study["base"] = {**SMALL_JOB, "schedule": {**SMALL_JOB["schedule"], "creep": False}}
    study["samples"] = 4
    return study


def test_a_study_runs_as_sweep_points_cancels_resumes_and_matches_the_local_run(
    backend, procs, make_client
):
    client = make_client(backend.settings())
    study = _study()
    made = client.post("/studies", json=study)
    assert made.status_code == 202, made.text
    sid = made.json()["id"]
    assert made.headers["Location"] == f"/studies/{sid}"
    assert made.json()["status_counts"] == {"queued": 4}
    # no worker yet: cancel leaves every sample cancelled, and the result counts them failed
    assert client.post(f"/studies/{sid}/cancel").json()["status_counts"] == {"cancelled": 4}
    doc = client.get(f"/studies/{sid}/result").json()
    assert doc["n_failed"] == 4 and doc["outcomes"] == {}
    # resume queues them again as new points of the same sweep; a worker runs them batched
    assert client.post(f"/studies/{sid}/resume").json()["status_counts"] == {"queued": 4}
    procs.worker(backend, n=1, sweep_batch_size=4)

    def finished():
        s = client.get(f"/studies/{sid}").json()
        return s if s["finished"] else None

    final = wait_until(finished, 240, "the study's samples to finish")
    assert final["status_counts"] == {"succeeded": 4} and final["progress"] == 1.0, procs.logs()
    assert "more points of its sweep in one batch" in procs.logs()
    doc = client.get(f"/studies/{sid}/result").json()
    assert doc["n_failed"] == 0
    csv = client.get(f"/studies/{sid}/samples.csv")
    assert csv.status_code == 200 and len(csv.text.strip().splitlines()) == 5
    # its columns: the sample index, then the varied fields (no unnamed row-index column)
    head = csv.text.splitlines()[0].split(",")
    assert head[: 1 + len(study["vary"])] == ["sample", *study["vary"]]
    # the sweep of the study shows its points too
    assert client.get(f"/sweeps/{sid}").json()["n_points"] == 4

    import hipwear.study as hs

    local = hs.run_study(study)
    served = {int(r["sample"]): r for r in _rows(csv.text)}
    for j, path in enumerate(local.draw.paths):
        assert [served[i][path] for i in range(4)] == [float(v) for v in local.draw.values[:, j]]
    for name, values in local.table.items():
        got = np.array([served[i][name] for i in range(4)])
        np.testing.assert_allclose(got, values, rtol=1e-9, err_msg=name)
        assert np.isclose(
            doc["outcomes"][name]["mean"], local.stats["outcomes"][name]["mean"], rtol=1e-9
        )


def _rows(text: str) -> list[dict]:
    lines = text.strip().splitlines()
    head = lines[0].split(",")
    out = []
    for line in lines[1:]:
        cells = line.split(",")
        out.append(
            {h: (c if h == "status" else float(c)) for h, c in zip(head, cells, strict=True)}
        )
    return out


def test_bad_studies_are_refused_naming_the_field_before_anything_is_stored(
    sqlite_backend, make_client
):
    client = make_client(sqlite_backend.settings(max_study_runs=50))
    cases = [
        ({"vary": {"bearing.inclinaton_deg": "normal(45,5)"}}, "body.vary.bearing.inclinaton_deg",
         "did you mean bearing.inclination_deg"),
        ({"vary": {"bearing.inclination_deg": "normal(45,-5)"}},
         "body.vary.bearing.inclination_deg", "sd must be > 0"),
        ({"vary": {"bearing.inclination_deg": "uniform(80,90)"}},
         "body.vary.bearing.inclination_deg", "empty support"),
        ({"vary": {"bearing.inclination_deg": "normal(45,5)"}, "samples": 51}, "body.samples",
         "at most 50"),
        ({"vary": {"bearing.inclination_deg": "normal(45,5)"}, "samples": 2,
          "base": {"mesh": {"bearing_nodes": 10**5}}}, "body.base (sample 0).mesh.bearing_nodes",
         "at most"),
    ]  # fmt: skip
    for body, loc, words in cases:
        r = client.post("/studies", json=body)
        assert r.status_code == 422, (body, r.text)
        errors = r.json()["errors"]
        assert errors[0]["loc"] == loc and words in errors[0]["msg"], (body, errors)
    assert client.get("/jobs").json()["total"] == 0
    assert client.get("/studies/nosuch").status_code == 404


def test_the_python_client_submits_replays_cancels_and_reads_a_study(sqlite_backend, make_client):
    from hipwear.client import Client, ProblemError

    tc = make_client(sqlite_backend.settings())
    with Client("http://127.0.0.1", transport=tc._transport) as client:
        study = _study()
        made = client.submit_study(study, idempotency_key="k1")
        again = client.submit_study(study, idempotency_key="k1")
        assert again["id"] == made["id"]  # a retry with the same key is the same study
        assert client.study(made["id"])["status_counts"] == {"queued": 4}
        try:
            client.study_result(made["id"])
        except ProblemError as err:
            assert err.status == 409 and "still queued or running" in str(err.problem)
        else:
            raise AssertionError("a result while samples are queued")
        assert client.cancel_study(made["id"])["finished"]
        assert client.study_result(made["id"])["n_failed"] == 4
    assert tc.get("/jobs").json()["total"] == 4


def test_a_studys_designs_have_their_own_quota_beside_the_jobs_one(backend, make_client):
    """A study of more samples than the job quota is accepted (its designs count against
    max_active_study_runs_per_owner), a second one over that quota is 429 naming study
    designs, and neither quota blocks the other kind. Reference: the two settings and the
    sample counts of the requests, not the code under test."""
    client = make_client(
        backend.settings(max_active_jobs_per_owner=2, max_active_study_runs_per_owner=6)
    )
    study = _study()  # 4 samples: over the job quota of 2
    first = client.post("/studies", json=study)
    assert first.status_code == 202, first.text
    second = client.post("/studies", json={**study, "seed": 30})
    assert second.status_code == 429, second.text
    assert "4 queued or running study designs" in second.json()["detail"]
    assert int(second.headers["retry-after"]) >= 1
    # jobs are counted apart from the study's designs: two fit, the third does not
    assert [client.post("/jobs", json=SMALL_JOB).status_code for _ in range(3)] == [202, 202, 429]
    # a cancelled study frees its designs' places
    client.post(f"/studies/{first.json()['id']}/cancel")
    assert client.post("/studies", json={**study, "seed": 31}).status_code == 202


def test_a_sobol_study_resumes_nothing_while_queued_and_cancels_around_a_finished_sample(
    sqlite_backend, make_client
):
    """A Sobol study (indices) of 4 base samples and 4 factors is 4 x (4 + 2) = 24 designs
    (Saltelli's scheme); resuming it while every sample is still queued queues nothing; a
    sample that finishes between the cancel's listing and its own cancel (its request_cancel
    answers 409) is left as it is and the others are cancelled; the result of a study whose
    samples all failed has no outcomes and no indices. Reference: the counts worked out here."""
    from hipwear.service import studies
    from hipwear.service.errors import JobConflictError

    client = make_client(sqlite_backend.settings(max_active_study_runs_per_owner=100))
    study = {**_study(), "indices": True, "method": "sobol"}
    made = client.post("/studies", json=study)
    assert made.status_code == 202, made.text
    sid = made.json()["id"]
    assert made.json()["n_runs"] == 24 and made.json()["status_counts"] == {"queued": 24}
    resumed = client.post(f"/studies/{sid}/resume")
    assert resumed.status_code == 200 and resumed.json()["status_counts"] == {"queued": 24}
    assert client.get("/jobs").json()["total"] == 24  # no new job

    store = client.app.state.store
    jobs = client.get("/jobs", params={"limit": 100}).json()["items"]
    finished = jobs[0]["id"]

    class Racing:
        """The store, but one job finishes as its cancel arrives."""

        def __getattr__(self, name):
            return getattr(store, name)

        def request_cancel(self, job_id, owner=None):
            if job_id == finished:
                raise JobConflictError(job_id, f"Job {job_id} has finished.")
            return store.request_cancel(job_id, owner)

    studies.cancel(Racing(), sid, None)
    assert client.get(f"/jobs/{finished}").json()["status"] == "queued"
    counts = client.get(f"/studies/{sid}").json()["status_counts"]
    assert counts == {"queued": 1, "cancelled": 23}
    client.post(f"/studies/{sid}/cancel")
    doc = client.get(f"/studies/{sid}/result").json()
    assert doc["n_runs"] == 24 and doc["n_failed"] == 24
    assert doc["outcomes"] == {} and doc["sobol"] == {}
    assert doc["request"]["indices"] is True
