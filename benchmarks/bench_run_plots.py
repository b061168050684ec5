"""What the report figures add to ``hipwear run`` (issue #30): the whole command for the default
case with its plots against the same command with ``--no-plots``.

Each repetition runs ``hipwear run --out DIR --quiet`` and ``hipwear run --out DIR --quiet
--no-plots`` one after the other (the order alternates), each a fresh process, so both see the
same load on the machine; the measure is the ratio of their wall times (the target: at most
2). Also times the figures alone, drawn from the run's ``result.json`` in this process
(matplotlib imported, nothing else), by kind.

    .venv/bin/python benchmarks/bench_run_plots.py [--repeat 3] [--write]

Prints a Markdown section; ``--write`` replaces "## Report figures of hipwear run" in
docs/benchmarks.md with it.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from report import machine_line, write_section  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
TITLE = "Report figures of hipwear run"


def _run(out: Path, plots: bool) -> float:
    cmd = [sys.executable, "-m", "hipwear.service.cli", "run", "--out", str(out), "--quiet"]
    if not plots:
        cmd.append("--no-plots")
    start = time.perf_counter()
    subprocess.run(cmd, cwd=ROOT, check=True, capture_output=True)
    return time.perf_counter() - start


def _figures(result: Path) -> dict[str, float]:
    """Seconds per figure kind (drawn and saved as PNG), matplotlib already imported."""
    from hipwear.reports import plots

    doc = json.loads(result.read_text())
    out = {}
    for kind in plots.available_kinds(doc):
        start = time.perf_counter()
        plots.render(doc, kind, "png")
        out[kind] = time.perf_counter() - start
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--write", action="store_true", help="update docs/benchmarks.md")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        with_plots, without = [], []
        for i in range(args.repeat):
            pair = [(True, with_plots), (False, without)]
            for plots, times in pair if i % 2 == 0 else pair[::-1]:
                times.append(_run(Path(tmp) / f"run{i}{plots}", plots))
        figures = _figures(Path(tmp) / "run0True" / "result.json")
    ratios = [a / b for a, b in zip(with_plots, without, strict=True)]
    lines = [
        "`python benchmarks/bench_run_plots.py`: `hipwear run --out DIR` of the default case "
        "(the paper's 28 mm / 0.04 mm, 5 Mc, 5000 nodes) with and without `--no-plots`, each a "
        f"fresh process, {args.repeat} pairs, alternating. {machine_line()}",
        "",
        "| | with plots [s] | `--no-plots` [s] | ratio |",
        "|---|---|---|---|",
    ]
    for a, b, r in zip(with_plots, without, ratios, strict=True):
        lines.append(f"| pair | {a:.1f} | {b:.1f} | {r:.2f} |")
    lines.append(
        f"| median | {statistics.median(with_plots):.1f} | {statistics.median(without):.1f} "
        f"| **{statistics.median(ratios):.2f}** |"
    )
    lines += [
        "",
        f"The {len(figures)} figures drawn again in one process from the run's result.json, "
        f"matplotlib imported: {sum(figures.values()):.2f} s in all; by kind [s]: "
        + ", ".join(f"{k} {v:.2f}" for k, v in figures.items())
        + ".",
    ]
    body = "\n".join(lines)
    sys.stdout.write(body + "\n")
    if args.write:
        write_section(TITLE, body)


if __name__ == "__main__":
    main()
