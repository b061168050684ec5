"""``Annotated`` dependency aliases of the routes; tests build apps with their own settings.

The dependencies are ``async`` because they never block: FastAPI would otherwise run each one
in its thread pool, a hop per dependency per request.
"""

from __future__ import annotations

import hashlib
import hmac
from dataclasses import dataclass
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


@dataclass(frozen=True)
class Caller:
    """Who is asking: ``owner`` keys their jobs (None with auth off), ``admin`` sees all."""

    owner: str | None
    admin: bool


def owner_key(token: str) -> str:
    return hashlib.sha256(token.encode()).hexdigest()[:32]


def _known(token: str, tokens: list[str]) -> bool:
    # compare against every token, so the time taken does not tell which one matched
    found = False
    for known in tokens:
        found |= hmac.compare_digest(known.encode(), token.encode())
    return found


def authenticate(settings: Settings, header: str) -> Caller:
    """The caller of an ``Authorization`` header; with auth off everyone is an admin.

    Raises:
        HTTPException: 401 when auth is on and the header carries no known bearer token.
    """
    if not settings.auth_tokens and not settings.admin_tokens:
        return Caller(None, True)
    scheme, _, token = header.partition(" ")
    token = token.strip()
    if scheme.lower() != "bearer" or not token:
        raise HTTPException(401, "A bearer token is required.", {"WWW-Authenticate": "Bearer"})
    admin = _known(token, settings.admin_tokens)
    if admin or _known(token, settings.auth_tokens):
        return Caller(owner_key(token), admin)
    raise HTTPException(401, "The bearer token is not valid.", {"WWW-Authenticate": "Bearer"})


async def _caller(request: Request) -> Caller:
    return authenticate(request.app.state.settings, request.headers.get("authorization", ""))


async def _owner(request: Request) -> str | None:
    """The caller's owner key when auth is on (a hash of its token), else None (no owners)."""
    return (await _caller(request)).owner


SettingsDep = Annotated[Settings, Depends(_settings)]
StoreDep = Annotated[Store, Depends(_store)]
QueueDep = Annotated[JobQueue, Depends(_queue)]
OwnerDep = Annotated[str | None, Depends(_owner)]
CallerDep = Annotated[Caller, Depends(_caller)]
