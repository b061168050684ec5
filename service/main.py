"""The FastAPI app factory: lifespan (store, queue, reaper), routers and error handlers."""

from __future__ import annotations

import logging
from contextlib import asynccontextmanager

from fastapi import FastAPI
from fastapi.responses import JSONResponse

from .. import __version__
from .config import Settings, get_settings
from .deps import CallerDep
from .limits import RequestGuard
from .problems import install_handlers
from .queue import JobQueue, Reaper
from .routes import calibrations, health, jobs, materials, studies, sweeps, ui
from .store import get_store

logger = logging.getLogger(__name__)

DESCRIPTION = """Simulates wear and creep of UHMWPE hip cups (Liu, Fisher & Jin 2012) as jobs.

Submit a `JobSpec` to `POST /jobs`, poll `GET /jobs/{id}`, then fetch the series, the result and
the worn mesh. Every dimensional field names its unit. Errors are `application/problem+json`
(RFC 9457). With auth on, send `Authorization: Bearer <token>`; each job belongs to its token.
"""


def create_app(settings: Settings | None = None, *, reaper: bool = True) -> FastAPI:
    """Build the API; ``settings`` default to the environment, ``reaper`` runs the reaper."""
    settings = settings or get_settings()
    settings.data_dir.mkdir(parents=True, exist_ok=True)
    store = get_store(settings.store_url, busy_timeout_s=settings.sqlite_busy_timeout_s)
    queue = JobQueue(settings)
    thread = Reaper(
        store,
        queue,
        settings.reaper_interval_s,
        settings.max_attempts,
        settings.queue_reconcile_s,
    )

    @asynccontextmanager
    async def lifespan(app: FastAPI):
        if reaper:
            thread.start()
        logger.info(
            "hipwear API: store %s, queue %s", store.engine.url.render_as_string(), queue.backend
        )
        try:
            yield
        finally:
            if reaper:
                thread.stop()

    open_docs = settings.public_docs or not (settings.auth_tokens or settings.admin_tokens)
    app = FastAPI(
        title="hipwear",
        version=__version__,
        description=DESCRIPTION,
        lifespan=lifespan,
        openapi_url="/openapi.json" if open_docs else None,
        # /docs is served by routes/ui.py from the vendored Swagger UI (FastAPI's own page
        # loads it from a CDN, blank on a network without internet); no ReDoc
        docs_url=None,
        redoc_url=None,
    )
    app.state.settings = settings
    app.state.store = store
    app.state.queue = queue
    app.state.reaper = thread
    if not open_docs:
        _token_only_openapi(app)
    app.add_middleware(
        RequestGuard, max_bytes=settings.max_request_bytes, hosts=settings.host_names
    )
    install_handlers(app)
    app.include_router(jobs.router)
    app.include_router(sweeps.router)
    app.include_router(studies.router)
    app.include_router(calibrations.router)
    app.include_router(health.router)
    app.include_router(materials.router)
    ui.install(app, docs=open_docs)
    return app


def _token_only_openapi(app: FastAPI) -> None:
    """With auth on (and PUBLIC_DOCS off) the OpenAPI document goes to token holders only; the
    HTML pages, which a browser loads without a token, are not served."""

    @app.get("/openapi.json", include_in_schema=False)
    async def openapi(caller: CallerDep) -> JSONResponse:
        del caller  # a valid token is all it takes
        return JSONResponse(app.openapi())


def app_from_env() -> FastAPI:
    """uvicorn factory (``uvicorn --factory hipwear.service.main:app_from_env``)."""
    return create_app()
