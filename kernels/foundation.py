"""The elastic-foundation contact model (docs/model.md §6.2-6.3).

With head-centre displacement e [mm] (cup frame), node i of unit outward normal n_i, accumulated
wear + creep h_i [mm] and radial clearance c [mm], the linearised gap is

    g_i = c + h_i - e . n_i                                             [mm]

and a bonded layer of thickness d_i [mm] on a rigid backing answers with

    p_i = K_i max(0, -g_i),   K_i = (1 - nu) E / ((1 + nu)(1 - 2 nu) d_i)   [MPa]

(E = 500 MPa, nu = 0.4: constrained modulus 1071 MPa; ``kernels.material``). The displacement e
solves the load balance sum_i p_i A_i n_i = F. It is the minimiser of the convex energy

    Pi(e) = sum_i 1/2 K_i A_i max(0, -g_i)^2 - F . e,

found by damped Newton on the 3 unknowns, all time points of the cycle at once; each Newton step
is one parallel reduction over (time point, node block). Reference: Liu, Fisher & Jin,
Proc IMechE J 226 (2012) 552, DOI 10.1177/1350650112441908; the elastic-foundation form is the
one of their refs. 9/17. The interface it implements is ``kernels.contact.ContactModel``.
"""

from collections.abc import Sequence
from typing import Any

import numpy as np
import taichi as ti

from hipwear.schemas.kernel_inputs import KernelInputs

from .contact_area import combine_area_blocks, positive_fraction
from .cup import build_bearing_mesh
from .errors import ContactSolveError
from .geometry import offset_contact_gap
from .material import constrained_modulus_mpa
from .mesh import BearingMesh
from .runtime import BLOCK, REAL, Scalars, ScalarsKN, Triangles, Vectors
from .state import CupState, small_vectors_from_numpy, small_vectors_to_numpy

N_SUMS = 10  # force (3), Hessian (6: xx yy zz xy xz yz), energy (1)


@ti.func
def foundation_stiffness(modulus_mpa: REAL, thickness_mm: REAL) -> REAL:
    """K_i = E_c / d_i, the foundation's pressure per unit overlap at a node [MPa/mm]."""
    return modulus_mpa / thickness_mm


@ti.func
def foundation_overlap(
    e: ti.template(), nv: ti.template(), clearance_mm: REAL, penetration_mm: REAL
) -> REAL:
    """Overlap -g = e . n - c - h of one node at head displacement e [mm]: its contact level
    (> 0 in contact)."""
    return e.dot(nv) - clearance_mm - penetration_mm


@ti.func
def foundation_overlap_pressure(
    e: ti.template(), nv: ti.template(), clearance_mm: REAL, penetration_mm: REAL,
    stiffness_mpa_per_mm: REAL,
):  # fmt: skip
    """(overlap -g [mm], pressure K max(0, -g) [MPa]) of one node at head displacement e, of
    foundation stiffness K (``foundation_stiffness``)."""
    overlap = foundation_overlap(e, nv, clearance_mm, penetration_mm)
    p = 0.0
    if overlap > 0.0:
        p = stiffness_mpa_per_mm * overlap
    return overlap, p


@ti.func
def node_sums(fa: REAL, w: REAL, nv: ti.template(), overlap: REAL):
    """One node's terms of the Newton sums (``N_SUMS``): its force fa n (fa = p A [N]), its
    Hessian weight w n n^T (xx yy zz xy xz yz; w = K A [N/mm]) and its strain energy
    fa overlap / 2 [N mm]. The translated head's sums (``kernels.translation``) start with the
    same ten terms, along its own contact direction."""
    return ti.Vector(
        [
            fa * nv[0],
            fa * nv[1],
            fa * nv[2],
            w * nv[0] * nv[0],
            w * nv[1] * nv[1],
            w * nv[2] * nv[2],
            w * nv[0] * nv[1],
            w * nv[0] * nv[2],
            w * nv[1] * nv[2],
            0.5 * fa * overlap,
        ]
    )


@ti.func
def foundation_block_sums(
    q: ti.i32, b: ti.i32, n_t: ti.i32, n: ti.i32, block: ti.i32, normal_soa: ti.template(),
    stiffness_area: ti.template(), penetration_mm: ti.template(), head_disp_mm: ti.template(),
    clearance_mm: ti.template(),
):  # fmt: skip
    """Force, Hessian and energy sums (``N_SUMS``) of node block b of problem q, in node order.

    Branch-free: a node out of contact adds exact zeros (weight 0), so the sums are those of
    the contact set; the normals are read per component (``normal_soa``, (3, B n)). With
    k_a = K_i A_i on the contact set and 0 off it, the force is k_a (-g) n, the Hessian
    k_a n n^T and the energy k_a g^2 / 2. A branch per node on (B n, 3) normals, with a bound
    that skipped 16-node chunks out of reach, cost 1.15-1.2x more (docs/benchmarks.md, issue
    27, third round): the loop without a branch keeps the pipeline full on every node."""
    d = q // n_t
    e = ti.Vector([head_disp_mm[q, 0], head_disp_mm[q, 1], head_disp_mm[q, 2]], dt=REAL)
    c_d = clearance_mm[d]
    acc = ti.Vector.zero(REAL, N_SUMS)
    for j in range(ti.min(block, n - b * block)):
        i = d * n + b * block + j
        nv = ti.Vector([normal_soa[0, i], normal_soa[1, i], normal_soa[2, i]], dt=REAL)
        overlap = foundation_overlap(e, nv, c_d, penetration_mm[i])
        w = ti.select(overlap > 0.0, stiffness_area[i], 0.0)  # k_a on the contact set
        acc += node_sums(w * overlap, w, nv, overlap)  # w * overlap: p_i A_i
    return acc


@ti.kernel
def prepare_foundation_nodes(
    thickness_mm: Scalars,
    area_mm2: Scalars,
    modulus_mpa: ti.types.ndarray(dtype=REAL, ndim=1),
    stiffness: Scalars,
    stiffness_area: Scalars,
):
    """What every evaluation of one solve reads of the current geometry, once per solve.

    Reads: thickness_mm, area_mm2 (B n); modulus_mpa (B) [MPa].
    Writes: stiffness (B n): K_i = E_c / d_i [MPa/mm] (``foundation_stiffness``);
    stiffness_area (B n): K_i A_i [N/mm], the node's Hessian weight. (Each evaluation divided
    by d_i twice per node and time point before; the values are the same.)
    """
    n = thickness_mm.shape[0] // modulus_mpa.shape[0]
    for i in range(thickness_mm.shape[0]):
        k_i = foundation_stiffness(modulus_mpa[i // n], thickness_mm[i])
        stiffness[i] = k_i
        stiffness_area[i] = k_i * area_mm2[i]


@ti.kernel
def accumulate_foundation_forces(
    normal_soa: ScalarsKN,
    stiffness_area: Scalars,
    penetration_mm: Scalars,
    head_disp_mm: ti.types.ndarray(dtype=REAL, ndim=2),
    active: ti.types.ndarray(dtype=ti.i32, ndim=1),
    clearance_mm: ti.types.ndarray(dtype=REAL, ndim=1),
    block: ti.i32,
    partials: ti.types.ndarray(dtype=REAL, ndim=3),
    sums: ti.types.ndarray(dtype=REAL, ndim=2),
):
    """Sums of the foundation pressure per (design, time point): the Newton evaluation of all
    the problems of a batch in one launch. It writes no nodal field (``write_foundation_fields``
    does, once, at the solution): a batch's (n_t, B n) fields do not fit a cache, and writing
    them at every evaluation made the evaluation memory-bound.

    Each (problem, node block) sums its nodes in order into ``partials``; a second pass adds
    the blocks of each problem in block order. No atomic adds: the sums are the same bits
    whatever the thread count and scheduling (issue 23).

    Reads: normal_soa (3, B n), the unit normals per component; stiffness_area, penetration_mm
    (B n); head_disp_mm (B n_t, 3) [mm]; active (B n_t): problems still iterating (the others
    are skipped and get zero sums); clearance_mm (B) [mm]: each design's own (stiffness_area:
    ``prepare_foundation_nodes``).
    Writes: partials (B n_t, blocks, 10), scratch; sums (B n_t, 10) = force [N], Hessian sum
    K A n n^T [N/mm], strain energy [N mm].
    The NumPy arrays are passed as ndarray arguments, so a Newton step costs one launch and no
    field copies.
    """
    n_t = sums.shape[0] // clearance_mm.shape[0]
    n = normal_soa.shape[1] // clearance_mm.shape[0]  # nodes per design
    n_blocks = partials.shape[1]
    for q, b in ti.ndrange(sums.shape[0], n_blocks):
        if active[q] != 0:
            acc = foundation_block_sums(
                q, b, n_t, n, block, normal_soa, stiffness_area, penetration_mm, head_disp_mm,
                clearance_mm,
            )  # fmt: skip
            for c in ti.static(range(N_SUMS)):
                partials[q, b, c] = acc[c]
    # the fixed-order pass is small: serial, in the launching thread (a parallel offload's
    # thread hand-off cost more than its adds on a shared 2-core machine)
    ti.loop_config(serialize=True)
    for q in range(sums.shape[0]):
        total = ti.Vector.zero(REAL, N_SUMS)
        if active[q] != 0:
            for b in range(n_blocks):
                for c in ti.static(range(N_SUMS)):
                    total[c] += partials[q, b, c]
        for c in ti.static(range(N_SUMS)):
            sums[q, c] = total[c]


@ti.func
def foundation_block_area(
    q: ti.i32, b: ti.i32, n_t: ti.i32, m: ti.i32, block: ti.i32, e: ti.template(),
    clearance_mm: REAL, normal: ti.template(), penetration_mm: ti.template(),
    triangle_area_mm2: ti.template(), triangles: ti.template(), pressure_mpa: ti.template(),
) -> REAL:  # fmt: skip
    """Contact area of triangle block b of (design, time point) q at head displacement e, in
    triangle order: ``kernels.contact_area.triangle_block_area`` on the foundation's contact
    level, which is not stored. A corner's pressure is > 0 exactly where its level is, so
    the pressure row (just written) decides a triangle wholly in or out of contact, and only
    a triangle the contact edge cuts has its corners' levels recomputed (``foundation_overlap``,
    the fields' own expression): the same fractions as from a stored level, so the same bits.
    """
    d = q // n_t
    k = q - d * n_t
    acc = 0.0
    first = d * m + b * block  # design d's triangle block b
    for j in range(ti.min(block, m - b * block)):
        g = first + j
        tri = triangles[g]
        l0, l1, l2 = pressure_mpa[k, tri[0]], pressure_mpa[k, tri[1]], pressure_mpa[k, tri[2]]
        n_pos = ti.cast(l0 > 0.0, ti.i32) + ti.cast(l1 > 0.0, ti.i32) + ti.cast(l2 > 0.0, ti.i32)
        frac = ti.select(n_pos == 3, 1.0, 0.0)  # ``positive_fraction``'s, wholly in or out
        if n_pos == 1 or n_pos == 2:
            l0 = foundation_overlap(e, normal[tri[0]], clearance_mm, penetration_mm[tri[0]])
            l1 = foundation_overlap(e, normal[tri[1]], clearance_mm, penetration_mm[tri[1]])
            l2 = foundation_overlap(e, normal[tri[2]], clearance_mm, penetration_mm[tri[2]])
            frac = positive_fraction(l0, l1, l2)
        acc += triangle_area_mm2[g] * frac
    return acc


@ti.kernel
def write_foundation_fields(
    normal: Vectors,
    stiffness: Scalars,
    penetration_mm: Scalars,
    head_disp_mm: ti.types.ndarray(dtype=REAL, ndim=2),
    clearance_mm: ti.types.ndarray(dtype=REAL, ndim=1),
    triangle_area_mm2: Scalars,
    triangles: Triangles,
    block: ti.i32,
    pressure_mpa: ScalarsKN,
    area_partials: ti.types.ndarray(dtype=REAL, ndim=2),
    contact_area_mm2: ti.types.ndarray(dtype=REAL, ndim=1),
):
    """Pressure of every (time point, node) at the solved displacements, and the contact area
    of every (design, time point).

    One (design, time point) per iteration, its nodes inside in order: each writes one
    contiguous row (a node per iteration wrote n_t rows at once, more store streams than a
    core follows), and the design index costs one division per row. The contact area
    (``foundation_block_area``: the blocks and order of sums of
    ``kernels.contact_area.compute_contact_area``) reads the pressure row just written, while
    it is in cache. The contact level is not stored: storing it, and reading it back in a
    separate area kernel, streamed two more (n_t, B n) arrays through memory per solve.

    Reads: normal, stiffness (``prepare_foundation_nodes``), penetration_mm (B n);
    head_disp_mm (B n_t, 3) [mm]; clearance_mm (B) [mm]; triangle_area_mm2, triangles (B m).
    Writes: pressure_mpa [MPa] (n_t, B n); area_partials (B n_t, triangle blocks), scratch;
    contact_area_mm2 (B n_t) [mm^2].
    """
    n_t = pressure_mpa.shape[0]
    n = normal.shape[0] // clearance_mm.shape[0]  # nodes per design
    m = triangles.shape[0] // clearance_mm.shape[0]  # triangles per design
    for q in range(clearance_mm.shape[0] * n_t):
        d = q // n_t
        k = q - d * n_t
        e = ti.Vector([head_disp_mm[q, 0], head_disp_mm[q, 1], head_disp_mm[q, 2]], dt=REAL)
        c_d = clearance_mm[d]
        for j in range(n):
            i = d * n + j
            _overlap, p = foundation_overlap_pressure(
                e, normal[i], c_d, penetration_mm[i], stiffness[i]
            )
            pressure_mpa[k, i] = p
        for b in range(area_partials.shape[1]):
            area_partials[q, b] = foundation_block_area(
                q, b, n_t, m, block, e, c_d, normal, penetration_mm, triangle_area_mm2,
                triangles, pressure_mpa,
            )  # fmt: skip
    # the fixed-order pass is small: serial, in the launching thread (a parallel offload's
    # thread hand-off cost more than its adds on a shared 2-core machine)
    ti.loop_config(serialize=True)
    for q in range(contact_area_mm2.shape[0]):
        combine_area_blocks(q, area_partials, contact_area_mm2)


@ti.kernel
def accumulate_penetration_change(
    pressure_mpa: ScalarsKN,
    normal: Vectors,
    stiffness_area: Scalars,
    penetration_mm: Scalars,
    previous_mm: Scalars,
    n_designs: ti.i32,
    block: ti.i32,
    partials: ti.types.ndarray(dtype=REAL, ndim=3),
    sums: ti.types.ndarray(dtype=REAL, ndim=2),
):
    """Force lost to the wear and creep since the last solve, over its contact set.

    With the last solve's active set and Hessian H, the head displacement that restores the
    load is e + H^-1 sum_active K_i A_i dh_i n_i: a Newton step taken before any evaluation,
    which keeps small-load time points in contact when the cup wears by more than their overlap.
    Blocks sum into ``partials``, then in block order (no atomics, as
    ``accumulate_foundation_forces``).

    Reads: pressure_mpa (n_t, B n) of the last solve; normal, stiffness_area (K_i A_i of the
    current geometry, ``prepare_foundation_nodes``), penetration_mm, previous_mm (B n).
    Writes: partials (B n_t, blocks, 3), scratch; sums (B n_t, 3) = sum K A dh n [N].
    """
    n_t = pressure_mpa.shape[0]
    n = stiffness_area.shape[0] // n_designs  # nodes per design
    n_blocks = partials.shape[1]
    for q, b in ti.ndrange(sums.shape[0], n_blocks):
        d = q // n_t
        k = q - d * n_t
        acc = ti.Vector.zero(REAL, 3)
        first = d * n + b * block
        for j in range(ti.min(block, n - b * block)):
            i = first + j
            if pressure_mpa[k, i] > 0.0:
                acc += stiffness_area[i] * (penetration_mm[i] - previous_mm[i]) * normal[i]
        for c in ti.static(range(3)):
            partials[q, b, c] = acc[c]
    # the fixed-order pass is small: serial, in the launching thread (a parallel offload's
    # thread hand-off cost more than its adds on a shared 2-core machine)
    ti.loop_config(serialize=True)
    for q in range(sums.shape[0]):
        total = ti.Vector.zero(REAL, 3)
        for b in range(n_blocks):
            for c in ti.static(range(3)):
                total[c] += partials[q, b, c]
        for c in ti.static(range(3)):
            sums[q, c] = total[c]


def n_blocks(n: int, block: int = BLOCK) -> int:
    """Node blocks of one design in the blocked sums."""
    return (n + block - 1) // block


class ElasticFoundationContact:
    """Elastic-foundation contact of one design, or of a batch of designs solved together.

    A batch is B designs of the same node count (each its own mesh, clearance, modulus and
    load): every Newton step evaluates all B x n_t (design, time point) problems in one launch,
    and each problem iterates, accepts and converges on its own, exactly as it would alone.
    It has no state tied to the geometry and no coupled creep solve (``couples_creep`` is
    False, so it is not a ``CreepCoupledContactModel``): the loop iterates the implicit creep
    update on plain solves.

    Args:
        inputs: the job in kernel units, or one per design of a batch.
        mesh: optional mesh (one per design for a batch) to use instead of building one from
            ``inputs.bearing_nodes``.
    """

    def __init__(
        self,
        inputs: KernelInputs | Sequence[KernelInputs],
        mesh: BearingMesh | Sequence[BearingMesh] | None = None,
    ):
        designs = [inputs] if isinstance(inputs, KernelInputs) else list(inputs)
        if mesh is None:
            meshes = [build_bearing_mesh(i) for i in designs]
        else:
            meshes = [mesh] if isinstance(mesh, BearingMesh) else list(mesh)
        if len(meshes) != len(designs):
            raise ValueError(f"{len(designs)} designs but {len(meshes)} meshes")
        self.designs = designs
        self.meshes = meshes
        self.mesh = meshes[0]  # the mesh of a batch of one (ContactModel.mesh)
        self.clearance_mm = np.array([i.radial_clearance_mm for i in designs])
        self.modulus_mpa = np.array(
            [constrained_modulus_mpa(i.elastic_modulus_mpa, i.poisson_ratio) for i in designs]
        )
        self.tolerance = np.array([i.force_tolerance for i in designs])
        self.max_iterations = max(i.max_iterations for i in designs)
        self.iterations = 0  # Newton evaluations of the last solve
        self._previous_mm: Any = None  # penetration at the last solve (for the warm start)
        self._hessian: np.ndarray | None = None  # Hessian of the last solve, (B n_t, 3, 3)
        self._mesh_means: tuple[np.ndarray, np.ndarray] | None = None  # ``initial_guess``
        # the nodes' unit normals per component (3, B n), and their stiffness K_i and K_i A_i
        # of the current geometry (``prepare_nodes``)
        self._stiffness: Any = None
        self._stiffness_area: Any = None
        self._normal_soa: Any = None

    couples_creep = False
    batches = True  # a kernels.contact.BatchContactModel: ``meshes`` and ``select``

    def select(self, designs: Sequence[int]) -> "ElasticFoundationContact":
        """The model of the listed designs, with their warm-start memory (``CupState.select``)."""
        out = ElasticFoundationContact(
            [self.designs[d] for d in designs], [self.meshes[d] for d in designs]
        )
        if self._previous_mm is not None and self._hessian is not None:
            n, n_t = self.mesh.n_nodes, len(self._hessian) // len(self.designs)
            idx = np.asarray(designs, dtype=np.int64)
            nodes = (idx[:, None] * n + np.arange(n)[None, :]).ravel()
            times = (idx[:, None] * n_t + np.arange(n_t)[None, :]).ravel()
            out._previous_mm = ti.ndarray(REAL, shape=len(nodes))
            out._previous_mm.from_numpy(np.ascontiguousarray(self._previous_mm.to_numpy()[nodes]))
            out._hessian = self._hessian[times].copy()
        return out

    def update_geometry(self, state: CupState) -> None:
        """The foundation reads the penetration at every solve; on a cup whose surface leaves
        the bearing sphere it reads it plus that surface's own gap (``kernels.cup``)."""
        if state.has_gap:
            offset_contact_gap(state.penetration_mm, state.gap_ref_mm, state.contact_gap_mm)

    @staticmethod
    def _gap(state: CupState):
        """What the foundation adds to the clearance at each node: h_i (+ g0_i on a cup with
        a chamfer or fillet)."""
        return state.contact_gap_mm if state.has_gap else state.penetration_mm

    def _per_problem(self, state: CupState, values: np.ndarray) -> np.ndarray:
        """A per-design (B,) array repeated for each of its time points: (B n_t,)."""
        return np.repeat(values, state.n_t)

    def equivalent_plastic_strain(self) -> None:
        """None: the foundation is linear elastic (``material.yield_stress_mpa`` is read by
        the finite-element contact only)."""
        return None

    def plastic_state(self) -> dict[str, np.ndarray]:
        return {}

    def restore_plastic_state(self, arrays: dict[str, np.ndarray]) -> None:
        """Nothing to restore: no plastic state."""

    def prepare_nodes(self, state: CupState) -> None:
        """The nodes' normals per component (once: the unworn normals of the state), and their
        stiffness (every solve: the geometry changes between solves;
        ``prepare_foundation_nodes``)."""
        if self._normal_soa is None or self._normal_soa.shape[1] != state.normal.shape[0]:
            self._normal_soa = ti.ndarray(REAL, shape=(3, state.normal.shape[0]))
            self._normal_soa.from_numpy(np.ascontiguousarray(state.normal.to_numpy().T))
            self._stiffness = ti.ndarray(REAL, shape=state.normal.shape[0])
            self._stiffness_area = ti.ndarray(REAL, shape=state.normal.shape[0])
        prepare_foundation_nodes(
            state.thickness_mm, state.area_mm2, self.modulus_mpa, self._stiffness,
            self._stiffness_area,
        )  # fmt: skip

    def _evaluate(self, state: CupState, disp: np.ndarray, active: np.ndarray) -> np.ndarray:
        disp = np.ascontiguousarray(disp, dtype=np.float64)
        active = np.ascontiguousarray(active, dtype=np.int32)
        q = state.n_designs * state.n_t
        sums = np.empty((q, N_SUMS))
        partials = np.empty((q, n_blocks(state.n_nodes), N_SUMS))
        accumulate_foundation_forces(
            self._normal_soa,
            self._stiffness_area,
            self._gap(state),
            disp,
            active,
            self.clearance_mm,
            BLOCK,
            partials,
            sums,
        )
        return sums

    def initial_guess(self, state: CupState, load: np.ndarray) -> np.ndarray:
        """Head displacement along the load that surely closes the gap near the load line."""
        mag = np.linalg.norm(load, axis=1)
        unit = load / np.maximum(mag, 1e-300)[:, None]
        pen = state.penetration_mm.to_numpy().reshape(state.n_designs, state.n_nodes)
        h_max = np.maximum(pen.max(axis=1), 0.0)
        if self._mesh_means is None:  # the meshes' mean thickness and radius, once
            self._mesh_means = (
                np.array([float(m.thickness_mm.mean()) for m in self.meshes]),
                np.array([m.radius_mm for m in self.meshes]),
            )
        thickness, radius = self._mesh_means
        stiff = self._per_problem(state, self.modulus_mpa / thickness)
        reach = self._per_problem(state, self.clearance_mm + h_max)
        depth = reach + mag / (stiff * np.pi * self._per_problem(state, radius) ** 2)
        return unit * depth[:, None]

    def warm_start(self, state: CupState) -> np.ndarray:
        """Last solution plus the Newton step of its Hessian for the wear since then."""
        warm = small_vectors_to_numpy(state.head_disp_mm)
        if self._previous_mm is None or self._previous_mm.shape != state.penetration_mm.shape:
            self._previous_mm = ti.ndarray(REAL, shape=state.penetration_mm.shape[0])
            self._hessian = None
        elif self._hessian is not None:
            lost = np.empty((len(warm), 3))
            accumulate_penetration_change(
                state.pressure_mpa,
                state.normal,
                self._stiffness_area,
                state.penetration_mm,
                self._previous_mm,
                state.n_designs,
                BLOCK,
                np.empty((len(warm), n_blocks(state.n_nodes), 3)),
                lost,
            )
            trace = np.trace(self._hessian, axis1=1, axis2=2)
            ok = trace > 0.0
            if ok.any():
                reg = self._hessian[ok] + (1e-12 * trace[ok])[:, None, None] * np.eye(3)
                warm[ok] += np.linalg.solve(reg, lost[ok][:, :, None])[:, :, 0]
        return warm

    def solve(self, state: CupState) -> None:
        """Solve every (design, time point) of the cycle; see the module docstring.

        Raises:
            ContactSolveError: the load is not balanced to ``force_tolerance`` within
                ``max_iterations`` Newton evaluations; ``designs`` lists the batch's designs
                that did not balance.
        """
        if state.n_designs != len(self.designs):
            raise ValueError(
                f"the state holds {state.n_designs} designs, the contact model {len(self.designs)}"
            )
        load = small_vectors_to_numpy(state.load_n)
        mag = np.linalg.norm(load, axis=1)
        loaded = mag > 0.0
        tolerance = self._per_problem(state, self.tolerance)
        self.prepare_nodes(state)
        warm = self.warm_start(state)
        # the initial guess (a copy of the penetration) only when a problem needs it: a cold
        # start, or a Newton step with no node in contact
        guess_memo: list[np.ndarray] = []

        def guess() -> np.ndarray:
            if not guess_memo:
                guess_memo.append(self.initial_guess(state, load))
            return guess_memo[0]

        cold = ~(np.linalg.norm(warm, axis=1) > 0.0) & loaded
        cand = np.where(cold[:, None], guess(), warm) if cold.any() else warm.copy()
        cand[~loaded] = 0.0
        acc = cand.copy()
        energy_acc = np.full(len(load), np.inf)
        grad_acc = np.zeros_like(load)
        hess_acc = np.zeros((len(load), 3, 3))
        residual_acc = np.full(len(load), np.inf)
        done = ~loaded
        eye = np.eye(3)
        for it in range(1, self.max_iterations + 1):
            s = self._evaluate(state, cand, ~done | (it == 1))
            force = s[:, 0:3]
            hess = np.empty((len(load), 3, 3))
            hess[:, 0, 0], hess[:, 1, 1], hess[:, 2, 2] = s[:, 3], s[:, 4], s[:, 5]
            hess[:, 0, 1] = hess[:, 1, 0] = s[:, 6]
            hess[:, 0, 2] = hess[:, 2, 0] = s[:, 7]
            hess[:, 1, 2] = hess[:, 2, 1] = s[:, 8]
            grad = force - load
            energy = s[:, 9] - np.einsum("ki,ki->k", load, cand)
            residual = np.linalg.norm(grad, axis=1)
            step = cand - acc
            armijo = energy <= energy_acc + 1e-4 * np.einsum("ki,ki->k", grad_acc, step)
            accept = (~done) & (armijo | (residual < residual_acc))
            acc[accept] = cand[accept]
            energy_acc[accept] = energy[accept]
            grad_acc[accept] = grad[accept]
            hess_acc[accept] = hess[accept]
            residual_acc[accept] = residual[accept]
            done |= accept & (residual <= tolerance * mag)
            if done.all():
                self.iterations = it
                write_foundation_fields(
                    state.normal,
                    self._stiffness,
                    self._gap(state),
                    np.ascontiguousarray(acc),
                    self.clearance_mm,
                    state.triangle_area_mm2,
                    state.triangles,
                    BLOCK,
                    state.pressure_mpa,
                    np.empty((len(acc), n_blocks(state.n_triangles))),
                    state.contact_area_mm2,
                )
                small_vectors_from_numpy(state.force_residual_n, grad_acc)
                small_vectors_from_numpy(state.head_disp_mm, acc)
                self._previous_mm.copy_from(state.penetration_mm)
                self._hessian = hess_acc
                return
            trace = np.trace(hess, axis1=1, axis2=2)
            regular = np.where(
                (trace > 0.0)[:, None, None], hess + (1e-12 * trace)[:, None, None] * eye, eye
            )
            newton = acc - np.linalg.solve(regular, grad_acc[:, :, None])[:, :, 0]
            halved = acc + 0.5 * (cand - acc)
            # no node in contact yet: move along the load until one is
            open_ = (trace <= 0.0) & accept
            nxt = np.where(open_[:, None], guess() + acc, newton) if open_.any() else newton
            nxt = np.where(accept[:, None], nxt, halved)
            cand = np.where(done[:, None], acc, nxt)
        rel = np.where(loaded, residual_acc / np.maximum(mag, 1e-300), 0.0)
        worst = float(np.max(rel[loaded]))
        failed = sorted({int(q) // state.n_t for q in np.flatnonzero(~done)})
        err = ContactSolveError(
            f"elastic-foundation contact did not balance the load within "
            f"{self.max_iterations} iterations: relative force residual {worst:.3g} > "
            f"{float(np.max(self.tolerance)):.3g}"
        )
        err.designs = failed  # type: ignore[attr-defined]
        raise err
