"""The schema of node ``controller`` (pure): common graph parameters, ``ControllerParams``
and, under ``drive.*``, the drive parameters the inverse static map needs (the bring-up copies
them from the scenario's drive section, so controller and drives agree)."""

from __future__ import annotations

from fd_common.params import node_schema, with_read_only
from fd_common.schema import ParamSpec, build, specs_of
from fd_drive.core.params import DriveParams

from fd_controller.core import ControllerParams
from fd_controller.core.params import NEEDS_PRESSURE, needs_state

DRIVE_PREFIX = 'drive.'


#: start-up only: the current limit and the drive constants that must match the drives
RUNTIME_READ_ONLY = frozenset({'current_saturation', 'drive.rated_current', 'drive.underlap',
                               'drive.pad_area'})


def controller_node_specs() -> list[ParamSpec]:
    return with_read_only(specs_of(ControllerParams) + specs_of(DriveParams, prefix=DRIVE_PREFIX),
                          RUNTIME_READ_ONLY)


def node_specs() -> list[ParamSpec]:
    return node_schema(100.0, controller_node_specs())


def needs_plant_state(law: str, signal_chain: str = 'project',
                      velocity_source: str = 'auto') -> bool:
    """True when the controller reads ``plant/state`` (see
    :func:`fd_controller.core.params.needs_state`)."""
    return needs_state(law, signal_chain, velocity_source)


def needs_pressure(law: str) -> bool:
    return law in NEEDS_PRESSURE


def build_controller(values: dict) -> tuple[ControllerParams, DriveParams]:
    """Controller parameters and the drive parameters of its inverse map, from the node's
    flat values (used by the node and the batch engine alike)."""
    cp = build(ControllerParams, values)
    dp = build(DriveParams, {k[len(DRIVE_PREFIX):]: v for k, v in values.items()
                             if k.startswith(DRIVE_PREFIX)})
    return cp, dp
