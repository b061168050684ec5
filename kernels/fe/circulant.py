"""The shell of revolution solved harmonic by harmonic: K^-1 and the surface compliance of a
revolved hex mesh through the discrete Fourier transform in azimuth (NumPy/SciPy, docs/fe.md).

The revolved layout (``hexmesh.revolved_hemisphere_quads``) maps onto itself under the rotation
by 2 pi / M about the pole axis, node (k, r, a) -> (k, r, a + 1); so do the trilinear element
stiffness, the bonded outer surface and the rim. With every ring node's displacement written in
its own cylindrical frame (e_rho, e_phi, e_z) at the azimuth phi_a = 2 pi a / M, the stiffness of
the ring nodes is block circulant,

    K[(a, i), (b, j)] = C_ij(b - a),   C(d) = 0 unless d in {-1, 0, 1},

(i, j: the meridional dofs (ring, layer, component)), and the discrete Fourier transform in a
splits it into one Hermitian band matrix per harmonic m = 0 .. M/2,

    K_m = C(0) + C(1) w^m + C(-1) w^-m,   w = exp(2 pi i / M),

of the size of one meridian (rings x layers x 3 dofs, bandwidth ~ 3 (layers + 1)). The nodes on
the pole axis (one per layer, the wedges' shared edge) are fixed points of the rotation; they
are eliminated through their Schur complement S = K_aa - B^T A^-1 B, which takes as many ring
solves as the axis has free dofs (3 per layer). Everything is exact: the harmonics are the
same linear algebra as K^-1 (tests compare with SuperLU to round-off); what changes is the
cost. Only the elements of one sector (and the pole's wedges) are integrated; a solve costs
M log M per meridional dof plus one band solve per harmonic; and the normal compliance of
the bearing surface is one rings x rings matrix per harmonic,

    G_m = N^T K_m^-1 N,   (G P)_r(a) = irfft_a( sum_s G_m[r, s] rfft_a(P_s) ),

which is real by the mirror symmetry phi -> -phi (the normal has no e_phi part), plus a rank
n_axis correction for the axis. A product with the whole compliance of 8101 nodes (0.5 mm)
costs ~0.2 Mflop per load case against 66 Mflop for a dense matrix.

Reference: Zienkiewicz & Taylor, The Finite Element Method, vol. 1 (2000), §9.6 (solids of
revolution under non-symmetric loads); Davis, Circulant Matrices (1979), ch. 5.
"""

from __future__ import annotations

import numpy as np
import scipy.fft as sfft
import scipy.linalg as sla

from .elasticity import element_stiffness_values
from .hexmesh import HexShellMesh
from .threads import MAX_THREADS, cores, one_blas_thread, pool

#: threads of the inverse FFT of the volume solves (SciPy's pocketfft; -1: every core)
_FFT_WORKERS = -1

#: the band solves of the harmonics run in threads (groups of harmonics, ``threads.pool``)
#: with at least this many right-hand sides (below, the threads cost more than they save)
_THREAD_MIN_RHS = 8


def _harmonic_groups(harmonics: int, nrhs: int) -> list[slice]:
    """The harmonics split into one contiguous group per thread (one group: no threads)."""
    n = min(cores(), MAX_THREADS, harmonics) if nrhs >= _THREAD_MIN_RHS else 1
    edges = np.linspace(0, harmonics, n + 1).round().astype(int)
    return [slice(int(a), int(b)) for a, b in zip(edges[:-1], edges[1:], strict=True)]


def _low_harmonic_inner(a_hat: np.ndarray, x_hat: np.ndarray, azimuthal: int) -> np.ndarray:
    """A^T X summed over the M azimuths, from harmonics 0 and 1 of the rfft (Parseval), for an
    A of those harmonics alone (the axis terms, ``_check_low_harmonics``): a_hat (n, 2, p),
    x_hat (n, >= 2, k) complex -> (p, k) = (Re A^_0^T X^_0 + 2 Re(A^_1^H X^_1)) / M."""
    a0, a1, x0, x1 = a_hat[:, 0], a_hat[:, 1], x_hat[:, 0], x_hat[:, 1]
    return (a0.real.T @ x0.real + 2.0 * (a1.real.T @ x1.real + a1.imag.T @ x1.imag)) / azimuthal


class NotRevolvedError(ValueError):
    """The mesh or its constraints are not invariant under the rotations about the pole axis."""


def _check_low_harmonics(azimuthal: int, *spectra: np.ndarray, what: str) -> None:
    """Refuse an axis term with azimuthal harmonics above 1 (rfft spectra, harmonic axis
    first): the products on harmonics 0 and 1 alone would then be wrong. A revolved mesh has
    none above round-off (the pole's forces load its rings as cos, sin phi and uniformly)."""
    high = max(
        float(np.abs(h[2:]).max(initial=0.0)) / max(float(np.abs(h).max(initial=0.0)), 1e-300)
        for h in spectra
    )
    if azimuthal < 3 or high > 1e-12:
        raise NotRevolvedError(f"{what} is not of azimuthal harmonics 0 and 1 ({high:.2g})")


class CirculantShell:
    """Factorised stiffness of a revolved ``HexShellMesh`` (``hexmesh.revolved_hemisphere_quads``).

    Args:
        shell: the mesh (``shell.revolved``).
        elastic_modulus_mpa, poisson_ratio: isotropic elasticity [MPa], [-].
        fixed_dofs: (3 n_nodes,) bool, constrained Cartesian dofs. On every ring they must be
            the same at each azimuth, with x fixed exactly where y is (so that the constraint
            holds in the cylindrical frame): the bonded outer layer, u_z = 0 on the rim.

    Attributes:
        n_free: free dofs [-]; harmonics: M // 2 + 1 [-]; bandwidth: of the K_m [-];
        nnz: stored factor entries (band factors, the axis coupling) [-].

    Raises:
        NotRevolvedError: the mesh is not revolved or the constraints break the symmetry.
    """

    def __init__(
        self,
        shell: HexShellMesh,
        elastic_modulus_mpa: float,
        poisson_ratio: float,
        fixed_dofs: np.ndarray,
    ):
        if not shell.revolved:
            raise NotRevolvedError("the circulant solver needs the revolved mesh layout")
        self.shell = shell
        m_az, rings, n_layer = shell.azimuthal, shell.rings, shell.layers + 1
        self._m, self._rings, self._n_layer = m_az, rings, n_layer
        fixed = np.asarray(fixed_dofs, bool).reshape(n_layer, shell.n_surf, 3)
        ring_fixed = fixed[:, 1:].reshape(n_layer, rings, m_az, 3)
        if (
            not (ring_fixed == ring_fixed[:, :, :1]).all()
            or not (ring_fixed[..., 0] == ring_fixed[..., 1]).all()
        ):
            raise NotRevolvedError("the constraints are not the same around every ring")
        # meridional dofs (ring r, layer k, component rho/phi/z), ring-major: a band matrix
        mer = np.full((rings, n_layer, 3), -1, dtype=np.int64)
        free_mer = ~ring_fixed[:, :, 0, :].transpose(1, 0, 2)  # (rings, layers, 3)
        mer[free_mer] = np.arange(int(free_mer.sum()))
        self._mer = mer
        self._mer_free = np.flatnonzero(mer.ravel() >= 0)  # (ring, layer, comp) positions
        self.n_mer = int(free_mer.sum())
        axis = np.full((n_layer, 3), -1, dtype=np.int64)
        free_ax = ~fixed[:, 0]
        axis[free_ax] = np.arange(int(free_ax.sum()))
        self._axis = axis
        self.n_axis = int(free_ax.sum())
        self.n_free = int((~fixed).sum())
        self._free = ~fixed.ravel()  # node-major Cartesian dofs, as ShellStiffness numbers them
        phi = 2.0 * np.pi * np.arange(m_az) / m_az
        self._cos, self._sin = np.cos(phi), np.sin(phi)

        c_blocks, b_axis, c_axis = self._sector_blocks(
            elastic_modulus_mpa, poisson_ratio, shell.points_mm, shell.hexes
        )
        self.harmonics = m_az // 2 + 1
        self._factor_harmonics(c_blocks)
        # the axis: Z = A^-1 B (ring solves, one per axis dof), S = K_aa - B^T Z
        z_axis = self._ring_solve(b_axis) if self.n_axis else b_axis
        s = c_axis - b_axis.reshape(-1, self.n_axis).T @ z_axis.reshape(-1, self.n_axis)
        self._s = sla.cho_factor(0.5 * (s + s.T)) if self.n_axis else None
        self._z = z_axis  # (M, n_mer, n_axis)
        # the axis forces load the rings as harmonics 0 and 1 only (cos/sin phi for x, y;
        # uniform for z), so B and Z = A^-1 B act on those harmonics alone (``_solve_parts``)
        self._bz_hat = None
        if self.n_axis:
            b_hat, z_hat = np.fft.rfft(b_axis, axis=0), np.fft.rfft(z_axis, axis=0)
            _check_low_harmonics(m_az, b_hat, z_hat, what="the axis coupling")
            # (n_mer, 2, n_axis): the meridional dofs first, as the solves' harmonic arrays
            self._bz_hat = (b_hat[:2].swapaxes(0, 1).copy(), z_hat[:2].swapaxes(0, 1).copy())
        self.nnz = int(self._bands.size + self._d_inv.size + self._c_blocks.size + b_axis.size)

    # ------------------------------------------------------------------ set-up
    def _sector_blocks(self, e_mpa, nu, points, hexes):
        """C(-1), C(0), C(1) from the elements of sector 0; B and K_aa from the pole's wedges."""
        sh, m_az, rings = self.shell, self._m, self._rings
        n_quads = len(sh.quads)
        layers = sh.layers
        # quads: the cap's M wedges first, then M per band between rings r and r + 1
        sector0 = np.concatenate([[0], m_az * np.arange(1, rings)])
        pole = np.arange(m_az)
        per_layer = np.arange(layers)[:, None] * n_quads
        sel0 = (per_layer + sector0[None, :]).ravel()
        selp = (per_layer + pole[None, :]).ravel()
        sel = np.concatenate([sel0, selp])
        ke = element_stiffness_values(points, hexes[sel], e_mpa, nu).reshape(len(sel), 8, 3, 8, 3)
        nodes = hexes[sel]
        k_layer, j = np.divmod(nodes, sh.n_surf)
        on_axis = j == 0
        rr, aa = np.divmod(np.maximum(j - 1, 0), m_az)
        # rotation of each element node into its cylindrical frame (identity on the axis)
        c = np.where(on_axis, 1.0, self._cos[aa])
        s = np.where(on_axis, 0.0, self._sin[aa])
        q = np.zeros(nodes.shape + (3, 3))
        q[..., 0, 0], q[..., 0, 1], q[..., 1, 0], q[..., 1, 1] = c, -s, s, c
        q[..., 2, 2] = 1.0
        kl = np.einsum("epji,epjqk,eqkl->epiql", q, ke, q)  # Q^T K Q per node pair
        # dof numbers: meridional (ring nodes) and axis
        mer = np.where(on_axis[..., None], -1, self._mer[rr, k_layer])  # (e, 8, 3)
        ax = np.where(on_axis[..., None], self._axis[k_layer], -1)
        n0 = len(sel0)
        n_mer, n_ax = self.n_mer, self.n_axis
        c_blocks = np.zeros((3, n_mer, n_mer))
        # ring-ring pairs of sector 0: C(d), d = a_q - a_p in {-1, 0, 1}
        e_, p_, ci, q_, cj = np.nonzero(
            (mer[:n0, :, :, None, None] >= 0) & (mer[:n0, None, None, :, :] >= 0)
        )
        d = aa[:n0][e_, q_] - aa[:n0][e_, p_]
        d = np.where(d > 1, d - m_az, np.where(d < -1, d + m_az, d))
        np.add.at(
            c_blocks,
            (d + 1, mer[:n0][e_, p_, ci], mer[:n0][e_, q_, cj]),
            kl[:n0][e_, p_, ci, q_, cj],
        )
        # the pole's wedges: ring-axis coupling B (rows at each azimuth) and K_aa
        b_axis = np.zeros((m_az, n_mer, n_ax))
        c_axis = np.zeros((n_ax, n_ax))
        mp, axp, klp, ap = mer[n0:], ax[n0:], kl[n0:], aa[n0:]
        e_, p_, ci, q_, cj = np.nonzero((mp[:, :, :, None, None] >= 0) & (axp[:, None, None] >= 0))
        np.add.at(
            b_axis,
            (ap[e_, p_], mp[e_, p_, ci], axp[e_, q_, cj]),
            klp[e_, p_, ci, q_, cj],
        )
        e_, p_, ci, q_, cj = np.nonzero((axp[:, :, :, None, None] >= 0) & (axp[:, None, None] >= 0))
        np.add.at(c_axis, (axp[e_, p_, ci], axp[e_, q_, cj]), klp[e_, p_, ci, q_, cj])
        return c_blocks, b_axis, 0.5 * (c_axis + c_axis.T)

    def _factor_harmonics(self, c_blocks: np.ndarray) -> None:
        """Band Cholesky factors (upper storage) of the real K'_m = D^H K_m D, m = 0 .. M/2.

        D = diag(1, i, 1) on the (rho, phi, z) components: by the mirror phi -> -phi the
        rho-phi and phi-z entries of K_m are imaginary and the others real, so D makes K_m
        real symmetric (a real band Cholesky, ~4x fewer flops than the complex one)."""
        rows, cols = np.nonzero(np.abs(c_blocks).sum(axis=0))
        self.bandwidth = u = int(np.max(np.abs(rows - cols))) if len(rows) else 0
        n = self.n_mer
        w = np.exp(2j * np.pi * np.arange(self.harmonics) / self._m)
        comp = np.zeros(n, dtype=np.int64)
        for axis in range(3):
            comp[self._mer[..., axis][self._mer[..., axis] >= 0]] = axis
        self._phi_rows = comp == 1  # the e_phi rows, where D = diag(1, i, 1) is i
        phase = np.where(self._phi_rows, 1j, 1.0)
        upper = rows <= cols
        r, c = rows[upper], cols[upper]
        turn = np.conj(phase[r]) * phase[c]
        bands = np.zeros((self.harmonics, u + 1, n))
        imag = 0.0
        for m in range(self.harmonics):
            km = (c_blocks[1, r, c] + c_blocks[2, r, c] * w[m] + c_blocks[0, r, c] / w[m]) * turn
            imag = max(imag, float(np.abs(km.imag).max() / max(np.abs(km.real).max(), 1e-300)))
            bands[m, u + r - c, c] = km.real
        if imag > 1e-10:
            raise NotRevolvedError(f"the harmonic stiffness is not mirror symmetric ({imag:.2g})")
        for m in range(self.harmonics):
            bands[m] = sla.cholesky_banded(bands[m], lower=False, check_finite=False)
        self._bands = bands
        self._block_factors()

    def _block_factors(self) -> None:
        """The band factors U_m as block bidiagonal matrices, for solves batched over the
        harmonics: with blocks of b = bandwidth rows, U_m = blockdiag(D_I) + blocksuper(C_I)
        (U[i, j] = 0 for j - i > b), stored as D_I^-1 and C_I, (blocks, harmonics, b, b)
        each (padding rows: identity). ``_block_solve`` then costs two batched b x b matrix
        products per block and direction, all harmonics in one BLAS call each."""
        u, n, n_h = self.bandwidth, self.n_mer, self.harmonics
        b = max(u, 1)
        nb = -(-n // b)
        d_blocks = np.zeros((nb, n_h, b, b))
        c_blocks = np.zeros((max(nb - 1, 0), n_h, b, b))
        d, j = (a.ravel() for a in np.meshgrid(np.arange(u + 1), np.arange(n), indexing="ij"))
        keep = j >= d
        d, j = d[keep], j[keep]
        i = j - d  # band storage: bands[m, u - d, j] = U_m[j - d, j]
        same = i // b == j // b
        for sel, out in ((same, d_blocks), (~same, c_blocks)):
            out[i[sel] // b, :, i[sel] % b, j[sel] % b] = self._bands[:, u - d[sel], j[sel]].T
        pad = np.arange(n - (nb - 1) * b, b)
        d_blocks[nb - 1, :, pad, pad] = 1.0
        self._block = b
        self._d_inv = np.linalg.inv(d_blocks)
        self._c_blocks = c_blocks

    def _block_solve(self, g: np.ndarray) -> np.ndarray:
        """U_m^-1 U_m^-T g_m = K'_m^-1 g_m, in place, for g (blocks x b, harmonics, nrhs) real:
        the meridional dofs first (padded to whole blocks, padding rows zero), harmonics next.
        The harmonics are independent: groups of them go to threads (NumPy's matrix products
        release the GIL), 46 -> 33 ms for 16 load cases at 0.5 mm on 2 cores."""
        groups = _harmonic_groups(self.harmonics, g.shape[2])
        if len(groups) == 1:
            return self._block_solve_part(g, self._d_inv, self._c_blocks)
        parts = [np.ascontiguousarray(g[:, h]) for h in groups]
        with one_blas_thread():  # the threads are the parallelism
            done = list(
                pool().map(
                    lambda part, h: self._block_solve_part(
                        part, self._d_inv[:, h], self._c_blocks[:, h]
                    ),
                    parts,
                    groups,
                )
            )
        for h, part in zip(groups, done, strict=True):
            g[:, h] = part
        return g

    def _block_solve_part(self, g: np.ndarray, d_inv: np.ndarray, c_blk: np.ndarray):
        """``_block_solve`` on the harmonics of g (contiguous) with their block factors."""
        b, nb = self._block, len(d_inv)
        z = g.reshape(nb, b, g.shape[1], g.shape[2]).swapaxes(1, 2)  # (block, harmonic, b, nrhs)
        d_inv_t, c_t = d_inv.swapaxes(-1, -2), c_blk.swapaxes(-1, -2)
        z[0] = d_inv_t[0] @ z[0]  # U^T z = f: D_I^T z_I = f_I - C_{I-1}^T z_{I-1}
        for blk in range(1, nb):
            z[blk] = d_inv_t[blk] @ (z[blk] - c_t[blk - 1] @ z[blk - 1])
        z[nb - 1] = d_inv[nb - 1] @ z[nb - 1]  # U x = z: D_I x_I = z_I - C_I x_{I+1}
        for blk in range(nb - 2, -1, -1):
            z[blk] = d_inv[blk] @ (z[blk] - c_blk[blk] @ z[blk + 1])
        return g

    # ------------------------------------------------------------------ solves
    def _stacked(self, k: int) -> np.ndarray:
        """Zeros (blocks x b, harmonics, 2k): the real and imaginary right-hand sides of k
        complex ones, side by side, as ``_block_solve`` takes them."""
        return np.zeros((len(self._d_inv) * self._block, self.harmonics, 2 * k))

    def _unstack(self, g: np.ndarray) -> np.ndarray:
        """K_m^-1 f_m (n_mer, harmonics, k) complex from the solved ``_stacked`` g: the real
        and imaginary halves put together and D applied (e_phi rows times i)."""
        n, k = self.n_mer, g.shape[2] // 2
        out = np.empty((n, self.harmonics, k), dtype=np.complex128)
        out.real, out.imag = g[:n, :, :k], g[:n, :, k:]
        phi = self._phi_rows
        out[phi] = 1j * out[phi]
        return out

    def _harmonic_solve(self, f_hat: np.ndarray) -> np.ndarray:
        """K_m^-1 f_m = D K'_m^-1 D^H f_m for every harmonic: f_hat (n_mer, harmonics, nrhs)
        complex; real and imaginary parts go through the real factor together."""
        n, k = self.n_mer, f_hat.shape[2]
        g = self._stacked(k)
        g[:n, :, :k], g[:n, :, k:] = f_hat.real, f_hat.imag
        phi = np.flatnonzero(self._phi_rows)  # D^H: e_phi rows times -i
        g[phi, :, :k], g[phi, :, k:] = f_hat.imag[phi], -f_hat.real[phi]
        return self._unstack(self._block_solve(g))

    def _ring_solve(self, f: np.ndarray) -> np.ndarray:
        """A^-1 f for ring loads f (M, n_mer, nrhs) in the cylindrical frames (axis held)."""
        f_hat = np.fft.rfft(f, axis=0).transpose(1, 0, 2)
        return np.fft.irfft(self._harmonic_solve(f_hat), n=self._m, axis=1).transpose(1, 0, 2)

    def solve(self, rhs: np.ndarray) -> np.ndarray:
        """K^-1 rhs for free-dof vectors rhs (n_free,) or (n_free, nrhs), in the Cartesian dofs
        of ``ShellStiffness`` (node-major, x y z, constrained dofs left out)."""
        rhs = np.asarray(rhs, dtype=np.float64)
        rhs2 = rhs[:, None] if rhs.ndim == 1 else rhs
        full = np.zeros((rhs2.shape[1], 3 * self.shell.n_nodes))
        full[:, self._free] = rhs2.T
        out = self.solve_nodal(full.reshape(len(full), -1, 3)).reshape(len(full), -1)
        out = out[:, self._free].T
        return out[:, 0] if rhs.ndim == 1 else out

    def _axis_parts(self, y_hat: np.ndarray, f_axis: np.ndarray) -> np.ndarray:
        """The axis through its Schur complement, given the ring solve y_hat = A^-1 f_ring
        (n_mer, harmonics, k) with the axis held: x_axis (n_axis, k), and y_hat corrected by
        -Z x_axis, in place. The axis couples to harmonics 0 and 1 only (B^T y by
        ``_low_harmonic_inner``; Z x enters y^_0 and y^_1)."""
        if self._bz_hat is None:
            return f_axis
        b_hat, z_hat = self._bz_hat
        x_axis = sla.cho_solve(self._s, f_axis - _low_harmonic_inner(b_hat, y_hat, self._m))
        y_hat[:, 0] -= z_hat[:, 0] @ x_axis
        y_hat[:, 1] -= z_hat[:, 1] @ x_axis
        return x_axis

    def solve_nodal(self, force_n: np.ndarray) -> np.ndarray:
        """K^-1 f for m nodal load cases (m, n_nodes, 3) [N] -> (m, n_nodes, 3) [mm], as
        ``solve`` (forces on constrained dofs ignored, zero displacement there) but straight
        from and to nodal arrays: the rotation into the cylindrical frames and back is done
        on the ring nodes' views, with no detour through free-dof vectors."""
        f = np.asarray(force_n, dtype=np.float64)
        m = len(f)
        if m == 0:
            return np.zeros((0, self.shell.n_nodes, 3))
        m_az, rings, n_layer, n_surf = self._m, self._rings, self._n_layer, self.shell.n_surf
        cs, sn = self._cos, self._sin
        f = f.reshape(m, n_layer, n_surf, 3)
        ring = f[:, :, 1:].reshape(m, n_layer, rings, m_az, 3)
        loc = np.empty((m_az, rings, n_layer, 3, m))
        loc[..., 0, :] = (cs * ring[..., 0] + sn * ring[..., 1]).transpose(3, 2, 1, 0)
        loc[..., 1, :] = (cs * ring[..., 1] - sn * ring[..., 0]).transpose(3, 2, 1, 0)
        loc[..., 2, :] = ring[..., 2].transpose(3, 2, 1, 0)
        f_ring = loc.reshape(m_az, -1, m)[:, self._mer_free]
        f_axis = f[:, :, 0].transpose(1, 2, 0)[self._axis >= 0]
        y_hat = self._harmonic_solve(sfft.rfft(f_ring, axis=0).transpose(1, 0, 2))
        return self._nodal(y_hat, self._axis_parts(y_hat, f_axis))

    def solve_surface_normal(self, force_n: np.ndarray, normals: np.ndarray) -> np.ndarray:
        """K^-1 f for m sets of normal forces on the bearing surface, f_i = P_i n_i at the
        layer-0 nodes: P (m, n_surf) [N], normals (n_surf, 3) as ``surface_compliance`` takes
        them -> (n_nodes, m, 3) [mm], node-major (the fields of the plasticity check). Equal to
        ``solve_nodal`` of those forces; the load goes into the harmonics straight from the
        rings' rfft (no volume arrays on the way in), and with no e_phi part it needs no D^H."""
        p = np.asarray(force_n, dtype=np.float64)
        m = len(p)
        if m == 0:
            return np.zeros((self.shell.n_nodes, 0, 3))
        nloc = self._ring_normals(normals)
        rows = self._mer[:, 0]  # (rings, 3), all free (``_ring_normals`` checks)
        p_hat = sfft.rfft(p[:, 1:].reshape(m, self._rings, self._m), axis=2)  # (m, ring, H)
        g = self._stacked(m)
        for c in (0, 2):  # rho and z: the normal has no e_phi part
            part = p_hat.transpose(1, 2, 0) * nloc[:, c, None, None]  # (ring, H, m)
            g[rows[:, c], :, :m], g[rows[:, c], :, m:] = part.real, part.imag
        y_hat = self._unstack(self._block_solve(g))
        f_axis = np.zeros((self._n_layer, 3, m))
        f_axis[0] = normals[0][:, None] * p[:, 0][None, :]
        x_axis = self._axis_parts(y_hat, f_axis[self._axis >= 0])
        return self._nodal(y_hat, x_axis, node_major=True)

    def _nodal(self, y_hat: np.ndarray, x_axis: np.ndarray, node_major: bool = False):
        """Cartesian nodal displacements [mm] from the ring harmonics y_hat (n_mer, harmonics,
        m) and the axis dofs x_axis (n_axis, m): (m, n_nodes, 3), or with ``node_major``
        (n_nodes, m, 3), the cheaper one to make (the load cases stay the inner axis)."""
        m_az, rings, n_layer, n_surf = self._m, self._rings, self._n_layer, self.shell.n_surf
        m = y_hat.shape[2]
        loc = np.zeros((rings * n_layer * 3, m_az, m))
        loc[self._mer_free] = sfft.irfft(y_hat, n=m_az, axis=1, workers=_FFT_WORKERS)
        loc = loc.reshape(rings, n_layer, 3, m_az, m)
        axis = np.zeros((n_layer, 3, m))
        axis[self._axis >= 0] = x_axis
        if node_major:  # (layer, node, case, xyz); rotations broadcast over the cases
            out = np.empty((n_layer, n_surf, m, 3))
            ring = out[:, 1:].reshape(n_layer, rings, m_az, m, 3)
            ux, uy, uz = (loc[:, :, c].transpose(1, 0, 2, 3) for c in range(3))
            cs, sn = self._cos[:, None], self._sin[:, None]
            out[:, 0] = axis.transpose(0, 2, 1)
        else:  # (case, layer, node, xyz)
            out = np.empty((m, n_layer, n_surf, 3))
            ring = out[:, :, 1:].reshape(m, n_layer, rings, m_az, 3)
            ux, uy, uz = (loc[:, :, c].transpose(3, 1, 0, 2) for c in range(3))
            cs, sn = self._cos, self._sin
            out[:, :, 0] = axis.transpose(2, 0, 1)
        ring[..., 0] = cs * ux - sn * uy
        ring[..., 1] = sn * ux + cs * uy
        ring[..., 2] = uz
        return out.reshape(-1, m, 3) if node_major else out.reshape(m, -1, 3)

    def _ring_normals(self, normals: np.ndarray) -> np.ndarray:
        """(rings, 3) the layer-0 normals in each ring's cylindrical frame, checked to be the
        same at every azimuth and to sit on free dofs."""
        rings, m_az = self._rings, self._m
        n_ring = normals[1:].reshape(rings, m_az, 3)
        loc = np.stack(
            [
                self._cos * n_ring[..., 0] + self._sin * n_ring[..., 1],
                -self._sin * n_ring[..., 0] + self._cos * n_ring[..., 1],
                n_ring[..., 2],
            ],
            axis=-1,
        )  # (ring, a, 3)
        if not np.allclose(loc, loc[:, :1], rtol=0.0, atol=1e-12):
            raise NotRevolvedError("the surface normals are not the same around every ring")
        if np.any(self._mer[:, 0] < 0) or np.any(self._axis[0] < 0):
            raise NotRevolvedError("the bearing surface has constrained dofs")
        return loc[:, 0]

    # ------------------------------------------------------------------ surface
    def surface_compliance(self, normals: np.ndarray) -> SurfaceCompliance:
        """The normal compliance of the bearing surface (layer 0) as a ``SurfaceCompliance``.

        Args:
            normals: (n_surf, 3) unit normals of the layer-0 nodes; the normal of ring r must be
                the same in its cylindrical frame at every azimuth (radial ones are).
        """
        rings, m_az = self._rings, self._m
        nloc = self._ring_normals(normals)  # (ring, 3)
        n_hat = np.zeros((self.n_mer, rings))
        for c in range(3):
            n_hat[self._mer[:, 0, c], np.arange(rings)] = nloc[:, c]
        # D^H N = N (the normal has no e_phi part), so G_m = N^T K'_m^-1 N = W^T W with
        # U^T W = N (K'_m = U^T U): one band triangular solve and a Gram product per harmonic
        g_m = np.empty((self.harmonics, rings, rings))
        for m in range(self.harmonics):
            w_m, info = sla.lapack.dtbtrs(self._bands[m], n_hat, uplo="U", trans="T")
            if info != 0:
                raise np.linalg.LinAlgError(f"band triangular solve failed (info {info})")
            g_m[m] = w_m.T @ w_m
        # the axis: normal components of Z at the surface rings, and the pole's own dof
        y = np.einsum("ri,arix->rax", nloc, self._surface_rows(self._z))  # (ring, a, n_axis)
        pole_vec = np.zeros(self.n_axis)  # the pole's normal in the Cartesian axis dofs
        pole_vec[self._axis[0]] = normals[0]
        s_inv = sla.cho_solve(self._s, np.eye(self.n_axis)) if self.n_axis else np.zeros((0, 0))
        return SurfaceCompliance(g_m, y.reshape(rings * m_az, -1), pole_vec, s_inv, m_az)

    def _surface_rows(self, x_ring: np.ndarray) -> np.ndarray:
        """(M, n_mer, n) ring vectors -> (M, rings, 3, n) at layer 0 (cylindrical frames)."""
        idx = self._mer[:, 0]  # (rings, 3)
        return x_ring[:, idx]


class SurfaceCompliance:
    """Normal compliance of the revolved bearing surface [mm/N] as an operator (``apply``).

    Surface node 0 is the pole, node 1 + r M + a is ring r at azimuth a. With P_0 the pole's
    force and P_r the ring forces [N], the normal displacements are

        x = S^-1 (p P_0 - Y^T P_ring),
        w_ring = G_circ P_ring - Y x,   w_0 = p . x,

    where G_circ is the block circulant compliance with the axis held (one real rings x rings
    matrix per harmonic), Y (rings M, n_axis) the ring normal displacements under unit axis
    forces with the axis held, S the axis Schur complement and p the pole's normal in the axis
    dofs. Memory: harmonics x rings^2 + rings M n_axis numbers.
    """

    def __init__(self, g_m, y, pole, s_inv, azimuthal):
        self.g_m = np.ascontiguousarray(g_m)
        self.g_m32 = self.g_m.astype(np.float32)
        self.y = np.ascontiguousarray(y)
        self.pole = pole
        self.s_inv = s_inv
        self.azimuthal = azimuthal
        self.rings = g_m.shape[1]
        self.n_nodes = 1 + self.rings * azimuthal
        # The axis forces (x, y, z at the pole) load each ring as cos/sin phi (x, y) and
        # uniformly (z): Y has azimuthal harmonics 0 and 1 only, so its two products act on
        # those harmonics of the rfft the circulant product computes anyway (Parseval).
        self._y_hat = None
        if len(pole):
            y_hat = np.fft.rfft(self.y.reshape(self.rings, azimuthal, -1), axis=1)
            _check_low_harmonics(azimuthal, y_hat.swapaxes(0, 1), what="the axis compliance")
            self._y_hat = np.ascontiguousarray(y_hat[:, :2])

    @property
    def nbytes(self) -> int:
        return int(self.g_m.nbytes + self.g_m32.nbytes + self.y.nbytes + self.s_inv.nbytes)

    def apply(self, force: np.ndarray, single: bool = False) -> np.ndarray:
        """w = G P for force (n_nodes, n_cases) [N] -> (n_nodes, n_cases) [mm].

        ``single``: the harmonic products in float32 (for the CG's step lengths)."""
        return self._circulant(self.g_m32 if single else self.g_m, force)

    def _circulant(self, blocks: np.ndarray, x: np.ndarray) -> np.ndarray:
        """The block circulant product on the rings: irfft(blocks_m rfft(x_ring)). The
        harmonics' real and imaginary parts are the interleaved columns of one real batched
        matrix product (views, no copies).

        The axis term (where the pole has free dofs) on harmonics 0 and 1 (``_y_hat``): with
        f^ = rfft(P_ring), Y^T P_ring by ``_low_harmonic_inner``, and Y x adds Y^_m x to the
        harmonics m = 0, 1 of w before the irfft."""
        n_t = x.shape[1]
        rings, m_az = self.rings, self.azimuthal
        real = blocks.dtype  # float32 blocks: the transforms in single precision too
        complex_ = np.result_type(real, np.complex64)
        ring_x = x[1:].reshape(rings, m_az, n_t).astype(real, copy=False)
        x_hat = sfft.rfft(ring_x, axis=1)  # (ring, H, n_t)
        stacked = np.ascontiguousarray(x_hat.transpose(1, 0, 2)).view(real)
        w_hat = np.matmul(blocks, stacked).view(complex_).transpose(1, 0, 2)
        out = np.empty((self.n_nodes, n_t))
        out[0] = 0.0
        if self._y_hat is not None:  # (ring, 2, n_axis)
            proj = _low_harmonic_inner(self._y_hat, x_hat, m_az)
            a = self.s_inv @ (self.pole[:, None] * x[0][None, :] - proj)
            w_hat[:, 0] -= self._y_hat[:, 0] @ a
            w_hat[:, 1] -= self._y_hat[:, 1] @ a
            out[0] = self.pole @ a
        out[1:] = sfft.irfft(w_hat, n=m_az, axis=1).reshape(-1, n_t)
        return out

    def diagonal(self) -> np.ndarray:
        """G_ii (n_nodes,) [mm/N]: the circulant part's d = 0 term plus the axis correction."""
        ring = np.fft.irfft(np.einsum("mrr->mr", self.g_m), n=self.azimuthal, axis=0)[0]
        out = np.empty(self.n_nodes)
        out[1:] = np.repeat(ring, self.azimuthal)
        if len(self.pole):
            out[1:] += np.einsum("ix,xy,iy->i", self.y, self.s_inv, self.y)
            out[0] = self.pole @ self.s_inv @ self.pole
        return out

    def dense(self) -> np.ndarray:
        """The whole matrix (n_nodes, n_nodes) [mm/N] (tests and small meshes only)."""
        return self.apply(np.eye(self.n_nodes))
