"""The schema of node ``road`` (pure): common graph parameters + ``RoadParams``."""

from __future__ import annotations

from fd_common.params import common_specs
from fd_common.schema import ParamSpec, specs_of

from fd_road.core import RoadParams


def node_specs() -> list[ParamSpec]:
    return common_specs(500.0) + specs_of(RoadParams)
