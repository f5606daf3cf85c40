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
The per-valve pieces (:func:`spool_step`, :func:`valve_areas`, :func:`secant`,
:func:`chamber_coefficients`, :func:`chamber_update`) and the supply's relief-valve step
(:func:`supply_update`) serve both :func:`substeps` (one drive; :func:`advance_rows` and
:func:`drives_advance`: several independent drives, their substeps interleaved, each with the
bits of :func:`substeps`) and :func:`shared_substeps` (several valves on one supply, thesis
§7.2).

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
shared supply (:func:`shared_substeps`)
    per valve ``j``: ``c[j]``, state row ``st[j]`` (layout of ``st``), ``sp[j]``,
    ``cv[j]`` (:func:`shared_valve_array`); the supply vector ``sup`` (:func:`supply_array`).
friction ``fp`` (float64, :data:`N_FRICTION`)
    ``[law (0 coulomb, 1 stribeck), mu, mu_static, stribeck_velocity, stribeck_exponent,
    viscous_coefficient, v_eps, tau_l, delay_fn (0/1)]``.
"""

from __future__ import annotations

import math

import numpy as np

from .hydraulics import bulk_modulus_at

try:  # numba is optional: without it the kernel runs as plain Python (same results path)
    from numba import njit as _njit

    def _compile(fn):
        return _njit(cache=True, nogil=True)(fn)

    def _compile_inline(fn):
        # also inlined by numba into the compiled functions that call it (its IR: the same
        # operations); a compiled call increments and decrements the reference count of
        # every array argument, a locked instruction each, which inlining saves (the
        # functions that take arrays and run once or more per substep or exchange step)
        return _njit(cache=True, nogil=True, inline='always')(fn)
    COMPILED = True
except ImportError:  # pragma: no cover - depends on the environment
    def _compile(fn):
        return fn
    _compile_inline = _compile
    COMPILED = False

#: length of the drive state vector ``st``
N_STATE = 8
#: length of the friction parameter vector ``fp``
N_FRICTION = 9
#: friction law codes in ``fp[0]``
LAW_CODES = {'coulomb': 0.0, 'stribeck': 1.0}


def _spool_step(second, p11, p12, p21, p22, zt, u, z, zd):
    """One substep of the spool: exact ZOH transition towards ``zt`` [m] then the end stops
    at ``+-u`` (second order), or ``zt`` clipped (static); returns ``(z, zd)``."""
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
    return z, zd


def _valve_areas(z, u, k, kuu, leak, kls, cr):
    """Flow areas times ``cr = sqrt(2/rho)``, ``(a1, a3)``, of the supply and tank lands at
    spool ``z`` [m] (Eryilmaz-Wilson leakage law on the closing land when ``leak``); ``kuu``
    is ``k*u^2``, the numerator of the closing land."""
    if leak:
        if z >= 0.0:
            a1 = k * (u + z)
            a3 = kuu / (u + kls * z)
        else:
            a1 = kuu / (u - kls * z)
            a3 = k * (u - z)
    else:
        a1 = k * (u + z)
        a3 = k * (u - z)
    return a1 * cr, a3 * cr


def _secant(a, d, x, p0, s0):
    """Secant conductance Q/dP of an orifice of ``a = area*sqrt(2/rho)`` at the pressure
    drop ``d = |dP|`` [Pa]: ``a/sqrt(d)``, smoothed below ``p0`` with ``x = dP/p0`` (either
    sign) and ``s0 = sqrt(p0)``."""
    if d >= p0:
        return a / math.sqrt(d)
    return a * (1.25 - 0.25 * x * x) / s0


def _chamber_coefficients(aa, g1, g3, pa, pt):
    """``(m, ra)`` of the chamber's linearly implicit step, ``PA_new = (ra + aa*g1*Ps_new)
    / m``, with ``aa = h*B/Va``."""
    m = 1.0 + aa * (g1 + g3)
    ra = pa + aa * g3 * pt
    return m, ra


def _chamber_update(aa, m, ra, g1, psn):
    """New actuator pressure [Pa] for the new supply pressure ``psn`` [Pa]."""
    return (ra + aa * g1 * psn) / m


def _supply_update(rhs, base, a_s, ikrv, pc):
    """``(Ps_new, Qrv)`` of the supply's linearly implicit step ``base*Ps_new = rhs`` (with
    ``a_s = h*B/Vhose``), the relief valve (``Qrv = (Ps - pc)/krv`` above ``pc``) solved
    exactly at the new pressure."""
    psn = rhs / base
    if psn > pc:                       # relief open at the new pressure
        psn = (rhs + a_s * ikrv * pc) / (base + a_s * ikrv)
        return psn, (psn - pc) * ikrv
    return psn, 0.0


def _substeps(n, h, c, sp, zt, ps, pa, z, zd, t, ts_out, fn_out):
    """Integrate ``n`` substeps of ``h`` [s] of a drive with the constants ``c`` and the spool
    transition ``sp`` (module docstring), the spool target ``zt`` [m] held, from the state
    ``ps, pa, z, zd, t``; returns (ps, pa, z, zd, t, sq1, sq3, sqrv).

    ``ts_out[i]``/``fn_out[i]`` receive the time [s] and pad normal force [N] after
    substep i. ``sq1, sq3, sqrv`` are the sums of the flows used [m^3/s]. (The constants as
    arrays, not 37 arguments: Python passes more than 30 arguments through a tuple, which
    numba neither inlines nor passes cheaply.)
    """
    p11 = sp[0]
    p12 = sp[1]
    p21 = sp[2]
    p22 = sp[3]
    u = c[0]
    k = c[1]
    cr = c[2]
    p0 = c[3]
    leak = c[4] != 0.0
    kls = c[5]
    pt = c[6]
    pc = c[7]
    qp = c[8]
    ikrv = c[9]
    ideal = c[10] != 0.0
    dyn_b = c[11] != 0.0
    va = c[12]
    vh = c[13]
    ca = c[14]
    cs = c[15]
    second = c[16] != 0.0
    area = c[17]
    b_base = c[18]
    patm = c[19]
    pd = c[20]
    afa = c[21]
    s0 = math.sqrt(p0)
    ip0 = 1.0 / p0
    kuu = k * (u * u)
    sq1 = 0.0
    sq3 = 0.0
    sqrv = 0.0
    if ideal:
        ps = pc
    for i in range(n):
        z, zd = spool_step(second, p11, p12, p21, p22, zt, u, z, zd)
        a1, a3 = valve_areas(z, u, k, kuu, leak, kls, cr)
        # secant conductances Q/dP, frozen over the substep (smoothed below p0)
        d = ps - pa
        if d < 0.0:
            d = -d
        g1 = secant(a1, d, d * ip0, p0, s0)
        d = pa - pt
        if d < 0.0:
            d = -d
        g3 = secant(a3, d, d * ip0, p0, s0)
        if dyn_b:
            ca = _bulk(pa, b_base, patm, pd, afa) / va
        aa = h * ca
        m, ra = chamber_coefficients(aa, g1, g3, pa, pt)
        if ideal:
            pan = chamber_update(aa, m, ra, g1, pc)
            psn = pc
            qrv = 0.0
        else:
            if dyn_b:
                cs = _bulk(ps, b_base, patm, pd, afa) / vh
            a_s = h * cs
            base = 1.0 + a_s * g1 * (1.0 - aa * g1 / m)
            rhs = ps + a_s * (qp + g1 * ra / m)
            psn, qrv = supply_update(rhs, base, a_s, ikrv, pc)
            pan = chamber_update(aa, m, ra, g1, psn)
        sq1 += g1 * (psn - pan)
        sq3 += g3 * (pan - pt)
        sqrv += qrv
        ps = psn
        pa = pan
        t += h
        ts_out[i] = t
        fn_out[i] = area * pa if pa > 0.0 else 0.0
    return ps, pa, z, zd, t, sq1, sq3, sqrv


def _advance_rows(n, h, act, sp, zt, c, st, ht, hv, hidx, w):
    """:func:`substeps` of every drive ``j = act[a]`` at once: ``n`` substeps of ``h`` [s],
    the drives' substeps interleaved (rows of 2-D arrays: state ``st[j]``, constants ``c[j]``,
    spool ``sp[j]``, target ``zt[j]`` [m], history ``ht[j]``, ``hv[j]``, ``hidx[j]``).

    The drives are independent, so the processor overlaps their long chains of divisions and
    square roots (about a third faster for four drives than one :func:`substeps` call per
    drive). The arithmetic of a substep is that of :func:`substeps` operation for operation,
    so each drive gets its bits (``test_batch_fused.py`` checks it on random states and every
    model variant); an edit of one must be made in the other. (Not one shared substep
    function: numba keeps the drive state in registers only in a loop of its own.)

    The time [s] and pad normal force [N] after each substep are appended to the history
    (the caller has made room for ``n`` samples: :func:`hist_reserve`); updates ``st[j, 0:5]``
    (ps, pa, z, zd, t) and sets the mean flows ``st[j, 5:8]``; the history end ``hidx[j, 1]``
    moves by ``n`` (the caller trims). ``w`` is a ``(rows, 6)`` scratch array.
    """
    na = act.shape[0]
    for a in range(na):
        j = act[a]
        p0 = c[j, 3]
        w[j, 0] = 0.0                       # sums of the flows used q1, q3, qrv [m^3/s]
        w[j, 1] = 0.0
        w[j, 2] = 0.0
        w[j, 3] = math.sqrt(p0)             # s0
        w[j, 4] = 1.0 / p0                  # ip0
        u = c[j, 0]
        w[j, 5] = c[j, 1] * (u * u)         # kuu
        if c[j, 10] != 0.0:                 # ideal supply: Ps = Pc
            st[j, 0] = c[j, 7]
    for _ in range(n):
        for a in range(na):
            j = act[a]
            u = c[j, 0]
            k = c[j, 1]
            cr = c[j, 2]
            p0 = c[j, 3]
            pt = c[j, 6]
            pc = c[j, 7]
            s0 = w[j, 3]
            ip0 = w[j, 4]
            ps = st[j, 0]
            pa = st[j, 1]
            z, zd = spool_step(c[j, 16] != 0.0, sp[j, 0], sp[j, 1], sp[j, 2], sp[j, 3], zt[j],
                               u, st[j, 2], st[j, 3])
            a1, a3 = valve_areas(z, u, k, w[j, 5], c[j, 4] != 0.0, c[j, 5], cr)
            # secant conductances Q/dP, frozen over the substep (smoothed below p0)
            d = ps - pa
            if d < 0.0:
                d = -d
            g1 = secant(a1, d, d * ip0, p0, s0)
            d = pa - pt
            if d < 0.0:
                d = -d
            g3 = secant(a3, d, d * ip0, p0, s0)
            dyn_b = c[j, 11] != 0.0
            if dyn_b:
                ca = _bulk(pa, c[j, 18], c[j, 19], c[j, 20], c[j, 21]) / c[j, 12]
            else:
                ca = c[j, 14]
            aa = h * ca
            m, ra = chamber_coefficients(aa, g1, g3, pa, pt)
            if c[j, 10] != 0.0:
                pan = chamber_update(aa, m, ra, g1, pc)
                psn = pc
                qrv = 0.0
            else:
                if dyn_b:
                    cs = _bulk(ps, c[j, 18], c[j, 19], c[j, 20], c[j, 21]) / c[j, 13]
                else:
                    cs = c[j, 15]
                a_s = h * cs
                base = 1.0 + a_s * g1 * (1.0 - aa * g1 / m)
                rhs = ps + a_s * (c[j, 8] + g1 * ra / m)
                psn, qrv = supply_update(rhs, base, a_s, c[j, 9], pc)
                pan = chamber_update(aa, m, ra, g1, psn)
            w[j, 0] += g1 * (psn - pan)
            w[j, 1] += g3 * (pan - pt)
            w[j, 2] += qrv
            st[j, 0] = psn
            st[j, 1] = pan
            st[j, 2] = z
            st[j, 3] = zd
            t = st[j, 4] + h
            st[j, 4] = t
            e = hidx[j, 1]
            ht[j, e] = t
            hv[j, e] = c[j, 17] * pan if pan > 0.0 else 0.0
            hidx[j, 1] = e + 1
    for a in range(na):
        j = act[a]
        st[j, 5] = w[j, 0] / n
        st[j, 6] = w[j, 1] / n
        st[j, 7] = w[j, 2] / n


def _bulk(pressure, base, patm, pd, afa):
    """Bulk modulus with air going into solution (as hydraulics.bulk_modulus_at)."""
    pabs = max(pressure + patm, 0.05 * patm)
    x = afa * patm / pabs * max(0.0, (pd - pabs) / (pd - patm))
    return 1.0 / (base + min(x, 1.0) / pabs)


_bulk = _compile(_bulk)
spool_step = _compile(_spool_step)
valve_areas = _compile(_valve_areas)
secant = _compile(_secant)
chamber_coefficients = _compile(_chamber_coefficients)
chamber_update = _compile(_chamber_update)
supply_update = _compile(_supply_update)
substeps = _compile_inline(_substeps)
advance_rows = _compile_inline(_advance_rows)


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


hist_trim = _compile_inline(_hist_trim)
hist_value = _compile_inline(_hist_value)
hist_reserve = _compile_inline(_hist_reserve)
hist_delayed = _compile_inline(_hist_delayed)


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


friction_law = _compile_inline(_friction_law)
pad_force = _compile_inline(_pad_force)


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
    ps, pa, z, zd, t, sq1, sq3, sqrv = substeps(n, h, c, sp, zt, st[0], st[1], st[2], st[3],
                                                st[4], ht[m:m + n], hv[m:m + n])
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


def _drives_advance(act, st, c, sp, zt, n, h, ht, hv, hidx, tau, w):
    """:func:`drive_advance` of every drive ``j = act[a]`` (rows of 2-D arrays, as in
    :func:`advance_rows`; ``zt`` (rows,) [m], ``tau`` (rows,) [s]) over the same ``n``
    substeps of ``h`` [s], their substeps interleaved: the bits of one
    :func:`drive_advance` per drive. Returns False, with nothing changed, when a drive's
    history has no room for ``n`` samples (grow them and call again)."""
    cap = ht.shape[1]
    for a in range(act.shape[0]):
        j = act[a]
        if hidx[j, 1] + n > cap and hidx[j, 1] - hidx[j, 0] + n > cap:
            return False         # hist_reserve would fail
    for a in range(act.shape[0]):
        j = act[a]
        hist_reserve(ht[j], hv[j], hidx[j], n)
    advance_rows(n, h, act, sp, zt, c, st, ht, hv, hidx, w)
    for a in range(act.shape[0]):
        j = act[a]
        hist_trim(ht[j], hidx[j], st[j, 4] - tau[j])
    return True


drive_output = _compile_inline(_drive_output)
drive_advance = _compile_inline(_drive_advance)
drives_advance = _compile_inline(_drives_advance)


# ------------------------------------------------------------------ shared supply
def _shared_substeps(n, h, c, cv, st, sp, zt, sup, ps, t, ts_out, fn_out):
    """Integrate ``n`` substeps of ``h`` [s] of ``nv = c.shape[0]`` valves on one supply
    (pump + relief + supply line); returns ``(ps, t, sqrv)``.

    Valve ``j`` has the constants ``c[j]`` (:func:`constants_array` of its DriveParams) and
    ``cv[j]`` (:func:`shared_valve_array`), the state row ``st[j]`` (``pa, z, zd`` and the
    means ``q1, q3`` are used and updated; the ``ps, t, qrv`` entries are left alone), the
    spool transition ``sp[j]`` and the target ``zt[j]`` [m]. ``sup`` is
    :func:`supply_array` of the supply's DriveParams. ``ts_out[i]`` and ``fn_out[j, i]``
    receive the time [s] and valve j's pad normal force [N] after substep i; ``sqrv`` is the
    sum of the relief flows used [m^3/s].

    Per substep and valve the pieces of :func:`substeps`: :func:`spool_step`,
    :func:`valve_areas`, :func:`secant`, :func:`chamber_coefficients`; then the arrow-shaped
    system of the supply and the chambers eliminated in valve order, :func:`supply_update`
    (relief valve solved exactly) and :func:`chamber_update` of every chamber. The arguments
    of the pieces keep the rounding of the shared circuit's former Python code (``k*u*u``,
    ``dP/p0``, ``h*B/V``), which differs in the last bits from that of :func:`substeps`
    (``k*(u*u)``, ``|dP|*(1/p0)``, ``h*(B/V)``).
    """
    nv = c.shape[0]
    pc = sup[0]
    qp = sup[1]
    ikrv = sup[2]
    ideal = sup[3] != 0.0
    vh = sup[5]
    g1v = np.empty(nv)
    g3v = np.empty(nv)
    aav = np.empty(nv)
    mv = np.empty(nv)
    rav = np.empty(nv)
    s0 = np.empty(nv)
    for j in range(nv):
        s0[j] = math.sqrt(c[j, 3])
        st[j, 5] = 0.0
        st[j, 6] = 0.0
    sqrv = 0.0
    if ideal:
        ps = pc
    for i in range(n):
        sum_g1 = 0.0
        corr = 0.0
        rhs = 0.0
        for j in range(nv):
            cj = c[j]
            u = cj[0]
            p0 = cj[3]
            pt = cj[6]
            pa = st[j, 1]
            z, zd = spool_step(cj[16] != 0.0, sp[j, 0], sp[j, 1], sp[j, 2], sp[j, 3], zt[j], u,
                               st[j, 2], st[j, 3])
            st[j, 2] = z
            st[j, 3] = zd
            a1, a3 = valve_areas(z, u, cj[1], cv[j, 0], cj[4] != 0.0, cj[5], cj[2])
            dp = ps - pa
            g1 = secant(a1, abs(dp), dp / p0, p0, s0[j])
            dp = pa - pt
            g3 = secant(a3, abs(dp), dp / p0, p0, s0[j])
            if cj[11] != 0.0:
                b = _bulk(pa, cj[18], cj[19], cj[20], cj[21])
            else:
                b = cv[j, 1]
            aa = h * b / cj[12]
            m, ra = chamber_coefficients(aa, g1, g3, pa, pt)
            g1v[j] = g1
            g3v[j] = g3
            aav[j] = aa
            mv[j] = m
            rav[j] = ra
            sum_g1 += g1
            corr += g1 * aa * g1 / m
            rhs += g1 * ra / m
        if ideal:
            psn = pc
            qrv = 0.0
        else:
            if sup[4] != 0.0:
                b = _bulk(ps, sup[7], sup[8], sup[9], sup[10])
            else:
                b = sup[6]
            a_s = h * b / vh
            base = 1.0 + a_s * (sum_g1 - corr)
            rhs = ps + a_s * (qp + rhs)
            psn, qrv = supply_update(rhs, base, a_s, ikrv, pc)
        for j in range(nv):
            g1 = g1v[j]
            pan = chamber_update(aav[j], mv[j], rav[j], g1, psn)
            st[j, 5] += g1 * (psn - pan)
            st[j, 6] += g3v[j] * (pan - c[j, 6])
            st[j, 1] = pan
            fn_out[j, i] = c[j, 17] * pan if pan > 0.0 else 0.0
        sqrv += qrv
        ps = psn
        t += h
        ts_out[i] = t
    for j in range(nv):
        st[j, 5] /= n
        st[j, 6] /= n
    return ps, t, sqrv


shared_substeps = _compile(_shared_substeps)


def shared_valve_array(p):
    """The row ``cv[j]`` of :func:`shared_substeps` for a valve's DriveParams ``p``:
    ``[k*u*u, B]`` (the closing land's numerator, the bulk modulus of the constant models)."""
    k = p.discharge_coefficient * math.pi * p.valve_bore
    return np.array([k * p.underlap * p.underlap, float(bulk_modulus_at(0.0, p))])


def supply_array(p):
    """The supply vector ``sup`` of :func:`shared_substeps` for the supply's DriveParams
    ``p``: ``[pc, qp, 1/krv, ideal, dyn_b, Vhose, B (constant models), b_base, patm, pd,
    air_fraction_atm]``."""
    c = constants(p)
    return np.array([c[7], c[8], c[9], float(c[10]), float(c[11]), c[13],
                     float(bulk_modulus_at(0.0, p)), c[18], c[19], c[20], c[21]])


def constants(p) -> tuple:
    """The drive constants for DriveParams ``p``, in the order of the vector ``c`` (module
    docstring) that :func:`constants_array` gives as float64."""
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
    return np.array([float(x) for x in constants(p)])


def friction_array(p):
    """The friction vector ``fp`` of DriveParams ``p`` (module docstring); the law code is
    -1.0 for a law these kernels do not cover (seven_parameter)."""
    delay_fn = p.friction_memory in ('normal_force', 'both') and \
        p.friction_model != 'seven_parameter'
    return np.array([LAW_CODES.get(p.friction_model, -1.0), float(p.mu), float(p.mu_static),
                     float(p.stribeck_velocity), float(p.stribeck_exponent),
                     float(p.viscous_coefficient), float(p.v_eps), float(p.tau_l),
                     1.0 if delay_fn else 0.0])
