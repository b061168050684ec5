"""Session set-up: ``--arch`` picks the Taichi backend (cpu by default) for every kernel test.

``pytest --arch=cuda tests/kernels`` reruns the same tests on a GPU and skips them, never falls
back to the CPU, where CUDA is missing. Tests that need no kernels never start Taichi.
"""

from __future__ import annotations

import pytest


def pytest_addoption(parser):
    parser.addoption("--arch", default="cpu", choices=["cpu", "cuda"], help="Taichi arch")
    parser.addoption(
        "--taichi-debug",
        action="store_true",
        default=False,
        help="run kernels in Taichi debug mode (bounds checks; much slower)",
    )


@pytest.fixture(scope="session")
def taichi_arch(request) -> str:
    """Initialise the Taichi runtime once for the session and return its arch."""
    from hipwear.kernels.runtime import RuntimeConfigError, init_runtime

    arch = request.config.getoption("--arch")
    try:
        return init_runtime(arch, "f64", debug=request.config.getoption("--taichi-debug"))
    except RuntimeConfigError as err:
        if arch == "cuda":
            pytest.skip(f"CUDA requested but not available: {err}")
        raise
