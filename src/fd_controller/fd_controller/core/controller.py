"""Sampled four-corner controller: measured working spaces -> valve currents.

Signal chain at each sample (rate ``ControllerParams.rate``, App. C):

1. reject invalid / non-finite corners (zero demand there, differentiator restarted);
2. rate estimate: backward difference + named low-pass (:mod:`.differentiator`), or with
   ``velocity_source`` plant (or auto with ``signal_chain`` thesis) the ideal working-space
   rate of :class:`ControllerExtras` (``ws_rate``, from the plant state; §4.2.3 took velocity
   as an algebraic signal, the §5.4 pilot rig measured it with a velocity transducer; the
   differentiator still runs so that a switch of source is bumpless);
3. the selected law (:mod:`.laws`) -> normal-force demand Fn* >= 0, capped at fn_max;
4. ``corners`` mask and dead-band (§5.4) -> zero demand where they apply;
5. demand -> current through the drive's inverse static map (:mod:`.mapping`), the
   linear slope map with ``use_inverse_map`` false, or with ``signal_chain`` thesis the
   linear map across the rated drive (the thesis had no inverse model of the drive,
   §8.2.2), plus optional dither, saturated to the current limit.

Laws that need more than the working spaces take those signals from
:class:`ControllerExtras`, which the caller fills from the plant state (absolute body and
wheel velocities, body acceleration) or from the drive (actuator pressure). A corner whose
required extra is missing or not finite gets zero demand.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from . import laws
from .differentiator import RateEstimator
from .mapping import DemandMap
from .params import (
    NEEDS_BODY_ACC,
    NEEDS_BODY_VEL,
    NEEDS_PRESSURE,
    NEEDS_WHEEL_VEL,
    ControllerError,
    ControllerParams,
)

N_CORNERS = 4


@dataclass
class ControllerExtras:
    """Signals besides the working spaces, per corner FL, FR, RL, RR (None = not available).

    Attributes
    ----------
    pressure : array (4,) or None
        Actuator pressure PA [Pa] (force-tracking laws, N48).
    body_acc : array (4,) or None
        Vertical body acceleration at the corner [m/s^2] (spring x friction switching, N57).
    body_vel : array (4,) or None
        Absolute vertical body velocity at the corner [m/s] (skyhook); taken by the caller
        from the plant state, since the thesis's transducer set measures no absolute motion.
    wheel_vel : array (4,) or None
        Absolute vertical wheel (unsprung) velocity under the corner [m/s] (groundhook); from
        the plant state as well.
    ws_rate : array (4,) or None
        True working-space rate [m/s] from the plant state (``velocity_source`` plant, or
        auto with ``signal_chain`` thesis).
    """

    pressure: Sequence[float] | None = None
    body_acc: Sequence[float] | None = None
    body_vel: Sequence[float] | None = None
    wheel_vel: Sequence[float] | None = None
    ws_rate: Sequence[float] | None = None


@dataclass
class ControlOutput:
    """Controller decision at one sample (fields per corner FL, FR, RL, RR).

    Attributes
    ----------
    current : ndarray (4,)
        Valve current command [A].
    fn_demand : ndarray (4,)
        Normal-force demand [N], >= 0.
    active : ndarray (4,) of bool
        Structure on: a positive normal force is demanded.
    surface : ndarray (4,)
        Switching-function value of the law (law-dependent unit, see :mod:`.laws`).
    x : ndarray (4,)
        Working space used [m] (0 at invalid corners).
    x_dot : ndarray (4,)
        Working-space rate estimate used [m/s] (0 at invalid corners).
    law : str
        Law that produced the demand.
    stale : bool
        True for the passive-safe output of :meth:`Controller.stale`.
    """

    current: np.ndarray
    fn_demand: np.ndarray
    active: np.ndarray
    surface: np.ndarray
    x: np.ndarray
    x_dot: np.ndarray
    law: str = ''
    stale: bool = False
    valid: np.ndarray = field(default_factory=lambda: np.zeros(N_CORNERS, dtype=bool))


def _extra(values: Sequence[float] | None, j: int) -> float:
    """Corner ``j`` of an optional extra signal; NaN when absent."""
    if values is None:
        return math.nan
    try:
        return float(values[j])
    except (IndexError, TypeError, ValueError):
        return math.nan


class Controller:
    """Four-corner semi-active friction-damper controller (pure core, explicit time).

    Parameters
    ----------
    params : ControllerParams
        Law, gains and signal-chain settings.
    drive_params : DriveParams or sequence of 4 DriveParams
        Drive model(s) used for the demand -> current map (``fd_drive.core``).
    """

    def __init__(self, params: ControllerParams, drive_params: Any) -> None:
        params.check()
        if isinstance(drive_params, (list, tuple)):
            if len(drive_params) != N_CORNERS:
                raise ControllerError(f'drive_params: expected 4 corners, got '
                                      f'{len(drive_params)}')
            self._drives = list(drive_params)
        else:
            self._drives = [drive_params] * N_CORNERS
        self.params = params
        self._est = RateEstimator(N_CORNERS, params.rate, params.velocity_filter,
                                  params.filter_cutoff, params.max_gap)
        self._configure(params)

    # --- configuration ---------------------------------------------------------------
    def _configure(self, p: ControllerParams) -> None:
        maps = {}
        self._maps = []
        for d in self._drives:
            key = id(d)
            if key not in maps:
                maps[key] = DemandMap(d, p.current_saturation, p.inverse_map,
                                      p.linear_kp, span=p.signal_chain == 'thesis')
            self._maps.append(maps[key])
        self._shared_map = self._maps[0] if len(maps) == 1 else None
        self._fn_max = [p.fn_max if p.fn_max > 0.0 else m.fn_max for m in self._maps]
        self._i_zero = [m.i_min for m in self._maps]
        self._mask = [c > 0.5 for c in p.corners]
        self._scale = 1.0 / p.mu_assumed if p.z_scaling == 'friction' else 1.0
        self._c_v = 2.0 * p.zeta_res * math.sqrt(p.ks * p.m1)

    def set_params(self, new_params: ControllerParams) -> None:
        """Switch law / gains at run time, bumplessly.

        The differentiator history and filter state are kept (a changed filter is started at
        the current rate estimate), so the first output after the switch is what the new law
        gives on the same estimates: no transient beyond the law's own jump.
        """
        new_params.check()
        self._est.reconfigure(new_params.rate, new_params.velocity_filter,
                              new_params.filter_cutoff, new_params.max_gap)
        self._configure(new_params)
        self.params = new_params

    def reset(self) -> None:
        """Forget the differentiator and filter history."""
        self._est.reset()

    # --- outputs ---------------------------------------------------------------------
    def stale(self) -> ControlOutput:
        """Passive-safe output: zero demand everywhere, i.e. the back-pressure floor current."""
        z = np.zeros(N_CORNERS)
        return ControlOutput(current=np.array(self._i_zero, dtype=float), fn_demand=z.copy(),
                             active=np.zeros(N_CORNERS, dtype=bool), surface=z.copy(),
                             x=z.copy(), x_dot=z.copy(), law=self.params.law, stale=True)

    def update(self, t: float, x_meas: Sequence[float], valid: Sequence[bool] | None = None,
               extras: ControllerExtras | None = None) -> ControlOutput:
        """One controller sample.

        Parameters
        ----------
        t : float
            Sample time [s] (monotonic; used by the backward difference and the dither).
        x_meas : array (4,)
            Measured working spaces [m], extension positive.
        valid : array (4,) of bool, optional
            Per-corner validity (default all valid). Invalid or non-finite corners get zero
            demand and restart their differentiator.
        extras : ControllerExtras, optional
            Additional signals needed by some laws.

        Returns
        -------
        ControlOutput
        """
        p = self.params
        est = self._est
        if len(x_meas) != N_CORNERS:
            raise ControllerError(f'x_meas: expected 4 corners, got {len(x_meas)}')
        xs = [0.0] * N_CORNERS
        vs = [0.0] * N_CORNERS
        ok = [False] * N_CORNERS
        for j in range(N_CORNERS):
            xj = float(x_meas[j])
            if (valid is None or bool(valid[j])) and math.isfinite(xj):
                ok[j] = True
                xs[j] = xj
                vs[j] = est.update(j, t, xj)
            else:
                est.restart(j)
        if p.ideal_velocity:
            wsr = extras.ws_rate if extras is not None else None
            for j in range(N_CORNERS):
                if ok[j]:
                    vj = _extra(wsr, j)
                    if math.isfinite(vj):
                        vs[j] = vj
                    else:                       # no ideal rate: no demand at this corner
                        ok[j] = False
                        vs[j] = 0.0
                        xs[j] = 0.0
        fn, surf = self._law(p, xs, vs, ok, extras)

        act = [False] * N_CORNERS
        for j in range(N_CORNERS):
            f = fn[j]
            if not (ok[j] and self._mask[j]) or not math.isfinite(f) or f <= 0.0:
                f = 0.0
            elif self._in_dead_band(p, xs[j], vs[j]):
                f = 0.0
            f = min(f, self._fn_max[j])
            fn[j] = f
            act[j] = f > 0.0
            if not math.isfinite(surf[j]):
                surf[j] = 0.0
        if not any(act):
            cur = list(self._i_zero)                 # nothing demanded: the floor current
        elif self._shared_map is not None:
            cur = self._shared_map.currents(fn)
        else:
            cur = [m.current(f) for m, f in zip(self._maps, fn)]
        if p.dither_amplitude > 0.0 and p.dither_frequency > 0.0:
            dither = p.dither_amplitude * math.sin(2.0 * math.pi * p.dither_frequency * t)
            for j in range(N_CORNERS):
                if ok[j] and self._mask[j]:
                    cur[j] = self._maps[j].saturate(cur[j] + dither)
        return ControlOutput(current=np.array(cur), fn_demand=np.array(fn),
                             active=np.array(act), surface=np.array(surf), x=np.array(xs),
                             x_dot=np.array(vs), law=p.law, valid=np.array(ok))

    # --- internals -------------------------------------------------------------------
    @staticmethod
    def _in_dead_band(p: ControllerParams, x: float, v: float) -> bool:
        in_x = abs(x) < p.dead_band_x
        in_v = abs(v) < p.dead_band_v
        return (in_x and in_v) if p.dead_band_logic == 'and' else (in_x or in_v)

    def _law(self, p: ControllerParams, xs: list[float], vs: list[float], ok: list[bool],
             extras: ControllerExtras | None) -> tuple[list[float], list[float]]:
        law = p.law
        fn = [0.0] * N_CORNERS
        surf = [0.0] * N_CORNERS
        if law == 'passive':
            return fn, surf
        if law == 'anti_roll_pitch':
            return laws.anti_roll_pitch(xs, vs, p.k_roll, p.c_roll, p.k_pitch, p.c_pitch,
                                        p.lever_front, p.lever_rear, p.track, p.mu_assumed)
        ex = extras if extras is not None else ControllerExtras()
        for j in range(N_CORNERS):
            if not ok[j]:
                continue
            x, v = xs[j], vs[j]
            if law == 'balance_logic':
                r = laws.balance_logic(x, v, p.b, p.ks)
            elif law == 'switched_state_feedback':
                r = laws.switched_state_feedback(x, v, p.b, p.z1, p.z2, p.ks, p.m1, self._scale)
            elif law == 'multivariable':
                r = laws.multivariable_corner(x, v, p.k_corner[j], p.b_mv)
            elif law == 'relay_smc':
                r = laws.relay_smc(x, v, p.c1, self._fn_max[j], p.smc_surface)
            elif law in NEEDS_PRESSURE:
                pa = _extra(ex.pressure, j)
                if not math.isfinite(pa):
                    continue
                area = self._maps[j].area
                if law == 'force_tracking_smc':
                    r = laws.force_tracking_smc(x, pa, p.ks, p.m1, area, self._fn_max[j],
                                                p.ft_reference)
                else:
                    r = laws.lyapunov_force_tracking(x, v, pa, p.ks, p.m1, area,
                                                     self._fn_max[j], p.ft_reference)
            elif law in NEEDS_BODY_ACC:
                acc = _extra(ex.body_acc, j)
                if not math.isfinite(acc):
                    continue
                r = laws.spring_friction_switching(x, v, acc, p.b, p.ks, p.m1, self._c_v)
            elif law in NEEDS_BODY_VEL:
                vb = _extra(ex.body_vel, j)
                if not math.isfinite(vb):
                    continue
                r = laws.skyhook(vb, v, p.c_sky * self._scale, self._fn_max[j],
                                 law == 'skyhook_continuous')
            elif law in NEEDS_WHEEL_VEL:
                vw = _extra(ex.wheel_vel, j)
                if not math.isfinite(vw):
                    continue
                r = laws.groundhook(vw, v, p.c_ground * self._scale, self._fn_max[j],
                                    law == 'groundhook_continuous')
            else:  # pragma: no cover - choices are validated by the schema
                raise ControllerError(f'law: {law!r} is not implemented')
            fn[j], surf[j] = r
        return fn, surf
