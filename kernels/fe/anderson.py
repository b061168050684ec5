"""Anderson acceleration of a fixed-point iteration x = G(x) (docs/fe.md, "The plastic
iteration"): the next iterate is the combination of the last few outputs G(x_j) whose residuals
G(x_j) - x_j combine to the least-squares smallest one (Anderson 1965; "type II" with mixing 1,
Walker & Ni, SIAM J. Numer. Anal. 49 (2011) 1715). Quantities linear in x ("riders", here the
displacement K^-1 f_p of a plastic strain) are combined with the same coefficients, so they need
no solve of their own.
"""

import numpy as np


class AndersonMixing:
    """Anderson mixing over the last ``depth`` differences.

    Args:
        depth: the differences kept (0: plain iteration, x_next = G(x)).
    """

    def __init__(self, depth: int = 5):
        if depth < 0:
            raise ValueError(f"depth = {depth} must be >= 0")
        self.depth = int(depth)
        self._g: list[np.ndarray] = []
        self._r: list[np.ndarray] = []
        self._riders: list[tuple[np.ndarray, ...]] = []

    def reset(self) -> None:
        """Forget the history (the vector's layout changed, or the last step did not help)."""
        self._g, self._r, self._riders = [], [], []

    def mix(
        self, x: np.ndarray, g: np.ndarray, riders: tuple[np.ndarray, ...] = ()
    ) -> tuple[np.ndarray, tuple[np.ndarray, ...]]:
        """(x_next, riders of x_next) from the iterate x, its image g = G(x) (1-D, the same
        layout every call since the last ``reset``) and the riders of g.

        With r_j = g_j - x_j and the differences dR, dG over the history,
        gamma = argmin |r - dR gamma| and x_next = g - dG gamma. A residual larger than the
        one before restarts the history (x_next = g): the step stays a plain one then.
        """
        r = g - x
        if self._r and float(r @ r) > float(self._r[-1] @ self._r[-1]):
            self.reset()
        # copies: the history must not change when the caller updates its arrays in place
        g = g.copy()
        riders = tuple(rider.copy() for rider in riders)
        self._g.append(g)
        self._r.append(r)
        self._riders.append(riders)
        if len(self._g) > self.depth + 1:
            del self._g[0], self._r[0], self._riders[0]
        if len(self._g) == 1:
            return g.copy(), tuple(rider.copy() for rider in riders)
        d_r = np.stack([b - a for a, b in zip(self._r[:-1], self._r[1:], strict=True)], axis=1)
        gamma, *_ = np.linalg.lstsq(d_r, r, rcond=None)
        x_next = g.copy()
        out = [rider.copy() for rider in riders]
        for j, c in enumerate(gamma):
            x_next -= c * (self._g[j + 1] - self._g[j])
            for k, rider in enumerate(out):
                rider -= c * (self._riders[j + 1][k] - self._riders[j][k])
        return x_next, tuple(out)
