"""Schemas of placement maps and approach densities (paper 004)."""

from __future__ import annotations

from typing import Any

from app.schemas.common import ReadSchema

__all__ = ["SurfaceRead", "PlaceDensityRead", "GraspDensityRead"]


class SurfaceRead(ReadSchema):
    id: str
    environment: str
    surface: str
    size_m: list[float]
    object: str | None = None


class PlaceDensityRead(ReadSchema):
    """Grids are rows along the surface frame's y, each a list of columns along its x;
    ``sdf`` is null where there is no boundary (a surface without a valid cell)."""

    id: str
    environment: str
    surface: str
    size_m: list[float]
    resolution_m: float
    rows: int
    columns: int
    frame: str
    source: str
    plan: int | None
    objects: list[dict[str, Any]]
    occupancy: list[list[int]]
    sdf: list[list[float | None]]
    object: str | None
    shape: str | None
    placements: int
    method: str | None
    reach_m: list[float] | None = None
    point: list[float] | None
    fits: list[list[int]] | None
    density: list[list[float | None]] | None
    model: dict[str, Any] | None
    valid_rate: float | None


class GraspDensityRead(ReadSchema):
    object: str
    object_id: int
    shape: str
    grasps: int
    mean_direction: list[float] | None
    concentration: float | None
    spread_deg_95: float | None
    samples: list[list[float]]
