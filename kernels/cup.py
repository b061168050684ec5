"""The liner's bearing surface for any cup design (docs/model.md §2.2-2.4; NumPy, set-up only;
no Taichi, so the service can mesh a cup too).

``build_bearing_mesh(inputs)`` is the one builder the elastic foundation calls: the built-in
hemisphere (``inputs.cup`` None) is ``kernels.mesh.build_hemisphere_mesh`` exactly as before;
any other design is meshed here along its meridian (``schemas.cup.meridian``): rings of
constant normalised arc length t from the pole (or the relief edge, t = 0) to the rim edge
(t = 1), each with nodes proportional to its circumference, neighbouring rings zipped in
azimuth as on the hemisphere. A hood lengthens the meridian over its azimuths, so a ring's
nodes sit at the same t of their own azimuth's meridian and the last ring is the rim edge
everywhere.

What the foundation reads per node (docs/model.md §6.2 on these designs):

* ``normals``: the contact direction u_i = x_i / |x_i|, radial from the bearing centre. The
  head is a rigid frictionless sphere, so the contact force on it acts along its own normal,
  through its centre; on the bearing sphere u_i is the surface normal, as before.
* ``gap_mm``: g0_i = |x_i| - R_c, the extra gap beyond the radial clearance (0 on the sphere;
  positive on a chamfer or fillet, which lie outside the sphere): the linearised gap is
  g_i = c + g0_i + h_i - e . u_i.
* ``thickness_mm``: the layer thickness along the normal to the backing, d_i = R_out -
  |x_i - c_b| with the backing sphere's centre c_b = (0, 0, ``centre_offset_mm``).
* ``rim_distance_mm``: Euclidean distance to the rim edge (the boundary loop farthest from the
  pole), for the rim-contact measure.
"""

from __future__ import annotations

import functools
import hashlib
import math
from dataclasses import replace

import numpy as np

from hipwear.schemas.cup import cup_profile, cup_rings
from hipwear.schemas.kernel_inputs import CupInputs, KernelInputs

from .mesh import (
    BearingMesh,
    _hemisphere_layout,
    _zip_rings,
    build_hemisphere_mesh,
    nodal_areas,
    orient_outward,
)

#: Width of the band along the rim edge whose contact the rim measures report [mm]: "contact
#: within 1 mm of the rim edge" is the definition of issue #24.
RIM_BAND_MM = 1.0


def build_bearing_mesh(inputs: KernelInputs) -> BearingMesh:
    """The bearing surface of ``inputs``' cup with about ``inputs.bearing_nodes`` nodes."""
    if inputs.cup is None:
        return _hemisphere(inputs.cup_radius_mm, inputs.bearing_nodes, inputs.thickness_mm)
    if inputs.cup.surface_data:
        return build_file_mesh(
            inputs.cup,
            inputs.cup_radius_mm,
            inputs.radial_clearance_mm,
            inputs.cup_outer_radius_mm,
            inputs.bearing_nodes,
        )
    return build_revolved_mesh(
        inputs.cup, inputs.cup_radius_mm, inputs.cup_outer_radius_mm, inputs.bearing_nodes
    )


def build_revolved_mesh(
    cup: CupInputs, radius_mm: float, outer_radius_mm: float, n_target: int
) -> BearingMesh:
    """Quasi-uniform triangulation of a cup design's bearing surface (module docstring).

    Args:
        cup: the design in kernel units.
        radius_mm: bearing-sphere radius R_c [mm].
        outer_radius_mm: backing-sphere radius R_out [mm].
        n_target: requested nodes [-]; the mesh has within a few percent of it.
    """
    theta_p, _, _, point = cup_profile(cup, radius_mm)
    pole_node = theta_p == 0.0
    t_rings, counts, junction = cup_rings(cup, radius_mm, n_target)
    golden = math.pi * (3.0 - math.sqrt(5.0))
    pts, rings, on_sphere = [], [], []
    start = 0
    for j, m in enumerate(counts):
        phi = np.mod(golden * j + 2.0 * math.pi * np.arange(m) / m, 2.0 * math.pi)
        r, z, sph = point(np.full(m, t_rings[j]), phi, junction)
        pts.append(np.stack([r * np.cos(phi), r * np.sin(phi), z], axis=1))
        on_sphere.append(sph)
        rings.append((np.arange(start, start + m), phi))
        start += m
    points = np.concatenate(pts)
    sphere = np.concatenate(on_sphere)
    if pole_node:
        points[0] = (0.0, 0.0, radius_mm)
    tris = np.concatenate([_zip_rings(*rings[j], *rings[j + 1]) for j in range(len(counts) - 1)])
    tris = tris[
        (tris[:, 0] != tris[:, 1]) & (tris[:, 1] != tris[:, 2]) & (tris[:, 0] != tris[:, 2])
    ]
    tris = orient_outward(points, tris)
    dist = np.linalg.norm(points, axis=1)
    backing_centre = np.array([0.0, 0.0, cup.centre_offset_mm])
    return BearingMesh(
        points_mm=points,
        normals=points / dist[:, None],
        triangles=tris,
        node_area_mm2=nodal_areas(points, tris),
        thickness_mm=outer_radius_mm - np.linalg.norm(points - backing_centre, axis=1),
        radius_mm=float(radius_mm),
        gap_mm=np.where(sphere, 0.0, np.maximum(dist - radius_mm, 0.0)),
        rim_distance_mm=rim_distance_mm(points, tris),
    )


def build_file_mesh(
    cup: CupInputs,
    radius_mm: float,
    clearance_mm: float,
    outer_radius_mm: float,
    n_target: int,
) -> BearingMesh:
    """The solver's nodes on a bearing surface from a file (``schemas.surface_file``).

    The file's cap, in the liner frame, is resampled onto rings of polar angle
    theta = t theta_edge(phi) (t from 0 at the pole to 1 on the file's rim, theta_edge its rim's
    polar angle at azimuth phi), nodes per ring as on the built-in cups. Each node's distance
    from the bearing centre comes from the file triangle its direction passes through: the
    vertices' distances interpolated with the barycentric weights of the ray's crossing of
    that triangle (``_ray_radii``), so a file of vertices on a sphere gives nodes on it.
    """
    from hipwear.schemas.surface_file import file_rings, read_cap, rim_polar

    cap = read_cap(cup.surface_data, cup.surface_format, cup.surface_units, radius_mm, clearance_mm)
    theta_edge = rim_polar(cap)
    t_rings, counts = file_rings(cap, radius_mm, n_target)
    golden = math.pi * (3.0 - math.sqrt(5.0))
    dirs, rings = [], []
    start = 0
    for j, m in enumerate(counts):
        phi = np.mod(golden * j + 2.0 * math.pi * np.arange(m) / m, 2.0 * math.pi)
        theta = t_rings[j] * theta_edge(phi)
        st = np.sin(theta)
        dirs.append(np.stack([st * np.cos(phi), st * np.sin(phi), np.cos(theta)], axis=1))
        rings.append((np.arange(start, start + m), phi))
        start += m
    unit = np.concatenate(dirs)
    unit[0] = (0.0, 0.0, 1.0)
    r = _ray_radii(cap.points_mm, cap.triangles, unit)
    points = r[:, None] * unit
    tris = np.concatenate([_zip_rings(*rings[j], *rings[j + 1]) for j in range(len(counts) - 1)])
    tris = tris[
        (tris[:, 0] != tris[:, 1]) & (tris[:, 1] != tris[:, 2]) & (tris[:, 0] != tris[:, 2])
    ]
    tris = orient_outward(points, tris)
    if cup.back_data:  # the liner's own back: the distance to it (its normal through x_i)
        from hipwear.schemas.surface_file import distance_to_surface, read_back

        back = read_back(cup.back_data, cup.surface_format, cup.surface_units, cap)
        thickness = distance_to_surface(back, points)
    elif cup.backing_thickness_mm is not None:
        thickness = np.full(len(points), cup.backing_thickness_mm)
    else:
        backing_centre = np.array([0.0, 0.0, cup.centre_offset_mm])
        thickness = outer_radius_mm - np.linalg.norm(points - backing_centre, axis=1)
    return BearingMesh(
        points_mm=points,
        normals=unit,
        triangles=tris,
        node_area_mm2=nodal_areas(points, tris),
        thickness_mm=thickness,
        radius_mm=float(radius_mm),
        gap_mm=r - radius_mm,
        rim_distance_mm=rim_distance_mm(points, tris),
    )


def _ray_radii(vertices: np.ndarray, triangles: np.ndarray, unit: np.ndarray) -> np.ndarray:
    """Distance from the origin of the file's surface along each unit direction [mm].

    Candidates are the 16 triangles whose centroid directions are nearest (a k-d tree); the
    ray x = s u crosses the plane of triangle (a, b, c) at barycentric weights l, and the one
    with all l >= 0 (within round-off) gives r = sum_k l_k |v_k|. A ray just past the rim
    (the rim's own chords) takes the nearest candidate with its weights clipped to it."""
    from scipy.spatial import cKDTree

    a, b, c = (vertices[triangles[:, k]] for k in range(3))
    centroid = (a + b + c) / 3.0
    tree = cKDTree(centroid / np.linalg.norm(centroid, axis=1)[:, None])
    k = min(16, len(triangles))
    _, cand = tree.query(unit, k=k)
    cand = cand.reshape(len(unit), k)
    va, vb, vc = a[cand], b[cand], c[cand]  # (n, k, 3)
    u = unit[:, None, :]
    normal = np.cross(vb - va, vc - va)
    s = np.einsum("nkj,nkj->nk", normal, va) / np.einsum("nkj,nkj->nk", normal, u)
    x = s[..., None] * u
    area2 = np.einsum("nkj,nkj->nk", normal, normal)
    l_a = np.einsum("nkj,nkj->nk", np.cross(vb - x, vc - x), normal) / area2
    l_b = np.einsum("nkj,nkj->nk", np.cross(vc - x, va - x), normal) / area2
    l_c = 1.0 - l_a - l_b
    weights = np.stack([l_a, l_b, l_c], axis=-1)  # (n, k, 3)
    worst = weights.min(axis=-1)
    pick = np.argmax(worst, axis=1)  # inside: worst >= 0; else the least outside
    rows = np.arange(len(unit))
    w = np.clip(weights[rows, pick], 0.0, None)
    w /= w.sum(axis=1, keepdims=True)
    radii = np.linalg.norm(vertices, axis=1)[triangles[cand[rows, pick]]]
    return np.einsum("nk,nk->n", w, radii)


#: ``boundary_loops`` of the meshes seen in this process, by their triangles' bytes: the
#: built-in hemisphere has the same triangles for every radius of one node count, so a sweep
#: finds its loops once (the edge sort cost ~20 ms of CPU per 5k-node design).
_LOOPS: dict[tuple[bytes, tuple[int, ...]], tuple[np.ndarray, ...]] = {}
_LOOPS_KEPT = 32


def boundary_loops(triangles: np.ndarray) -> list[np.ndarray]:
    """The closed loops of boundary edges (edges of one triangle), each as ordered node ids
    (read-only arrays, shared by the calls with the same triangles)."""
    triangles = np.ascontiguousarray(triangles, dtype=np.int64)
    key = (hashlib.blake2b(triangles.tobytes(), digest_size=20).digest(), triangles.shape)
    found = _LOOPS.get(key)
    if found is None:
        found = tuple(_boundary_loops(triangles))
        for loop in found:
            loop.flags.writeable = False
        if len(_LOOPS) >= _LOOPS_KEPT:
            _LOOPS.pop(next(iter(_LOOPS)))
        _LOOPS[key] = found
    return list(found)


def _boundary_loops(triangles: np.ndarray) -> list[np.ndarray]:
    edges = np.concatenate([triangles[:, [0, 1]], triangles[:, [1, 2]], triangles[:, [2, 0]]])
    key = np.sort(edges, axis=1)
    # one integer per undirected edge, in the rows' lexicographic order (np.unique on rows
    # sorts a structured view, several times slower)
    code = key[:, 0] * (int(key.max(initial=0)) + 1) + key[:, 1]
    _, inverse, count = np.unique(code, return_inverse=True, return_counts=True)
    boundary = edges[count[inverse.ravel()] == 1]
    nxt = {int(a): int(b) for a, b in boundary}
    loops, seen = [], set()
    for a in nxt:
        if a in seen:
            continue
        loop = [a]
        seen.add(a)
        b = nxt[a]
        while b != a and b not in seen and b in nxt:
            loop.append(b)
            seen.add(b)
            b = nxt[b]
        loops.append(np.array(loop, dtype=np.int64))
    return loops


def rim_distance_mm(
    points: np.ndarray, triangles: np.ndarray, within_mm: float | None = None
) -> np.ndarray:
    """Distance of every node to the rim edge [mm]: to the nearest segment of the boundary loop
    lowest along the cup axis (the opening; a pole relief's loop is the other one).

    With ``within_mm``, only the nodes within that distance of the rim's bounding box are
    measured (the rim lies in its box, so every other node is farther than ``within_mm`` from
    it) and the others get +inf: the same band for a small fraction of the work (every node
    against every rim segment cost ~0.1 s per 5k-node design, more than its whole loop).
    """
    loops = boundary_loops(triangles)
    if not loops:
        raise ValueError("the bearing surface has no boundary: it is not a cap")
    rim = min(loops, key=lambda lp: float(points[lp, 2].mean()))
    a = points[rim]
    b = points[np.roll(rim, -1)]
    ab = b - a
    out = np.full(len(points), np.inf)
    nodes = np.arange(len(points))
    if within_mm is not None:
        lo, hi = a.min(axis=0), a.max(axis=0)
        outside = np.maximum(np.maximum(lo - points, points - hi), 0.0)
        nodes = np.flatnonzero(np.linalg.norm(outside, axis=1) <= within_mm)
    chunk = max(1, 200_000 // max(len(rim), 1))  # a few MB per temporary
    for s in range(0, len(nodes), chunk):
        idx = nodes[s : s + chunk]
        p = points[idx, None, :]
        t = np.clip(np.einsum("nkj,kj->nk", p - a, ab) / np.einsum("kj,kj->k", ab, ab), 0, 1)
        d = np.linalg.norm(p - (a + t[..., None] * ab), axis=2)
        out[idx] = d.min(axis=1)
    return out


@functools.lru_cache(maxsize=16)
def _unit_rim_distance(n_target: int) -> np.ndarray:
    """Every node's distance to the rim edge on the unit hemisphere of about ``n_target``
    nodes (``rim_distance_mm`` on ``_hemisphere_layout``), once per node count: a hemisphere of
    radius R is the unit one scaled by R, rim and nodes alike, so its distances are R times
    these. Measured on each radius's own mesh, the band's nodes against every rim segment cost
    ~7 ms of CPU per 5k-node design, 7% of a design's batched run (docs/benchmarks.md, issue
    27). Read-only."""
    unit, triangles = _hemisphere_layout(n_target)
    dist = rim_distance_mm(unit, triangles)  # the layout's triangles are the mesh's, outward
    dist.flags.writeable = False
    return dist


@functools.lru_cache(maxsize=32)
def _hemisphere(radius_mm: float, n_target: int, thickness_mm: float) -> BearingMesh:
    """``build_hemisphere_mesh`` with every node's rim distance, built once per process for
    each (radius, nodes, thickness): a calibration or a sweep asks for the same few meshes in
    every batch, and building one (rings, triangles, the rim's distances) cost as much as a
    quarter of a batch's run (docs/benchmarks.md, "Calibration"). Its arrays are read-only, so
    no caller can change the copy the others share."""
    mesh = build_hemisphere_mesh(radius_mm, n_target, thickness_mm)
    rim = radius_mm * _unit_rim_distance(n_target)
    mesh = replace(mesh, rim_distance_mm=rim)
    for array in (mesh.points_mm, mesh.normals, mesh.triangles, mesh.node_area_mm2,
                  mesh.thickness_mm, rim):  # fmt: skip
        array.flags.writeable = False
    return mesh


def rim_band(mesh: BearingMesh) -> np.ndarray:
    """(n,) 1.0 for the nodes within ``RIM_BAND_MM`` of the rim edge, else 0.0."""
    dist = mesh.rim_distance_mm
    if dist is None:
        dist = rim_distance_mm(mesh.points_mm, mesh.triangles, within_mm=RIM_BAND_MM)
    return (dist <= RIM_BAND_MM).astype(np.float64)
