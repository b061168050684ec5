"""Assembly and factorisation of the shell stiffness, and the surface normal compliance.

K u = f with K = sum_e K^e [N/mm] (``elasticity.compute_element_stiffness``), u nodal
displacement [mm], f nodal force [N]; constrained dofs (the bonded outer surface, and for the
Lame test the rim-plane symmetry u_z = 0) are eliminated. K is factorised once (SuperLU, minimum
degree on K + K^T, symmetric mode, i.e. an LDL^T without pivoting) and reused for every right-
hand side. With the optional extra ``fe-fast`` (``pypardiso``, Intel MKL PARDISO: nested-
dissection ordering, supernodal, multithreaded, many right-hand sides per call) K is factorised
as an LDL^T of its upper triangle instead (``mtype = 2``, symmetric positive definite); the
backend used is logged and kept in ``ShellStiffness.backend``. A revolved mesh
(``hexmesh.revolved_hemisphere_quads``, the default) is solved by neither: ``circulant.
CirculantShell`` splits it into one small band matrix per azimuthal harmonic, exactly, without
assembling K. The normal compliance of the bearing surface,

    G_ij = n_i . (K^-1 n_j e_j)   [mm/N],

is the normal displacement of surface node i under a unit normal force on node j; its columns
are computed in blocks of right-hand sides, for the contact-candidate nodes only.

Reference: Johnson, Contact Mechanics (1985), §5.9 (influence-coefficient contact).
"""

from __future__ import annotations

import logging
import time
from typing import TYPE_CHECKING

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from .elasticity import element_stiffness_values
from .hexmesh import HexShellMesh

if TYPE_CHECKING:
    from .circulant import CirculantShell

logger = logging.getLogger(__name__)

BACKENDS = ("circulant", "pardiso", "superlu")


def default_backend(shell: HexShellMesh | None = None) -> str:
    """'circulant' for a revolved ``shell``; else 'pardiso' when pypardiso (and MKL) can be
    loaded, else 'superlu'."""
    if shell is not None and shell.revolved:
        return "circulant"
    try:
        import pypardiso  # noqa: F401
    except ImportError:
        return "superlu"
    return "pardiso"


class _PardisoFactor:
    """K = L D L^T by MKL PARDISO (upper triangle of the SPD K, mtype 2), reused per solve."""

    def __init__(self, matrix: sp.spmatrix):
        import pypardiso

        self._upper = sp.triu(matrix, format="csr")
        self._upper.sort_indices()
        self._solver = pypardiso.PyPardisoSolver(mtype=2)
        self._solver.factorize(self._upper)
        self.nnz = int(self._solver.get_iparm(18))

    def solve(self, rhs: np.ndarray) -> np.ndarray:
        return self._solver.solve(self._upper, np.asfortranarray(rhs))


class _SuperLUFactor:
    """SuperLU with minimum degree on K + K^T, symmetric mode (an LDL^T without pivoting)."""

    def __init__(self, matrix: sp.spmatrix):
        self._lu = spla.splu(
            matrix,
            permc_spec="MMD_AT_PLUS_A",
            diag_pivot_thresh=0.0,
            options={"SymmetricMode": True},
        )
        self.nnz = int(self._lu.L.nnz + self._lu.U.nnz)

    def solve(self, rhs: np.ndarray) -> np.ndarray:
        return self._lu.solve(rhs)


class ShellStiffness:
    """Assembled and factorised stiffness of a ``HexShellMesh``.

    Args:
        shell: the mesh.
        elastic_modulus_mpa: Young's modulus E [MPa].
        poisson_ratio: nu [-].
        fixed_dofs: boolean mask (3 * n_nodes) of constrained dofs (zero displacement).
        backend: "circulant" (revolved meshes only), "pardiso" or "superlu"; default
            ``default_backend(shell)``.
        on_setup: progress callback ``(phase, done, total, elapsed_s, eta_s)`` told when the
            "assembly" and the "factorization" start (0 of 1) and end (1 of 1); neither has a
            known remaining time while it runs (``eta_s`` None).

    Attributes:
        backend: the linear solver used.
        timings_s: wall time of "assembly" and "factorization" [s].
        matrix: the assembled K (CSC, free dofs) of the sparse back ends; None for
            "circulant", which integrates one sector only and never assembles it.
        circulant: the ``CirculantShell`` of that back end, else None.
    """

    def __init__(
        self,
        shell: HexShellMesh,
        elastic_modulus_mpa: float,
        poisson_ratio: float,
        fixed_dofs: np.ndarray,
        backend: str | None = None,
        on_setup=None,
    ):
        backend = default_backend(shell) if backend is None else backend
        if backend not in BACKENDS:
            raise ValueError(f"linear-solver backend {backend!r} is not one of {BACKENDS}")
        self.backend = backend
        self.shell = shell
        self.timings_s: dict[str, float] = {}
        self.circulant: CirculantShell | None = None
        self._lu: _PardisoFactor | _SuperLUFactor | CirculantShell
        report = on_setup if on_setup is not None else (lambda *a: None)
        report("assembly", 0, 1, 0.0, None)
        t0 = time.perf_counter()
        if backend == "circulant":
            self._init_circulant(shell, elastic_modulus_mpa, poisson_ratio, fixed_dofs, report, t0)
            return
        vals = element_stiffness_values(
            shell.points_mm, shell.hexes, elastic_modulus_mpa, poisson_ratio
        )
        n_dof = 3 * shell.n_nodes
        free = ~np.asarray(fixed_dofs, bool)
        index = np.full(n_dof, -1, dtype=np.int64)
        index[free] = np.arange(int(free.sum()))
        dofs = index[(3 * shell.hexes[:, :, None] + np.arange(3)).reshape(-1, 24)]
        rows = np.repeat(dofs, 24, axis=1).ravel()
        cols = np.tile(dofs, (1, 24)).ravel()
        keep = (rows >= 0) & (cols >= 0)
        n_free = int(free.sum())
        self.matrix = sp.csc_matrix((vals[keep], (rows[keep], cols[keep])), shape=(n_free, n_free))
        # the COO arrays (~40 kB per hex: 1.5 GB at 0.5 mm) go before the factor is built, so
        # the peak is the larger of assembly and factorisation, not their sum
        del vals, dofs, rows, cols, keep
        self.dof_index = index
        self.n_free = n_free
        t1 = time.perf_counter()
        report("assembly", 1, 1, t1 - t0, 0.0)
        report("factorization", 0, 1, 0.0, None)
        factor = _PardisoFactor if backend == "pardiso" else _SuperLUFactor
        self._lu = factor(self.matrix)
        t2 = time.perf_counter()
        report("factorization", 1, 1, t2 - t1, 0.0)
        self.timings_s["assembly"] = t1 - t0
        self.timings_s["factorization"] = t2 - t1
        logger.info(
            "FE stiffness (%s): %d free dofs, nnz(K)=%d, nnz(factor)=%d, assembly %.2fs, "
            "factor %.2fs",
            backend,
            n_free,
            self.matrix.nnz,
            self._lu.nnz,
            t1 - t0,
            t2 - t1,
        )

    def _init_circulant(self, shell, e_mpa, nu, fixed_dofs, report, t0) -> None:
        """The "circulant" back end: the sector's element stiffness and the harmonic factors
        are one step (reported as the assembly, the factorisation taking no time)."""
        from .circulant import CirculantShell

        free = ~np.asarray(fixed_dofs, bool)
        index = np.full(3 * shell.n_nodes, -1, dtype=np.int64)
        index[free] = np.arange(int(free.sum()))
        self.dof_index = index
        self.n_free = int(free.sum())
        self.matrix = None
        self._lu = self.circulant = circulant = CirculantShell(shell, e_mpa, nu, fixed_dofs)
        t1 = time.perf_counter()
        report("assembly", 1, 1, t1 - t0, 0.0)
        report("factorization", 0, 1, 0.0, None)
        report("factorization", 1, 1, 0.0, 0.0)
        self.timings_s["assembly"] = t1 - t0
        self.timings_s["factorization"] = 0.0
        logger.info(
            "FE stiffness (circulant): %d free dofs, %d harmonics of %d dofs (bandwidth %d), "
            "%d axis dofs, %.2fs",
            self.n_free,
            circulant.harmonics,
            circulant.n_mer,
            circulant.bandwidth,
            circulant.n_axis,
            t1 - t0,
        )

    def solve(self, force_n: np.ndarray) -> np.ndarray:
        """Nodal displacements (n_nodes, 3) [mm] under nodal forces (n_nodes, 3) [N]."""
        f = np.asarray(force_n, dtype=np.float64).reshape(-1)
        rhs = f[self.dof_index >= 0]
        u = np.zeros(3 * self.shell.n_nodes)
        u[self.dof_index >= 0] = self._lu.solve(rhs)
        return u.reshape(-1, 3)

    def solve_many(self, force_n: np.ndarray) -> np.ndarray:
        """Nodal displacements (m, n_nodes, 3) [mm] under m load cases (m, n_nodes, 3) [N],
        all through one call of the factorisation (many right-hand sides, BLAS-3); forces on
        constrained dofs are ignored, as in ``solve``."""
        if self.circulant is not None:
            return self.circulant.solve_nodal(force_n)
        f = np.asarray(force_n, dtype=np.float64).reshape(len(force_n), -1)
        free = self.dof_index >= 0
        u = np.zeros_like(f)
        if len(f):
            u[:, free] = self._lu.solve(np.asfortranarray(f[:, free].T)).T
        return u.reshape(len(f), -1, 3)

    def solve_surface_normal(self, force_n: np.ndarray, normals: np.ndarray) -> np.ndarray:
        """Nodal displacements (n_nodes, m, 3) [mm], node-major, under m sets of normal forces
        P_i n_i on the bearing surface (layer 0): force_n (m, n_surf) [N], normals (n_surf, 3).
        The circulant back end takes them into its harmonics directly
        (``CirculantShell.solve_surface_normal``); the sparse ones solve the nodal loads."""
        p = np.asarray(force_n, dtype=np.float64)
        if self.circulant is not None:
            return self.circulant.solve_surface_normal(p, normals)
        f = np.zeros((len(p), self.shell.n_nodes, 3))
        f[:, : p.shape[1]] = p[:, :, None] * normals[None, :, :]
        return np.ascontiguousarray(self.solve_many(f).transpose(1, 0, 2))

    def normal_compliance(
        self,
        row_nodes: np.ndarray,
        row_normals: np.ndarray,
        col_nodes: np.ndarray,
        col_normals: np.ndarray,
        block: int = 128,
    ) -> np.ndarray:
        """G[r, c] = n_r . u_r under a unit force n_c on node c [mm/N].

        Args:
            row_nodes, row_normals: nodes (global indices) and unit normals where the normal
                displacement is read.
            col_nodes, col_normals: nodes and unit normals where a unit force is applied.
            block: right-hand sides per triangular solve (memory vs BLAS-3 efficiency; at
                0.5 mm 128 takes ~33 ms per column, 256 ~43, 32 ~39).

        Returns:
            (len(row_nodes), len(col_nodes)) compliance [mm/N].
        """
        idx = self.dof_index
        row_dofs = idx[3 * row_nodes[:, None] + np.arange(3)]  # (nr, 3)
        col_dofs = idx[3 * col_nodes[:, None] + np.arange(3)]
        if np.any(row_dofs < 0) or np.any(col_dofs < 0):
            raise ValueError("compliance asked at a constrained dof")
        out = np.empty((len(row_nodes), len(col_nodes)))
        for s in range(0, len(col_nodes), block):
            cs = slice(s, min(s + block, len(col_nodes)))
            nb = cs.stop - cs.start
            rhs = np.zeros((self.n_free, nb), order="F")
            for i in range(3):
                rhs[col_dofs[cs, i], np.arange(nb)] = col_normals[cs, i]
            u = self._lu.solve(rhs)
            out[:, cs] = np.einsum("rib,ri->rb", u[row_dofs], row_normals)
        return out
