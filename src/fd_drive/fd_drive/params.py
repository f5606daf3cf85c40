"""The schema of node ``drive`` (pure): common graph parameters, the drive core's
``DriveParams`` and the node's own settings (supply sharing, faults, state decimation)."""

from __future__ import annotations

import dataclasses

from fd_common.params import node_schema, with_read_only
from fd_common.schema import ParamSpec, build, specs_of

from fd_drive.core.params import DriveParams, split_supply

#: safety-critical: changing them at runtime would change the current-to-force scale under a
#: running controller
RUNTIME_READ_ONLY = frozenset({'rated_current', 'underlap', 'pad_area'})


def drive_node_specs() -> list[ParamSpec]:
    return with_read_only(specs_of(DriveParams), RUNTIME_READ_ONLY) + [
        ParamSpec('friction_enabled', 'bool', True, 'false: no friction damper at this corner '
                  '(the passive car); the drive still runs and reports', read_only=True),
        ParamSpec('supply_mode', 'str', 'per_corner', 'per_corner: own pump and relief valve; '
                  'split: this corner integrates a quarter of one shared supply (Qp/4, '
                  'Vhose/4), exact when the four valves draw alike (the batch engine couples '
                  'the four valves on one supply exactly)', choices=('per_corner', 'split'),
                  read_only=True),
        ParamSpec('command_rate', 'float', 100.0, 'rate of the valve commands (the controller '
                  'rate); lockstep waits for a command on those steps', unit='Hz', lo=1.0,
                  hi=10000.0, read_only=True),
        ParamSpec('state_decimation', 'int', 1, 'publish drive_state every N exchange steps',
                  lo=1, hi=1000, read_only=True),
        ParamSpec('fault.stuck', 'bool', False, 'valve stuck: the spool is driven to '
                  'fault.stuck_position whatever the command'),
        ParamSpec('fault.stuck_position', 'float', 0.0, 'stuck spool position as a fraction '
                  'of the underlap (-1 vents, +1 full supply)', lo=-1.0, hi=1.0),
        ParamSpec('fault.pump_failure', 'bool', False, 'loss of supply: pump flow 0'),
        ParamSpec('fault.bulk_modulus_factor', 'float', 1.0, 'air in the oil: the bulk '
                  'modulus is multiplied by this factor', lo=1e-3, hi=1.0),
        ParamSpec('fault.mu_factor', 'float', 1.0, 'friction-coefficient change (e.g. 0.375 '
                  'for the lubricated pad, 0.15/0.4)', lo=0.0, hi=3.0),
    ]


def node_specs() -> list[ParamSpec]:
    return node_schema(500.0, drive_node_specs())


def effective_drive_params(values: dict) -> DriveParams:
    """The DriveParams a drive runs with: the configured values, the supply share and the
    injected faults (pump failure, air in the oil, friction change) applied."""



    p = build(DriveParams, values)
    if values.get('supply_mode', 'per_corner') == 'split':
        p = split_supply(p)
    changes = {}
    if values.get('fault.pump_failure', False):
        changes['pump_flow'] = 0.0
    f = float(values.get('fault.bulk_modulus_factor', 1.0))
    if f != 1.0:
        changes['bulk_modulus'] = p.bulk_modulus * f
        changes['air_bulk_modulus'] = p.air_bulk_modulus * f
        changes['oil_bulk_modulus'] = p.oil_bulk_modulus * f
        changes['hose_bulk_modulus'] = p.hose_bulk_modulus * f
    m = float(values.get('fault.mu_factor', 1.0))
    if m != 1.0:
        changes['mu'] = p.mu * m
    return dataclasses.replace(p, **changes) if changes else p


def command_current(values: dict, p: DriveParams, current: float) -> float:
    """The current the valve actually sees: the command, or the stuck-valve fault's."""
    if values.get('fault.stuck', False):
        return float(values['fault.stuck_position']) * p.underlap / p.kz
    return current
