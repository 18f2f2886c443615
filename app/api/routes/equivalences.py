"""Routes of affordance equivalences and the Bayesian networks behind them (paper 000)."""

from __future__ import annotations

from fastapi import APIRouter, Response, status

from app.auth_gate import GatedRoute
from app.auth import needs
from app.deps import CurrentNetwork, Limit, Offset, ReadSessionDep, SessionDep
from app.schemas.common import Page
from app.schemas.equivalences import EquivalenceIn, EquivalenceRead, NetworkIn, NetworkRead
from app.services import equivalences as service

router = APIRouter(route_class=GatedRoute, tags=["learning"])


@router.post("/equivalences",
             summary="Which (actor, action, object) configurations reach an effect, and how "
                     "they are equivalent",
             openapi_extra=needs("read"))
def find(data: EquivalenceIn, session: ReadSessionDep) -> EquivalenceRead:
    """Learns a Bayesian network over the selected actions (hill climbing with the MDL
    score), asks it P(effect | actor, action, object) for every observed configuration,
    and classifies each pair above ``theta`` by paper 000's Tables 1 and 2."""
    return service.find_equivalences(session=session, data=data)


@router.post("/networks", status_code=status.HTTP_201_CREATED,
             summary="Learn a network as POST /equivalences does, and store it as a graph")
def create(data: NetworkIn, session: SessionDep) -> NetworkRead:
    """Its variables and edges become ``Network`` and ``Variable`` nodes of the Cypher
    projection (``HAS_VARIABLE``, ``PARENT_OF``) and are drawn by the dashboard."""
    return service.create_network(session=session, data=data)


@router.get("/networks")
def list_networks(session: SessionDep, limit: Limit = 50, offset: Offset = 0
                  ) -> Page[NetworkRead]:
    return service.list_networks(session=session, limit=limit, offset=offset)


@router.get("/networks/{network_id}")
def read_network(network: CurrentNetwork) -> NetworkRead:
    return service.network_read(network)


@router.delete("/networks/{network_id}", status_code=status.HTTP_204_NO_CONTENT,
                openapi_extra=needs("admin"))
def delete_network(network: CurrentNetwork, session: SessionDep) -> Response:
    service.delete_network(session=session, network=network)
    return Response(status_code=status.HTTP_204_NO_CONTENT)
