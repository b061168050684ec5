"""benchmarks/coverage_table.py: a hand-made report of a hand-made module gives the rows a
reader can count by eye (which module is under the threshold, how many of its missed
statements lie in a Taichi kernel's body, which function holds them)."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
_spec = importlib.util.spec_from_file_location(
    "_hipwear_coverage_table", ROOT / "benchmarks" / "coverage_table.py"
)
assert _spec is not None and _spec.loader is not None
TABLE = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(TABLE)

SOURCE = """import taichi as ti


@ti.kernel
def k(x: ti.i32) -> ti.i32:
    y = x + 1
    return y


def plain(a):
    if a:
        return 1
    return 2
"""


def test_rows_count_missed_statements_by_function_and_kernel_bodies(tmp_path):
    (tmp_path / "m.py").write_text(SOURCE)
    (tmp_path / "full.py").write_text("x = 1\n")
    report = {
        "files": {
            # lines 6, 7: the kernel's body; 12: plain's first return
            "m.py": {"summary": {"percent_covered": 40.0, "num_statements": 8},
                     "missing_lines": [6, 7, 12]},
            "full.py": {"summary": {"percent_covered": 100.0, "num_statements": 1},
                        "missing_lines": []},
        }
    }  # fmt: skip
    (tmp_path / "coverage.json").write_text(json.dumps(report))
    rows = TABLE.rows(report, tmp_path, 85.0)
    assert rows == [(40.0, "m.py", 8, 3, 2, "`k` (kernel body) 2, `plain` 1")]
    assert TABLE.rows(report, tmp_path, 40.0) == []  # at the threshold is not under it
