"""Process lifetimes: a child dies with its parent, and SIGTERM stops like Ctrl-C.

``hipwear serve`` starts a ``hipwear worker`` child, which forks the worker processes that run
jobs. If any parent in that chain dies (SIGKILL, a crash, the container's PID 1 going), its
children must not live on and keep taking jobs. Two mechanisms, both here:

- ``parent_death_signal(sig)``: Linux ``prctl(PR_SET_PDEATHSIG)``, the kernel's own notice;
  used as ``preexec_fn`` of a child and in forked workers.
- ``watch_parent(on_orphan)``: a thread that polls ``getppid()`` (portable, and it also covers
  the window before the prctl took effect).
"""

from __future__ import annotations

import ctypes
import ctypes.util
import logging
import os
import signal
import sys
import threading
from collections.abc import Callable

logger = logging.getLogger(__name__)

PR_SET_PDEATHSIG = 1


def parent_death_signal(sig: int = signal.SIGTERM) -> bool:
    """Ask the kernel to send ``sig`` to this process when its parent dies (Linux only)."""
    if not sys.platform.startswith("linux"):
        return False
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6", use_errno=True)
        return libc.prctl(PR_SET_PDEATHSIG, int(sig), 0, 0, 0) == 0
    except OSError:
        return False


def watch_parent(on_orphan: Callable[[], None], interval_s: float = 0.5) -> threading.Thread:
    """Call ``on_orphan()`` once, from a daemon thread, when this process's parent is gone."""
    parent = os.getppid()

    def loop() -> None:
        stop = threading.Event()
        while not stop.wait(interval_s):
            if os.getppid() != parent:
                logger.warning("parent process %d is gone; stopping", parent)
                on_orphan()
                return

    thread = threading.Thread(target=loop, name="hipwear-parent-watch", daemon=True)
    thread.start()
    if os.getppid() != parent:  # died between getppid() and the thread start
        on_orphan()
    return thread


_orphan_hooks: list[Callable[[], None]] = []


class _Registration:
    """A weak-referenceable key for multiprocessing's after-fork registry."""


_AFTER_FORK = _Registration()


def on_orphan(hook: Callable[[], None]) -> None:
    """Run ``hook()`` (before exiting) when this process finds its parent gone; see
    ``exit_with_parent``."""
    _orphan_hooks.append(hook)


def exit_with_parent() -> None:
    """Make this process exit when its parent dies: SIGTERM from the kernel (Linux), and a
    watch thread that runs the ``on_orphan`` hooks, then exits. Call it in a forked child."""
    parent_death_signal(signal.SIGTERM)
    watch_parent(_orphaned)


def _orphaned() -> None:
    for hook in list(_orphan_hooks):
        try:
            hook()
        except Exception:  # exiting regardless: a child must not outlive its parent
            logger.exception("orphan hook failed")
    logging.shutdown()
    os._exit(0)


def exit_forked_children_with_parent() -> None:
    """Every process this one forks through multiprocessing (huey's workers and scheduler)
    calls ``exit_with_parent`` as it starts."""
    import multiprocessing.util

    multiprocessing.util.register_after_fork(_AFTER_FORK, lambda _: exit_with_parent())


def terminate_self() -> None:
    """Send SIGTERM to this process: the same path as an operator's ``kill``."""
    os.kill(os.getpid(), signal.SIGTERM)


_stop = threading.Event()


def defer_sigterm() -> None:
    """Make SIGTERM only ask for a stop (``stop_requested``), never interrupt the code where it
    lands: a server checks the flag once its own handlers are in place. (uvicorn re-raises
    the signal it caught after its shutdown; with the default handler that killed the process
    before its clean-up, and a KeyboardInterrupt raised mid start-up could leave it hanging.)"""
    signal.signal(signal.SIGTERM, lambda signum, frame: _stop.set())


def stop_requested() -> bool:
    return _stop.is_set()
