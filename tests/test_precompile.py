"""``hipwear.precompile``: the solver's kernels compiled into Taichi's offline cache once, so that
processes that never end cleanly (the service's workers) load them instead of compiling.

Checked on a cache folder of the test's own, in processes of their own (Taichi writes its cache
when its program ends): the run writes the cache and its marker; a later process running the
same solver path adds nothing to that cache, so it loaded every kernel from it; a second run
returns at once; any change to a kernel source is a new digest."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

from hipwear import precompile

ROOT = Path(__file__).resolve().parents[1]


def _python(code: str, cache: Path) -> subprocess.CompletedProcess:
    env = {**os.environ, "TI_OFFLINE_CACHE_FILE_PATH": str(cache)}
    return subprocess.run(
        [sys.executable, "-c", code], cwd=ROOT, env=env, capture_output=True, text=True,
        timeout=300, check=False,
    )  # fmt: skip


def test_precompile_fills_a_cold_cache_that_a_later_process_only_reads(tmp_path):
    cache = tmp_path / "ticache"
    one = "{'foundation, explicit creep': {}}"
    made = _python(f"import hipwear.precompile as p; p.PATHS = {one}; p.main([])", cache)
    assert made.returncode == 0, made.stderr
    assert "compiled 2 solver paths" in made.stdout  # the one path and a batch
    compiled = {p.name for p in cache.glob("*.tic")}
    assert len(compiled) >= 10  # the loop's kernels: sliding, contact, steps, measures, ...
    mark = [p for p in cache.glob("hipwear-*.compiled")]
    assert [p.name for p in mark] == [f"hipwear-{precompile.digest('cpu')}.compiled"]
    assert mark[0].read_text() == "foundation, explicit creep\na batch of two designs\n"

    # the same path in a new process that ends cleanly: every kernel came from the cache
    ran = _python(
        f"import hipwear; hipwear.run({precompile._TINY!r}, progress=False, limits=False)", cache
    )
    assert ran.returncode == 0, ran.stderr
    assert {p.name for p in cache.glob("*.tic")} == compiled

    # marked: nothing runs, Taichi is not even imported
    again = _python(
        "import sys, hipwear.precompile as p; p.main([]); print('taichi' in sys.modules)", cache
    )
    assert again.returncode == 0, again.stderr
    assert again.stdout.splitlines() == [f"hipwear.precompile: up to date ({mark[0]})", "False"]


def test_the_digest_follows_every_kernel_source_and_the_arch(tmp_path):
    copy = tmp_path / "kernels"
    shutil.copytree(precompile.KERNELS, copy, ignore=shutil.ignore_patterns("__pycache__"))
    assert precompile.digest("cpu", copy) == precompile.digest("cpu")
    assert precompile.digest("cuda", copy) != precompile.digest("cpu", copy)
    nested = copy / "fe" / "plasticity.py"
    nested.write_text(nested.read_text() + "\n# an edit\n")
    assert precompile.digest("cpu", copy) != precompile.digest("cpu")


def test_the_cache_folder_is_taichis(monkeypatch, tmp_path):
    monkeypatch.setenv("TI_OFFLINE_CACHE_FILE_PATH", str(tmp_path))
    assert precompile.cache_dir() == tmp_path
    assert precompile.marker("cpu").parent == tmp_path
    monkeypatch.delenv("TI_OFFLINE_CACHE_FILE_PATH")
    assert precompile.cache_dir() == Path.home() / ".cache" / "taichi" / "ticache"
