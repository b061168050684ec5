"""``CupState``: one Taichi ndarray per nodal or per-time-point quantity; no physics here.

Shapes: ``n`` bearing-surface nodes, ``n_t`` time points of one gait cycle, ``m`` triangles.
Per-(time point, node) arrays written by the contact models are (n_t, n); the sliding, read only
per node, is (n, n_t). Sliding directions are stored in each node's tangent basis
(``kernels.sliding.tangent_basis``).
Interval k runs from time point k to time point (k+1) mod n_t (the cycle is periodic).
"""

import numpy as np
import taichi as ti

from .mesh import BearingMesh, triangle_areas
from .runtime import IVEC3, REAL, VEC2, VEC3


class CupState:
    """Arrays of the wear loop. Make it after ``init_runtime``.

    Ndarrays rather than fields, so that kernels compile once per process and not once per run
    (see ``kernels.runtime``); they have the same ``to_numpy``/``from_numpy`` bridges.
    """

    def __init__(self, mesh: BearingMesh, n_t: int):
        n, m = mesh.n_nodes, mesh.n_triangles
        self.n_nodes, self.n_t, self.n_triangles = n, n_t, m
        # geometry (unworn reference and current)
        self.normal = ti.ndarray(VEC3, shape=n)  # unit outward normal, unworn [-]
        self.point_ref_mm = ti.ndarray(VEC3, shape=n)  # unworn position [mm]
        self.point_mm = ti.ndarray(VEC3, shape=n)  # worn position [mm]
        self.area_mm2 = ti.ndarray(REAL, shape=n)  # nodal area, unworn [mm^2]
        self.thickness_ref_mm = ti.ndarray(REAL, shape=n)  # unworn PE thickness [mm]
        self.thickness_mm = ti.ndarray(REAL, shape=n)  # current PE thickness [mm]
        self.triangles = ti.ndarray(IVEC3, shape=m)
        self.triangle_area_mm2 = ti.ndarray(REAL, shape=m)  # unworn triangle area [mm^2]
        # accumulated state
        self.wear_mm = ti.ndarray(REAL, shape=n)  # accumulated wear depth [mm]
        self.creep_mm = ti.ndarray(REAL, shape=n)  # creep depth [mm]
        self.penetration_mm = ti.ndarray(REAL, shape=n)  # wear + creep [mm]
        self.history_pressure_mpa = ti.ndarray(REAL, shape=n)  # p', history-mean pressure [MPa]
        # one gait cycle
        self.load_n = ti.ndarray(VEC3, shape=n_t)  # load on the head, cup frame [N]
        self.head_disp_mm = ti.ndarray(VEC3, shape=n_t)  # head-centre displacement, cup frame [mm]
        self.force_residual_n = ti.ndarray(VEC3, shape=n_t)  # sum p A n - F [N]
        self.pressure_mpa = ti.ndarray(REAL, shape=(n_t, n))  # contact pressure [MPa]
        self.contact_level_mm = ti.ndarray(REAL, shape=(n_t, n))  # >0 in contact, <0 open [mm]
        # sliding of interval k, node-major (n, n_t): the per-node wear kernel reads a node's
        # whole cycle contiguously
        self.slide_mm = ti.ndarray(REAL, shape=(n, n_t))  # sliding distance [mm]
        self.slide_dir = ti.ndarray(VEC2, shape=(n, n_t))  # unit direction, tangent basis [-]
        # per-cycle results
        self.cross_shear = ti.ndarray(REAL, shape=n)  # CSR [-]
        self.wear_per_cycle_mm = ti.ndarray(REAL, shape=n)  # wear depth per cycle [mm]
        self.mean_pressure_mpa = ti.ndarray(REAL, shape=n)  # cycle-mean pressure [MPa]
        self._load_mesh(mesh)

    def _load_mesh(self, mesh: BearingMesh) -> None:
        self.normal.from_numpy(mesh.normals.astype(np.float64))
        self.point_ref_mm.from_numpy(mesh.points_mm.astype(np.float64))
        self.point_mm.from_numpy(mesh.points_mm.astype(np.float64))
        self.area_mm2.from_numpy(mesh.node_area_mm2.astype(np.float64))
        self.thickness_ref_mm.from_numpy(mesh.thickness_mm.astype(np.float64))
        self.thickness_mm.from_numpy(mesh.thickness_mm.astype(np.float64))
        self.triangles.from_numpy(mesh.triangles.astype(np.int32))
        self.triangle_area_mm2.from_numpy(triangle_areas(mesh.points_mm, mesh.triangles))
