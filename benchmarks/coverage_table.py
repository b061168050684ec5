"""The modules under a coverage threshold, and where their missed statements are.

    python benchmarks/coverage_table.py coverage.json [--under 85]

``coverage.json`` is pytest-cov's JSON report of a whole-suite run (``.ci/run``'s
``PYTEST_ADDOPTS`` with ``--cov-report=json:coverage.json`` added). Prints a Markdown table for
docs/coverage.md: per module its statement coverage, the missed statements, how many of them lie
in the bodies of ``@ti.kernel`` / ``@ti.func`` functions (compiled by Taichi, so never traced by
coverage.py, though the kernel tests run them), and the five functions with most missed
statements. Paths are relative to the directory the report was made in.
"""

from __future__ import annotations

import argparse
import ast
import collections
import json
from pathlib import Path


def _functions(source: str) -> list[tuple[int, int, str, bool]]:
    """(first line, last line, name, is a Taichi kernel or func) of every function."""
    out = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            taichi = any(ast.unparse(d).startswith("ti.") for d in node.decorator_list)
            out.append((node.lineno, node.end_lineno or node.lineno, node.name, taichi))
    return out


def rows(report: dict, root: Path, under: float) -> list[tuple[float, str, int, int, int, str]]:
    out = []
    for path, entry in report["files"].items():
        summary = entry["summary"]
        if summary["percent_covered"] >= under:
            continue
        functions = _functions((root / path).read_text())
        missed: collections.Counter[str] = collections.Counter()
        taichi: dict[str, bool] = {}
        for line in entry["missing_lines"]:
            around = [f for f in functions if f[0] <= line <= f[1]]
            name, is_taichi = (max(around)[2], max(around)[3]) if around else ("(module)", False)
            missed[name] += 1
            taichi[name] = is_taichi
        in_kernels = sum(n for name, n in missed.items() if taichi[name])
        where = ", ".join(
            f"`{name}`{' (kernel body)' if taichi[name] else ''} {n}"
            for name, n in missed.most_common(5)
        )
        n_missed = len(entry["missing_lines"])
        out.append(
            (summary["percent_covered"], path, summary["num_statements"], n_missed, in_kernels,
             where)
        )  # fmt: skip
    return sorted(out)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("report", type=Path)
    parser.add_argument("--under", type=float, default=85.0)
    args = parser.parse_args()
    report = json.loads(args.report.read_text())
    totals = report["totals"]
    print(
        f"Overall: {totals['percent_covered']:.1f}% ({totals['covered_lines']} of "
        f"{totals['num_statements']} statements, {totals['covered_branches']} of "
        f"{totals['num_branches']} branches).\n"
    )
    print("| module | cover | missed statements | of them in kernel bodies | where (missed) |")
    print("|---|---|---|---|---|")
    for cover, path, n, n_missed, in_kernels, where in rows(
        report, args.report.resolve().parent, args.under
    ):
        print(f"| `{path}` | {cover:.0f}% | {n_missed} of {n} | {in_kernels} | {where} |")


if __name__ == "__main__":
    main()
