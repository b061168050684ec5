"""Regenerate docs/validation.md: the paper's numbers (docs/model.md §11) beside this model's.

    python docs/make_validation.py [--contact elastic_foundation finite_element] [--fe-size 1.0]

Every run is the full 5 Mc schedule; only the quantity named in a row changes. Both readings
of the load direction are shown for the elastic foundation (default mesh): the cup inclined
35 deg to the load (the default) and the load on the pole (inclination 0, the paper's
"directed to the pole"). The finite-element model runs at inclination 35 deg only, at
``--fe-size`` mm on the bearing surface and 6 layers. A second table compares the two models
for the paper's cups (Table 1 thicknesses 11 / 8 / 6 / 4 mm for the 22 / 28 / 32 / 36 mm heads).
"""

from __future__ import annotations

import argparse
import functools
import sys
import time
from pathlib import Path

from hipwear.schemas import JobSpec

OUT = Path(__file__).with_name("validation.md")
CLEARANCE_RANGE = (0.02, 0.35)
FE_SIZE_MM = [1.0]  # set by --fe-size before any run
PAPER_CUPS = ((22.0, 11.0), (28.0, 8.0), (32.0, 6.0), (36.0, 4.0))  # head, PE thickness [mm]


@functools.cache
def run(
    contact: str,
    inclination: float,
    head: float = 28.0,
    clearance: float = 0.04,
    creep: bool = True,
    outer: float | None = None,
) -> dict:
    from hipwear.kernels import run_simulation

    bearing = {
        "head_diameter_mm": head,
        "radial_clearance_mm": clearance,
        "inclination_deg": inclination,
    }
    if outer is not None:
        bearing["cup_outer_diameter_mm"] = outer
    contact_spec = {"model": contact}
    if contact == "finite_element":
        contact_spec["fe"] = {"element_size_mm": FE_SIZE_MM[0]}
    spec = JobSpec.model_validate(
        {"bearing": bearing, "schedule": {"creep": creep}, "contact": contact_spec}
    )
    return run_simulation(spec.to_kernel_inputs()).summary


def deviation(paper, ours) -> str:
    """Relative deviation per value, or where the values fall against a paper range."""
    if paper is None:
        return "-"
    if paper[0] == "range":
        lo, hi = paper[1], paper[2]
        parts = []
        for v in ours:
            if v > hi:
                parts.append(f"{(v / hi - 1) * 100:+.0f}% above")
            elif v < lo:
                parts.append(f"{(v / lo - 1) * 100:+.0f}% below")
            else:
                parts.append("in range")
        return " / ".join(parts)
    return " / ".join(f"{(o / p - 1) * 100:+.0f}%" for p, o in zip(paper, ours, strict=True))


def fe_label(contact: str) -> str:
    return f" ({FE_SIZE_MM[0]:g} mm, 6 layers)" if contact == "finite_element" else ""


def rows(contact: str, inc: float) -> list[tuple[str, str, list[float], str, object]]:
    """(label, paper text, our values, our text format, paper values for the deviation)."""
    r = functools.partial(run, contact, inc)
    base, nocreep = r(), r(creep=False)
    c02, c32 = r(clearance=0.02), r(clearance=0.32)
    per_mc = lambda s: [s["wear_rate_per_million_mm3"][0], s["wear_rate_per_million_mm3"][-1]]  # noqa: E731
    out = [
        (
            "28 mm, c = 0.04: wear volume at 5 Mc, with / without creep [mm^3]",
            "62 / 50",
            [base["wear_volume_mm3"], nocreep["wear_volume_mm3"]],
            "{:.1f} / {:.1f}",
            (62, 50),
        ),
        (
            "28 mm, c = 0.04: wear increase from creep [%]",
            "+25",
            [(base["wear_volume_mm3"] / nocreep["wear_volume_mm3"] - 1) * 100],
            "{:+.0f}",
            (25,),
        ),
        (
            "28 mm, c = 0.04: creep share of the total volume change at 1 Mc [%]",
            "~80",
            [base["creep_share_at_1mc"] * 100],
            "{:.0f}",
            (80,),
        ),
        (
            "28 mm, c = 0.04: creep volume [mm^3], max creep penetration [mm]",
            "~40, ~0.1",
            [base["creep_volume_mm3"], base["max_creep_mm"]],
            "{:.1f}, {:.3f}",
            (40, 0.1),
        ),
        (
            "28 mm, c = 0.04: max linear penetration, max wear depth at 5 Mc [mm]",
            "~0.2, ~0.1",
            [base["max_linear_penetration_mm"], base["max_wear_depth_mm"]],
            "{:.3f}, {:.3f}",
            (0.2, 0.1),
        ),
        (
            "28 mm, c = 0.02: wear rate 1st -> 5th Mc [mm^3/Mc]",
            "13.7 -> 12.8",
            per_mc(c02),
            "{:.1f} -> {:.1f}",
            (13.7, 12.8),
        ),
        (
            "28 mm, c = 0.32: wear rate 1st -> 5th Mc [mm^3/Mc]",
            "6.0 -> 7.2",
            per_mc(c32),
            "{:.1f} -> {:.1f}",
            (6.0, 7.2),
        ),
    ]
    for head, paper, ref in (
        (22, "4-6 (about flat)", ("range", 4, 6)),
        (28, "6-14", ("range", 6, 14)),
        (36, "10-24 (25 -> 10)", (25, 10)),
    ):
        ends = [r(head=head, clearance=c)["wear_rate_mm3_per_mc"] for c in CLEARANCE_RANGE]
        out.append(
            (
                f"{head} mm: mean wear rate at c = 0.02 -> 0.35 [mm^3/Mc]",
                paper,
                ends,
                "{:.1f} -> {:.1f}",
                ref,
            )
        )
    out.append(
        (
            "28 mm, c = 0.04: peak pressure [MPa], mean contact area [mm^2], unworn",
            "-",
            [base["initial_peak_pressure_mpa"], base["initial_mean_contact_area_mm2"]],
            "{:.1f}, {:.0f}",
            None,
        )
    )
    return out


def cup_table(contacts: list[str]) -> list[str]:
    """Elastic foundation vs finite element for the paper's cups (inclination 35 deg)."""
    models = [c for c in ("elastic_foundation", "finite_element") if c in contacts]
    if len(models) < 2:
        return []
    c = 0.04
    lines = [
        "## Elastic foundation vs finite element for the paper's cups",
        "",
        f"Inclination 35 deg, c = {c} mm, cup outer diameter = head + 2 thickness + 2 c "
        f"(Table 1 thicknesses), FE at {FE_SIZE_MM[0]:g} mm elements and 6 layers. Peak "
        "pressure and contact area (mean over the cycle) are those of the unworn cup; FE/EF is "
        "the ratio minus one.",
        "",
        "| head [mm] | PE thickness [mm] | peak pressure EF / FE [MPa] | FE/EF | contact area EF /"
        " FE [mm^2] | FE/EF | 5 Mc wear EF / FE [mm^3] | FE/EF |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for head, thick in PAPER_CUPS:
        outer = head + 2 * thick + 2 * c
        ef, fe = (run(m, 35.0, head=head, clearance=c, outer=outer) for m in models)
        cells = [f"{head:g}", f"{thick:g}"]
        for key, fmt in (
            ("initial_peak_pressure_mpa", "{:.1f}"),
            ("initial_mean_contact_area_mm2", "{:.0f}"),
            ("wear_volume_mm3", "{:.1f}"),
        ):
            cells.append(f"{fmt.format(ef[key])} / {fmt.format(fe[key])}")
            cells.append(f"{(fe[key] / ef[key] - 1) * 100:+.0f}%")
        lines.append("| " + " | ".join(cells) + " |")
    return ["", *lines]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--contact", nargs="+", default=["elastic_foundation", "finite_element"])
    parser.add_argument(
        "--fe-size",
        type=float,
        default=FE_SIZE_MM[0],
        help="FE element size on the bearing surface [mm]",
    )
    parser.add_argument("--arch", default="cpu")
    args = parser.parse_args()
    FE_SIZE_MM[0] = args.fe_size
    from hipwear.kernels import init_runtime

    init_runtime(args.arch)
    t0 = time.perf_counter()
    columns = [
        (c, inc)
        for c in args.contact
        for inc in ((35.0, 0.0) if c == "elastic_foundation" else (35.0,))
    ]
    tables = {col: rows(*col) for col in columns}
    cups = cup_table(args.contact)
    header = (
        "| quantity | paper | "
        + " | ".join(
            f"{c.replace('_', ' ')}{fe_label(c)}, inclination {inc:g} deg | deviation"
            for c, inc in columns
        )
        + " |"
    )
    lines = [
        "# Validation against the paper",
        "",
        "Liu, Fisher & Jin (2012), docs/model.md §11, beside this model at the default mesh "
        f"(~5000 bearing nodes, 16 time points, 5 Mc). Generated by `python {Path(__file__).name}`"
        f" in docs/ ({time.perf_counter() - t0:.0f} s); do not edit by hand.",
        "",
        header,
        "|---|---|" + "---|---|" * len(columns),
    ]
    first = tables[columns[0]]
    for i, (label, paper, *_rest) in enumerate(first):
        cells = []
        for c in columns:
            _, _, ours, fmt, ref = tables[c][i]
            cells.append(f"{fmt.format(*ours)} | {deviation(ref, ours)}")
        lines.append(f"| {label} | {paper} | " + " | ".join(cells) + " |")
    lines += cups
    lines += ["", Path(__file__).with_name("validation_notes.md").read_text().strip(), ""]
    # written by benchmarks/mutation.py; kept here so that regenerating the tables keeps it
    mutation = Path(__file__).with_name("mutation.md")
    if mutation.exists():
        lines += ["", mutation.read_text().strip(), ""]
    OUT.write_text("\n".join(lines))
    sys.stdout.write(OUT.read_text())


if __name__ == "__main__":
    main()
