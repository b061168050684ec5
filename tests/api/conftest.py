"""The Python API's tests start the Taichi runtime the way ``hipwear.run`` does (once, cpu)."""

import pytest


@pytest.fixture(autouse=True, scope="session")
def _runtime(taichi_arch):
    return taichi_arch
