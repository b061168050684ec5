"""Compile the solver's kernels into Taichi's offline cache: once per machine and code version.

Taichi compiles a kernel the first time a process launches it and keeps the machine code in its
offline cache (``~/.cache/taichi/ticache``, or ``TI_OFFLINE_CACHE_FILE_PATH``), but it writes
that cache only when a process ends cleanly. A service worker never does (it dies with its
consumer), so on a machine whose cache is cold every worker, ``serve`` and test process compiles
every kernel it launches again: the smallest foundation job took 9.3 s in a process on a cold
cache against 4.9 s on a warm one on the 2-core development machine, and the test suite
1,484 against 1,225 CPU-s (docs/tests.md).

``python -m hipwear.precompile`` runs the smallest job of each solver path (the contact models,
the creep updates, the wear laws, edge loading, a cup with a rim band, a batch), then ends
cleanly so Taichi writes what they compiled, and leaves a marker named after the digest of the
solver's sources (``kernels/``), Taichi's version and the arch. A later call with the same
marker returns at once; a changed kernel source changes the digest and compiles again. The
results of these runs are not used: only the compiled code is kept.
"""

from __future__ import annotations

import argparse
import hashlib
import os
import sys
from importlib import metadata
from pathlib import Path

KERNELS = Path(__file__).resolve().parent / "kernels"

#: The smallest job of each solver path: every kernel a worker launches compiles in one of them
#: (a kernel is compiled per its template arguments and argument types, not per array size).
#: The paths, not the physics, matter here; each is a few updates of a coarse cup.
_TINY = {
    "mesh": {"bearing_nodes": 200},
    "schedule": {
        "cycles": 3000,
        "initial_phase_steps": 2,
        "update_interval_cycles": 1000,
        "time_points_per_cycle": 4,
    },
}
_FE_TINY = {"element_size_mm": 3.0, "layers": 2}
#: Each path as dotted-path overrides of ``_TINY`` (``hipwear.api.load_spec``'s).
PATHS: dict[str, dict] = {
    "foundation, explicit creep": {},
    "foundation, implicit creep": {"schedule.creep_update": "implicit"},
    "foundation, no creep, Archard": {
        "schedule.creep": False,
        "wear_law": {"kind": "archard", "archard_factor_mm3_per_nm": 1.066e-6},
    },
    "sub-hemispherical cup": {"cup.coverage_deg": 165},
    "edge loading": {
        "bearing.inclination_deg": 65.0,
        "gait.preset": "iso14242_4",
        "gait.translation": {
            "kind": "spring",
            "direction": [-1.0, 0.0, 0.0],
            "stiffness_n_per_mm": 100.0,
            "preload_n": 400.0,
        },
    },
    "finite element": {"contact.model": "finite_element", "contact.fe": _FE_TINY},
    "finite element, plastic": {
        "contact.model": "finite_element",
        "contact.fe": _FE_TINY,
        "material.yield_stress_mpa": 10.8,
    },
}


def cache_dir() -> Path:
    """Taichi's offline-cache folder: ``TI_OFFLINE_CACHE_FILE_PATH`` or its default."""
    path = os.environ.get("TI_OFFLINE_CACHE_FILE_PATH")
    return Path(path) if path else Path.home() / ".cache" / "taichi" / "ticache"


def digest(arch: str = "cpu", kernels: Path = KERNELS) -> str:
    """Hex digest of every file of the solver's sources, Taichi's version and the arch."""
    h = hashlib.sha256(f"taichi {metadata.version('taichi')} {arch}\n".encode())
    for path in sorted(kernels.rglob("*.py")):
        h.update(str(path.relative_to(kernels)).encode() + b"\0" + path.read_bytes() + b"\0")
    return h.hexdigest()[:16]


def marker(arch: str = "cpu") -> Path:
    """The file whose presence says this code's kernels are in the cache."""
    return cache_dir() / f"hipwear-{digest(arch)}.compiled"


def compile_kernels(arch: str = "cpu") -> list[str]:
    """Run every path of ``PATHS``, then a batch of two designs, in this process; returns their
    names. Taichi writes what they compiled when its program ends (``ti.reset()`` or a clean
    exit of the process)."""
    import hipwear
    from hipwear.api import load_spec
    from hipwear.kernels.batch import run_designs

    done = []
    for name, overrides in PATHS.items():
        hipwear.run(load_spec(_TINY, overrides), arch=arch, progress=False, limits=False)
        done.append(name)
    pair = [
        load_spec(_TINY, {"bearing.radial_clearance_mm": c}).to_kernel_inputs()
        for c in (0.04, 0.06)
    ]
    run_designs(pair, batch_size=2)
    done.append("a batch of two designs")
    return done


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m hipwear.precompile", description=__doc__)
    parser.add_argument("--arch", default="cpu", choices=["cpu", "cuda"])
    parser.add_argument("--force", action="store_true", help="compile even where marked done")
    args = parser.parse_args(argv)
    done = marker(args.arch)
    if done.exists() and not args.force:
        sys.stdout.write(f"hipwear.precompile: up to date ({done})\n")
        return 0
    names = compile_kernels(args.arch)
    import taichi as ti

    ti.reset()  # ends the Taichi program, which writes the offline cache now, not at exit
    done.parent.mkdir(parents=True, exist_ok=True)
    done.write_text("\n".join(names) + "\n")
    sys.stdout.write(f"hipwear.precompile: compiled {len(names)} solver paths into {done.parent}\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
