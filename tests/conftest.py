"""Session set-up: ``--arch`` picks the Taichi backend (cpu by default) for every kernel test.

``pytest --arch=cuda tests/kernels`` reruns the same tests on a GPU and skips them, never falls
back to the CPU, where CUDA is missing. Tests that need no kernels never start Taichi.
"""

from __future__ import annotations

import importlib.util
import json
import os
import py_compile
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

#: One BLAS thread per process (docs/tests.md, fifth round). The suite runs two processes on two
#: cores, each with the solver's Taichi threads and often a service process beside it; OpenBLAS's
#: own threads (NumPy's and SciPy's: two each on this machine) spin while they wait for work, so
#: the FE tests' many small dense products cost about three times their single-thread CPU
#: (the plastic sphere at 0.98 of its limit load: 10.3 CPU-s against 3.2). Set here, before
#: anything of the tests imports NumPy (the plugins pytest loads first do not), and inherited by
#: every process a test starts; a value the environment already sets is kept.
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")


def pytest_addoption(parser):
    parser.addoption("--arch", default="cpu", choices=["cpu", "cuda"], help="Taichi arch")
    parser.addoption(
        "--taichi-debug",
        action="store_true",
        default=False,
        help="run kernels in Taichi debug mode (bounds checks; much slower)",
    )
    parser.addoption(
        "--image",
        action="store_true",
        default=False,
        help="also build the Docker image and smoke-run it (tests/service/test_image.py; "
        "podman, minutes; CI runs it in a step of its own, .ci/run)",
    )


#: The files that take longest (docs/tests.md: seconds of one serial run each, measured in
#: issue 31), heaviest first. On two processes (``--dist loadfile``) a file is one unit of work
#: and the units go out in collection order; left to xdist's default order (most tests first)
#: these files, which have few tests, came last, and one of them could keep one process busy
#: for minutes after the other had run out of work. Sent first, they overlap each other and the
#: many short files fill the gaps at the end. A file missing here only runs later; serial runs
#: (``-n 0``) keep the plain file order.
HEAVY_FIRST = (
    # by the sums of their tests' times in the fresh-clone run of 2026-12-18 15:40 (lead, quiet
    # machine, two processes: docs/tests.md), less what the fifth round took off each, heaviest
    # first
    "tests/api/test_calibration.py",
    "tests/service/test_lifecycle.py",
    "tests/kernels/fe/test_fe_cup.py",
    "tests/browser/test_dashboard.py",
    "tests/kernels/fe/test_plasticity.py",
    "tests/service/test_many_jobs.py",
    "tests/service/test_faults.py",
    "tests/service/test_sweep_batches.py",
    "tests/service/test_queue_file.py",
    "tests/kernels/fe/test_fe_convergence.py",
    "tests/service/test_served_results.py",
    "tests/service/test_crash_resume.py",
    "tests/service/test_end_to_end.py",
    "tests/browser/test_issue_30_cup.py",
    "tests/service/test_calibrations.py",
    "tests/service/test_fatal_signals.py",
    "tests/service/test_progress.py",
    "tests/service/test_store_migrations.py",
    "tests/kernels/fe/test_lame.py",
    "tests/service/test_edge_guard.py",
)


#: The project's own modules: hipwear/ and the folders its links point to (pyproject.toml).
PROJECT_PACKAGES = ("hipwear", "kernels", "schemas", "reports", "service")


def compile_project(root: Path = ROOT) -> int:
    """Write a hash-checked ``.pyc`` for each of the project's modules whose ``.pyc`` is missing
    or does not match its source; return how many were written.

    An editable install is never byte-compiled by pip, and where ``PYTHONDONTWRITEBYTECODE`` is
    set (this machine's environment) no process writes a ``.pyc`` either, so every process a
    test starts (``serve``, ``api``, ``worker``, the CLI: hundreds in the suite) compiled the
    project's modules from source, ~0.7 CPU-s each (docs/tests.md). Python still reads a
    ``.pyc`` under that setting. Hash-checked (PEP 552): at every import Python compares the
    source's hash with the one in the ``.pyc`` and compiles from source where they differ, so an
    edited module (a mutation, an edit in the same second) is never run from a stale ``.pyc``,
    which a timestamp ``.pyc`` could not promise. The tests' environment is left as it is."""
    written = 0
    for package in PROJECT_PACKAGES:
        for folder, _dirs, files in os.walk(root / package):  # the links are not followed
            for name in files:
                if not name.endswith(".py"):
                    continue
                source = Path(folder) / name
                cfile = Path(importlib.util.cache_from_source(str(source)))
                want = importlib.util.MAGIC_NUMBER + b"\x03\x00\x00\x00"
                want += importlib.util.source_hash(source.read_bytes())
                try:
                    with open(cfile, "rb") as f:
                        if f.read(16) == want:
                            continue
                except OSError:
                    pass
                try:
                    py_compile.compile(
                        str(source),
                        cfile=str(cfile),
                        doraise=True,
                        invalidation_mode=py_compile.PycInvalidationMode.CHECKED_HASH,
                    )
                except (OSError, py_compile.PyCompileError):
                    continue  # a read-only tree, or a module that does not compile: from source
                written += 1
    return written


def warm_kernel_cache(config) -> None:
    """Compile the solver's kernels into Taichi's offline cache where it lacks this code's
    (``hipwear.precompile``, its own process, which ends cleanly so Taichi writes the cache).
    The service's workers never end cleanly, so on a cold cache each worker, ``serve`` and CLI
    process a test starts compiled every kernel again: 1,484 CPU-s for the suite against 1,225
    on a warm cache (docs/tests.md). Once here, ~11 CPU-s; a no-op where the marker exists."""
    if config.getoption("--arch") != "cpu":
        return  # the CUDA runs compile their own
    from hipwear.precompile import marker

    if marker("cpu").exists():
        return
    subprocess.run(
        [sys.executable, "-m", "hipwear.precompile"],
        cwd=ROOT,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        check=False,  # a failure here only costs time; the tests that run the solver report it
    )


def pytest_configure(config):
    if not hasattr(config, "workerinput"):  # once per run, before any test process starts
        compile_project()
        warm_kernel_cache(config)


def pytest_collection_modifyitems(config, items):
    if not hasattr(config, "workerinput"):
        return  # not an xdist worker: the file order stays
    rank = {path: i for i, path in enumerate(HEAVY_FIRST)}
    # stable: the files not listed, and every file's own tests, keep their order
    items.sort(key=lambda item: rank.get(item.nodeid.split("::", 1)[0], len(rank)))


@pytest.fixture(scope="session")
def taichi_arch(request) -> str:
    """Initialise the Taichi runtime once for the session and return its arch."""
    from hipwear.kernels.runtime import RuntimeConfigError, init_runtime

    arch = request.config.getoption("--arch")
    try:
        return init_runtime(arch, "f64", debug=request.config.getoption("--taichi-debug"))
    except RuntimeConfigError as err:
        if arch == "cuda":
            pytest.skip(f"CUDA requested but not available: {err}")
        raise


#: The spec file of the shared ``hipwear run`` (``cli_run``); its flags override the file's
#: clearance, node count and cycles, so the run checks the flags as well as the file.
CLI_RUN_FILE = {
    "bearing": {"radial_clearance_mm": 0.05},
    "mesh": {"bearing_nodes": 600},
    "schedule": {
        "cycles": 1_000_000,
        "update_interval_cycles": 100_000,
        "time_points_per_cycle": 8,
    },
}
CLI_RUN_FLAGS = ("--radial-clearance", "0.08", "--nodes", "300", "--cycles", "300000")
#: The spec that file and flags make together (what the Python API is given to compare).
CLI_RUN_SPEC = {
    "bearing": {"radial_clearance_mm": 0.08},
    "mesh": {"bearing_nodes": 300},
    "schedule": {"cycles": 300_000, "update_interval_cycles": 100_000, "time_points_per_cycle": 8},
}


@dataclass(frozen=True)
class CliRun:
    out: Path
    proc: subprocess.CompletedProcess


@pytest.fixture(scope="session")
def cli_run(tmp_path_factory) -> CliRun:
    """One ``hipwear run CLI_RUN_FILE CLI_RUN_FLAGS --quiet --out DIR`` (a fresh process: its own
    Taichi start and kernel compile) whose files several test files read (the result files,
    tests/service/test_cli_run.py; the plots, tests/service/test_plots.py; the numbers against
    the Python API, tests/api/test_run.py). Read it, never write into ``out``."""
    tmp = tmp_path_factory.mktemp("cli_run")
    spec = tmp / "spec.json"
    spec.write_text(json.dumps(CLI_RUN_FILE))
    out = tmp / "out"
    proc = subprocess.run(
        [sys.executable, "-m", "hipwear.service.cli", "run", str(spec), *CLI_RUN_FLAGS]
        + ["--quiet", "--out", str(out)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=300,
    )
    return CliRun(out, proc)
