"""The yield screen of the revolved cup: a rigorous bound on how far the plasticity check's answer
can move between two contact solves, so that a solve whose forces stay close to those of the
last exact check skips that check (its volume solve and its Gauss-point sweep; docs/fe.md,
"The yield screen").

From a fixed committed plastic state the trial stress at every Gauss point is affine in the
nodal normal contact forces P (the elastic predictor u = K^-1 (f(P) + f_p)), and the von Mises
stress q is a seminorm of the stress. So for the forces P of a new solve and P_ref of the last
exact check, at Gauss point g of hex h, time point t,

    f_g(P) = q_g(P) - (sigma_y + H alpha_g) <= f_g(P_ref) + sum_i a_hi |P_it - P_ref,it|,

with a_hi the largest q over the Gauss points of h under a unit normal force at surface node i
(the triangle inequality, node by node). The check found E_ht >= max_g f_g(P_ref) (exact on the
hexes it evaluated, centre bounds elsewhere: ``ElasticPlasticShell.trial_yield``). If
E_ht + (a |dP_t|)_h < 0 for every hex and time point, no Gauss point can yield: the check would
return the committed state at every time point, which is what the screen returns.

a is a hex-by-node matrix (48600 x 8101 at 0.5 mm), but the revolved layout maps onto itself
under the rotations by 2 pi / M about the pole axis, and q is invariant under rotations: a_hi
of hex (layer, row, azimuth a) and ring node (r, b) is that of hex (layer, row, a - b) and node
(r, 0). The influence is therefore rings + 1 unit-load solves (the pole and one node per
ring), and a |dP| is a circular convolution along the azimuth: one batched product per
azimuthal harmonic, like the circulant compliance.
"""

from collections.abc import Callable

import numpy as np
import scipy.fft as sfft

from .hexmesh import HexShellMesh

#: unit-load cases per volume solve while the influence is built (bounds its memory)
_CHUNK = 16


class YieldScreen:
    """The influence of unit nodal normal forces on the hexes' von Mises stress, and the last
    exact check it bounds from (``clears``).

    Args:
        shell: the revolved hex mesh (``HexShellMesh.revolved``).
        unit_von_mises: P (m, n_surf) [N] -> (n_e, m) [MPa], the largest von Mises stress over
            each hex's Gauss points of the elastic field of those normal surface forces from
            the virgin state (``ElasticPlasticShell.elastic_von_mises``).
        yield_stress_mpa: sigma_y [MPa] (sets the round-off slack).
    """

    def __init__(
        self,
        shell: HexShellMesh,
        unit_von_mises: Callable[[np.ndarray], np.ndarray],
        yield_stress_mpa: float,
    ):
        if not shell.revolved:
            raise ValueError("the yield screen needs the revolved layout (rotational symmetry)")
        self.layers, self.rows, self.azimuthal = shell.layers, shell.rings, shell.azimuthal
        self.n_surf, self.n_elements = shell.n_surf, shell.n_elements
        if self.n_elements != self.layers * self.rows * self.azimuthal:
            raise ValueError("the hexes are not laid out layer by row by azimuth")
        self.yield_stress_mpa = float(yield_stress_mpa)
        self._unit_von_mises = unit_von_mises
        self._a_hat: np.ndarray | None = None  # (harmonics, layer row, ring) complex
        self._a_pole: np.ndarray | None = None  # (azimuth, layer row) [MPa/N]
        self._reference: tuple[object, np.ndarray, np.ndarray] | None = None

    def _hex_order(self, per_hex: np.ndarray) -> np.ndarray:
        """(n_e, ...) in hex order -> (azimuth, layer row, ...), the convolution's order."""
        lrm = per_hex.reshape(self.layers * self.rows, self.azimuthal, *per_hex.shape[1:])
        return np.ascontiguousarray(np.swapaxes(lrm, 0, 1))

    def _build(self) -> None:
        """The unit-load influence: the pole, then node (r, azimuth 0) of every ring."""
        m_az = self.azimuthal
        nodes = np.concatenate([[0], 1 + np.arange(self.rows) * m_az])
        a = np.empty((m_az, self.layers * self.rows, len(nodes)))
        for start in range(0, len(nodes), _CHUNK):
            part = nodes[start : start + _CHUNK]
            unit = np.zeros((len(part), self.n_surf))
            unit[np.arange(len(part)), part] = 1.0
            a[:, :, start : start + len(part)] = self._hex_order(self._unit_von_mises(unit))
        self._a_pole = np.ascontiguousarray(a[:, :, 0])
        # rfft along the azimuth: (harmonic, layer row, ring), the batched product's layout
        self._a_hat = np.ascontiguousarray(sfft.rfft(a[:, :, 1:], axis=0))

    def set_reference(self, state: object, force_n: np.ndarray, excess_mpa: np.ndarray) -> None:
        """Record an exact check: the committed ``state`` it started from, the contact forces
        (n_t, n_surf) [N] and its per-(hex, time point) excess bound E (n_e, n_t) [MPa]."""
        force = np.array(force_n, dtype=np.float64)
        self._reference = (state, force, self._hex_order(np.asarray(excess_mpa, np.float64)))

    def bound_mpa(self, force_change_n: np.ndarray) -> np.ndarray:
        """(a |dP|) in the convolution's order, (azimuth, layer row, n_t) [MPa], for force
        changes dP (n_t, n_surf) [N]."""
        if self._a_hat is None:
            self._build()
        assert self._a_hat is not None and self._a_pole is not None
        dp = np.abs(np.asarray(force_change_n, dtype=np.float64))
        n_t, m_az = len(dp), self.azimuthal
        d_hat = sfft.rfft(dp[:, 1:].reshape(n_t, self.rows, m_az), axis=2)  # (t, ring, H)
        conv_hat = np.matmul(self._a_hat, np.ascontiguousarray(d_hat.transpose(2, 1, 0)))
        conv = sfft.irfft(conv_hat, n=m_az, axis=0)  # (azimuth, layer row, t)
        conv += self._a_pole[:, :, None] * dp[:, 0][None, None, :]
        return conv

    def clears(self, state: object, force_n: np.ndarray) -> bool:
        """True when no Gauss point can yield under the forces (n_t, n_surf) [N] from the
        committed ``state``: the reference check started from that same state object, and
        E + a |P - P_ref| stays below zero, less a round-off slack, everywhere."""
        ref = self._reference
        if ref is None or ref[0] is not state or ref[1].shape != np.shape(force_n):
            return False
        _, force_ref, excess = ref
        conv = self.bound_mpa(np.asarray(force_n, dtype=np.float64) - force_ref)
        # the influence and the convolution are exact up to round-off (FFTs, the mesh's
        # rotational symmetry to ~1e-15): a slack far above it and far below any margin
        slack = 1e-9 * self.yield_stress_mpa + 1e-9 * float(conv.max(initial=0.0))
        return bool((excess + conv).max(initial=-np.inf) < -slack)
