"""Linearised pressure dynamics of the drive (thesis eq. 4.22-4.27, model-notes N36-N38).

Leakage is neglected (linear openings ``u +- z``), the supply pressure is held constant and
the valve is linearised about ``(z0, PA0)`` with ``PA0`` from N40.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from .hydraulics import bulk_modulus_at
from .params import DriveParams
from .static_map import static_pressure, static_supply_pressure

__all__ = ['LinearGains', 'linear_gains', 'pressure_transfer']


@dataclass(frozen=True)
class LinearGains:
    """Valve coefficients at an operating point (N36-N38)."""

    z0: float       # m, spool operating point
    ps: float       # Pa, supply pressure held constant
    pa0: float      # Pa, actuator pressure at the operating point (N40)
    kq1: float      # m^2/s, supply-land flow gain
    kq3: float      # m^2/s, tank-land flow gain
    kc1: float      # m^3/(s*Pa), supply-land flow-pressure coefficient
    kc3: float      # m^3/(s*Pa), tank-land flow-pressure coefficient
    kp: float       # Pa/m, static pressure gain (kq1 + kq3)/(kc1 + kc3)
    bulk: float     # Pa, bulk modulus at PA0
    tau_h: float    # s, hydraulic time constant Vt/(B*(kc1 + kc3))


def linear_gains(p: DriveParams, z0: float, ps: float | None = None) -> LinearGains:
    """Linear valve gains about spool position ``z0`` [m] (|z0| < u).

    ``ps`` [Pa] defaults to the static supply pressure without leakage (the cracking
    pressure with ``ideal_supply``).
    """
    u = p.underlap
    if not abs(z0) < u:
        raise ValueError(f'z0: {z0!r} m must lie strictly inside (-u, u)')
    if ps is None:
        ps = float(static_supply_pressure(z0, p, leakage=False))
    pa0 = float(static_pressure(z0, p, leakage=False, ps=ps))
    pt, rho = p.tank_pressure, p.oil_density
    w = p.discharge_coefficient * math.pi * p.valve_bore
    d1, d3 = ps - pa0, pa0 - pt
    kq1 = w * math.sqrt(2.0 * d1 / rho)
    kq3 = w * math.sqrt(2.0 * d3 / rho)
    kc1 = w * (u + z0) / math.sqrt(2.0 * rho * d1)
    kc3 = w * (u - z0) / math.sqrt(2.0 * rho * d3)
    b = bulk_modulus_at(pa0, p)
    return LinearGains(z0=z0, ps=ps, pa0=pa0, kq1=kq1, kq3=kq3, kc1=kc1, kc3=kc3,
                       kp=(kq1 + kq3) / (kc1 + kc3), bulk=b,
                       tau_h=p.actuator_volume / (b * (kc1 + kc3)))


def pressure_transfer(p: DriveParams, z0: float, s: Any, ps: float | None = None,
                      include_spool: bool = True) -> Any:
    """Linear transfer function at complex frequency ``s`` [rad/s].

    ``include_spool=True``: ``pA/i`` [Pa/A] of N37 (spool second order times N36);
    ``False``: ``pA/z`` [Pa/m] of N36.
    """
    g = linear_gains(p, z0, ps)
    s = np.asarray(s, dtype=complex)
    hz = (g.kq1 + g.kq3) / (p.actuator_volume * s / g.bulk + g.kc1 + g.kc3)
    if include_spool:
        wn, zt = p.spool_wn, p.spool_damping
        hz = hz * p.kz * wn * wn / (s * s + 2.0 * zt * wn * s + wn * wn)
    return complex(hz) if hz.ndim == 0 else hz
