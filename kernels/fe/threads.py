"""Threads for the FE solves: one pool per process for work split over independent pieces
(the harmonics of the band solves), and the BLAS thread count around it.

NumPy's matrix products and SciPy's FFTs release the GIL, so Python threads run them in
parallel. BLAS's own threads would then oversubscribe the cores (two pool threads each asking
OpenBLAS for two), and an OpenBLAS worker left spinning after a product takes a core from the
next Taichi kernel; ``one_blas_thread`` holds BLAS to one thread inside such sections.
"""

from __future__ import annotations

import contextlib
import os
from concurrent.futures import ThreadPoolExecutor

from threadpoolctl import ThreadpoolController

#: threads of the pool at most, whatever the cores
MAX_THREADS = 8

_POOL: tuple[int, ThreadPoolExecutor] | None = None
_CONTROLLER: ThreadpoolController | None = None


def cores() -> int:
    """Cores this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        return os.cpu_count() or 1


def pool() -> ThreadPoolExecutor:
    """This process's thread pool, min(cores, MAX_THREADS) threads, made on first use and
    again in a forked child (a pool's threads do not survive a fork)."""
    global _POOL
    if _POOL is None or _POOL[0] != os.getpid():
        _POOL = (os.getpid(), ThreadPoolExecutor(min(cores(), MAX_THREADS)))
    return _POOL[1]


def one_blas_thread() -> contextlib.AbstractContextManager:
    """A context holding the loaded BLAS libraries to one thread (~25 us to enter: the
    libraries are looked up once per process, not per call)."""
    global _CONTROLLER
    if _CONTROLLER is None:
        _CONTROLLER = ThreadpoolController()
    return _CONTROLLER.limit(limits=1, user_api="blas")
