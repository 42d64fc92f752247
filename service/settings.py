"""Service settings, read from ``UAVPLAN_*`` environment variables (e.g. ``UAVPLAN_WORKERS=4``)."""

from __future__ import annotations

from pydantic import Field, field_validator
from pydantic_settings import BaseSettings, SettingsConfigDict


class Settings(BaseSettings):
    model_config = SettingsConfigDict(env_prefix="UAVPLAN_", extra="ignore")

    max_fe: int = Field(100_000, ge=1, description="most function evaluations one plan may ask for")
    max_experiment_fe: int = Field(
        2_500_000, ge=1, description="most runs x algorithms x max_fe in one experiment job"
    )
    max_samples: int = Field(2000, ge=4, description="most path samples a scenario may ask for")
    max_control_points: int = Field(60, ge=1, description="most free control points")
    max_threats: int = Field(100, ge=0, description="most radars, artillery or no-fly zones (each)")
    max_terrain_work: int = Field(
        20_000_000, ge=1, description="most terrain cells x peaks rasterised for one scenario"
    )
    max_body_bytes: int = Field(1 << 20, ge=1024, description="largest request body accepted")
    request_timeout_s: float = Field(60.0, gt=0, description="a synchronous request's deadline")
    job_timeout_s: float = Field(3600.0, gt=0, description="a job's deadline; then it is cancelled")
    workers: int = Field(2, ge=1, description="worker processes")
    queue_size: int = Field(8, ge=0, description="tasks waiting beyond the busy workers")
    max_jobs: int = Field(200, ge=1, description="job records kept; the oldest finished go first")
    job_ttl_s: float = Field(3600.0, gt=0, description="how long a finished job's result is kept")
    api_key: str | None = Field(None, description="if set, every endpoint but /health needs it")
    dask_address: str | None = Field(None, description="run tasks on this Dask scheduler instead")
    warm_up: bool = Field(True, description="plan a tiny path in each worker at start (JIT)")
    header_timeout_s: float = Field(
        10.0, gt=0, le=3600, description="a request's line and headers must arrive within this"
    )
    body_timeout_s: float = Field(
        30.0, gt=0, le=3600, description="a request's body must arrive within this (else 408)"
    )
    shutdown_timeout_s: float = Field(
        15.0,
        gt=0,
        le=3600,
        description="on SIGTERM, in-flight requests get this long to finish; then the rest is "
        "cancelled and the process exits (a couple of seconds later at most)",
    )
    scenario_cache_bytes: int = Field(
        64 << 20, ge=0, description="validated scenarios kept in the server, in bytes"
    )
    terrain_cache_bytes: int = Field(
        96 << 20, ge=0, description="rasterised terrains kept in each worker, in bytes"
    )
    parse_concurrency: int = Field(
        2, ge=1, description="request bodies validated at once (each may rasterise a terrain)"
    )

    @field_validator("api_key")
    @classmethod
    def _not_empty(cls, key: str | None) -> str | None:
        if key is not None and not key.strip():
            raise ValueError("is empty; unset it to turn authentication off")
        return key
