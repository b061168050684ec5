"""Test double of ``kernels`` for the 200-job service test (PYTHONPATH puts it first).

Why a double: the real solver compiles its kernels in every run (about 2 s here), so 200 real
runs would blow the suite's time budget, and what that test checks (every job accepted, claimed
once, finished) does not depend on the physics. It honours the real contract: on_update after
each update with a real ``Checkpoint``, should_stop, resume, and a real ``SimulationResult``.
"""

from __future__ import annotations

import time

import numpy as np

from .results import Checkpoint, SimulationResult, UpdateReport

_N_UPDATES = 3


def init_runtime(arch: str = "cpu", precision: str = "f64", debug: bool = False) -> str:
    return arch


def run_simulation(inputs, on_update=None, resume=None, should_stop=None) -> SimulationResult:
    t0 = time.perf_counter()
    n = 12
    wear = np.zeros(n) if resume is None else resume.wear_mm.copy()
    series = {"cycles": [], "wear_volume_mm3": []} if resume is None else resume.series
    start = 0 if resume is None else resume.updates_done
    per = inputs.cycles / _N_UPDATES
    for k in range(start, _N_UPDATES):
        wear += 1e-3
        series = {
            "cycles": [*series["cycles"], (k + 1) * per],
            "wear_volume_mm3": [*series["wear_volume_mm3"], float(wear.sum())],
        }
        cp = Checkpoint(
            k + 1, int((k + 1) * per), wear.copy(), wear * 0, wear * 0, np.zeros((4, 3)), series
        )
        if on_update:
            on_update(
                UpdateReport(
                    k + 1,
                    _N_UPDATES,
                    cp.cycles_done,
                    inputs.cycles,
                    "steady",
                    time.perf_counter() - t0,
                    cp,
                    {s: v[-1] for s, v in series.items()},
                )
            )
        if should_stop and should_stop():
            break
    theta = np.linspace(0, 2 * np.pi, n, endpoint=False)
    points = np.stack([np.cos(theta), np.sin(theta), np.zeros(n)], axis=1)
    triangles = np.array([[0, i, i + 1] for i in range(1, n - 1)])
    return SimulationResult(
        series={k: np.asarray(v) for k, v in series.items()},
        fields={"wear_depth_mm": wear},
        points_mm=points,
        triangles=triangles,
        summary={"wear_volume_mm3": float(wear.sum())},
        completed=len(series["cycles"]) == _N_UPDATES,
        arch="cpu",
        loop_wall_s=time.perf_counter() - t0,
    )
