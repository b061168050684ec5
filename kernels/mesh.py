"""Bearing-surface mesh: a quasi-uniform triangulated hemisphere of radius R_c (NumPy, set-up only).

Nodes lie on rings of constant polar angle theta (angle from the cup pole), with the number of
nodes on a ring proportional to its circumference, so every node owns about the same area
2 pi R_c^2 / n_nodes. The pole is a single node surrounded by a ring of at least six, so there is
no pole singularity (no fan of slivers as on a latitude-longitude grid). Neighbouring rings are
zipped together by merging their nodes in azimuth.

Nodal area A_i [mm^2] is a third of the area of every flat triangle touching node i; the sum
converges to the hemisphere area 2 pi R_c^2 at second order in the node spacing.

Frames: the cup frame has its z axis on the cup axis, pointing from the head centre to the pole;
the rim is the circle theta = 90 deg. ``normal`` is the unit outward normal of the bearing surface
(from the head centre into the polyethylene), radial on the unworn sphere.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class BearingMesh:
    """The nodes the wear loop works on, in the cup frame.

    Attributes:
        points_mm: (n, 3) node positions on the unworn bearing surface [mm].
        normals: (n, 3) unit outward normals of the unworn bearing surface [-].
        triangles: (m, 3) node indices, counter-clockwise seen from the head centre... outward.
        node_area_mm2: (n,) area owned by each node [mm^2].
        thickness_mm: (n,) polyethylene thickness behind each node [mm].
        radius_mm: bearing-surface radius R_c [mm].
        gap_mm: (n,) extra gap beyond the radial clearance along the normal, |x_i| - R_c [mm]
            (a chamfer or fillet; ``kernels.cup``); None: 0 everywhere (the sphere).
        rim_distance_mm: (n,) distance to the rim edge [mm] (+inf beyond the rim band where
            only the band was measured: ``kernels.cup.rim_distance_mm(within_mm=)``); None:
            computed from the mesh's boundary when asked (``kernels.cup.rim_band``).
    """

    points_mm: np.ndarray
    normals: np.ndarray
    triangles: np.ndarray
    node_area_mm2: np.ndarray
    thickness_mm: np.ndarray
    radius_mm: float
    gap_mm: np.ndarray | None = None
    rim_distance_mm: np.ndarray | None = None

    @property
    def n_nodes(self) -> int:
        return int(self.points_mm.shape[0])

    @property
    def n_triangles(self) -> int:
        return int(self.triangles.shape[0])


def _ring_counts(n_rings: int, spacing: float) -> np.ndarray:
    theta = np.linspace(0.0, 0.5 * np.pi, n_rings + 1)
    counts = np.maximum(6, np.rint(2.0 * np.pi * np.sin(theta) / spacing)).astype(np.int64)
    counts[0] = 1
    return counts


def _layout(n_target: int) -> tuple[int, np.ndarray]:
    """Number of rings and nodes per ring on the unit hemisphere for about n_target nodes."""
    spacing = np.sqrt(2.0 * np.pi / n_target * 2.0 / np.sqrt(3.0))
    best = None
    for _ in range(30):
        n_rings = max(2, int(round(0.5 * np.pi / spacing)))
        counts = _ring_counts(n_rings, 0.5 * np.pi / n_rings)
        total = int(counts.sum())
        if best is None or abs(total - n_target) < abs(best[1].sum() - n_target):
            best = (n_rings, counts)
        if total == n_target:
            break
        spacing *= np.sqrt(total / n_target)
    assert best is not None
    return best


@functools.lru_cache(maxsize=256)
def hemisphere_node_count(n_target: int) -> int:
    """Nodes of ``build_hemisphere_mesh`` for ``n_target`` (its ring layout, without the mesh:
    the cost estimate, ``kernels.cost``, counts them)."""
    return int(_layout(n_target)[1].sum())


def _zip_rings(a_idx: np.ndarray, a_phi: np.ndarray, b_idx: np.ndarray, b_phi: np.ndarray):
    """Triangles between two closed rings, merging their nodes in azimuth."""
    two_pi = 2.0 * np.pi
    p, q = len(a_idx), len(b_idx)
    # Start ring b at its node nearest in azimuth to a[0]; angles relative to a[0].
    rel_b = np.mod(b_phi - a_phi[0] + np.pi, two_pi) - np.pi
    j0 = int(np.argmin(np.abs(rel_b)))
    b_idx = np.roll(b_idx, -j0)
    rel_b = np.roll(rel_b, -j0)
    rel_b = rel_b[0] + np.mod(rel_b - rel_b[0], two_pi)
    rel_a = np.mod(a_phi - a_phi[0], two_pi)
    # Each step advances one ring; key = azimuth of the node it advances to.
    key_a = np.append(rel_a[1:], two_pi)
    key_b = np.append(rel_b[1:], rel_b[0] + two_pi)
    keys = np.concatenate([key_a, key_b])
    is_a = np.concatenate([np.ones(p, bool), np.zeros(q, bool)])
    order = np.argsort(keys, kind="stable")
    is_a = is_a[order]
    i_before = np.cumsum(is_a) - is_a
    j_before = np.cumsum(~is_a) - (~is_a)
    tri = np.empty((p + q, 3), dtype=np.int64)
    ai = a_idx[i_before % p]
    bj = b_idx[j_before % q]
    tri[:, 0] = ai
    tri[:, 1] = np.where(is_a, a_idx[(i_before + 1) % p], b_idx[(j_before + 1) % q])
    tri[:, 2] = bj
    return tri


@functools.lru_cache(maxsize=16)
def _hemisphere_layout(n_target: int) -> tuple[np.ndarray, np.ndarray]:
    """(unit (n, 3) node directions, outward triangles (m, 3)) of the hemisphere of about
    ``n_target`` nodes: both depend on the ring layout only, not on the radius or the
    thickness, so a sweep or a study over cup radii zips and orients the rings once per node
    count (4,000 ring pairs cost ~10 ms of CPU per 5k-node design, the orientation ~2 ms).
    Read-only arrays."""
    n_rings, counts = _layout(n_target)
    theta = np.linspace(0.0, 0.5 * np.pi, n_rings + 1)
    golden = np.pi * (3.0 - np.sqrt(5.0))
    pts, rings = [], []
    start = 0
    for j, m in enumerate(counts):
        phi = golden * j + 2.0 * np.pi * np.arange(m) / m
        phi = np.mod(phi, 2.0 * np.pi)
        st, ct = np.sin(theta[j]), np.cos(theta[j])
        pts.append(np.stack([st * np.cos(phi), st * np.sin(phi), np.full(m, ct)], axis=1))
        rings.append((np.arange(start, start + m), phi))
        start += m
    unit = np.concatenate(pts)
    unit[0] = (0.0, 0.0, 1.0)
    tris = [_zip_rings(*rings[j], *rings[j + 1]) for j in range(n_rings)]
    triangles = np.concatenate(tris)
    # Drop the degenerate triangles the one-node pole ring produces.
    triangles = triangles[
        (triangles[:, 0] != triangles[:, 1])
        & (triangles[:, 1] != triangles[:, 2])
        & (triangles[:, 0] != triangles[:, 2])
    ]
    # outward: the orientation test's sign is the same at any radius (it scales as R^3)
    triangles = orient_outward(unit, triangles)
    unit.flags.writeable = False
    triangles.flags.writeable = False
    return unit, triangles


@functools.lru_cache(maxsize=16)
def _unit_nodal_areas(n_target: int) -> np.ndarray:
    """``nodal_areas`` of the unit hemisphere of about ``n_target`` nodes, once per node count:
    a hemisphere of radius R has R^2 times these (to rounding). Read-only."""
    unit, triangles = _hemisphere_layout(n_target)
    area = nodal_areas(unit, triangles)
    area.flags.writeable = False
    return area


def build_hemisphere_mesh(radius_mm: float, n_target: int, thickness_mm: float) -> BearingMesh:
    """Quasi-uniform triangulated hemisphere of radius ``radius_mm`` with about n_target nodes.

    Args:
        radius_mm: bearing-surface radius R_c [mm].
        n_target: requested number of nodes [-]; the mesh has within a few percent of it.
        thickness_mm: polyethylene thickness behind every node [mm].

    Returns:
        The mesh, with outward-oriented triangles and nodal areas.
    """
    unit, triangles = _hemisphere_layout(n_target)
    points = radius_mm * unit
    return BearingMesh(
        points_mm=points,
        normals=unit.copy(),
        triangles=triangles.copy(),
        node_area_mm2=radius_mm**2 * _unit_nodal_areas(n_target),
        thickness_mm=np.full(len(points), float(thickness_mm)),
        radius_mm=float(radius_mm),
    )


def orient_outward(points: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """Reorder triangle corners so each face normal points away from the origin."""
    a, b, c = (points[triangles[:, k]] for k in range(3))
    flip = np.einsum("ij,ij->i", np.cross(b - a, c - a), a + b + c) < 0.0
    out = triangles.copy()
    out[flip, 1], out[flip, 2] = triangles[flip, 2], triangles[flip, 1]
    return out


def triangle_areas(points: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """Area of each flat triangle [mm^2]."""
    a, b, c = (points[triangles[:, k]] for k in range(3))
    return 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1)


def nodal_areas(points: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """A third of each adjacent triangle's area, summed per node [mm^2]."""
    tri_area = triangle_areas(points, triangles)
    area = np.zeros(len(points))
    for k in range(3):
        np.add.at(area, triangles[:, k], tri_area / 3.0)
    return area
