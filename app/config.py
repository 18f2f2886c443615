"""Settings from the environment (prefix ``AKG_``); no config file is needed to start."""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path
from typing import Literal

from pydantic import Field
from pydantic_settings import BaseSettings, SettingsConfigDict

from graph.db import DEFAULT_DATABASE_URL

__all__ = ["Settings", "get_settings", "PROJECT_ROOT"]

PROJECT_ROOT = Path(__file__).resolve().parent.parent


class Settings(BaseSettings):
    """Service settings; each field can be set as ``AKG_<NAME>`` (or in an optional ``.env``)."""

    model_config = SettingsConfigDict(env_prefix="AKG_", env_file=".env", extra="ignore")

    database_url: str = Field(
        DEFAULT_DATABASE_URL,
        description="SQLAlchemy URL: sqlite:///path.db or postgresql+psycopg://user@host:port/db",
    )
    host: str = "127.0.0.1"
    port: int = Field(8000, ge=1, le=65535)
    log_level: Literal["critical", "error", "warning", "info", "debug"] = "info"
    workers: int = Field(1, ge=1, le=64, description="Server processes (uvicorn workers).")
    max_active_runs: int = Field(
        2, ge=1, le=1000,
        description="Learning runs queued or running at once (each is a worker process).")
    data_dir: Path = Field(PROJECT_ROOT / "data", description="Folder of the bundled data.")


@lru_cache
def get_settings() -> Settings:
    return Settings()
