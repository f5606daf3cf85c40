"""The schema of node ``road`` (pure): common graph parameters + ``RoadParams``."""

from __future__ import annotations

from fd_common.params import node_schema
from fd_common.schema import ParamSpec, build, specs_of

from fd_road.core import RoadModel, RoadParams


def road_node_specs() -> list[ParamSpec]:
    return specs_of(RoadParams) + [
        ParamSpec('lookahead', 'int', 20, 'lockstep: profiles published ahead of the clock '
                  '(keeps the road off the critical path; must stay below the QoS depth 100)',
                  lo=0, hi=90, read_only=True),
    ]


def node_specs() -> list[ParamSpec]:
    return node_schema(500.0, road_node_specs())


def build_road(values: dict) -> RoadModel:
    """The road model of the node's flat values (node and batch engine alike)."""
    return RoadModel(build(RoadParams, values))
