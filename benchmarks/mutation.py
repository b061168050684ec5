"""Mutation testing: does the fast test selection catch a small slip in a physics line?

Applies the mutations of ``benchmarks/mutations.py`` one at a time to a copy of the tree and
runs the fast kernel and schema tests there,

    python -m pytest -m "not slow" -x -q -p no:cacheprovider tests/kernels tests/schemas

with PYTHONPATH on the copy, leaving out tests/kernels/test_golden.py (a file the code made
cannot be what catches a slip; ``--with-golden`` keeps it). A mutant is *killed* when that run
fails, and *survives* when it passes. Each mutation's snippet must occur exactly once in its
file: one that does not (the code moved on) is reported as *stale*, in the output and in the
report, and the run goes on with the others; tests/benchmarks/test_mutations.py fails while any
snippet is stale, so the list cannot rot silently. Writes the report to
docs/mutation.md and into the "Mutation testing" section of docs/validation.md
(``docs/make_validation.py`` keeps it).

    python benchmarks/mutation.py [--only ID ...] [--tests TEST ...] [--no-write]

``--only ID --tests tests/kernels/test_x.py::test_y`` shows that one test fails against one slip.
A mutation with its own ``tests`` (a service module's, whose tests are outside the fast
selection) runs those instead of the fast selection.

About 20-30 s per mutant on 2 cores (Taichi recompiles the mutated kernels).
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))
from mutations import MUTATIONS, Mutation  # noqa: E402

#: serial (-n 0 over pyproject's -n 2): the first failing test is then the first in file order
PYTEST = [sys.executable, "-m", "pytest", "-x", "-q", "-n", "0", "-p", "no:cacheprovider"]
TESTS = ["-m", "not slow", "tests/kernels", "tests/schemas"]
#: The golden file is made by the code: the score must not rest on it (issue 14).
DESELECT = ["--deselect", "tests/kernels/test_golden.py"]
#: hipwear/ holds links to kernels/, schemas/, reports/ and service/: copied as links, they point
#: into the copy, so the mutated file is the one the tests import.
COPIED = [
    "hipwear",
    "kernels",
    "schemas",
    "reports",
    "service",
    "tests",
    "benchmarks",
    "docs",
    "pyproject.toml",
]
REPORT = ROOT / "docs" / "mutation.md"
VALIDATION = ROOT / "docs" / "validation.md"
SECTION = "## Mutation testing"
#: The score of the suite before issue 14 (commit 4b48432, golden test included), for the record.
HISTORY = (
    "Before issue 14 the same selection, golden-file test included, killed 52 of the first 66 "
    "number-changing mutants; the 14 survivors were the reporting lines (series wear rate: "
    "cumulative, wrong denominator, wrong previous row; per-million rates: cumulative, first "
    "million dropped; mean rate; creep share at the end instead of at 1 Mc; pressure at peak "
    "load from the wrong time point, twice; cycle-mean pressure holding the history mean), the "
    "worn points, the steady schedule off its multiples, and a 5% shear modulus and Gauss "
    "points off 1/sqrt(3) in the FE element; 20 of the 52 kills came first from the golden file."
)


def duplicate_ids(mutations: list[Mutation]) -> list[str]:
    """Ids used by more than one mutation (each must be unique: the report is keyed by them)."""
    ids = [m.id for m in mutations]
    return sorted({i for i in ids if ids.count(i) > 1})


def stale_snippets(mutations: list[Mutation], root: Path = ROOT) -> list[tuple[Mutation, int]]:
    """(mutation, count) of every mutation whose snippet does not occur exactly once in its
    file under root (count 0: the code moved on; count > 1: the snippet is ambiguous)."""
    out = []
    for m in mutations:
        path = root / m.path
        count = path.read_text().count(m.original) if path.is_file() else 0
        if count != 1:
            out.append((m, count))
    return out


def copy_tree(dest: Path) -> None:
    ignore = shutil.ignore_patterns("__pycache__", "*.pyc", ".pytest_cache")
    for name in COPIED:
        src = ROOT / name
        if src.is_dir():
            shutil.copytree(src, dest / name, ignore=ignore, symlinks=True)
        else:
            shutil.copy2(src, dest / name)


def run_tests(tree: Path, timeout_s: float, command: list[str]) -> tuple[str, str, float]:
    """(outcome, first failing test or reason, wall time [s]) of the fast selection in tree."""
    env = dict(os.environ, PYTHONPATH=str(tree), PYTHONDONTWRITEBYTECODE="1")
    t0 = time.perf_counter()
    try:
        proc = subprocess.run(
            command, cwd=tree, env=env, capture_output=True, text=True, timeout=timeout_s
        )
    except subprocess.TimeoutExpired:
        return "killed", f"timeout after {timeout_s:.0f} s", time.perf_counter() - t0
    wall = time.perf_counter() - t0
    if proc.returncode == 0:
        return "survived", "", wall
    out = proc.stdout + proc.stderr
    failed = re.findall(r"^(?:FAILED|ERROR) (\S+)", out, re.M)
    return "killed", failed[0] if failed else f"exit status {proc.returncode}", wall


def markdown(
    results: list[dict], baseline_s: float, total_s: float, stale: list[tuple[Mutation, int]]
) -> str:
    real = [r for r in results if not r["m"].equivalent]
    equiv = [r for r in results if r["m"].equivalent]
    killed = sum(r["outcome"] == "killed" for r in real)
    survivors = [r for r in real if r["outcome"] == "survived"]
    lines = [
        SECTION,
        "",
        "`python benchmarks/mutation.py` applies each mutation of `benchmarks/mutations.py` (a "
        "small slip in a physics or reporting line: a constant off by 5%, a denominator, a "
        "cumulative for a per-interval value, an index, a sign) to a copy of the tree and runs "
        '`pytest -m "not slow" -x tests/kernels tests/schemas` on it, without the golden-file '
        "test (the code made that file, so the score must not rest on it); a mutant of a "
        "service, API or report module runs the tests its entry names (they lie outside that "
        "selection; the table's first failing test says which). "
        f"The unmutated selection takes {baseline_s:.0f} s; this run took {total_s / 60:.0f} min "
        "on 2 cores.",
        "",
        f"**Score: {killed} / {len(real)} number-changing mutants killed; "
        f"{len(survivors)} survived.** {len(equiv)} further mutants are equivalent: "
        "they cannot change a reported number (reasons below), so surviving is no fault, though "
        "a test that pins an intermediate quantity may still kill one.",
        "",
        HISTORY,
        "",
    ]
    if stale:
        lines += [
            f"**{len(stale)} stale mutations were not run** (their snippet does not occur "
            "exactly once in the file any more; re-aim them at the current code): "
            + ", ".join(f"`{m.id}` ({count} times in `{m.path}`)" for m, count in stale),
            "",
        ]
    lines += [
        "| mutant | file | slip | result | first failing test | s |",
        "|---|---|---|---|---|---|",
    ]
    for r in results:
        m = r["m"]
        outcome = r["outcome"] + (" (equivalent)" if m.equivalent else "")
        where = r["where"].replace("tests/", "").replace("|", "\\|")
        lines.append(
            f"| `{m.id}` | `{m.path}` | {m.description} | {outcome} | {where} | {r['wall']:.0f} |"
        )
    lines += [
        "",
        "Surviving number-changing mutants: "
        + (", ".join(f"`{r['m'].id}`" for r in survivors) if survivors else "none."),
        "",
    ]
    if equiv:
        lines += ["Equivalent mutants (why they cannot change a reported number):", ""]
        lines += [f"- `{r['m'].id}`: {r['m'].equivalent}." for r in equiv]
        lines.append("")
    return "\n".join(lines)


def write_docs(text: str) -> None:
    REPORT.write_text(text)
    doc = VALIDATION.read_text()
    pattern = re.compile(rf"^{re.escape(SECTION)}\n.*?(?=^## |\Z)", re.S | re.M)
    if pattern.search(doc):
        doc = pattern.sub(lambda _: text.rstrip() + "\n\n", doc, count=1)
    else:
        doc = doc.rstrip() + "\n\n" + text
    VALIDATION.write_text(doc.rstrip() + "\n")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", nargs="+", help="run only these mutation ids")
    parser.add_argument("--no-write", action="store_true", help="print, do not update docs")
    parser.add_argument("--timeout", type=float, default=600.0, help="per mutant [s]")
    parser.add_argument(
        "--tests",
        nargs="+",
        help="run these test ids (slow ones too) instead of the fast selection, to show "
        "that one test fails against one slip; implies --no-write",
    )
    parser.add_argument(
        "--with-golden", action="store_true", help="keep tests/kernels/test_golden.py in"
    )
    args = parser.parse_args()
    command = PYTEST + (args.tests or TESTS) + ([] if args.with_golden or args.tests else DESELECT)
    dup = duplicate_ids(MUTATIONS)
    if dup:
        raise SystemExit(f"duplicate mutation ids: {dup}")
    chosen = [m for m in MUTATIONS if not args.only or m.id in args.only]
    if args.only and len(chosen) != len(args.only):
        raise SystemExit(f"unknown ids: {sorted(set(args.only) - {m.id for m in chosen})}")
    stale = stale_snippets(chosen)
    for m, count in stale:
        print(
            f"{m.id:40s} stale: its snippet occurs {count} times in {m.path} (expected once), "
            f"not run: {m.original!r}",
            flush=True,
        )
    stale_ids = {m.id for m, _ in stale}
    chosen = [m for m in chosen if m.id not in stale_ids]
    t_start = time.perf_counter()
    results = []
    with tempfile.TemporaryDirectory(prefix="hipwear-mutation-") as tmp:
        tree = Path(tmp)
        copy_tree(tree)
        outcome, where, baseline_s = run_tests(tree, args.timeout, command)
        if outcome != "survived":
            raise SystemExit(f"the unmutated tests fail in the copy ({where}); fix that first")
        print(f"unmutated: passed in {baseline_s:.0f} s", flush=True)
        for m in chosen:
            target = tree / m.path
            original = target.read_text()
            target.write_text(original.replace(m.original, m.mutated, 1))
            own = PYTEST + list(m.tests) if m.tests and not args.tests else command
            try:
                outcome, where, wall = run_tests(tree, args.timeout, own)
            finally:
                target.write_text(original)
            results.append({"m": m, "outcome": outcome, "where": where, "wall": wall})
            print(f"{m.id:40s} {outcome:9s} {wall:5.0f} s  {where}", flush=True)
    text = markdown(results, baseline_s, time.perf_counter() - t_start, stale)
    if args.no_write or args.only or args.tests:
        print(text)
    else:
        write_docs(text)
        print(f"wrote {REPORT.relative_to(ROOT)} and the section of docs/validation.md")


if __name__ == "__main__":
    main()
