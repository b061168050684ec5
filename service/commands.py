"""The service's subcommands of ``hipwear``: ``serve`` (API + workers on one machine), ``api``
(the HTTP API alone) and ``worker`` (a huey consumer with process workers).

Command-line options are written into the ``HIPWEAR_*`` environment before settings are read,
so forked worker processes and the uvicorn factory see the same values.
"""

from __future__ import annotations

import argparse
import logging
import os
import signal
import subprocess
import sys
import threading
import time

logger = logging.getLogger(__name__)


def _apply(args: argparse.Namespace, names: dict[str, str]) -> None:
    for attr, env in names.items():
        value = getattr(args, attr, None)
        if value is not None:
            os.environ[env] = str(value)
    from .config import clear_settings_cache

    clear_settings_cache()


def _common(p: argparse.ArgumentParser) -> None:
    p.add_argument("--data-dir", metavar="DIR", help="data directory (SQLite store and queue)")
    p.add_argument("--database-url", metavar="URL", help="job store URL (postgresql://...)")
    p.add_argument("--queue-url", metavar="URL", help="queue URL (redis://...)")


_COMMON = {
    "data_dir": "HIPWEAR_DATA_DIR",
    "database_url": "HIPWEAR_DATABASE_URL",
    "queue_url": "HIPWEAR_QUEUE_URL",
    "host": "HIPWEAR_HOST",
    "port": "HIPWEAR_PORT",
    "workers": "HIPWEAR_WORKERS",
    "arch": "HIPWEAR_ARCH",
}


def cmd_worker(args: argparse.Namespace) -> int:
    """Run a huey consumer: ``workers`` forked processes, each with its own Taichi runtime."""
    _apply(args, _COMMON)
    from .config import get_settings
    from .queue import JobQueue

    settings = get_settings()
    queue = JobQueue(settings)
    logger.info(
        "hipwear worker: %d process(es) on %s, queue %s",
        settings.workers,
        settings.arch,
        queue.backend,
    )
    queue.consumer(settings.workers).run()
    return 0


def _uvicorn(settings) -> None:
    import uvicorn

    uvicorn.run(
        "service.main:app_from_env",
        factory=True,
        host=settings.host,
        port=settings.port,
        log_level="warning",
        access_log=False,
    )


def cmd_api(args: argparse.Namespace) -> int:
    """Run the HTTP API alone (it never imports Taichi)."""
    _apply(args, _COMMON)
    from .config import get_settings

    settings = get_settings()
    sys.stdout.write(f"hipwear API on http://{settings.host}:{settings.port} (docs at /docs)\n")
    sys.stdout.flush()
    _uvicorn(settings)
    return 0


def _smoke(base_url: str) -> None:
    """Submit the default (paper) case once the API answers, and say where to watch it."""
    import httpx

    for _ in range(300):
        try:
            if httpx.get(f"{base_url}/health", timeout=2.0).status_code == 200:
                break
        except httpx.HTTPError:
            pass
        time.sleep(0.1)
    else:
        logger.error("smoke job not submitted: the API did not come up at %s", base_url)
        return
    resp = httpx.post(f"{base_url}/jobs", json={}, timeout=10.0)
    if resp.status_code != 202:
        logger.error("smoke job refused: %s %s", resp.status_code, resp.text)
        return
    sys.stdout.write(
        f"smoke job (the paper's 28 mm / 0.04 mm case): {base_url}{resp.headers['location']}\n"
    )
    sys.stdout.flush()


def cmd_serve(args: argparse.Namespace) -> int:
    """API + worker pool on this machine; SQLite store and queue under the data directory."""
    _apply(args, _COMMON)
    from .config import get_settings

    settings = get_settings()
    settings.data_dir.mkdir(parents=True, exist_ok=True)
    cmd = [sys.executable, "-m", "service.cli"]
    if args.verbose:
        cmd.append("-v")
    worker = subprocess.Popen([*cmd, "worker"], env=os.environ.copy())
    base_url = f"http://{settings.host}:{settings.port}"
    sys.stdout.write(
        f"hipwear serving on {base_url} (docs at {base_url}/docs); {settings.workers} worker(s) "
        f"on {settings.arch}; data in {settings.data_dir.resolve()}\n"
    )
    sys.stdout.flush()
    if args.smoke:
        threading.Thread(target=_smoke, args=(base_url,), daemon=True).start()
    try:
        _uvicorn(settings)
    finally:
        # SIGINT is huey's graceful stop: running jobs are released to the queue at once and
        # resume from their checkpoints when a worker comes back.
        if worker.poll() is None:
            worker.send_signal(signal.SIGINT)
            try:
                worker.wait(timeout=15)
            except subprocess.TimeoutExpired:
                worker.kill()
                worker.wait()
    return 0


def register(sub) -> None:
    """Add ``serve``, ``api`` and ``worker`` to the ``hipwear`` subparsers."""
    serve = sub.add_parser("serve", help="run the API and a worker pool on this machine")
    _common(serve)
    serve.add_argument("--host", help="bind address (default 127.0.0.1)")
    serve.add_argument("--port", type=int, help="port (default 8000)")
    serve.add_argument("--workers", type=int, help="worker processes (default 1)")
    serve.add_argument("--arch", choices=["cpu", "cuda"], help="Taichi arch of the workers")
    serve.add_argument("--smoke", action="store_true", help="submit the default case once")
    serve.set_defaults(func=cmd_serve)

    api = sub.add_parser("api", help="run the HTTP API alone")
    _common(api)
    api.add_argument("--host", help="bind address (default 127.0.0.1)")
    api.add_argument("--port", type=int, help="port (default 8000)")
    api.set_defaults(func=cmd_api)

    worker = sub.add_parser("worker", help="run a worker pool (huey consumer, process workers)")
    _common(worker)
    worker.add_argument("--workers", type=int, help="worker processes (default 1)")
    worker.add_argument("--arch", choices=["cpu", "cuda"], help="Taichi arch")
    worker.set_defaults(func=cmd_worker)
