"""The node kinds of a graph, in one table: package, executable, schema and class.

Everything that starts, composes, validates or documents a node looks its kind up here: the
scenario loader (its schema), the graph description and the emitted scripts (package and
executable), the composed process (its class), the fault and fuzz trials (the instances).
Schemas and classes are named as ``module:attribute`` and imported on first use, so this
module imports neither rclpy nor the node packages.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass
from typing import Any

from fd_common.corners import CORNERS
from fd_common.schema import ParamSpec


@dataclass(frozen=True)
class NodeKind:
    """One kind of node: where it is and what it needs."""

    package: str
    executable: str
    #: ``module:function`` returning the parameter schema (a pure module)
    specs: str
    #: ``module:class`` of the rclpy node (imported only to compose or run one)
    node_class: str


KINDS: dict[str, NodeKind] = {
    'road': NodeKind('fd_road', 'road', 'fd_road.params:node_specs', 'fd_road.node:RoadNode'),
    'plant': NodeKind('fd_plant', 'plant', 'fd_plant.params:node_specs',
                      'fd_plant.node:PlantNode'),
    'drive': NodeKind('fd_drive', 'drive', 'fd_drive.params:node_specs',
                      'fd_drive.node:DriveNode'),
    'controller': NodeKind('fd_controller', 'controller', 'fd_controller.params:node_specs',
                           'fd_controller.node:ControllerNode'),
    'recorder': NodeKind('fd_bringup', 'recorder', 'fd_bringup.bag.recorder_params:node_specs',
                         'fd_bringup.bag.recorder:RecorderNode'),
    'master': NodeKind('fd_bringup', 'lockstep_master', 'fd_bringup.master:master_specs',
                       'fd_bringup.master:LockstepMaster'),
}

#: the model graph's node instances (fully qualified name -> kind): what a scenario sets
MODEL_NODES: dict[str, str] = {
    '/road': 'road',
    '/plant': 'plant',
    **{f'/{c}/drive': 'drive' for c in CORNERS},
    '/controller': 'controller',
}

#: fully qualified names of the bring-up's own nodes, when a run has them
RECORDER_FQN = '/recorder'
MASTER_FQN = '/lockstep_master'


def _attr(ref: str) -> Any:
    mod, name = ref.split(':')
    return getattr(importlib.import_module(mod), name)


def node_specs(kind: str) -> list[ParamSpec]:
    """The parameter schema of ``kind`` (every parameter with its descriptor)."""
    return list(_attr(KINDS[kind].specs)())


def node_class(kind: str) -> Any:
    """The rclpy node class of ``kind`` (imports rclpy and the node's package)."""
    return _attr(KINDS[kind].node_class)


def entry(kind: str, params: dict[str, Any]) -> dict[str, Any]:
    """One node of a graph description (:func:`fd_bringup.graph.describe`)."""
    k = KINDS[kind]
    return {'kind': kind, 'pkg': k.package, 'exe': k.executable, 'params': params}
