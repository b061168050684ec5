"""``Annotated`` dependency aliases of the routes; tests build apps with their own settings.

The dependencies are ``async`` because they never block: FastAPI would otherwise run each one
in its thread pool, a hop per dependency per request.
"""

from __future__ import annotations

import hashlib
import hmac
from typing import Annotated

from fastapi import Depends, HTTPException, Request

from .config import Settings
from .queue import JobQueue
from .store import Store


async def _settings(request: Request) -> Settings:
    return request.app.state.settings


async def _store(request: Request) -> Store:
    return request.app.state.store


async def _queue(request: Request) -> JobQueue:
    return request.app.state.queue


async def _owner(request: Request) -> str | None:
    """The caller's owner key when auth is on (a hash of its token), else None (no owners)."""
    settings: Settings = request.app.state.settings
    if not settings.auth_tokens:
        return None
    header = request.headers.get("authorization", "")
    scheme, _, token = header.partition(" ")
    token = token.strip()
    if scheme.lower() != "bearer" or not token:
        raise HTTPException(401, "A bearer token is required.", {"WWW-Authenticate": "Bearer"})
    for known in settings.auth_tokens:
        if hmac.compare_digest(known.encode(), token.encode()):
            return hashlib.sha256(token.encode()).hexdigest()[:32]
    raise HTTPException(401, "The bearer token is not valid.", {"WWW-Authenticate": "Bearer"})


SettingsDep = Annotated[Settings, Depends(_settings)]
StoreDep = Annotated[Store, Depends(_store)]
QueueDep = Annotated[JobQueue, Depends(_queue)]
OwnerDep = Annotated[str | None, Depends(_owner)]
