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

from hipwear.schemas.limits import DEFAULT_MAX_JOB_CPU_S, DEFAULT_MAX_JOB_MEMORY_MB

#: The names of this machine's loopback interface, which the API answers to by default.
LOOPBACK_NAMES = ("localhost", "127.0.0.1", "::1")
#: Bind addresses that mean every interface (no name of their own to allow).
WILDCARD_ADDRESSES = ("0.0.0.0", "::", "")


def _host_name(host: str) -> str:
    """``host`` as a Host header's name part compares: lower case, no brackets, no final dot."""
    name = host.strip().lower().rstrip(".")
    return name[1:-1] if name.startswith("[") and name.endswith("]") else name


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
    cancel_poll_s: float = Field(
        0.5,
        gt=0.0,
        le=10.0,
        description="How often a running worker reads its job's cancel flag [s].",
    )
    store_retry_s: float = Field(
        300.0,
        gt=0.0,
        description=(
            "How long a worker retries a failing store write (locked, read-only, unreachable) "
            "before it abandons the attempt to its lease; the job is never failed for it [s]."
        ),
    )
    sqlite_busy_timeout_s: float = Field(
        30.0, gt=0.0, le=600.0, description="SQLite store: how long a write waits for a lock [s]."
    )
    queue_reconcile_s: float = Field(
        30.0,
        gt=0.0,
        description=(
            "How often the reaper compares queued jobs with the queue's messages, and how old an "
            "enqueue must be before a job missing from the queue is enqueued again [s]."
        ),
    )
    shutdown_grace_s: float = Field(
        0.0,
        ge=0.0,
        le=3600.0,
        description=(
            "On SIGTERM/SIGINT, how long a worker lets a running job continue before handing it "
            "back to the queue (it resumes from its last checkpoint) [s]."
        ),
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
    max_study_runs: int = Field(
        5000,
        ge=1,
        description=(
            "Most designs one study (POST /studies) may run: its samples, or N (k + 2) with "
            "Sobol indices; every one counts against max_active_study_runs_per_owner [-]."
        ),
    )
    max_active_study_runs_per_owner: int = Field(
        5000,
        ge=1,
        description=(
            "Most queued + running designs of studies one token (or, with auth off, everyone) "
            "may have; more answers 429 with Retry-After. Study designs do not count against "
            "max_active_jobs_per_owner, nor jobs against this [-]."
        ),
    )
    sweep_batch_size: int = Field(
        16,
        ge=1,
        description=(
            "Most queued points of one sweep a worker claims together and runs as one batch "
            "(kernels/batch.py), further bounded by max_job_memory_mb (kernels.cost."
            "max_batch_size); 1 runs every point alone [-]."
        ),
    )
    max_job_memory_mb: float = Field(
        DEFAULT_MAX_JOB_MEMORY_MB,
        gt=0.0,
        description=(
            "Largest estimated solver memory of one job (kernels.cost); larger jobs are refused "
            "with 422 before they start [MB]."
        ),
    )
    max_job_cpu_s: float = Field(
        DEFAULT_MAX_JOB_CPU_S,
        gt=0.0,
        description=(
            "Largest estimated solver work of one job, in CPU-seconds of a reference 2-core "
            "machine (kernels.cost); larger jobs are refused with 422 [s]."
        ),
    )
    max_active_jobs_per_owner: int = Field(
        100,
        ge=1,
        description=(
            "Most queued + running jobs one token (or, with auth off, everyone) may have; more "
            "answers 429 with Retry-After [-]."
        ),
    )
    header_timeout_s: float = Field(
        10.0,
        gt=0.0,
        le=600.0,
        description=(
            "How long a connection may take to send a request's head, from its opening or its "
            "last response; a slower one is closed, so idle half-open connections do not pile "
            "up [s]."
        ),
    )
    max_request_bytes: int = Field(
        1_000_000, ge=1024, description="Largest request body accepted [bytes]."
    )
    page_size_max: int = Field(200, ge=1, description="Largest `limit` of GET /jobs [-].")
    auth_tokens: Annotated[list[str], NoDecode] = Field(
        default_factory=list,
        description="Bearer tokens (comma separated); empty turns auth off.",
    )
    admin_tokens: Annotated[list[str], NoDecode] = Field(
        default_factory=list,
        description=(
            "Bearer tokens (comma separated, also accepted as auth tokens) that see the whole "
            "service in /metrics and /health; other tokens see their own jobs only."
        ),
    )
    public_docs: bool = Field(
        False,
        description=(
            "With auth on, serve /docs, /redoc and /openapi.json without a token (they describe "
            "the API, not its data). With auth off they are always open."
        ),
    )
    allow_insecure: bool = Field(
        False,
        description=(
            "Serve on a non-loopback address with auth off. Without it, `serve`/`api` refuse "
            "to bind e.g. 0.0.0.0 unless AUTH_TOKENS is set."
        ),
    )
    allowed_hosts: Annotated[list[str], NoDecode] = Field(
        default_factory=lambda: list(LOOPBACK_NAMES),
        description=(
            "Host names (comma separated) the API answers to; a request whose Host header names "
            "another gets 400, so a web page that rebinds its own name to this machine's address "
            "cannot reach the API (DNS rebinding). Default: the loopback names, plus HOST when "
            "it is a specific address; IP literals are always answered (no DNS name, nothing "
            "to rebind). `*` accepts any host: only behind auth or a proxy that checks Host."
        ),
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
    test_update_delay_file: Path | None = Field(
        None,
        description=(
            "Testing only: with TEST_UPDATE_DELAY_S, sleep only while this file exists, so a "
            "test that needs a run slow until it has killed or cancelled it removes the file "
            "then and the rest of the run goes at full speed."
        ),
    )

    @field_validator("auth_tokens", "admin_tokens", "allowed_hosts", mode="before")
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
    def host_names(self) -> frozenset[str]:
        """The Host names requests may carry (lower case, no port): ``allowed_hosts``, and the
        bind address when it is a specific one; ``{"*"}`` for any."""
        names = {_host_name(h) for h in self.allowed_hosts}
        if "*" in names:
            return frozenset({"*"})
        if self.host not in WILDCARD_ADDRESSES:
            names.add(_host_name(self.host))
        return frozenset(names)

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
