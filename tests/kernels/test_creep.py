"""Creep: a hand-computed single-node history (MODEL.md §5)."""

from __future__ import annotations

import math

import numpy as np

from kernels.creep import apply_creep, update_pressure_history

from .conftest import make_state

B = 7.97e-4
D = 8.0


def test_creep_follows_the_log_law_over_two_intervals():
    mesh, state = make_state(thickness_mm=D)
    n = mesh.n_nodes
    # interval 1: 64,000 cycles at 4 MPa from the start; t = 64000 / 32 = 2000 min
    state.mean_pressure_mpa.from_numpy(np.full(n, 4.0))
    update_pressure_history(state.mean_pressure_mpa, 0.0, 64_000.0, state.history_pressure_mpa)
    apply_creep(
        state.history_pressure_mpa, state.thickness_ref_mm, B, math.log10(2000.0), state.creep_mm
    )
    np.testing.assert_allclose(state.history_pressure_mpa.to_numpy(), 4.0)
    # 7.97e-4 x 4 x log10(2000) x 8 = 0.0841895 mm
    np.testing.assert_allclose(state.creep_mm.to_numpy(), 0.0841895, rtol=1e-6)
    # interval 2: 186,000 cycles at 2 MPa: p' = (2 x 186000 + 4 x 64000) / 250000 = 2.512 MPa
    state.mean_pressure_mpa.from_numpy(np.full(n, 2.0))
    update_pressure_history(
        state.mean_pressure_mpa, 64_000.0, 186_000.0, state.history_pressure_mpa
    )
    apply_creep(
        state.history_pressure_mpa,
        state.thickness_ref_mm,
        B,
        math.log10(250_000 / 32),
        state.creep_mm,
    )
    np.testing.assert_allclose(state.history_pressure_mpa.to_numpy(), 2.512, rtol=1e-12)
    # recomputed from the history, not accumulated: 7.97e-4 x 2.512 x log10(7812.5) x 8 = 0.0623489
    np.testing.assert_allclose(state.creep_mm.to_numpy(), 0.0623489, rtol=1e-6)


def test_no_creep_before_one_minute_of_loading():
    mesh, state = make_state()
    state.history_pressure_mpa.from_numpy(np.full(mesh.n_nodes, 5.0))
    apply_creep(
        state.history_pressure_mpa, state.thickness_ref_mm, B, math.log10(0.5), state.creep_mm
    )
    assert np.all(state.creep_mm.to_numpy() == 0.0)
