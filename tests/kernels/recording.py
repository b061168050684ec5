"""A contact-model wrapper that checks the load balance independently after every solve."""

import numpy as np


def recording(model_cls):
    """Subclass of a contact model that records, after every ``solve``, the worst relative
    load residual |sum_i p_i A_i n_i - F| / |F| recomputed from the pressures it wrote, and
    the smallest pressure (``solve_with_creep`` too, where the model has it)."""

    class Recording(model_cls):
        def __init__(self, inputs, *args, **kwargs):
            super().__init__(inputs, *args, **kwargs)
            self.worst = 0.0
            self.solves = 0
            self.min_pressure = np.inf

        def solve(self, state):
            super().solve(state)
            self._record(state)

        if model_cls.couples_creep:

            def solve_with_creep(self, state, *args):
                super().solve_with_creep(state, *args)
                self._record(state)

        def _record(self, state):
            p = state.pressure_mpa.to_numpy()
            load = state.load_n.to_numpy()
            force = np.einsum("ti,i,ij->tj", p, self.mesh.node_area_mm2, self.mesh.normals)
            rel = np.linalg.norm(force - load, axis=1) / np.linalg.norm(load, axis=1)
            self.worst = max(self.worst, float(rel.max()))
            self.min_pressure = min(self.min_pressure, float(p.min()))
            self.solves += 1

    Recording.__name__ = f"Recording{model_cls.__name__}"
    return Recording
