"""Routes of placement maps and grasp-approach densities (paper 004)."""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Path, Query

from app.auth_gate import GatedRoute
from app.deps import CurrentEnvironment, CurrentObject, ReadSessionDep
from app.schemas.surfaces import GraspDensityRead, PlaceDensityRead, SurfaceRead
from app.services import surfaces as service
from learning.placement import RESOLUTION

router = APIRouter(route_class=GatedRoute, tags=["placement"])

SurfaceId = Annotated[str, Path(min_length=3, max_length=300,
                                description="<environment name or id>.<table|tray>")]


@router.get("/environments/{environment_id}/surfaces")
def list_surfaces(environment: CurrentEnvironment, session: ReadSessionDep) -> list[SurfaceRead]:
    """The surfaces of the environment's simulated scene and their ids."""
    return [SurfaceRead(**s) for s in service.list_surfaces(session=session,
                                                             environment=environment)]


@router.get("/surfaces/{surface_id}/place-density",
            summary="Occupancy, signed distance field and place density of a surface")
def place_density(
    surface_id: SurfaceId,
    session: ReadSessionDep,
    object_ref: Annotated[str | None, Query(alias="object", min_length=1, max_length=300,
                                            description=(
        "The object to put down (name or id in the environment): adds where it fits, the "
        "density learned from past placements of its shape, and the point chosen."))] = None,
    resolution: Annotated[float, Query(ge=0.005, le=0.1, description="Cell side (m).")]
    = RESOLUTION,
) -> PlaceDensityRead:
    """The surface as the current simulated scene has it: the last executed plan's final
    poses, else the scene as laid out."""
    return PlaceDensityRead(**service.place_density(session=session, surface_id=surface_id,
                                                    object_ref=object_ref, resolution=resolution))


@router.get("/objects/{object_id}/grasp-density",
            summary="The von Mises-Fisher density of successful approach directions")
def grasp_density(
    obj: CurrentObject,
    session: ReadSessionDep,
    samples: Annotated[int, Query(ge=0, le=service.MAX_SAMPLES)] = 100,
    seed: Annotated[int, Query(ge=0, le=2**31 - 1)] = 0,
) -> GraspDensityRead:
    """Fitted to the approaches of every stored successful action whose tool has this
    object's shape."""
    return GraspDensityRead(**service.grasp_density(session=session, obj=obj, samples=samples,
                                                    seed=seed))
