"""The schema of node ``plant`` (pure): common graph parameters, model selection, the
initial state (``initial_body_displacement``), the parameters of every model group
(``one_dof.*``, ``quarter_car.*``, ``full_car.*``), the working-space sensor (``sensor.*``)
and the sensor faults (``fault.*``)."""

from __future__ import annotations

from typing import Any

import numpy as np
from fd_common.lockstep import decimation
from fd_common.params import node_schema
from fd_common.schema import ParamSpec

from fd_plant.core import MODEL_NAMES, PRESETS, flat_specs, params_from_flat

GROUPS = ('one_dof', 'quarter_car', 'full_car', 'sensor')

#: Largest |initial_body_displacement| accepted [m] (well beyond any suspension travel).
INITIAL_BODY_MAX = 1.0
INITIAL_BODY_DOC = (
    'initial state of a free response: the sprung mass (1-DOF: the mass; quarter car: the '
    'body x1; 7-DOF: the body bounce z at the CG, pitch and roll 0) starts this far from its '
    'static equilibrium over a level road at 0, positive up, at rest, every other coordinate '
    '(wheels, rear axle) at its equilibrium: q = [d, 0, ...], q_dot = 0 (thesis §4.4: the '
    '1-DOF mass and §4.5: the 2-DOF body displaced 0.2 m, the wheel at equilibrium). Applied '
    'once, when the plant starts (read-only at runtime); 0: static equilibrium at rest')


def plant_specs() -> list[ParamSpec]:
    presets = ('',) + tuple(sorted(PRESETS))
    specs = [
        ParamSpec('model', 'str', 'full_car', 'plant model', choices=tuple(MODEL_NAMES),
                  read_only=True),
        ParamSpec('preset', 'str', '', 'named parameter preset of the model (empty: Appendix D '
                  'defaults); <model>.* values that differ from the Appendix D defaults '
                  'override it', choices=presets, read_only=True),
        ParamSpec('seed', 'int', 1, 'seed of the sensor noise', lo=0, hi=2**31 - 1,
                  read_only=True),
        ParamSpec('initial_body_displacement', 'float', 0.0, INITIAL_BODY_DOC, unit='m',
                  lo=-INITIAL_BODY_MAX, hi=INITIAL_BODY_MAX, read_only=True),
        ParamSpec('state_decimation', 'int', 1, 'publish plant/state every N exchange steps',
                  lo=1, hi=1000, read_only=True),
        ParamSpec('ws_publish_rate', 'float', 0.0, 'rate of the measured working spaces '
                  '(plant/working_space; the sensor is read only then); 0: every plant step. '
                  'Must divide the plant rate. Lockstep scenarios default to the controller '
                  'rate, the only samples the controller reads', unit='Hz', lo=0.0, hi=10000.0,
                  read_only=True),
        ParamSpec('fault.ws_bias', 'float_array', (0.0, 0.0, 0.0, 0.0),
                  'working-space sensor bias per corner (fault injection)', unit='m',
                  lo=-1.0, hi=1.0, length=4),
        ParamSpec('fault.ws_noise', 'float_array', (0.0, 0.0, 0.0, 0.0),
                  'extra working-space sensor noise std per corner (noise burst)', unit='m',
                  lo=0.0, hi=1.0, length=4),
        ParamSpec('fault.ws_freeze', 'float_array', (0.0, 0.0, 0.0, 0.0),
                  '1 freezes the working-space reading of that corner (still flagged valid)',
                  lo=0.0, hi=1.0, length=4),
        ParamSpec('fault.ws_dropout', 'float_array', (0.0, 0.0, 0.0, 0.0),
                  '1 drops that corner out (reading held, flagged invalid)',
                  lo=0.0, hi=1.0, length=4),
    ]
    for g in GROUPS:
        specs += flat_specs(g)
    return specs


def node_specs() -> list[ParamSpec]:
    return node_schema(500.0, plant_specs())


_SPEC_MAP: dict[str, ParamSpec] | None = None


def _spec_map() -> dict[str, ParamSpec]:
    global _SPEC_MAP
    if _SPEC_MAP is None:
        _SPEC_MAP = {s.name: s for s in plant_specs()}
    return _SPEC_MAP


def build_model_params(values: dict[str, Any]):
    """Model parameters from the node's flat values: the preset first, then every
    ``<model>.*`` value that differs from its Appendix D default (used by the node and the
    batch engine alike)."""
    specs = _spec_map()
    model = values['model']
    explicit = {k: v for k, v in values.items()
                if k.startswith(model + '.') and v != specs[k].default}
    return params_from_flat(model, explicit, preset=values['preset'] or None)


def initial_state(values: dict[str, Any], n_x: int) -> np.ndarray | None:
    """The plant's state ``[q; q_dot]`` (``n_x`` values) at start from
    ``initial_body_displacement`` (q[0], the sprung-mass bounce in every model, see
    :mod:`fd_plant.core.models`), or None for the static equilibrium at rest (the plant's
    own start, left untouched)."""
    d = float(values['initial_body_displacement'])
    if d == 0.0:
        return None
    x0 = np.zeros(n_x)
    x0[0] = d
    return x0


def apply_initial_state(plant, values: dict[str, Any]) -> None:
    """Reset a freshly built plant to :func:`initial_state` (nothing at equilibrium), as the
    node and the batch engine both do, so that they start from the same bits."""
    x0 = initial_state(values, plant.n_x)
    if x0 is not None:
        plant.reset(x0, time=plant.time)


def ws_decimation(values: dict[str, Any]) -> int:
    """Plant steps per ``plant/working_space`` sample (and sensor reading): 1 when
    ``ws_publish_rate`` is 0, else ``rate / ws_publish_rate`` (ParameterError if not whole)."""
    r = values['ws_publish_rate']
    return 1 if not r else decimation(values['rate'], r, 'ws_publish_rate')


def build_sensor_params(values: dict[str, Any]):
    """Working-space sensor parameters from the node's flat values."""
    return params_from_flat('sensor', values)


def apply_sensor_faults(sensor, values: dict[str, Any]) -> None:
    """Set the sensor faults of the ``fault.ws_*`` parameters (flags are 0/1 per corner)."""
    sensor.clear_faults()
    for i in range(4):
        sensor.set_bias(i, values['fault.ws_bias'][i])
        sensor.set_noise_burst(i, values['fault.ws_noise'][i])
        sensor.set_freeze(i, values['fault.ws_freeze'][i] >= 0.5)
        sensor.set_dropout(i, values['fault.ws_dropout'][i] >= 0.5)
