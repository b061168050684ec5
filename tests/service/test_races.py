"""Races the adversarial pass found (issue #23): one ``Idempotency-Key`` shared by concurrent
requests with different bodies, and a job that finishes right after its cancel was accepted.

References: the contract in docs/service.md (a key names one request: a different body is 422
however the requests interleave; a cancel answered ``cancel_requested: true`` is what the job
ends as).
"""

from __future__ import annotations

import json
from concurrent.futures import ThreadPoolExecutor

import httpx
import numpy as np
import pytest
from conftest import SMALL_JOB

from hipwear.schemas import JobStatus


def _store(backend):
    from hipwear.service.store import get_store

    settings = backend.settings()
    settings.data_dir.mkdir(parents=True, exist_ok=True)
    store = get_store(settings.store_url)
    store.create_schema()
    return store


def test_a_key_that_lost_the_insert_race_to_another_body_is_refused(backend):
    """The insert-conflict path: the key is already recorded (a concurrent twin won the insert)
    when this request's insert runs. It replayed the twin's job whatever its body was."""
    from hipwear.service.errors import IdempotencyKeyError

    store = _store(backend)
    job_a, replayed = store.create_job("{}", cycles_total=1, idempotency=("k1", "hash-a"))
    assert not replayed
    assert store.create_job("{}", cycles_total=1, idempotency=("k1", "hash-a")) == (job_a, True)
    with pytest.raises(IdempotencyKeyError, match="different job request"):
        store.create_job("{}", cycles_total=1, idempotency=("k1", "hash-b"))
    sweep = dict(owner=None, name=None, base_json="{}", grid={}, points=[({"a": 1}, "{}", 1)])
    sweep_a, _, replayed = store.create_sweep(**sweep, idempotency=("k2", "hash-a"))
    assert not replayed
    assert store.create_sweep(**sweep, idempotency=("k2", "hash-a"))[0] == sweep_a
    with pytest.raises(IdempotencyKeyError, match="different sweep request"):
        store.create_sweep(**sweep, idempotency=("k2", "hash-b"))
    with pytest.raises(IdempotencyKeyError, match="different job request"):
        store.create_sweep(**sweep, idempotency=("k1", "hash-a"))  # a job's key, for a sweep
    assert store.list_jobs(limit=100)[1] == 2  # a job and a sweep point: nothing refused stayed


def test_concurrent_requests_sharing_a_key_get_one_job_or_422(backend, procs):
    """Against a real API: 8 keys, each sent by 12 concurrent requests with different bodies
    (their names differ). Every 202 of one key must carry the one job that key made, and that
    job's spec must be the body of every request answered with it."""
    url = procs.api(backend)
    requests = [
        (f"key-{k}", {**SMALL_JOB, "name": f"body-{k}-{j % 3}"})
        for k in range(8)
        for j in range(12)
    ]

    def post(item):
        key, body = item
        with httpx.Client(base_url=url, timeout=60) as http:
            resp = http.post("/jobs", json=body, headers={"Idempotency-Key": key})
            return key, body["name"], resp.status_code, resp.json()

    with ThreadPoolExecutor(max_workers=16) as pool:
        answers = list(pool.map(post, requests))
    jobs: dict[str, set[str]] = {}
    with httpx.Client(base_url=url, timeout=30) as http:
        for key, name, status, doc in answers:
            assert status in (202, 422), doc
            if status == 422:
                assert "different job request" in doc["detail"]
                continue
            jobs.setdefault(key, set()).add(doc["id"])
            spec = http.get(f"/jobs/{doc['id']}/spec").json()
            assert spec["name"] == name  # never another body's job
        assert all(len(ids) == 1 for ids in jobs.values()), jobs
        assert http.get("/jobs").json()["total"] == len(jobs) == 8


def test_a_cancel_accepted_before_the_final_write_wins(backend):
    """A job finishing within the cancel poll after DELETE answered ``cancel_requested: true``
    ended ``succeeded``; the client's cancel now wins, and the whole result is kept."""
    from hipwear.service.store import Mesh

    store = _store(backend)
    mesh = Mesh(np.zeros((3, 3)), np.array([[0, 1, 2]]), {"wear_depth_mm": np.zeros(3)})
    ended = {}
    for cancel in (False, True):
        job_id, _ = store.create_job(json.dumps(SMALL_JOB), cycles_total=300000)
        claim = store.claim(job_id, "test:1", 60.0, "cpu")
        assert claim is not None
        if cancel:
            assert store.request_cancel(job_id).cancel_requested
        store.finish(claim, JobStatus.succeeded, summary={}, series={}, mesh=mesh, completed=True)
        ended[cancel] = store.get_job(job_id)
    assert ended[False].status is JobStatus.succeeded
    assert ended[True].status is JobStatus.cancelled
    assert ended[True].has_result and store.get_result(ended[True].id).completed
    # a repeated DELETE of the cancelled job answers as the cancel did; a succeeded one is 409
    assert store.request_cancel(ended[True].id).status is JobStatus.cancelled
    from hipwear.service.errors import JobConflictError

    with pytest.raises(JobConflictError, match="succeeded"):
        store.request_cancel(ended[False].id)
