"""Parameter groups of the plant models and their flat (ROS parameter) naming.

Three model parameter groups (frozen dataclasses built with :func:`fd_common.schema.pfield`)
and one sensor group:

=============  ====================  =========================================
group name     dataclass             model
=============  ====================  =========================================
``one_dof``    :class:`OneDofParams`     1-DOF mass-spring-damper on a moving base
``quarter_car`` :class:`QuarterCarParams` 2-DOF quarter car (model-notes N1-N3)
``full_car``   :class:`FullCarParams`    7-DOF ride model (model-notes N5-N15)
``sensor``     :class:`~fd_plant.core.sensor.SensorParams`  working-space sensor
=============  ====================  =========================================

Flat naming
-----------
A node declares the parameters of a group as ``<group>.<field>`` (for instance
``full_car.k1`` or ``quarter_car.m1``); in a YAML file they nest under the group name::

    plant:
      ros__parameters:
        model: full_car
        full_car:
          k1: 22000.0

:func:`flat_specs` lists the :class:`~fd_common.schema.ParamSpec` of a group with the prefix
applied (defaults optionally taken from a preset) and :func:`params_from_flat` builds the
dataclass back from a ``name -> value`` mapping, ignoring names outside the group's prefix.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from fd_common.corners import CORNERS
from fd_common.schema import (
    FdError,
    ParameterError,
    ParamSpec,
    build,
    flatten,
    pfield,
    specs_of,
    validate_mapping,
)

from fd_plant.core.sensor import SensorParams

__all__ = [
    'PlantError', 'OneDofParams', 'QuarterCarParams', 'FullCarParams', 'PRESETS',
    'MODEL_NAMES', 'CORNER_NAMES', 'flat_specs', 'params_from_flat', 'flatten_nested',
    'group_of', 'RESIDUAL_DAMPING_FRACTION', 'QUARTER_ZETA_PASSIVE', 'QUARTER_ZETA_RESIDUAL',
    'FULL_C_PASSIVE', 'FULL_C_RESIDUAL', 'TYRE_MODELS', 'GRAVITY', 'static_tyre_loads',
]

CORNER_NAMES = CORNERS
"""Corner order used by every 4-array of the package."""

MODEL_NAMES = ('one_dof', 'quarter_car', 'full_car')
"""Model names accepted by :func:`fd_plant.core.make_plant`."""

_INTEGRATORS = ('exact', 'rk4')
TYRE_MODELS = ('linear', 'unilateral')
GRAVITY = 9.81
"""Acceleration of gravity [m/s^2] (static tyre loads of the unilateral tyre)."""

RESIDUAL_DAMPING_FRACTION = 0.4
"""Residual viscous damping kept at a friction corner, as a fraction of the passive damper
(one reading for every model). The thesis keeps the viscous term beside the friction forces
(eq 3.3: ``M q'' + P^T C P q' + P^T K P q + Fd = ...``; §8.2.1 blames the validation mismatch
on "the poor modelling of the residual viscous damping"), and the only value it gives is
§4.4's: the controlled 1-DOF system keeps zeta = 0.1 "to represent the residual viscous
damping" against the passive 0.25, i.e. 0.4 of the passive damping. Applied to the quarter
car that is zeta = 0.1 (c_v = 281 N*s/m); to the full car 0.4 * 400 = 160 N*s/m per friction
corner. Alternatives (parameters ``quarter_car.zeta``, ``full_car.c_corner``): 0 (pure
friction; the full car's wheel hop is then damped by the tyre's c0 alone, zeta about 0.006)
or the full passive damper (eq 3.3 with the Appendix D C)."""

QUARTER_ZETA_PASSIVE = 0.25
"""Appendix D quarter-car damping ratio (passive benchmark)."""

QUARTER_ZETA_RESIDUAL = RESIDUAL_DAMPING_FRACTION * QUARTER_ZETA_PASSIVE
"""Quarter-car damping ratio at the friction corner, 0.1 (§4.4)."""

FULL_C_PASSIVE = 400.0
"""Appendix D passive damper per corner of the 7-DOF model [N*s/m]."""

FULL_C_RESIDUAL = RESIDUAL_DAMPING_FRACTION * FULL_C_PASSIVE
"""Residual viscous damping at a friction corner of the 7-DOF model, 160 N*s/m."""


def static_tyre_loads(params: Any) -> tuple[float, float, float, float]:
    """Static compressive load of each tyre fl, fr, rl, rr [N] (inf where there is no tyre).

    Quarter car: ``(m1 + m2)*g`` at its corner. 7-DOF car: the body weight split by the lever
    arms (moments about the CG: front axle ``m*g*b/(a+b)``, rear ``m*g*a/(a+b)``), halved
    per side, plus the front wheel mass or half the rear axle mass. The 1-DOF rig has none.
    """
    inf = math.inf
    if isinstance(params, QuarterCarParams):
        out = [inf] * 4
        out[params.corner] = (params.m1 + params.m2) * GRAVITY
        return tuple(out)
    if isinstance(params, FullCarParams):
        ab = params.a + params.b
        front = 0.5 * params.m * GRAVITY * params.b / ab + params.m1 * GRAVITY
        rear = 0.5 * params.m * GRAVITY * params.a / ab + 0.5 * params.m2 * GRAVITY
        return (front, front, rear, rear)
    return (inf,) * 4


class PlantError(FdError):
    """An error of the plant package (bad model name, bad step size, bad state shape...)."""


def _positive(obj: Any, *names: str) -> None:
    for name in names:
        value = getattr(obj, name)
        if not (math.isfinite(value) and value > 0.0):
            raise ParameterError(f'{name}: {value!r} must be a finite number > 0')


def _common_check(obj: Any) -> None:
    tyre = getattr(obj, 'tyre_model', 'linear')
    if tyre not in TYRE_MODELS:
        raise ParameterError(f'tyre_model: {tyre!r} is not one of linear, unilateral')
    if obj.integrator not in _INTEGRATORS:
        raise ParameterError(f'integrator: {obj.integrator!r} is not one of exact, rk4')
    if obj.substeps < 1:
        raise ParameterError(f'substeps: {obj.substeps!r} must be >= 1')


_TYRE_DOC = ('tyre contact: linear = the thesis\'s bilateral tyre spring (the model is '
             'linear, model-notes §1: the tyre never leaves the road; a dynamic tyre force '
             'above the static load is then a tensile contact force, counted as lift-off in '
             'the metrics); unilateral = the contact force max(0, static load - dynamic tyre '
             'force) (a lifted wheel is in free flight; the road seen by the tyre follows the '
             'wheel while it is lifted; runs in the Python step loop of the batch engine)')
_SUBSTEPS_DOC = ('integration sub-steps per exchange period; with integrator=exact the result '
                 'is the same for any value (kept for API symmetry with other plants)')
_INTEGRATOR_DOC = ('exact: zero/first-order-hold matrix-exponential discretisation; '
                   'rk4: classical Runge-Kutta reference (for convergence studies)')


@dataclass(frozen=True)
class OneDofParams:
    """1-DOF mass-spring-damper on a moving base (thesis §4.4 study, §5.4 pilot rig).

    ``M x1_ddot = fd - c (x1_dot - z0_dot) - k (x1 - z0)``, ``c = 2 zeta sqrt(k M)``.
    """

    m: float = pfield(165.0, 'moving mass M (thesis §4.4: 165 kg; pilot rig §5.4: 33 kg)',
                      unit='kg', lo=0.0)
    k: float = pfield(12000.0, 'spring rate k (§4.4: 12000 N/m; pilot rig: 2400 N/m)',
                      unit='N/m', lo=0.0)
    zeta: float = pfield(0.25, 'viscous damping ratio (0.25 passive; 0.1 in the controlled '
                         '§4.4 runs as residual damping; pilot rig about 0.2)', unit='1',
                         lo=0.0, hi=10.0)
    corner: int = pfield(3, 'index of the corner (0 fl, 1 fr, 2 rl, 3 rr) that the single '
                         'DOF occupies in the 4-arrays; other corners read 0', lo=0, hi=3)
    substeps: int = pfield(1, _SUBSTEPS_DOC, lo=1, hi=1000)
    integrator: str = pfield('exact', _INTEGRATOR_DOC, choices=_INTEGRATORS)

    @property
    def c(self) -> float:
        """Viscous damping coefficient ``2 zeta sqrt(k m)`` [N·s/m]."""
        return 2.0 * self.zeta * math.sqrt(self.k * self.m)

    def check(self) -> None:
        """Raise :class:`ParameterError` for non-positive mass/stiffness or bad options."""
        _positive(self, 'm', 'k')
        if not (math.isfinite(self.zeta) and self.zeta >= 0.0):
            raise ParameterError(f'zeta: {self.zeta!r} must be a finite number >= 0')
        if self.corner not in (0, 1, 2, 3):
            raise ParameterError(f'corner: {self.corner!r} must be 0, 1, 2 or 3')
        _common_check(self)


@dataclass(frozen=True)
class QuarterCarParams:
    """2-DOF quarter car, model-notes (N1)-(N3), Appendix D values."""

    m1: float = pfield(165.0, 'sprung (body) mass M1', unit='kg', lo=0.0)
    m2: float = pfield(20.0, 'unsprung (wheel) mass M2', unit='kg', lo=0.0)
    ks: float = pfield(12000.0, 'suspension spring rate ks', unit='N/m', lo=0.0)
    kt: float = pfield(148000.0, 'tyre stiffness kt', unit='N/m', lo=0.0)
    zeta: float = pfield(QUARTER_ZETA_PASSIVE, 'viscous damping ratio, c_v = 2 zeta '
                         'sqrt(ks/M1) M1: App. D 0.25 for the passive car; with the friction '
                         'damper the residual viscous damping is 0.4 of the passive value '
                         '(§4.4: zeta 0.1 "to represent the residual viscous damping"; eq 3.3 '
                         'and §8.2.1 keep a viscous term beside the friction force), i.e. 0.1, '
                         'the value the controlled scenarios set; 0 (pure friction) and 0.25 '
                         'are the alternatives', unit='1', lo=0.0, hi=10.0)
    c0: float = pfield(0.0, 'tyre damping (neglected in the thesis quarter car)',
                       unit='N*s/m', lo=0.0)
    corner: int = pfield(3, 'index of the corner (0 fl, 1 fr, 2 rl, 3 rr) the quarter car '
                         'occupies in the 4-arrays; other corners read 0', lo=0, hi=3)
    tyre_model: str = pfield('linear', _TYRE_DOC, choices=TYRE_MODELS)
    substeps: int = pfield(1, _SUBSTEPS_DOC, lo=1, hi=1000)
    integrator: str = pfield('exact', _INTEGRATOR_DOC, choices=_INTEGRATORS)

    @property
    def c(self) -> float:
        """Suspension viscous damping ``2 zeta sqrt(ks m1)`` [N·s/m] (N3)."""
        return 2.0 * self.zeta * math.sqrt(self.ks * self.m1)

    def check(self) -> None:
        """Raise :class:`ParameterError` for non-positive masses/stiffnesses or bad options."""
        _positive(self, 'm1', 'm2', 'ks', 'kt')
        for name in ('zeta', 'c0'):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0.0):
                raise ParameterError(f'{name}: {v!r} must be a finite number >= 0')
        if self.corner not in (0, 1, 2, 3):
            raise ParameterError(f'corner: {self.corner!r} must be 0, 1, 2 or 3')
        _common_check(self)


@dataclass(frozen=True)
class FullCarParams:
    """7-DOF ride model (model-notes §2), Appendix D values, literal a/b reading."""

    m: float = pfield(1020.0, 'sprung (body) mass', unit='kg', lo=0.0)
    m1: float = pfield(14.17, 'mass of each front wheel', unit='kg', lo=0.0)
    m2: float = pfield(50.0, 'rear axle mass', unit='kg', lo=0.0)
    j_alpha: float = pfield(1859.0, 'body pitch moment of inertia', unit='kg*m^2', lo=0.0)
    j_beta: float = pfield(471.0, 'body roll moment of inertia', unit='kg*m^2', lo=0.0)
    j_beta_ax: float = pfield(5.343, 'rear axle roll moment of inertia (legible in App. D '
                              'but not m2*E^2/12 = 8.9 kg*m^2)', unit='kg*m^2', lo=0.0)
    k1: float = pfield(22000.0, 'front spring rate (each corner)', unit='N/m', lo=0.0)
    k2: float = pfield(19000.0, 'rear spring rate (each corner)', unit='N/m', lo=0.0)
    k0: float = pfield(148000.0, 'tyre stiffness (each wheel)', unit='N/m', lo=0.0)
    c_corner: tuple[float, ...] = pfield(
        (FULL_C_PASSIVE,) * 4, 'viscous damping per corner fl, fr, rl, rr: App. D c = 400 '
        'for a passive damper; at a friction corner the residual viscous damping, 0.4 of the '
        'passive value as in the quarter car (§4.4 zeta 0.1 against 0.25; eq 3.3 and §8.2.1 '
        'keep a viscous term beside Fd), i.e. 160, the value the controlled scenarios set; '
        '0 (pure friction, wheel hop damped by c0 alone) and 400 are the alternatives',
        unit='N*s/m', lo=0.0, length=4)
    c0: float = pfield(20.0, 'tyre damping (each wheel)', unit='N*s/m', lo=0.0)
    a: float = pfield(1.025, 'CG to front suspension line, lever arm in P (App. D: "from the '
                      'front of the car"; Notation: "from front axle")', unit='m', lo=0.0)
    b: float = pfield(3.204, 'CG to rear axle, lever arm in P (App. D; a+b = 4.229 m is a car '
                      'length, not a wheelbase: see model-notes §2.5)', unit='m', lo=0.0)
    track_front: float = pfield(1.462, 'lateral spacing of the front suspension points '
                                '(thesis gives only the rear axle length E; same value assumed)',
                                unit='m', lo=0.0)
    track_rear: float = pfield(1.462, 'rear axle length E = spacing of the rear suspension '
                               'points', unit='m', lo=0.0)
    wheelbase_for_delay: float = pfield(4.229, 'front-to-rear distance used for the road '
                                        'delay T = L/V (not used by the plant itself)',
                                        unit='m', lo=0.0)
    tyre_model: str = pfield('linear', _TYRE_DOC, choices=TYRE_MODELS)
    substeps: int = pfield(1, _SUBSTEPS_DOC, lo=1, hi=1000)
    integrator: str = pfield('exact', _INTEGRATOR_DOC, choices=_INTEGRATORS)

    def check(self) -> None:
        """Raise :class:`ParameterError` for non-positive masses, inertias, stiffnesses."""
        _positive(self, 'm', 'm1', 'm2', 'j_alpha', 'j_beta', 'j_beta_ax', 'k1', 'k2', 'k0',
                  'a', 'b', 'track_front', 'track_rear', 'wheelbase_for_delay')
        if len(self.c_corner) != 4:
            raise ParameterError(f'c_corner: expected 4 values, got {len(self.c_corner)}')
        for v in (*self.c_corner, self.c0):
            if not (math.isfinite(v) and v >= 0.0):
                raise ParameterError(f'c_corner/c0: {v!r} must be a finite number >= 0')
        _common_check(self)


def _preset(obj: Any) -> Any:
    obj.check()
    return obj


_ORION_WHEELBASE = 2.5  # m, external figure for a Ford Orion (model-notes §2.5)

PRESETS: dict[str, Any] = {
    # 1-DOF study of thesis §4.4 (passive and controlled damping ratio).
    'study_4_4': _preset(OneDofParams()),
    'study_4_4_controlled': _preset(OneDofParams(zeta=QUARTER_ZETA_RESIDUAL)),
    # Pilot rig of thesis §5.4.
    'pilot_rig': _preset(OneDofParams(m=33.0, k=2400.0, zeta=0.2)),
    # Quarter car, Appendix D (passive and residual damping of §4.4).
    'quarter_appendix_d': _preset(QuarterCarParams()),
    'quarter_appendix_d_controlled': _preset(QuarterCarParams(zeta=QUARTER_ZETA_RESIDUAL)),
    # 7-DOF, literal reading of a and b (model-notes §2.5 reading L).
    'orion_literal': _preset(FullCarParams()),
    # ... with the residual viscous damping at four friction corners (RESIDUAL_DAMPING_FRACTION).
    'orion_literal_controlled': _preset(FullCarParams(c_corner=(FULL_C_RESIDUAL,) * 4)),
    # 7-DOF, alternative reading A: a to the front axle, wheelbase 2.5 m.
    'orion_wheelbase': _preset(FullCarParams(b=_ORION_WHEELBASE - 1.025,
                                             wheelbase_for_delay=_ORION_WHEELBASE)),
}
"""Named parameter sets: preset name -> params instance (its type tells the model)."""


def _groups() -> dict[str, type]:

    return {'one_dof': OneDofParams, 'quarter_car': QuarterCarParams,
            'full_car': FullCarParams, 'sensor': SensorParams}


def group_of(params: Any) -> str:
    """Group / model name of a params instance (``'full_car'`` for :class:`FullCarParams`)."""
    for name, cls in _groups().items():
        if isinstance(params, cls):
            return name
    raise PlantError(f'params: {type(params).__name__} is not a plant parameter dataclass')


def _group_class(group: str) -> type:
    groups = _groups()
    if group not in groups:
        raise PlantError(f'model: {group!r} is not one of {", ".join(groups)}')
    return groups[group]


def flat_specs(group: str, preset: str | Any | None = None) -> list[ParamSpec]:
    """Parameter specs of ``group`` named ``<group>.<field>``.

    Parameters
    ----------
    group : str
        ``one_dof``, ``quarter_car``, ``full_car`` or ``sensor``.
    preset : str or params instance, optional
        Name in :data:`PRESETS` (or an instance of the group's dataclass) giving the defaults.

    Returns
    -------
    list of ParamSpec
    """
    cls = _group_class(group)
    base: Any = cls
    if preset is not None:
        base = PRESETS[preset] if isinstance(preset, str) else preset
        if not isinstance(base, cls):
            raise PlantError(f'preset: {preset!r} is not a {group} preset')
    return specs_of(base, prefix=group + '.')


def params_from_flat(group: str, mapping: Mapping[str, Any],
                     preset: str | Any | None = None) -> Any:
    """Build the params dataclass of ``group`` from ``<group>.<field>`` values.

    Names outside the ``<group>.`` prefix are ignored (so the whole parameter set of a node
    can be passed); unknown names inside the prefix raise :class:`ParameterError`. Missing
    names take the preset's (or the dataclass's) defaults. Values are validated against the
    schema and then by the dataclass ``check()``.
    """
    cls = _group_class(group)
    specs = flat_specs(group, preset)
    prefix = group + '.'
    mine = {k: v for k, v in mapping.items() if k.startswith(prefix)}
    values = validate_mapping(specs, mine, strict=True)
    return build(cls, values, prefix=prefix)


def flatten_nested(mapping: Mapping[str, Any], prefix: str = '') -> dict[str, Any]:
    """Flatten nested dicts (as loaded from YAML) into dotted names, like ROS 2 does
    (``{'full_car': {'m': 1.0}}`` → ``{'full_car.m': 1.0}``); see
    :func:`fd_common.schema.flatten`. A ``{node: {'ros__parameters': ...}}`` wrapper must be
    removed by the caller."""
    return flatten(dict(mapping), prefix)


def as_dict(params: Any) -> dict[str, Any]:
    """Field name -> value of a params dataclass (for logs and reports)."""
    return {f.name: getattr(params, f.name) for f in dataclasses.fields(params)}
