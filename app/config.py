"""Settings from the environment (prefix ``AKG_``); no config file is needed to start."""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path
from typing import Literal

from pydantic import Field, field_validator
from pydantic_settings import BaseSettings, SettingsConfigDict

from app.bounds import MAX_BODY_BYTES, MAX_PAGE_SIZE, MAX_RANKED_PAIRS
from graph import DEFAULT_DATABASE_URL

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
    log_format: Literal["json", "text"] = Field(
        "json", description="The server's log lines: one JSON object each (time, level, "
        "logger, message, request_id, and an access line's fields), or text for people.")
    workers: int = Field(1, ge=1, le=64, description="Server processes (uvicorn workers).")
    max_active_runs: int = Field(
        2, ge=1, le=1000,
        description="Learning runs queued or running at once (each is a worker process).")
    max_body_bytes: int = Field(
        MAX_BODY_BYTES, ge=1024, le=1 << 30, description="Largest request body (declared or "
        "chunked); beyond it 413. `akg import FILE` has no limit.")
    max_anonymous_body_bytes: int = Field(
        1 << 20, ge=1024, le=1 << 30, description="Largest body a caller without a key may "
        "send to the routes open to it (predictions, Cypher, with AKG_READ_ACCESS=open); "
        "beyond it 413.")
    max_batch_items: int = Field(
        1000, ge=1, le=1000, description="Items per batch request (objects/bulk, "
        "demonstrations, ad-hoc objects of a prediction); beyond it 422 naming the field.")
    max_ranked_pairs: int = Field(
        MAX_RANKED_PAIRS, ge=1, le=MAX_RANKED_PAIRS, description="Ordered pairs a prediction "
        "of a two-role affordance (stack, insert) may rank; beyond it 422 naming the objects.")
    max_page_size: int = Field(
        MAX_PAGE_SIZE, ge=1, le=MAX_PAGE_SIZE, description="Largest `limit` of a listing; "
        "beyond it 422 naming `limit`.")
    max_runs_per_key: int = Field(
        2, ge=1, le=1000, description="Learning runs one API key may have queued or running "
        "at once (within max_active_runs).")
    max_event_streams: int = Field(
        500, ge=1, le=100_000, description="Event streams (GET /events) one server process "
        "keeps open at once; beyond it 503 with Retry-After. One poll of the events table "
        "feeds them all (app.event_feed).")
    max_event_streams_per_client: int = Field(
        8, ge=1, le=100_000, description="Event streams one client (an API key, or an "
        "address without one) may hold open in a server process; beyond it 429.")
    max_claims_per_actor: int = Field(
        4, ge=1, le=10_000, description="Experiments one actor may hold claimed (leases not "
        "yet expired) at once; a further claim answers 429 with Retry-After, so a greedy "
        "robot cannot lease every open experiment away from the others.")
    max_lease_seconds: float = Field(
        3600.0, gt=0, le=86_400, description="The longest lease a claim may ask for "
        "(ttl_seconds); beyond it 422.")
    data_dir: Path = Field(PROJECT_ROOT / "data", description="Folder of the bundled data.")
    reports_dir: Path = Field(PROJECT_ROOT / "reports", description="Folder of the "
                              "evaluation reports (`akg evaluate --out`) the API and the "
                              "dashboard list.")
    cypher_dir: Path | None = Field(
        None, description="Folder of the Cypher projection's snapshots (default: beside a "
        "SQLite file as <name>.cypher/, else var/cypher/<database>/). Processes sharing "
        "a database should share it: one builds, the others read.")
    cypher_model_floor: float = Field(
        1e-6, ge=0, le=1, description="Models below this posterior weight are left out of "
        "the Cypher projection.")
    cypher_model_cap: int = Field(
        10_000, ge=1, le=1_000_000, description="At most this many models per pool in the "
        "Cypher projection, heaviest first.")
    cypher_timeout_ms: int = Field(2_000, ge=10, le=600_000,
                                   description="Default time limit of a Cypher query.")
    cypher_max_timeout_ms: int = Field(30_000, ge=10, le=3_600_000,
                                       description="Largest timeout_ms a query may ask for.")
    cypher_max_rows: int = Field(10_000, ge=1, le=1_000_000,
                                 description="Row cap of a Cypher answer (sets truncated).")
    cypher_workers: int = Field(
        2, ge=1, le=64, description="Query worker processes that run Cypher queries (each "
        "runs one query at a time; a query waits for a free one up to its timeout, then "
        "answers 503).")
    cypher_worker_memory_mb: int = Field(
        2048, ge=1024, le=1_048_576, description="Address space one query worker may use "
        "(RLIMIT_AS), page cache included; a query needing more answers 422. A worker "
        "opens snapshots of up to a quarter of it (the engine reserves that much).")
    cypher_worker_cpu_seconds: int = Field(
        60, ge=1, le=86_400, description="CPU seconds one query may use in its worker "
        "(RLIMIT_CPU), beside its timeout_ms of wall time.")
    cors_origins: list[str] = Field(
        default_factory=list, description="Browser origins (scheme://host[:port]) other "
        "web pages may call the API from (CORS); empty, the default: none. A JSON list, "
        'e.g. AKG_CORS_ORIGINS=\'["http://lab-dashboard:3000"]\'.')

    read_access: Literal["open", "key"] = Field(
        "open", description="open: reads (GET, predictions, Cypher) need no key; key: "
        "they need a key with the read scope. Writes always need a key (app.auth).")
    rate_limit: str = Field(
        "100/second", description="Requests allowed per API key (per client address "
        "without a key) in each server process, as moving windows such as "
        "'100/second;3000/minute'; beyond them 429 with Retry-After. Empty: no limit. "
        "With several workers each counts its own share.")
    rate_limit_delay_ms: int = Field(
        100, ge=0, le=10_000, description="How long a request over the rate limit waits "
        "for its 429: a client retrying in a loop slows down instead of taking the "
        "server's time from the others.")
    forwarded_allow_ips: str = Field(
        "", description="Addresses of the reverse proxies whose X-Forwarded-For and "
        "X-Forwarded-Proto headers say who the client is (uvicorn's --forwarded-allow-ips: "
        "comma-separated addresses or networks, '*' for any); empty, the default: none, so "
        "a client cannot pick the address its per-address rate limit counts.")
    key_cache_seconds: float = Field(
        2.0, ge=0, le=300, description="How long a server process trusts its last look-up "
        "of a key: a revoked key is refused everywhere within this time (0: every "
        "request looks its key up).")
    local_key_file: Path = Field(
        PROJECT_ROOT / "var" / "local-admin.key", description="Where `akg keys local` "
        "(run by `make run`) keeps the laptop's admin key, and where the HTTP commands "
        "of `akg` look for a key when AKG_API_KEY is not set.")

    @field_validator("rate_limit")
    @classmethod
    def _parse_rate_limit(cls, value: str) -> str:
        from limits import parse_many

        if value.strip():
            try:
                parse_many(value)
            except ValueError as error:
                raise ValueError(f"not a rate such as '100/second;3000/minute': {error}")
        return value


@lru_cache
def get_settings() -> Settings:
    return Settings()
