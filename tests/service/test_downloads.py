"""Large downloads are rendered once per job and streamed from that one copy (issue #23: API
memory grew 183 -> 405 MB under 20 slow readers of a 3.7 MB mesh and stayed at 305 MB).

Reference: the arrays the test stores itself (a hand-built mesh), read back through each
encoding, and the identity of the cached buffer that every reader is served from.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from hipwear.schemas import JobStatus


@pytest.fixture
def finished(sqlite_backend, make_client):
    """An API and a job whose result (a 3000-node hand-built mesh) was written by the test."""
    from hipwear.service.store import Mesh

    client = make_client(sqlite_backend.settings(), reaper=False)
    store = client.app.state.store
    job_id = client.post("/jobs", json={"mesh": {"bearing_nodes": 300}}).json()["id"]
    claim = store.claim(job_id, "test:1", 60.0, "cpu")
    rng = np.random.default_rng(7)
    points = rng.uniform(-14.0, 14.0, size=(3000, 3))
    triangles = rng.integers(0, 3000, size=(5800, 3))
    fields = {
        "wear_depth_mm": rng.uniform(0.0, 0.1, 3000),
        "creep_depth_mm": rng.uniform(0.0, 0.05, 3000),
    }
    fields["total_penetration_mm"] = fields["wear_depth_mm"] + fields["creep_depth_mm"]
    store.finish(
        claim,
        JobStatus.succeeded,
        summary={"wear_volume_mm3": 1.5},
        series={"cycles": [0, 1000], "wear_volume_mm3": [0.0, 1.5]},
        mesh=Mesh(points, triangles, fields),
        completed=True,
    )
    return client, job_id, points, triangles, fields


def test_every_encoding_carries_the_stored_arrays(finished, tmp_path):
    import meshio

    client, job_id, points, triangles, fields = finished
    doc = client.get(f"/jobs/{job_id}/mesh").json()
    np.testing.assert_array_equal(np.array(doc["vertices_mm"]), points)
    np.testing.assert_array_equal(np.array(doc["faces"]), triangles)
    assert doc["fields"]["wear_depth_mm"]["unit"] == "mm"
    np.testing.assert_array_equal(
        np.array(doc["fields"]["creep_depth_mm"]["values"]), fields["creep_depth_mm"]
    )
    obj = client.get(f"/jobs/{job_id}/mesh", params={"format": "obj"})
    assert obj.headers["content-length"] == str(len(obj.content))
    vertices = [line.split()[1:4] for line in obj.text.splitlines() if line.startswith("v ")]
    np.testing.assert_allclose(np.array(vertices, dtype=float), points, rtol=1e-6)
    vtu = client.get(f"/jobs/{job_id}/mesh", params={"format": "vtu"})
    (tmp_path / "cup.vtu").write_bytes(vtu.content)
    grid = meshio.read(tmp_path / "cup.vtu")
    np.testing.assert_allclose(grid.points, points)
    np.testing.assert_allclose(
        grid.point_data["total_penetration_mm"], fields["total_penetration_mm"]
    )
    result = client.get(f"/jobs/{job_id}/result").json()
    assert result["summary"] == {"wear_volume_mm3": 1.5} and result["completed"] is True
    np.testing.assert_array_equal(
        np.array(result["fields"]["wear_depth_mm"]), fields["wear_depth_mm"]
    )


def test_readers_share_one_rendered_copy_served_in_slices(finished):
    from hipwear.service.routes.jobs import BODY_CACHE, STREAM_CHUNK

    client, job_id, *_ = finished
    first = client.get(f"/jobs/{job_id}/mesh")
    cached = BODY_CACHE.get((job_id, "mesh", "json"))
    assert cached is not None and first.content == cached
    assert len(cached) > 4 * STREAM_CHUNK  # large enough to be sent in several slices
    with client.stream("GET", f"/jobs/{job_id}/mesh") as resp:
        sizes = [len(chunk) for chunk in resp.iter_raw()]
    assert sum(sizes) == len(cached) and max(sizes) <= STREAM_CHUNK and len(sizes) > 1
    assert BODY_CACHE.get((job_id, "mesh", "json")) is cached  # rendered once
    json.loads(first.content)
