"""The Docker image builds (podman, via ../shared/tools/build-image) and, run, serves /health with
a worker and completes a short job. Skipped, with the reason, where podman cannot run.

Selected with ``--image`` (``pytest --image tests/service/test_image.py``; CI runs it so, in a
step of its own after the README's test command, .ci/run): a build installs podman and
debootstrap where they are missing, bootstraps a Debian base and pip-installs the project into
it, minutes on two cores that the README's command, which a user runs after every change,
should not spend on a packaging check. Without ``--image`` it is skipped with that reason."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
from pathlib import Path

import pytest
from conftest import ROOT, SMALL_JOB

BUILD_IMAGE = Path(os.environ.get("HIPWEAR_BUILD_IMAGE", ROOT.parent / "shared/tools/build-image"))

SMOKE = """python3 -m hipwear.precompile
HIPWEAR_AUTH_TOKENS=ci-token hipwear serve >/tmp/serve.log 2>&1 &
python3 - <<'PY'
import json, time, urllib.request as u
B = "http://127.0.0.1:8000"
h = {}
for _ in range(1500):  # up to ~5 min: Taichi's first start in a fresh container is slow
    try:
        h = json.load(u.urlopen(B + "/health", timeout=2))
        if h["workers"]:
            break
    except OSError:
        pass
    time.sleep(0.2)
print("HEALTH", json.dumps(h))
T = {"Authorization": "Bearer ci-token"}
req = u.Request(B + "/jobs", data=json.dumps(SPEC).encode(),
                headers={"content-type": "application/json", **T})
job = json.load(u.urlopen(req))
for _ in range(1500):
    job = json.load(u.urlopen(u.Request(B + "/jobs/" + job["id"], headers=T)))
    if job["status"] not in ("queued", "running"):
        break
    time.sleep(0.2)
print("JOB", json.dumps({"status": job["status"], "cycles": job["progress"]["cycles_done"]}))
PY
"""


def _skip_reason(config) -> str | None:
    if not config.getoption("--image"):
        return "the image build runs with --image (CI: .ci/run runs it in a step of its own)"
    if not BUILD_IMAGE.exists():
        return f"{BUILD_IMAGE} is not here"
    if os.geteuid() != 0 and not shutil.which("podman"):
        return "podman is missing and installing it needs root"
    return None


@pytest.mark.slow
def test_image_builds_serves_health_and_completes_a_short_job(pytestconfig):
    reason = _skip_reason(pytestconfig)
    if reason:
        pytest.skip(reason)
    smoke = SMOKE.replace("SPEC", json.dumps(SMALL_JOB))
    proc = subprocess.run(
        [str(BUILD_IMAGE), "localhost/hipwear:test", "--", "sh", "-c", smoke],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=1800,
    )
    out = proc.stdout + proc.stderr
    if proc.returncode != 0 and ("debootstrap" in out or "apt-get" in out) and "STEP" not in out:
        pytest.skip(f"podman/debootstrap cannot run here: {out[-500:]}")
    assert proc.returncode == 0, out[-3000:]
    health = json.loads(out.split("HEALTH ", 1)[1].splitlines()[0])
    assert health["status"] == "ok" and health["workers"][0]["arch"] == "cpu"
    assert health["workers"][0]["name"] is None  # auth on: /health names no host
    job = json.loads(out.split("JOB ", 1)[1].splitlines()[0])
    assert job == {"status": "succeeded", "cycles": SMALL_JOB["schedule"]["cycles"]}
    # the build compiled the kernels into the image's cache (the Dockerfile's precompile step)
    assert "hipwear.precompile: up to date" in out, out[-3000:]
