"""Compiled numerics of the drive: the substep loop, the pad's normal-force history and the
friction law, as plain functions on floats, ints and float64/int64 arrays.

They are compiled with numba when numba is installed (``njit``, no fastmath, cached), else they
run as ordinary Python: the same source either way. Every caller goes through them: the drive
nodes (through :class:`~fd_drive.core.drive.Drive` and
:class:`~fd_drive.core.friction.FrictionPad`) and the batch engine (whose compiled loop calls
these very functions), so a lockstep graph run and a batch run stay bit-identical. Without
fastmath numba keeps the IEEE order of every operation, so a function gives the same bits
called from Python or from another compiled function.

Substep scheme (see :mod:`fd_drive.core.drive`): per substep, the spool's exact
zero-order-hold transition and end-stop clip; the orifice secant conductances frozen at the
start of the substep; one linearly implicit Euler step of the two pressures with the relief
valve solved exactly; the pad normal force A*PA*H(PA) recorded at the end of the substep.

Array layouts
-------------
drive state ``st`` (float64, :data:`N_STATE`)
    ``[ps, pa, z, z_dot, t, q1_mean, q3_mean, qrv_mean]`` [Pa, Pa, m, m/s, s, m^3/s x3].
constants ``c`` (float64, 22)
    :func:`constants` as floats (booleans as 0.0/1.0); ``c[17]`` is the pad area [m^2].
spool ``sp`` (float64, 4)
    ZOH transition ``p11, p12, p21, p22`` of the spool for the substep (zeros if static).
normal-force history ``ht, hv`` (float64, capacity) and ``hidx`` (int64, 2)
    samples ``(ht[i], hv[i])`` [s, N] for ``hidx[0] <= i < hidx[1]``, times increasing;
    ``hidx[0]`` is the first live sample (the last one at or before the oldest time still
    queried), ``hidx[1]`` the end. The live window is moved to the front of the buffer when
    the end is reached (:func:`hist_reserve`); the caller grows the buffer when even that
    leaves no room.
friction ``fp`` (float64, :data:`N_FRICTION`)
    ``[law (0 coulomb, 1 stribeck), mu, mu_static, stribeck_velocity, stribeck_exponent,
    viscous_coefficient, v_eps, tau_l, delay_fn (0/1)]``.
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

#: length of the drive state vector ``st``
N_STATE = 8
#: length of the friction parameter vector ``fp``
N_FRICTION = 9
#: friction law codes in ``fp[0]``
LAW_CODES = {'coulomb': 0.0, 'stribeck': 1.0}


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


# ------------------------------------------------------------------ normal-force history
def _hist_trim(ht, hidx, tq):
    """Drop samples no longer needed for queries at or after ``tq`` [s].

    ``hidx[0] <- max(hidx[0], min(bisect_right(ht, tq, hidx[0], hidx[1]) - 1, hidx[1] - 2))``:
    the first live sample becomes the last one at or before ``tq`` (two samples always stay).
    """
    i0 = hidx[0]
    n = hidx[1]
    lo = i0
    hi = n
    while lo < hi:               # bisect_right
        mid = (lo + hi) // 2
        if tq < ht[mid]:
            hi = mid
        else:
            lo = mid + 1
    i = lo - 1
    if i > n - 2:
        i = n - 2
    if i > i0:
        hidx[0] = i


def _hist_value(ht, hv, hidx, tq):
    """History value at ``tq`` [s]: linear interpolation between the first two live samples,
    held constant before the first and after the second (call :func:`hist_trim` first)."""
    i0 = hidx[0]
    t0 = ht[i0]
    if tq <= t0 or hidx[1] - i0 == 1:
        return hv[i0]
    t1 = ht[i0 + 1]
    if tq >= t1:
        return hv[i0 + 1]
    return hv[i0] + (hv[i0 + 1] - hv[i0]) * (tq - t0) / (t1 - t0)


def _hist_reserve(ht, hv, hidx, m):
    """Make room for ``m`` more samples at the end; False if the buffer is too small.

    Moves the live window to the front when the end of the buffer is reached.
    """
    i0 = hidx[0]
    n = hidx[1]
    cap = ht.shape[0]
    if n + m <= cap:
        return True
    live = n - i0
    if live + m > cap:
        return False
    for i in range(live):
        ht[i] = ht[i0 + i]
        hv[i] = hv[i0 + i]
    hidx[0] = 0
    hidx[1] = live
    return True


def _hist_delayed(ht, hv, hidx, t, tau):
    """Value at ``t - tau`` [s] after trimming for that query time."""
    tq = t - tau
    hist_trim(ht, hidx, tq)
    return hist_value(ht, hv, hidx, tq)


hist_trim = _compile(_hist_trim)
hist_value = _compile(_hist_value)
hist_reserve = _compile(_hist_reserve)
hist_delayed = _compile(_hist_delayed)


# ------------------------------------------------------------------ friction law
def _friction_law(fp, fn, vm, v):
    """Coulomb or Stribeck friction force [N] on the body corner.

    ``fn`` [N] is the (delayed) normal force, ``vm`` [m/s] the velocity whose sign is taken,
    ``v`` [m/s] the present velocity (viscous term). ``sgn(0) = 0``, or ``tanh(vm/v_eps)``.
    """
    mu = fp[1]
    v_eps = fp[6]
    if v_eps > 0.0:
        s = math.tanh(vm / v_eps)
    else:
        s = 1.0 if vm > 0.0 else (-1.0 if vm < 0.0 else 0.0)
    if fp[0] == 0.0:
        return -mu * fn * s
    av = abs(vm) / fp[3]
    coef = mu + (fp[2] - mu) * math.exp(-(av ** fp[4]))
    return -fn * coef * s - fp[5] * v


def _pad_force(ht, hv, hidx, fp, t, v, fn_now):
    """Friction force [N] at time ``t`` [s] and velocity ``v`` [m/s]: ``Fn(t - tau_l)`` from
    the history when ``fp[8]`` (reading (a)), else ``fn_now`` [N]; velocity undelayed."""
    if fp[8] != 0.0:
        fn = hist_delayed(ht, hv, hidx, t, fp[7])
    else:
        fn = fn_now
    return friction_law(fp, fn, v, v)


friction_law = _compile(_friction_law)
pad_force = _compile(_pad_force)


# ------------------------------------------------------------------ one drive
def _drive_output(st, c, ht, hv, hidx, fp, v):
    """``(friction force [N], normal force [N])`` of a drive in state ``st`` at its clock,
    for the working-space rate ``v`` [m/s] (coulomb / stribeck pads, undelayed velocity)."""
    pa = st[1]
    fn = c[17] * pa if pa > 0.0 else 0.0
    return pad_force(ht, hv, hidx, fp, st[4], v, fn), fn


def _drive_advance(st, c, sp, zt, n, h, ht, hv, hidx, tau):
    """Integrate ``n`` substeps of ``h`` [s] with the spool target ``zt = kz*i`` [m] held.

    Appends the ``n`` normal-force samples to the history, sets the mean flows in ``st`` and
    trims the history for queries at ``t - tau`` [s]. Returns False, with nothing changed,
    when the history buffer has no room for ``n`` samples (grow it and call again).
    """
    if not hist_reserve(ht, hv, hidx, n):
        return False
    m = hidx[1]
    ps, pa, z, zd, t, sq1, sq3, sqrv = substeps(
        n, h, sp[0], sp[1], sp[2], sp[3], zt, c[0], c[1], c[2], c[3], c[4] != 0.0, c[5],
        c[6], c[7], c[8], c[9], c[10] != 0.0, c[11] != 0.0, c[12], c[13], c[14], c[15],
        c[16] != 0.0, c[17], c[18], c[19], c[20], c[21],
        st[0], st[1], st[2], st[3], st[4], ht[m:m + n], hv[m:m + n])
    hidx[1] = m + n
    st[0] = ps
    st[1] = pa
    st[2] = z
    st[3] = zd
    st[4] = t
    st[5] = sq1 / n
    st[6] = sq3 / n
    st[7] = sqrv / n
    hist_trim(ht, hidx, t - tau)
    return True


drive_output = _compile(_drive_output)
drive_advance = _compile(_drive_advance)


def constants(p) -> tuple:
    """The parameter arguments of :func:`substeps` (after ``zt``) for DriveParams ``p``
    (:func:`constants_array` gives them as the float64 vector ``c``)."""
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


def constants_array(p):
    """:func:`constants` of DriveParams ``p`` as the float64 vector ``c`` (bools as 0/1)."""
    import numpy as np
    return np.array([float(x) for x in constants(p)])


def friction_array(p):
    """The friction vector ``fp`` of DriveParams ``p`` (module docstring); the law code is
    -1.0 for a law these kernels do not cover (seven_parameter)."""
    import numpy as np
    delay_fn = p.friction_memory in ('normal_force', 'both') and \
        p.friction_model != 'seven_parameter'
    return np.array([LAW_CODES.get(p.friction_model, -1.0), float(p.mu), float(p.mu_static),
                     float(p.stribeck_velocity), float(p.stribeck_exponent),
                     float(p.viscous_coefficient), float(p.v_eps), float(p.tau_l),
                     1.0 if delay_fn else 0.0])
