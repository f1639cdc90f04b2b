"""Service settings: one pydantic-settings class, read from SQUEAL_* environment variables."""

from __future__ import annotations

import os
from functools import cache
from pathlib import Path
from typing import Any, Literal

from pydantic import Field
from pydantic_settings import BaseSettings, SettingsConfigDict


def _duration(default: float, most: float, description: str) -> Any:
    """A time setting [s]: finite, positive, at most ``most``."""
    return Field(
        default=default,
        gt=0,
        le=most,
        allow_inf_nan=False,
        description=f"{description} [s], in (0, {most:g}] s.",
    )


class Settings(BaseSettings):
    model_config = SettingsConfigDict(env_prefix="SQUEAL_", extra="ignore")

    host: str = Field(default="127.0.0.1", description="Address `squeal serve` binds.")
    port: int = Field(default=8000, ge=0, le=65535, description="Port `squeal serve` binds.")
    max_batch_cases: int = Field(default=10_000, ge=1, description="Cases per batch request.")
    max_sweep_rows_in_flight: int = Field(
        default=2_000_000,
        ge=1_000_000,
        description="Sweep cases (grid points × wheel modes) evaluated at once by one replica; "
        "a sweep waits for room (at least one of the largest, 1,000,000, fits).",
    )
    sweep_wait: float = _duration(
        30.0, 3600, "Longest a sweep waits for room before it is answered 503 with Retry-After"
    )
    max_body_bytes: int = Field(
        default=32 * 1024 * 1024, ge=1024, description="Largest accepted request body [bytes]."
    )
    data_dir: Path = Field(default=Path("./data"), description="Job store directory.")
    queue_url: str | None = Field(
        default=None,
        description="The job queue: absent or sqlite: for the embedded SQLite queue in "
        "data_dir, or redis://host:port/db. It carries job ids only: what it loses is queued "
        "again from the store.",
    )
    store_url: str | None = Field(
        default=None,
        description="The job store of record: absent or sqlite: for SQLite in data_dir, or "
        "postgresql://user@host:port/database (a schema by ?options=-csearch_path%3Dname).",
    )
    store_pool_size: int = Field(
        default=10, ge=1, le=1000, description="Connections of the PostgreSQL store's pool."
    )
    lease_duration: float = _duration(
        30.0,
        3600,
        "How long a running job's lease lasts unless its worker renews it (every third of it); "
        "a job whose lease ran out is queued again",
    )
    max_attempts: int = Field(
        default=3,
        ge=1,
        le=100,
        description="Runs a job may start (a lease that ran out ends one); after the last, "
        "the job ends failed (code worker_lost).",
    )
    node_name: str | None = Field(
        default=None,
        min_length=1,
        max_length=200,
        description="This machine's name in job leases and worker rows (default: its host "
        "name). The processes of one machine share it, and no two machines may: a lease "
        "holder of this machine whose process has ended is taken as gone at once, without "
        "waiting for its lease to run out.",
    )
    log_format: Literal["json", "text"] = Field(
        default="json",
        description="Log lines as JSON objects (with the request id) or as plain text.",
    )
    max_job_steps: int = Field(
        default=50_000_000,
        ge=1000,
        description="Step attempts one simulation job may take (about 50–100 s of a core); a "
        "request whose estimate exceeds it is refused at submission.",
    )
    max_job_seconds: float = _duration(600.0, 86_400, "Wall time one simulation job may take")
    max_queued_jobs: int = Field(
        default=10_000,
        ge=1,
        description="Jobs queued or running at once; a submission beyond answers 429.",
    )
    max_queued_jobs_per_caller: int = Field(
        default=1_000,
        ge=1,
        description="Jobs one API key may have queued or running at once (with API keys "
        "only); a submission beyond answers 429.",
    )
    job_retention: float = _duration(
        7 * 86_400.0, 100 * 365 * 86_400, "How long a finished job and its result are kept"
    )
    api_keys: str | None = Field(
        default=None,
        description="Comma-separated API keys; absent: the service is open. With keys every "
        "endpoint but /health and /ready needs one, and a caller sees only its own jobs.",
    )
    body_timeout: float = _duration(60.0, 3600, "Time a request body may take to arrive (408)")
    max_stream_unread: int = Field(
        default=1 << 30,
        ge=1 << 20,
        description="Bytes of a /predict/stream answer that may wait on disk for a client that "
        "sends before it reads (about 2 million curves of three wheel modes) [bytes].",
    )
    keep_alive_timeout: float = _duration(5.0, 3600, "Time an idle keep-alive connection is held")
    header_timeout: float = _duration(
        10.0, 3600, "Time a request's line and headers may take to arrive (connection closed)"
    )
    max_simulated_cases: int = Field(
        default=32,
        ge=0,
        description="Cases of one /predict request whose level ?amplitude=simulate takes from "
        "the simulation, each wheel mode of a wheel given as wheel.modes counting as one; "
        "beyond, no level (scope warning level_not_simulated).",
    )
    max_simulated_duration: float = _duration(
        10.0, 60, "Longest run ?amplitude=simulate integrates (physical time)"
    )
    max_simulated_seconds: float = _duration(
        30.0, 3600, "Wall time the runs of one ?amplitude=simulate request may take"
    )
    workers: int = Field(
        default_factory=lambda: os.cpu_count() or 1,
        ge=0,
        description="Simulation worker processes of `squeal serve` (0: the API alone) and of "
        "`squeal worker`.",
    )

    @property
    def api_key_list(self) -> tuple[str, ...]:
        """The API keys, without blanks."""
        return tuple(k.strip() for k in (self.api_keys or "").split(",") if k.strip())


@cache
def get_settings() -> Settings:
    return Settings()
