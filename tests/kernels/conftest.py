"""Every kernel test runs on the session's Taichi runtime."""

import pytest


@pytest.fixture(autouse=True, scope="session")
def _runtime(taichi_arch):
    return taichi_arch


def make_state(
    n_nodes: int = 60, n_t: int = 16, radius_mm: float = 14.04, thickness_mm: float = 8.0
):
    """A CupState on a small hemisphere mesh, for kernel tests with hand-set fields."""
    from hipwear.kernels.mesh import build_hemisphere_mesh
    from hipwear.kernels.state import CupState

    mesh = build_hemisphere_mesh(radius_mm, n_nodes, thickness_mm)
    return mesh, CupState(mesh, n_t)
