"""Normal-force demand -> valve current (model-notes §6.4).

The inverse static map itself lives in :mod:`fd_drive.core.static_map` (one implementation
for the whole project); this module only adds the controller-side choices: the saturation
current, the thesis-like linear alternative and the force cap used by the relay laws.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from fd_drive.core.static_map import (
    current_for_normal_force,
    normal_force_for_current,
    static_pressure,
)

from .params import ControllerError


def _field(p: Any, *names: str) -> float:
    for n in names:
        if hasattr(p, n):
            return float(getattr(p, n))
    raise ControllerError(f'drive parameters: none of {", ".join(names)} found on '
                          f'{type(p).__name__}')


def _scalar(v: Any) -> float:
    return float(np.asarray(v, dtype=float).reshape(-1)[0])


class DemandMap:
    """Maps a normal-force demand [N] of one corner to a valve current [A].

    Parameters
    ----------
    drive : DriveParams
        Parameters of the corner's drive (``fd_drive.core``).
    current_saturation : float
        Current limit |i| <= i_sat [A]; 0 takes the drive's rated current.
    use_inverse_map : bool
        True: the drive's inverse static map (PA* = clip(Fn*/A, P_min, P_max),
        z* = PA^-1(PA*), i* = z*/kz). False: the linear map
        ``i* = i_bias + Fn*/(A*Kp*kz)`` with ``i_bias = -PA(z=0)/(Kp*kz)`` so that the
        linearisation at z = 0 passes through PA(0).
    linear_kp : float
        Pressure gain Kp of the linear map [Pa/m]; 0 = the local slope dPA/dz of the drive's
        static map at z = 0 (with an ideal supply and no leakage that is Ps/u, N40).
    span : bool
        True (overrides the two above): the linear map across the rated drive,
        ``i* = -i_sat + 2*i_sat*Fn*/fn_max``: zero demand is the vent current (spool at -u,
        as the relay laws' -Vmax), ``fn_max`` the saturation current, and half of it z = 0,
        i.e. PA = Ps/2: exact at those three points of eq 4.30 and linear in between, with no
        inverse model of the drive (the thesis chain, §8.2.2). The slope map above leaves
        about 0.1*Ps (eq 4.30 at z = -u/2) in the chamber at zero demand.
    """

    def __init__(self, drive: Any, current_saturation: float = 0.0,
                 use_inverse_map: bool = True, linear_kp: float = 0.0,
                 span: bool = False) -> None:
        self.drive = drive
        self.area = _field(drive, 'pad_area', 'A')          # pad area [m^2]
        self.kz = _field(drive, 'kz')                   # spool gain [m/A]
        self.u = _field(drive, 'underlap', 'u')         # underlap [m]
        if current_saturation > 0.0:
            self.i_sat = float(current_saturation)
        else:
            self.i_sat = _field(drive, 'rated_current')
        if self.i_sat <= 0.0 or self.kz <= 0.0:
            raise ControllerError(f'drive map: i_sat {self.i_sat} A and kz {self.kz} m/A '
                                  f'must be positive')
        self.span = bool(span)
        self.use_inverse_map = bool(use_inverse_map) and not self.span
        pa0 = _scalar(static_pressure(0.0, drive))
        if linear_kp > 0.0:
            self.kp = float(linear_kp)
        else:
            dz = 0.01 * self.u
            self.kp = (_scalar(static_pressure(dz, drive))
                       - _scalar(static_pressure(-dz, drive))) / (2.0 * dz)
        self.i_bias = -pa0 / (self.kp * self.kz)        # [A]
        self._lin = 1.0 / (self.area * self.kp * self.kz)  # [A/N]
        # Largest force the drive can produce: at the saturation current (spool at +u).
        self.fn_max = _scalar(normal_force_for_current(self.i_sat, drive))
        if self.span:
            if not self.fn_max > 0.0:
                raise ControllerError('drive map: the drive gives no normal force at the '
                                      'saturation current (span map impossible)')
            self.i_bias = -self.i_sat
            self._lin = 2.0 * self.i_sat / self.fn_max
        self._i_nan = -self.i_sat                        # replaced by i_min below
        self.i_min = self.current(0.0)                   # current for zero demand [A]
        self._i_nan = self.i_min

    def saturate(self, i: float) -> float:
        """Clip a current to [-i_sat, i_sat] [A]; NaN -> the zero-demand current."""
        if not math.isfinite(i):
            return self._i_nan
        return min(max(i, -self.i_sat), self.i_sat)

    def current(self, fn: float) -> float:
        """Valve current [A] for a normal-force demand ``fn`` [N] (saturated)."""
        if self.use_inverse_map:
            i = _scalar(current_for_normal_force(float(fn), self.drive)[0])
        else:
            i = self.i_bias + fn * self._lin
        return self.saturate(i)

    def currents(self, fn: list[float]) -> list[float]:
        """Valve currents [A] for several demands [N] at once (one call into the drive)."""
        if self.use_inverse_map:
            raw = current_for_normal_force(np.asarray(fn, dtype=float), self.drive)[0]
            return [self.saturate(float(i)) for i in raw]
        return [self.saturate(self.i_bias + f * self._lin) for f in fn]
