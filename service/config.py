"""Service settings, read from the environment (prefix ``HIPWEAR_``) and cached per process.

Everything the service reads from outside comes through ``Settings``: where the job store and the
queue live, which Taichi arch the workers use, the lease/heartbeat/reaper timings of the
nothing-lost design, the request limits and the optional bearer tokens.
"""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path
from typing import Annotated, Literal

from pydantic import Field, field_validator
from pydantic_settings import BaseSettings, NoDecode, SettingsConfigDict


class Settings(BaseSettings):
    """All service configuration. Every field is also an environment variable ``HIPWEAR_<NAME>``."""

    model_config = SettingsConfigDict(env_prefix="HIPWEAR_", extra="ignore")

    data_dir: Path = Field(
        Path("data"),
        description="Directory of the embedded default's SQLite job store and queue files.",
    )
    database_url: str | None = Field(
        None,
        description=(
            "SQLAlchemy URL of the job store; empty means sqlite:///<data_dir>/jobs.db. "
            "postgresql://user@host/db uses psycopg 3."
        ),
    )
    queue_url: str | None = Field(
        None,
        description=(
            "Queue location: empty means a SqliteHuey file <data_dir>/queue.db, "
            "redis://host:6379/0 a RedisHuey."
        ),
    )
    queue_name: str = Field("hipwear", description="huey queue name (Redis key prefix).")
    arch: Literal["cpu", "cuda"] = Field("cpu", description="Taichi arch of the workers.")
    precision: Literal["f64"] = Field("f64", description="Solver precision.")
    workers: int = Field(1, ge=1, le=256, description="Worker processes per `hipwear worker`.")
    worker_nice: int = Field(
        10,
        ge=0,
        le=19,
        description=(
            "Niceness a worker process adds to itself before starting Taichi, so that on a shared "
            "machine the API (and its pollers) get the CPU first; 0 keeps the inherited priority."
        ),
    )
    worker_poll_s: float = Field(
        0.2, gt=0.0, le=10.0, description="Longest wait between queue polls of an idle worker [s]."
    )
    lease_s: float = Field(
        60.0, gt=0.0, description="A running job's lease; a job unrenewed this long is stale [s]."
    )
    heartbeat_s: float = Field(
        5.0, gt=0.0, description="How often a running worker renews its lease [s]."
    )
    reaper_interval_s: float = Field(
        5.0, gt=0.0, description="How often the API's reaper looks for stale jobs [s]."
    )
    max_attempts: int = Field(
        5, ge=1, description="Attempts after which a job whose worker keeps dying is failed [-]."
    )
    max_bearing_nodes: int = Field(
        50_000, ge=50, description="Largest mesh.bearing_nodes a job may ask for [-]."
    )
    max_cycles: int = Field(
        100_000_000, ge=1, description="Largest schedule.cycles a job may ask for [cycles]."
    )
    max_sweep_points: int = Field(100, ge=1, description="Most jobs one sweep may create [-].")
    max_request_bytes: int = Field(
        1_000_000, ge=1024, description="Largest request body accepted [bytes]."
    )
    page_size_max: int = Field(200, ge=1, description="Largest `limit` of GET /jobs [-].")
    auth_tokens: Annotated[list[str], NoDecode] = Field(
        default_factory=list,
        description="Bearer tokens (comma separated); empty turns auth off.",
    )
    host: str = Field("127.0.0.1", description="Address uvicorn binds.")
    port: int = Field(8000, ge=0, le=65535, description="Port uvicorn binds.")
    test_update_delay_s: float = Field(
        0.0,
        ge=0.0,
        description=(
            "Testing only: sleep this long in every update callback, so tests can kill or "
            "cancel a worker deterministically in the middle of a run [s]."
        ),
    )

    @field_validator("auth_tokens", mode="before")
    @classmethod
    def _split_tokens(cls, value: object) -> object:
        if isinstance(value, str):
            return [t.strip() for t in value.split(",") if t.strip()]
        return value

    @property
    def store_url(self) -> str:
        """The job store's SQLAlchemy URL (PostgreSQL URLs are pointed at psycopg 3)."""
        if not self.database_url:
            return f"sqlite:///{(self.data_dir / 'jobs.db').resolve()}"
        url = self.database_url
        for prefix in ("postgresql://", "postgres://"):
            if url.startswith(prefix):
                return "postgresql+psycopg://" + url[len(prefix) :]
        return url

    @property
    def queue_file(self) -> Path:
        return (self.data_dir / "queue.db").resolve()


@lru_cache
def get_settings() -> Settings:
    """The process's settings, read once from the environment."""
    return Settings()


def clear_settings_cache() -> None:
    """Forget cached settings (tests change the environment between apps)."""
    get_settings.cache_clear()
