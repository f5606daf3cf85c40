"""Pure core of the friction-damper drive (no ROS): parameters, dynamic model, static map.

Public API
----------
:class:`DriveParams`, :func:`split_supply`, :class:`DriveError`
    parameters (Appendix D defaults) and the per-node share of a common supply.
:class:`Drive`, :class:`SharedSupplyDrives`, :class:`DriveState`
    dynamic drive (per-corner supply) and four drives on one pump.
:mod:`fd_drive.core.static_map`
    ``static_pressure``, ``spool_for_pressure``, ``current_for_normal_force``,
    ``normal_force_for_current`` (the controller's inverse model).
:func:`linear_gains`, :func:`pressure_transfer`
    linearised valve/actuator analysis (N36-N38).
"""

from .drive import Drive, DriveState, SharedSupplyDrives
from .friction import FrictionPad, sgn
from .linear import LinearGains, linear_gains, pressure_transfer
from .params import (
    BULK_MODELS,
    FRICTION_MEMORIES,
    FRICTION_MODELS,
    SPOOL_MODELS,
    DriveError,
    DriveParams,
    split_supply,
)
from .static_map import (
    current_for_normal_force,
    min_pressure_closed_form,
    normal_force_for_current,
    pressure_range,
    spool_for_pressure,
    static_pressure,
    static_supply_pressure,
)

__all__ = [
    'BULK_MODELS', 'FRICTION_MEMORIES', 'FRICTION_MODELS', 'SPOOL_MODELS', 'Drive',
    'DriveError', 'DriveParams', 'DriveState', 'FrictionPad', 'LinearGains',
    'SharedSupplyDrives', 'current_for_normal_force', 'linear_gains',
    'min_pressure_closed_form', 'normal_force_for_current', 'pressure_range',
    'pressure_transfer', 'sgn', 'spool_for_pressure', 'split_supply', 'static_pressure',
    'static_supply_pressure',
]
