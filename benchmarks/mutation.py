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

    python benchmarks/mutation.py [--only ID ...] [--tests TEST ...] [--jobs N] [--no-write]

Each mutant runs first the tests that killed it in an earlier run
(``benchmarks/mutation_first.json``, id -> test ids, which a full run rewrites with the test
that killed each mutant): a kill there is a kill, in a few seconds instead of the whole
selection's minutes. A mutant that survives those (or has none recorded) then runs the whole
selection (or its entry's own ``tests``), so a survivor is only ever reported after the whole
selection passed against it. Before any mutant, the union of those first tests must pass
unmutated in the copy, and the whole selection (or an entry's own tests) too before the first
mutant that runs it.
``--jobs N`` runs N mutants at a time, each in its own copy of the tree; ``--log FILE`` appends
one JSON line per mutant as it finishes (a run stopped half-way keeps what it measured).

``--only ID --tests tests/kernels/test_x.py::test_y`` shows that one test fails against one slip.
A mutation with its own ``tests`` (a service module's, whose tests are outside the fast
selection) runs those instead of the fast selection.

About 20-30 s per mutant on 2 cores for the whole selection of old (Taichi recompiles the
mutated kernels); about 10-20 s for a mutant killed by its first tests.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import threading
import time
from concurrent.futures import ThreadPoolExecutor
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
    # the example inputs some service and API tests read (the calibration data, the study
    # file): without them those tests fail in the copy, which would count as a kill
    "examples",
    "pyproject.toml",
]
REPORT = ROOT / "docs" / "mutation.md"
#: id -> the tests that killed the mutant last time: each mutant runs those first
FIRST = ROOT / "benchmarks" / "mutation_first.json"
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
        # not a kill: on a loaded machine (or at nice 19) a starved run says nothing of the slip
        return "timeout", f"timeout after {timeout_s:.0f} s", time.perf_counter() - t0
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
    timeouts = [r for r in results if r["outcome"] == "timeout"]
    lines = [
        SECTION,
        "",
        "`python benchmarks/mutation.py` applies each mutation of `benchmarks/mutations.py` (a "
        "small slip in a physics or reporting line: a constant off by 5%, a denominator, a "
        "cumulative for a per-interval value, an index, a sign) to a copy of the tree and runs "
        '`pytest -m "not slow" -x tests/kernels tests/schemas` on it, without the golden-file '
        "test (the code made that file, so the score must not rest on it); a mutant of a "
        "service, API or report module runs the tests its entry names (they lie outside that "
        "selection; the table's first failing test says which). Each mutant runs first the "
        "tests that killed it in the previous run (`benchmarks/mutation_first.json`; column "
        "*run* `first`), and only if it survives those the whole selection or its own tests "
        "(`whole`, `own`): a survivor has passed the whole selection. "
        f"The unmutated first tests took {baseline_s:.0f} s; this run took "
        f"{total_s / 60:.0f} min on 2 cores.",
        "",
        f"**Score: {killed} / {len(real)} number-changing mutants killed; "
        f"{len(survivors)} survived"
        + (f", {len(timeouts)} timed out (neither: run them again)" if timeouts else "")
        + f".** {len(equiv)} further mutants are equivalent: "
        "they cannot change a reported number (reasons below), so surviving is no fault, though "
        "a test that pins an intermediate quantity may still kill one.",
        "",
        HISTORY,
        "",
        "The partial runs of issue 31 (which slips were re-aimed or added, against which tests, "
        "and the tests written for their survivors) are in "
        "[mutation_history.md](mutation_history.md).",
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
        "| mutant | file | slip | result | run | first failing test | s |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in results:
        m = r["m"]
        outcome = r["outcome"] + (" (equivalent)" if m.equivalent else "")
        where = r["where"].replace("tests/", "").replace("|", "\\|")
        lines.append(
            f"| `{m.id}` | `{m.path}` | {m.description} | {outcome} | {r.get('selection', '')} "
            f"| {where} | {r['wall']:.0f} |"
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


def load_first(path: Path = FIRST) -> dict[str, list[str]]:
    """id -> test ids (``file::function``) that killed the mutant in an earlier run."""
    return json.loads(path.read_text()) if path.is_file() else {}


def test_function(where: str) -> str:
    """``tests/x.py::test_y`` of a failing test id (the parameters dropped: every case of the
    function runs next time, so a renamed parameter cannot make the id miss)."""
    return where.split("[", 1)[0]


class Trees:
    """Copies of the tree, one per mutant running at a time; each test command a mutant runs
    after its first tests (the whole selection, an entry's own tests) is run unmutated once,
    before the first mutant that needs it."""

    def __init__(self, tmp: Path, n: int, timeout_s: float, command: list[str]) -> None:
        self.free = []
        for k in range(n):
            tree = tmp / f"tree{k}"
            tree.mkdir()
            copy_tree(tree)
            self.free.append(tree)
        self.lock = threading.Lock()
        self.baseline_lock = threading.Lock()
        self.baseline_s: float | None = None
        #: the test commands that passed unmutated in a copy
        self.passed: set[tuple[str, ...]] = set()
        self.timeout_s = timeout_s
        self.command = command

    def take(self) -> Path:
        with self.lock:
            return self.free.pop()

    def give(self, tree: Path) -> None:
        with self.lock:
            self.free.append(tree)

    def unmutated_passes(self, tree: Path, command: list[str]) -> None:
        """The tests of ``command`` (the whole selection or an entry's own tests) pass unmutated
        in the copy, checked once per command before the first mutant that runs it: a test that
        fails there for another reason (a file the copy lacks) would count every slip as
        killed. The whole selection's time is the report's baseline."""
        whole = command == self.command
        with self.baseline_lock:
            if tuple(command) in self.passed:
                return
            outcome, where, wall = run_tests(tree, self.timeout_s, command)
            what = "the selection" if whole else "an entry's own tests"
            if outcome != "survived":
                raise SystemExit(f"unmutated in the copy, {what} did not pass ({where})")
            self.passed.add(tuple(command))
            if whole:
                self.baseline_s = wall
            print(f"unmutated, {what}: passed in {wall:.0f} s", flush=True)


def run_mutant(m: Mutation, trees: Trees, first: list[str], own: list[str]) -> dict:
    tree = trees.take()
    target = tree / m.path
    original = target.read_text()
    t0 = time.perf_counter()
    try:
        selection = "first"
        outcome, where = "survived", ""
        if first:
            target.write_text(original.replace(m.original, m.mutated, 1))
            outcome, where, _ = run_tests(tree, trees.timeout_s, PYTEST + first)
            target.write_text(original)
        if outcome != "killed":
            selection = "own" if m.tests else "whole"
            trees.unmutated_passes(tree, own)
            target.write_text(original.replace(m.original, m.mutated, 1))
            outcome, where, _ = run_tests(tree, trees.timeout_s, own)
    finally:
        target.write_text(original)
        trees.give(tree)
    wall = time.perf_counter() - t0
    return {"m": m, "outcome": outcome, "where": where, "wall": wall, "selection": selection}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", nargs="+", help="run only these mutation ids")
    parser.add_argument("--no-write", action="store_true", help="print, do not update docs")
    parser.add_argument(
        "--timeout", type=float, default=600.0, help="per test run [s]; a timeout is no kill"
    )
    parser.add_argument(
        "--tests",
        nargs="+",
        help="run these test ids (slow ones too) instead of the fast selection, to show "
        "that one test fails against one slip; implies --no-write",
    )
    parser.add_argument(
        "--with-golden", action="store_true", help="keep tests/kernels/test_golden.py in"
    )
    parser.add_argument("--jobs", type=int, default=1, help="mutants run at a time")
    parser.add_argument(
        "--no-first", action="store_true", help="skip the recorded first tests (whole selection)"
    )
    parser.add_argument("--log", type=Path, help="append one JSON line per finished mutant")
    parser.add_argument(
        "--report-from",
        type=Path,
        help="write the report from a --log file of an earlier run (nothing runs); its first "
        "line may hold the run's totals: {'baseline_s': .., 'total_s': ..}",
    )
    args = parser.parse_args()
    if args.report_from:
        report_from(args.report_from, args.no_write)
        return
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
    recorded = {} if args.no_first or args.tests else load_first()
    firsts = {m.id: recorded.get(m.id, []) for m in chosen}
    t_start = time.perf_counter()
    results = []
    log_lock = threading.Lock()
    with tempfile.TemporaryDirectory(prefix="hipwear-mutation-") as tmp:
        trees = Trees(Path(tmp), max(1, args.jobs), args.timeout, command)
        union = sorted({t for ts in firsts.values() for t in ts})
        baseline_s = 0.0
        if union:
            tree = trees.take()
            outcome, where, baseline_s = run_tests(tree, args.timeout, PYTEST + union)
            trees.give(tree)
            if outcome != "survived":
                raise SystemExit(f"the unmutated first tests fail in the copy ({where})")
            print(f"unmutated first tests ({len(union)}): passed in {baseline_s:.0f} s", flush=True)

        def one(m: Mutation) -> dict:
            own = PYTEST + list(m.tests) if m.tests and not args.tests else command
            r = run_mutant(m, trees, firsts[m.id], own)
            print(
                f"{m.id:40s} {r['outcome']:9s} {r['wall']:5.0f} s  [{r['selection']}] {r['where']}",
                flush=True,
            )
            if args.log:
                with log_lock, args.log.open("a") as f:
                    row = {k: v for k, v in r.items() if k != "m"}
                    f.write(json.dumps({"id": m.id, **row}) + "\n")
            return r

        with ThreadPoolExecutor(max_workers=max(1, args.jobs)) as pool:
            results = list(pool.map(one, chosen))
        if trees.baseline_s is not None:
            baseline_s = trees.baseline_s
    text = markdown(results, baseline_s, time.perf_counter() - t_start, stale)
    if args.no_write or args.only or args.tests:
        print(text)
    else:
        write_docs(text)
        record_first(results, recorded)
        print(f"wrote {REPORT.relative_to(ROOT)} and the section of docs/validation.md")


def report_from(log: Path, no_write: bool) -> None:
    """The report of a run from its ``--log`` lines, in the list's order (a mutant logged
    twice: its last line)."""
    by_id = {m.id: m for m in MUTATIONS}
    rows: dict[str, dict] = {}
    totals = {"baseline_s": 0.0, "total_s": 0.0}
    for line in log.read_text().splitlines():
        row = json.loads(line)
        if "id" not in row:
            totals.update(row)
        elif row["id"] in by_id:
            rows[row["id"]] = row
    results = [{**rows[m.id], "m": m} for m in MUTATIONS if m.id in rows]
    missing = [m.id for m in MUTATIONS if m.id not in rows]
    stale = stale_snippets(MUTATIONS)
    text = markdown(results, totals["baseline_s"], totals["total_s"], stale)
    if missing:
        text += (
            f"\n**{len(missing)} mutations of the list were not in this run**: "
            + ", ".join(f"`{i}`" for i in missing)
            + "\n"
        )
    if no_write:
        print(text)
    else:
        write_docs(text)
        record_first(results, load_first())
        print(f"wrote {REPORT.relative_to(ROOT)} from {log}")


def record_first(results: list[dict], recorded: dict[str, list[str]]) -> None:
    """The test that killed each mutant goes first in its list for the next run."""
    out = dict(recorded)
    for r in results:
        if r["outcome"] == "killed" and "::" in r["where"]:
            t = test_function(r["where"])
            t = t if t.startswith("tests/") else "tests/" + t
            out[r["m"].id] = [t] + [x for x in recorded.get(r["m"].id, []) if x != t]
    FIRST.write_text(json.dumps(out, indent=1) + "\n")


if __name__ == "__main__":
    main()
