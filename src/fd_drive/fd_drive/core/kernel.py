"""The substep loop of :meth:`fd_drive.core.drive.Drive.advance` as one plain function.

It is compiled with numba when numba is installed (``njit``, no fastmath, cached), else it
runs as ordinary Python: the same source either way, and every caller (the drive nodes and the
batch engine) goes through it, so a lockstep graph run and a batch run stay identical.
Only float and int scalars and two float64 output arrays cross the boundary.

Scheme (see :mod:`fd_drive.core.drive`): per substep, the spool's exact zero-order-hold
transition and end-stop clip; the orifice secant conductances frozen at the start of the
substep; one linearly implicit Euler step of the two pressures with the relief valve solved
exactly; the pad normal force A*PA*H(PA) recorded at the end of the substep.
"""

from __future__ import annotations

import math

try:  # numba is optional: without it the kernel runs as plain Python (same results path)
    from numba import njit as _njit

    def _compile(fn):
        return _njit(cache=True, nogil=True)(fn)
    COMPILED = True
except ImportError:  # pragma: no cover - depends on the environment
    def _compile(fn):
        return fn
    COMPILED = False


def _substeps(n, h, p11, p12, p21, p22, zt, u, k, cr, p0, leak, kls, pt, pc, qp, ikrv, ideal,
              dyn_b, va, vh, ca, cs, second, area, b_base, patm, pd, afa,
              ps, pa, z, zd, t, ts_out, fn_out):
    """Integrate ``n`` substeps of ``h`` [s]; returns (ps, pa, z, zd, t, sq1, sq3, sqrv).

    ``ts_out[i]``/``fn_out[i]`` receive the time [s] and pad normal force [N] after
    substep i. ``sq1, sq3, sqrv`` are the sums of the flows used [m^3/s].
    """
    s0 = math.sqrt(p0)
    ip0 = 1.0 / p0
    uu = u * u
    sq1 = 0.0
    sq3 = 0.0
    sqrv = 0.0
    if ideal:
        ps = pc
    for i in range(n):
        # spool (exact ZOH, then end stops)
        if second:
            e = z - zt
            z = zt + p11 * e + p12 * zd
            zd = p21 * e + p22 * zd
            if z > u:
                z = u
                if zd > 0.0:
                    zd = 0.0
            elif z < -u:
                z = -u
                if zd < 0.0:
                    zd = 0.0
        else:
            z = u if zt > u else (-u if zt < -u else zt)
        # flow areas (Eryilmaz-Wilson leakage law on the closing land)
        if leak:
            if z >= 0.0:
                a1 = k * (u + z)
                a3 = k * uu / (u + kls * z)
            else:
                a1 = k * uu / (u - kls * z)
                a3 = k * (u - z)
        else:
            a1 = k * (u + z)
            a3 = k * (u - z)
        a1 *= cr
        a3 *= cr
        # secant conductances Q/dP, frozen over the substep (smoothed below p0)
        d = ps - pa
        if d < 0.0:
            d = -d
        if d >= p0:
            g1 = a1 / math.sqrt(d)
        else:
            d *= ip0
            g1 = a1 * (1.25 - 0.25 * d * d) / s0
        d = pa - pt
        if d < 0.0:
            d = -d
        if d >= p0:
            g3 = a3 / math.sqrt(d)
        else:
            d *= ip0
            g3 = a3 * (1.25 - 0.25 * d * d) / s0
        if dyn_b:
            ca = _bulk(pa, b_base, patm, pd, afa) / va
        aa = h * ca
        m = 1.0 + aa * (g1 + g3)
        ra = pa + aa * g3 * pt
        if ideal:
            pan = (ra + aa * g1 * pc) / m
            psn = pc
            qrv = 0.0
        else:
            if dyn_b:
                cs = _bulk(ps, b_base, patm, pd, afa) / vh
            a_s = h * cs
            base = 1.0 + a_s * g1 * (1.0 - aa * g1 / m)
            rhs = ps + a_s * (qp + g1 * ra / m)
            psn = rhs / base
            if psn > pc:                       # relief open at the new pressure
                psn = (rhs + a_s * ikrv * pc) / (base + a_s * ikrv)
                qrv = (psn - pc) * ikrv
            else:
                qrv = 0.0
            pan = (ra + aa * g1 * psn) / m
        sq1 += g1 * (psn - pan)
        sq3 += g3 * (pan - pt)
        sqrv += qrv
        ps = psn
        pa = pan
        t += h
        ts_out[i] = t
        fn_out[i] = area * pa if pa > 0.0 else 0.0
    return ps, pa, z, zd, t, sq1, sq3, sqrv


def _bulk(pressure, base, patm, pd, afa):
    """Bulk modulus with air going into solution (as hydraulics.bulk_modulus_at)."""
    pabs = max(pressure + patm, 0.05 * patm)
    x = afa * patm / pabs * max(0.0, (pd - pabs) / (pd - patm))
    return 1.0 / (base + min(x, 1.0) / pabs)


_bulk = _compile(_bulk)
substeps = _compile(_substeps)


def constants(p) -> tuple:
    """The parameter arguments of :func:`substeps` (after ``zt``) for DriveParams ``p``."""
    from .hydraulics import bulk_modulus_at
    dyn_b = p.bulk_model == 'dissolving_air'
    if dyn_b:
        ca = cs = 0.0   # evaluated per substep from the pressures
    else:
        b = bulk_modulus_at(0.0, p)
        ca, cs = b / p.actuator_volume, b / p.hose_volume
    patm = float(p.atmospheric_pressure)
    k = p.discharge_coefficient * math.pi * p.valve_bore
    cr = math.sqrt(2.0 / p.oil_density)
    return (float(p.underlap), float(k), float(cr), float(p.laminar_pressure), bool(p.leakage),
            float(p.leakage_coefficient), float(p.tank_pressure), float(p.cracking_pressure),
            float(p.pump_flow), 1.0 / p.relief_gain, bool(p.ideal_supply), dyn_b,
            float(p.actuator_volume), float(p.hose_volume), float(ca), float(cs),
            p.spool_model == 'second_order', float(p.pad_area),
            1.0 / p.oil_bulk_modulus + 1.0 / p.hose_bulk_modulus, patm,
            patm + p.air_dissolve_pressure, float(p.air_fraction_atm))
