"""Hydraulic building blocks shared by the dynamic drive and the static map.

* valve openings of the underlapped 3-way valve with or without the Eryilmaz-Wilson leakage
  law (model-notes N33-N34), as flow areas ``Cq*pi*D*opening`` [m^2];
* the regularised orifice law ``Q = a*sqrt(2/rho)*f(dP)`` where ``f(dP) = sgn(dP)*sqrt|dP|``
  above ``laminar_pressure`` and the odd cubic ``f = (dP/s)*(5/4 - dP^2/(4*p0^2))``
  (``s = sqrt(p0)``) below it, which matches value and slope at ``|dP| = p0``;
* the effective bulk modulus (constant, eq. 6.1 with entrained air, or dissolving air);
* the exact zero-order-hold transition of the spool's second-order model (N35).
"""

from __future__ import annotations

import math

import numpy as np

from .params import DriveParams

__all__ = [
    'flow_areas', 'flow_areas_array', 'orifice', 'conductance', 'bulk_modulus_at',
    'bulk_modulus_array', 'spool_transition',
]


def flow_areas(z: float, p: DriveParams, leakage: bool) -> tuple[float, float]:
    """Flow areas (supply->actuator, actuator->tank) at spool position ``z`` [m] -> [m^2].

    ``z`` is clipped to [-u, u]. With ``leakage`` the closing land keeps the hyperbolic
    opening ``u^2/(u + kls*|z|)`` (N33-N34); without it both lands are ``u +- z``.
    """
    u = p.underlap
    k = p.discharge_coefficient * math.pi * p.valve_bore
    z = min(max(z, -u), u)
    if not leakage:
        return k * (u + z), k * (u - z)
    kls = p.leakage_coefficient
    if z >= 0.0:
        return k * (u + z), k * u * u / (u + kls * z)
    return k * u * u / (u - kls * z), k * (u - z)


def flow_areas_array(z: np.ndarray, p: DriveParams, leakage: bool
                     ) -> tuple[np.ndarray, np.ndarray]:
    """Vectorised :func:`flow_areas` (``z`` [m], any shape) -> two arrays [m^2]."""
    u = p.underlap
    k = p.discharge_coefficient * math.pi * p.valve_bore
    z = np.clip(np.asarray(z, dtype=float), -u, u)
    if not leakage:
        return k * (u + z), k * (u - z)
    kls = p.leakage_coefficient
    pos = z >= 0.0
    zp = np.where(pos, z, 0.0)
    zn = np.where(pos, 0.0, z)
    a1 = np.where(pos, k * (u + z), k * u * u / (u - kls * zn))
    a3 = np.where(pos, k * u * u / (u + kls * zp), k * (u - z))
    return a1, a3


def orifice(area: float, dp: float, p: DriveParams) -> tuple[float, float]:
    """Regularised orifice flow and its slope.

    Parameters
    ----------
    area : float
        Flow area ``Cq*pi*D*opening`` [m^2].
    dp : float
        Pressure drop across the orifice [Pa].
    p : DriveParams
        Supplies ``oil_density`` and ``laminar_pressure``.

    Returns
    -------
    (q, dq_ddp) : tuple of float
        Flow [m^3/s] and its derivative with respect to ``dp`` [m^3/(s*Pa)].
    """
    cr = area * math.sqrt(2.0 / p.oil_density)
    p0 = p.laminar_pressure
    if dp >= p0:
        r = math.sqrt(dp)
        return cr * r, 0.5 * cr / r
    if dp <= -p0:
        r = math.sqrt(-dp)
        return -cr * r, 0.5 * cr / r
    s = math.sqrt(p0)
    x = dp / p0
    return cr * s * x * (1.25 - 0.25 * x * x), cr * (1.25 - 0.75 * x * x) / s


def conductance(area: float, dp: float, p: DriveParams) -> float:
    """Secant conductance ``Q/dP`` [m^3/(s*Pa)] of the regularised orifice (always > 0).

    The drive's implicit step freezes it over a substep, so each pressure update is a
    convex combination of the neighbouring pressures (no overshoot, no sign change).
    """
    cr = area * math.sqrt(2.0 / p.oil_density)
    p0 = p.laminar_pressure
    adp = abs(dp)
    if adp >= p0:
        return cr / math.sqrt(adp)
    x = dp / p0
    return cr * (1.25 - 0.25 * x * x) / math.sqrt(p0)


def bulk_modulus_at(pressure: float, p: DriveParams) -> float:
    """Effective bulk modulus [Pa] of a volume at gauge ``pressure`` [Pa] (see params)."""
    model = p.bulk_model
    if model == 'constant':
        return p.bulk_modulus
    base = 1.0 / p.oil_bulk_modulus + 1.0 / p.hose_bulk_modulus
    if model == 'entrained_air':
        return 1.0 / (base + p.air_fraction / p.air_bulk_modulus)
    patm = p.atmospheric_pressure
    pabs = max(pressure + patm, 0.05 * patm)
    pd = patm + p.air_dissolve_pressure
    x = p.air_fraction_atm * patm / pabs * max(0.0, (pd - pabs) / (pd - patm))
    return 1.0 / (base + min(x, 1.0) / pabs)


def bulk_modulus_array(pressure: np.ndarray, p: DriveParams) -> np.ndarray:
    """Vectorised :func:`bulk_modulus_at` (gauge pressures [Pa]) -> [Pa]."""
    pr = np.asarray(pressure, dtype=float)
    if p.bulk_model != 'dissolving_air':
        return np.full(pr.shape, bulk_modulus_at(0.0, p))
    patm = p.atmospheric_pressure
    pabs = np.maximum(pr + patm, 0.05 * patm)
    pd = patm + p.air_dissolve_pressure
    x = p.air_fraction_atm * patm / pabs * np.maximum(0.0, (pd - pabs) / (pd - patm))
    base = 1.0 / p.oil_bulk_modulus + 1.0 / p.hose_bulk_modulus
    return 1.0 / (base + np.minimum(x, 1.0) / pabs)


def spool_transition(wn: float, zeta: float, h: float) -> tuple[float, float, float, float]:
    """Exact transition matrix of ``e_ddot = -wn^2*e - 2*zeta*wn*e_dot`` over ``h`` [s].

    Returns ``(p11, p12, p21, p22)`` with ``[e, e_dot](t+h) = P @ [e, e_dot](t)``; with the
    drive held over the step, ``e = z - kz*i`` so the spool update is exact (ZOH).
    """
    a = zeta * wn
    if zeta < 1.0 - 1e-9:
        wd = wn * math.sqrt(1.0 - zeta * zeta)
        c, s = math.cos(wd * h), math.sin(wd * h)
        ex = math.exp(-a * h)
        p11 = ex * (c + a / wd * s)
        p12 = ex * s / wd
        p21 = -ex * wn * wn * s / wd
        p22 = ex * (c - a / wd * s)
    elif zeta > 1.0 + 1e-9:
        r = wn * math.sqrt(zeta * zeta - 1.0)
        l1, l2 = -a + r, -a - r
        e1, e2 = math.exp(l1 * h), math.exp(l2 * h)
        d = l1 - l2
        p11 = (l1 * e2 - l2 * e1) / d
        p12 = (e1 - e2) / d
        p21 = l1 * l2 * (e2 - e1) / d
        p22 = (l1 * e1 - l2 * e2) / d
    else:
        ex = math.exp(-wn * h)
        p11 = ex * (1.0 + wn * h)
        p12 = ex * h
        p21 = -ex * wn * wn * h
        p22 = ex * (1.0 - wn * h)
    return p11, p12, p21, p22
