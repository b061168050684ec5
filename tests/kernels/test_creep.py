"""Creep: a hand-computed single-node history (MODEL.md §5)."""

from __future__ import annotations

import math

import numpy as np

from kernels.creep import update_creep

from .conftest import make_state

B = 7.97e-4
D = 8.0


def creep_step(state, mean_mpa, before, added, cpm=32.0, on=True):
    state.mean_pressure_mpa.from_numpy(np.full(state.n_nodes, mean_mpa))
    minutes = (before + added) / cpm
    update_creep(
        state.mean_pressure_mpa, float(before), float(added), state.thickness_ref_mm, B,
        math.log10(minutes), int(on), state.history_pressure_mpa, state.creep_mm,
    )  # fmt: skip


def test_creep_follows_the_log_law_over_two_intervals():
    _, state = make_state(thickness_mm=D)
    # interval 1: 64,000 cycles at 4 MPa from the start; t = 64000 / 32 = 2000 min
    creep_step(state, 4.0, 0, 64_000)
    np.testing.assert_allclose(state.history_pressure_mpa.to_numpy(), 4.0)
    # 7.97e-4 x 4 x log10(2000) x 8 = 0.0841895 mm
    np.testing.assert_allclose(state.creep_mm.to_numpy(), 0.0841895, rtol=1e-6)
    # interval 2: 186,000 cycles at 2 MPa: p' = (2 x 186000 + 4 x 64000) / 250000 = 2.512 MPa
    creep_step(state, 2.0, 64_000, 186_000)
    np.testing.assert_allclose(state.history_pressure_mpa.to_numpy(), 2.512, rtol=1e-12)
    # recomputed from the history, not accumulated: 7.97e-4 x 2.512 x log10(7812.5) x 8 = 0.0623489
    np.testing.assert_allclose(state.creep_mm.to_numpy(), 0.0623489, rtol=1e-6)


def test_no_creep_before_one_minute_of_loading():
    _, state = make_state()
    creep_step(state, 5.0, 0, 16)  # 0.5 min at 32 cycles/min
    np.testing.assert_allclose(state.history_pressure_mpa.to_numpy(), 5.0)
    assert np.all(state.creep_mm.to_numpy() == 0.0)


def test_creep_off_keeps_the_history_but_no_creep():
    _, state = make_state()
    creep_step(state, 5.0, 0, 64_000, on=False)
    np.testing.assert_allclose(state.history_pressure_mpa.to_numpy(), 5.0)
    assert np.all(state.creep_mm.to_numpy() == 0.0)
