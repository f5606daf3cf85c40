"""Static (steady-state) pressure map of the drive and its inverse.

This is the single implementation of the drive's static characteristic; the controller
imports it to turn a normal-force demand into a drive current (model-notes §6.4).

In steady state the chamber flow balances, Q1 = Q3, so with flow areas ``a1`` (supply land)
and ``a3`` (tank land) at spool position ``z`` [m]::

    PA = PT + (Ps - PT) * r/(1 + r),   r = (a1/a3)^2

which is N40 for the linear openings (``leakage=False``) and N42 with the leakage law.

Supply pressure
---------------
``ps=None`` (the default everywhere) uses the *static supply pressure* of one valve on its
own pump (per-corner supply): the relief flow closes the flow balance
``Qp = Q1 + max(Ps - Pc, 0)/krv`` with ``Q1 = g(z)*sqrt(Ps - PT)``, solved in closed form. When
the valve draws less than the pump it is ``Pc + krv*(Qp - Q1)``; when the valve alone takes
more than ``Qp`` at ``Pc`` the relief shuts and Ps falls to ``PT + (Qp/g)^2`` (with the
Appendix D values this happens mid-stroke: Ps(z=0) ≈ 18.6 bar). With ``ideal_supply`` (the
default, the thesis's assumption of §4.2.2) it is the cracking pressure. Pass ``ps`` (for
example a measured or shared-supply pressure) to override it; the inverse then uses the
closed form N41 (no leakage) or a table.

Everything accepts numpy arrays (any shape) and returns arrays of that shape; scalars in give
Python floats out.
"""

from __future__ import annotations

import math
from bisect import bisect_right
from functools import lru_cache
from typing import Any

import numpy as np

from .hydraulics import flow_areas, flow_areas_array
from .params import DriveParams

__all__ = [
    'static_pressure', 'static_supply_pressure', 'pressure_range', 'spool_for_pressure',
    'current_for_normal_force', 'normal_force_for_current', 'min_pressure_closed_form',
]

_TABLE_POINTS = 4001


def _out(x: np.ndarray, like: Any) -> Any:
    return float(x) if np.ndim(like) == 0 else x


def _leak(p: DriveParams, leakage: bool | None) -> bool:
    return p.leakage if leakage is None else bool(leakage)


def _balance(z: np.ndarray, p: DriveParams, leakage: bool) -> tuple[np.ndarray, np.ndarray]:
    """Return (ratio = (PA-PT)/(Ps-PT), g) with Q1 = g*sqrt(Ps - PT) in steady state."""
    a1, a3 = flow_areas_array(z, p, leakage)
    s1, s3 = a1 * a1, a3 * a3
    ratio = s1 / (s1 + s3)
    g = a1 * a3 * math.sqrt(2.0 / p.oil_density) / np.sqrt(s1 + s3)
    return ratio, g


def _supply(g: np.ndarray, p: DriveParams) -> np.ndarray:
    pt = p.tank_pressure
    if p.ideal_supply:
        return np.full(np.shape(g), p.cracking_pressure)
    qp, pc, krv = p.pump_flow, p.cracking_pressure, p.relief_gain
    c = krv * qp + pc - pt
    kg = krv * g
    s = 2.0 * c / (kg + np.sqrt(kg * kg + 4.0 * c))          # relief open
    with np.errstate(divide='ignore'):
        closed = pt + (qp / np.where(g > 0.0, g, 1.0)) ** 2   # relief shut
    shut = g * math.sqrt(pc - pt) >= qp
    return np.where(shut, closed, pt + s * s)


def _is_scalar(x: Any) -> bool:
    return isinstance(x, (float, int)) and not isinstance(x, bool)


def _scalar_pa_ps(z: float, p: DriveParams, leak: bool, ps: float | None
                  ) -> tuple[float, float]:
    """Scalar (PA, Ps) at spool ``z`` (plain float math, the controller's fast path)."""
    a1, a3 = flow_areas(float(z), p, leak)
    s1, s3 = a1 * a1, a3 * a3
    ratio = s1 / (s1 + s3)
    pt = p.tank_pressure
    if ps is None:
        if p.ideal_supply:
            ps = p.cracking_pressure
        else:
            g = a1 * a3 * math.sqrt(2.0 / p.oil_density / (s1 + s3))
            qp, pc, krv = p.pump_flow, p.cracking_pressure, p.relief_gain
            if g * math.sqrt(pc - pt) >= qp:
                ps = pt + (qp / g) ** 2
            else:
                c = krv * qp + pc - pt
                kg = krv * g
                r = 2.0 * c / (kg + math.sqrt(kg * kg + 4.0 * c))
                ps = pt + r * r
    return pt + (ps - pt) * ratio, ps


def static_supply_pressure(z: Any, p: DriveParams, leakage: bool | None = None) -> Any:
    """Steady supply pressure [Pa] of one valve at spool ``z`` [m] on its own pump/relief."""
    if _is_scalar(z):
        return _scalar_pa_ps(z, p, _leak(p, leakage), None)[1]
    ratio, g = _balance(np.asarray(z, dtype=float), p, _leak(p, leakage))
    return _out(_supply(g, p), z)


def static_pressure(z: Any, p: DriveParams, leakage: bool | None = None,
                    ps: Any = None) -> Any:
    """Steady actuator pressure PA [Pa] at spool position ``z`` [m] (N40 / N42).

    Parameters
    ----------
    z : float or array
        Spool position [m], clipped to [-u, u].
    p : DriveParams
        Drive parameters.
    leakage : bool, optional
        Override ``p.leakage`` (False: N40, True: N42).
    ps : float or array, optional
        Supply pressure [Pa]; default the static supply pressure (module docstring).
    """
    if _is_scalar(z) and (ps is None or _is_scalar(ps)):
        return _scalar_pa_ps(z, p, _leak(p, leakage), ps)[0]
    zz = np.asarray(z, dtype=float)
    ratio, g = _balance(zz, p, _leak(p, leakage))
    ps_ = _supply(g, p) if ps is None else np.asarray(ps, dtype=float)
    pt = p.tank_pressure
    return _out(pt + (ps_ - pt) * ratio, z)


def min_pressure_closed_form(p: DriveParams, ps: float) -> float:
    """Leakage-law pressure at z = -u [Pa]: PT + (Ps-PT)/(1 + 4*(1+kls)^2) (N42)."""
    return p.tank_pressure + (ps - p.tank_pressure) / (1.0 + 4.0 * (1.0 + p.leakage_coefficient)
                                                       ** 2)


@lru_cache(maxsize=64)
def _table(p: DriveParams, leakage: bool, ps: float | None) -> tuple[np.ndarray, np.ndarray]:
    """Monotone (PA, z) table over [-u, u], denser towards the ends."""
    theta = np.linspace(-0.5 * math.pi, 0.5 * math.pi, _TABLE_POINTS)
    z = p.underlap * np.sin(theta)
    z[0], z[-1] = -p.underlap, p.underlap
    pa = np.asarray(static_pressure(z, p, leakage, ps), dtype=float)
    pa = np.maximum.accumulate(pa)            # guard: keep the table non-decreasing
    keep = np.concatenate(([True], np.diff(pa) > 0.0))
    return pa[keep], z[keep]


@lru_cache(maxsize=64)
def _table_lists(p: DriveParams, leakage: bool, ps: float | None
                 ) -> tuple[list[float], list[float]]:
    tab_pa, tab_z = _table(p, leakage, ps)
    return tab_pa.tolist(), tab_z.tolist()


@lru_cache(maxsize=256)
def _range(p: DriveParams, leakage: bool, ps: float | None) -> tuple[float, float]:
    u = p.underlap
    return (_scalar_pa_ps(-u, p, leakage, ps)[0], _scalar_pa_ps(u, p, leakage, ps)[0])


def pressure_range(p: DriveParams, leakage: bool | None = None,
                   ps: float | None = None) -> tuple[float, float]:
    """(P_min, P_max) [Pa]: static pressure at z = -u (back-pressure floor) and z = +u."""
    return _range(p, _leak(p, leakage), None if ps is None else float(ps))


@lru_cache(maxsize=64)
def _ctx(p: DriveParams, leak: bool, ps: float | None
         ) -> tuple[float, float, list[float] | None, list[float] | None]:
    """(P_min, P_max, table PA, table z) of one scalar-path configuration (one cache hit)."""
    lo, hi = _range(p, leak, ps)
    if not leak and ps is not None:
        return lo, hi, None, None
    tp, tz = _table_lists(p, leak, ps)
    return lo, hi, tp, tz


def _scalar_spool(pa: float, p: DriveParams, leak: bool, ps: float | None,
                  ctx: tuple | None = None) -> float:
    u = p.underlap
    if not leak and ps is not None:
        pt = p.tank_pressure
        s = min(1.0, max(-1.0, 2.0 * (pa - pt) / (ps - pt) - 1.0))
        return u * s / (1.0 + math.sqrt(1.0 - s * s))
    _, _, tp, tz = _ctx(p, leak, ps) if ctx is None else ctx
    if pa <= tp[0]:
        return tz[0]
    if pa >= tp[-1]:
        return tz[-1]
    k = bisect_right(tp, pa)
    p0, p1 = tp[k - 1], tp[k]
    return tz[k - 1] + (tz[k] - tz[k - 1]) * (pa - p0) / (p1 - p0)


def spool_for_pressure(pa: Any, p: DriveParams, leakage: bool | None = None,
                       ps: Any = None) -> Any:
    """Spool position z [m] whose static pressure is ``pa`` [Pa], clipped to [-u, u].

    Closed form N41 without leakage and with a given ``ps``; otherwise a monotone table of
    the forward map (4001 points, cached per parameter set) with linear interpolation.
    Pressures outside the reachable range map to the end stops.
    """
    leak = _leak(p, leakage)
    if _is_scalar(pa) and (ps is None or _is_scalar(ps)):
        return _scalar_spool(float(pa), p, leak, None if ps is None else float(ps))
    u = p.underlap
    pa_ = np.asarray(pa, dtype=float)
    if not leak and ps is not None:
        pt = p.tank_pressure
        s = np.clip(2.0 * (pa_ - pt) / (np.asarray(ps, dtype=float) - pt) - 1.0, -1.0, 1.0)
        return _out(u * s / (1.0 + np.sqrt(1.0 - s * s)), pa)
    if ps is not None and np.ndim(ps) > 0:
        raise ValueError('ps: an array of supply pressures needs leakage=False')
    tab_pa, tab_z = _table(p, leak, None if ps is None else float(ps))
    return _out(np.interp(pa_, tab_pa, tab_z), pa)


def current_for_normal_force(fn: Any, p: DriveParams, leakage: bool | None = None,
                             ps: Any = None) -> tuple[Any, Any, Any]:
    """Drive current for a normal-force demand (model-notes §6.4 pipeline, steps 1-3).

    ``PA* = clip(Fn*/A, P_min, P_max)``, ``z* = PA^-1(PA*)``, ``i* = z*/kz`` saturated to the
    rated current.

    Returns
    -------
    (current [A], z [m], pa_demand [Pa])
    """
    if _is_scalar(fn) and (ps is None or _is_scalar(ps)):
        leak = _leak(p, leakage)
        ps_ = None if ps is None else float(ps)
        ctx = _ctx(p, leak, ps_)
        lo, hi = ctx[0], ctx[1]
        pa_d = min(hi, max(lo, fn / p.pad_area))
        z = _scalar_spool(pa_d, p, leak, ps_, ctx)
        i = min(p.rated_current, max(-p.rated_current, z / p.kz))
        return i, z, pa_d
    lo, hi = pressure_range(p, leakage, None if ps is None or np.ndim(ps) > 0 else ps)
    if ps is not None and np.ndim(ps) > 0:
        lo_arr = np.asarray(static_pressure(-p.underlap, p, leakage, ps))
        hi_arr = np.asarray(static_pressure(p.underlap, p, leakage, ps))
        pa_d = np.clip(np.asarray(fn, dtype=float) / p.pad_area, lo_arr, hi_arr)
    else:
        pa_d = np.clip(np.asarray(fn, dtype=float) / p.pad_area, lo, hi)
    z = np.asarray(spool_for_pressure(pa_d, p, leakage, ps), dtype=float)
    i = np.clip(z / p.kz, -p.rated_current, p.rated_current)
    return _out(i, fn), _out(z, fn), _out(pa_d, fn)


def normal_force_for_current(i: Any, p: DriveParams, leakage: bool | None = None,
                             ps: Any = None) -> Any:
    """Static pad normal force [N] at drive current ``i`` [A]: A*PA(kz*i)*H(PA)."""
    if _is_scalar(i) and (ps is None or _is_scalar(ps)):
        pa_s = _scalar_pa_ps(i * p.kz, p, _leak(p, leakage), ps)[0]
        return p.pad_area * pa_s if pa_s > 0.0 else 0.0
    z = np.asarray(i, dtype=float) * p.kz
    pa = np.asarray(static_pressure(z, p, leakage, ps), dtype=float)
    return _out(p.pad_area * np.maximum(pa, 0.0), i)
