"""Compiled controller sample: the signal chain of :class:`~.controller.Controller` on arrays.

:func:`sample` is one controller sample (:meth:`Controller.update <.controller.Controller.update>`
step by step: validity, backward difference and low-pass, the law, mask, dead-band and cap,
demand -> current through the drive's inverse static map or the linear maps, dither and
saturation) on floats and float64 arrays, so that numba compiles it
(:func:`fd_common.jit.compile_kernel`; plain Python without numba, the same source) and the
batch engine's compiled loop (:func:`fd_bringup.batch.kernel.run_periods`) calls it between
the plant and drive steps of many controller periods in one compiled call.

The laws are the functions of :mod:`.laws` themselves, compiled from the same source; the
rest repeats the arithmetic of :class:`~.differentiator.RateEstimator`,
:class:`~.mapping.DemandMap` (with :func:`fd_drive.core.static_map.current_for_normal_force`:
the scalar table lookup for per-corner maps, ``numpy.interp``'s formula for the shared map)
and :class:`~.controller.Controller` operation for operation, with Python's ``min``/``max``
semantics, so that a compiled sample gives the Python controller's bits
(``test_core_compiled.py`` checks every law on random inputs and time histories).

:func:`arrays` takes the parameter, map and state arrays from a :class:`Controller`;
:class:`CompiledController` is a drop-in ``update`` on them.

Array layouts
-------------
``pc`` (float64, :data:`N_PC`): the scalar parameters, indices ``P_*``;
``cc`` (float64, (4, :data:`N_CC`)): per-corner constants, columns ``C_*``;
``tp, tz`` (float64, (4, L)): the inverse-map tables (PA [Pa], z [m]) of each corner's map,
``cc[j, C_NTAB]`` entries long;
``fb, fa`` (float64, 3): the velocity filter ``b, a`` (zero-padded, order ``pc[P_ORDER]``);
``es`` (float64, (4, :data:`N_ES`)): the rate estimator of each corner ``[x_prev, t_prev,
has_prev, v, zi0, zi1]``;
``out`` (float64, (7, 4)): rows current [A], fn_demand [N], active, surface, x [m],
x_dot [m/s], valid (1.0/0.0).
"""

from __future__ import annotations

import hashlib
import math
import types
from pathlib import Path
from typing import Any

import numpy as np
from fd_common.jit import COMPILED, compile_kernel
from fd_drive.core.static_map import _ctx, _leak

from . import laws
from .controller import ControlOutput
from .params import LAWS

__all__ = ['LAW_CODES', 'N_PC', 'N_CC', 'N_ES', 'sample', 'arrays', 'CompiledController',
           'supported']

#: law name -> code in ``pc[P_LAW]``
LAW_CODES = {name: float(i) for i, name in enumerate(LAWS)}
_PASSIVE = LAW_CODES['passive']
_RELAY = LAW_CODES['relay_smc']
_FT_SMC = LAW_CODES['force_tracking_smc']
_LYAP = LAW_CODES['lyapunov_force_tracking']
_BALANCE = LAW_CODES['balance_logic']
_SSF = LAW_CODES['switched_state_feedback']
_SFS = LAW_CODES['spring_friction_switching']
_MV = LAW_CODES['multivariable']
_SKY_OO = LAW_CODES['skyhook_on_off']
_SKY_C = LAW_CODES['skyhook_continuous']
_GND_OO = LAW_CODES['groundhook_on_off']
_GND_C = LAW_CODES['groundhook_continuous']
_ARP = LAW_CODES['anti_roll_pitch']

(P_LAW, P_CONVENTIONAL, P_C1, P_FT_SIGNED, P_B, P_Z1, P_Z2, P_KS, P_M1, P_SCALE, P_CV,
 P_BMV, P_CSKY, P_CGROUND, P_KROLL, P_CROLL, P_KPITCH, P_CPITCH, P_LF, P_LR, P_TRACK, P_MU,
 P_IDEAL, P_DBX, P_DBV, P_DB_OR, P_DITHER_A, P_DITHER_F, P_RATE, P_MAX_GAP, P_ORDER,
 P_SHARED) = range(32)
N_PC = 32
(C_MASK, C_FN_MAX, C_I_ZERO, C_K, C_AREA, C_I_SAT, C_I_BIAS, C_LIN, C_I_NAN, C_INVERSE,
 C_LO, C_HI, C_KZ, C_RATED, C_PAD_AREA, C_NTAB) = range(16)
N_CC = 16
S_X, S_T, S_HAS, S_V, S_Z0, S_Z1 = range(6)
N_ES = 6


def _compiled(fn, **helpers):
    """``fn`` of :mod:`.laws` compiled from its own code, the functions of :mod:`.laws` it
    calls resolved to their compiled versions ``helpers`` (numba compiles no call of a plain
    Python function); cached on laws.py. Without numba: ``fn`` itself."""
    if not COMPILED:
        return fn
    g = dict(fn.__globals__)
    g.update(helpers)
    f = types.FunctionType(fn.__code__, g, fn.__name__, fn.__defaults__, fn.__closure__)
    f.__qualname__ = fn.__qualname__
    f.__module__ = fn.__module__
    f.__doc__ = fn.__doc__
    return compile_kernel(f)


# the laws of .laws, compiled from their own source
_sgn = _compiled(laws.sgn)
_ft_surface = _compiled(laws.force_tracking_surface)
_balance_logic = _compiled(laws.balance_logic)
_roll_pitch = _compiled(laws.roll_pitch_from_working_spaces)
_relay_smc = _compiled(laws.relay_smc)
_force_tracking_smc = _compiled(laws.force_tracking_smc, force_tracking_surface=_ft_surface)
_lyapunov_force_tracking = _compiled(laws.lyapunov_force_tracking,
                                     force_tracking_surface=_ft_surface)
_switched_state_feedback = _compiled(laws.switched_state_feedback)
_spring_friction_switching = _compiled(laws.spring_friction_switching, sgn=_sgn)
_multivariable_corner = _compiled(laws.multivariable_corner, balance_logic=_balance_logic)
_skyhook = _compiled(laws.skyhook)
_groundhook = _compiled(laws.groundhook)
_anti_roll_pitch = _compiled(laws.anti_roll_pitch,
                             roll_pitch_from_working_spaces=_roll_pitch)


def _pmin(a, b):
    """Python's ``min(a, b)``: ``a`` unless ``b < a``."""
    return b if b < a else a


def _pmax(a, b):
    """Python's ``max(a, b)``: ``a`` unless ``b > a``."""
    return b if b > a else a


def _restart(es, j):
    es[j, S_HAS] = 0.0
    es[j, S_V] = 0.0
    es[j, S_Z0] = 0.0
    es[j, S_Z1] = 0.0


def _estimate(es, j, t, x, fb, fa, order, rate, max_gap):
    # RateEstimator.update
    if es[j, S_HAS] != 0.0:
        dt = t - es[j, S_T]
        if dt <= 0.0:
            return es[j, S_V]
        if dt > max_gap + 0.5 / rate:
            _restart(es, j)
            raw = 0.0
        else:
            raw = (x - es[j, S_X]) / dt
    else:
        raw = 0.0
    es[j, S_X] = x
    es[j, S_T] = t
    es[j, S_HAS] = 1.0
    if order == 0:
        y = fb[0] * raw + 0.0
    elif order == 1:
        y = fb[0] * raw + es[j, S_Z0]
        es[j, S_Z0] = fb[1] * raw - fa[1] * y + 0.0
    else:
        y = fb[0] * raw + es[j, S_Z0]
        es[j, S_Z0] = fb[1] * raw - fa[1] * y + es[j, S_Z1]
        es[j, S_Z1] = fb[2] * raw - fa[2] * y + 0.0
    if not math.isfinite(y):
        _restart(es, j)
        y = 0.0
    es[j, S_V] = y
    return y


def _saturate(cc, j, i):
    # DemandMap.saturate
    if not math.isfinite(i):
        return cc[j, C_I_NAN]
    return _pmin(_pmax(i, -cc[j, C_I_SAT]), cc[j, C_I_SAT])


def _table_spool(pa, tp, tz, n):
    # static_map._scalar_spool (table branch): bisect_right and linear interpolation
    if pa <= tp[0]:
        return tz[0]
    if pa >= tp[n - 1]:
        return tz[n - 1]
    lo = 0
    hi = n
    while lo < hi:              # bisect_right
        mid = (lo + hi) // 2
        if pa < tp[mid]:
            hi = mid
        else:
            lo = mid + 1
    k = lo
    p0 = tp[k - 1]
    p1 = tp[k]
    return tz[k - 1] + (tz[k] - tz[k - 1]) * (pa - p0) / (p1 - p0)


def _np_interp(x, xp, fp, n):
    # numpy.interp of one value (numpy's compiled_base arr_interp, left/right = end values)
    if math.isnan(x):
        return x
    if x > xp[n - 1]:
        return fp[n - 1]
    if x < xp[0]:
        return fp[0]
    lo = 0
    hi = n
    while lo < hi:              # j with xp[j] <= x < xp[j + 1]
        mid = (lo + hi) // 2
        if x < xp[mid]:
            hi = mid
        else:
            lo = mid + 1
    j = lo - 1
    if j == n - 1:
        return fp[j]
    if xp[j] == x:
        return fp[j]
    slope = (fp[j + 1] - fp[j]) / (xp[j + 1] - xp[j])
    r = slope * (x - xp[j]) + fp[j]
    if math.isnan(r):
        r = slope * (x - xp[j + 1]) + fp[j + 1]
        if math.isnan(r) and fp[j] == fp[j + 1]:
            r = fp[j]
    return r


def _current(cc, tp, tz, j, fn, shared):
    # DemandMap.current (scalar path) or one element of DemandMap.currents (shared map)
    if cc[j, C_INVERSE] != 0.0:
        n = int(cc[j, C_NTAB])
        if shared:              # numpy path of current_for_normal_force
            pa_d = _pmin(_pmax(fn / cc[j, C_PAD_AREA], cc[j, C_LO]), cc[j, C_HI])
            z = _np_interp(pa_d, tp[j], tz[j], n)
            rc = cc[j, C_RATED]
            i = _pmin(_pmax(z / cc[j, C_KZ], -rc), rc)
        else:                   # scalar path
            pa_d = _pmin(cc[j, C_HI], _pmax(cc[j, C_LO], fn / cc[j, C_PAD_AREA]))
            z = _table_spool(pa_d, tp[j], tz[j], n)
            rc = cc[j, C_RATED]
            i = _pmin(rc, _pmax(-rc, z / cc[j, C_KZ]))
    else:
        i = cc[j, C_I_BIAS] + fn * cc[j, C_LIN]
    return _saturate(cc, j, i)


def _fingerprint() -> int:
    """63-bit hash of the source of :mod:`.laws` (the laws the sample calls)."""
    h = hashlib.sha256(Path(laws.__file__).read_bytes())
    return int.from_bytes(h.digest()[:8], 'little') >> 1


def _make_law(fingerprint: int):
    # numba keys its disk cache on this file only: the closures hold a fingerprint of laws.py
    # (their cache key), so an edit of the laws recompiles them, never a stale inlined copy
    def _corner_law(law, pc, cc, j, x, v, pa, acc, vb, vw):
        """(fn, surface) of corner ``j`` under a per-corner law; (0, 0) without its extra."""
        if fingerprint < 0:      # never: the fingerprint only keys the compiled cache
            return 0.0, 0.0
        if law == _BALANCE:
            return _balance_logic(x, v, pc[P_B], pc[P_KS])
        if law == _SSF:
            return _switched_state_feedback(x, v, pc[P_B], pc[P_Z1], pc[P_Z2], pc[P_KS],
                                            pc[P_M1], pc[P_SCALE])
        if law == _MV:
            return _multivariable_corner(x, v, cc[j, C_K], pc[P_BMV])
        if law == _RELAY:
            if pc[P_CONVENTIONAL] != 0.0:
                return _relay_smc(x, v, pc[P_C1], cc[j, C_FN_MAX], 'conventional')
            return _relay_smc(x, v, pc[P_C1], cc[j, C_FN_MAX], 'thesis')
        if law == _FT_SMC or law == _LYAP:
            if not math.isfinite(pa):
                return 0.0, 0.0
            ref = 'signed' if pc[P_FT_SIGNED] != 0.0 else 'magnitude'
            if law == _FT_SMC:
                return _force_tracking_smc(x, pa, pc[P_KS], pc[P_M1], cc[j, C_AREA],
                                           cc[j, C_FN_MAX], ref)
            return _lyapunov_force_tracking(x, v, pa, pc[P_KS], pc[P_M1], cc[j, C_AREA],
                                            cc[j, C_FN_MAX], ref)
        if law == _SFS:
            if not math.isfinite(acc):
                return 0.0, 0.0
            return _spring_friction_switching(x, v, acc, pc[P_B], pc[P_KS], pc[P_M1], pc[P_CV])
        if law == _SKY_OO or law == _SKY_C:
            if not math.isfinite(vb):
                return 0.0, 0.0
            return _skyhook(vb, v, pc[P_CSKY] * pc[P_SCALE], cc[j, C_FN_MAX], law == _SKY_C)
        if law == _GND_OO or law == _GND_C:
            if not math.isfinite(vw):
                return 0.0, 0.0
            return _groundhook(vw, v, pc[P_CGROUND] * pc[P_SCALE], cc[j, C_FN_MAX],
                               law == _GND_C)
        return 0.0, 0.0

    return compile_kernel(_corner_law)


def _make_sample(fingerprint: int):
    # as _make_law (the sample calls the anti-roll law of laws.py and _corner_law)
    def _sample(t, x_meas, valid, pressure, body_acc, body_vel, wheel_vel, ws_rate,
                pc, cc, tp, tz, fb, fa, es, out):
        """One controller sample at time ``t`` [s] (:meth:`Controller.update`); fills ``out``.

        ``valid`` (4,) nonzero where the corner is valid; the extras (4,) are NaN where absent
        (``ControllerExtras`` field None); ``es`` is updated.
        """
        if fingerprint < 0:      # never: the fingerprint only keys the compiled cache
            return
        order = int(pc[P_ORDER])
        rate = pc[P_RATE]
        max_gap = pc[P_MAX_GAP]
        xs = out[4]
        vs = out[5]
        okf = out[6]
        for j in range(4):
            xj = x_meas[j]
            if valid[j] != 0.0 and math.isfinite(xj):
                okf[j] = 1.0
                xs[j] = xj
                vs[j] = _estimate(es, j, t, xj, fb, fa, order, rate, max_gap)
            else:
                okf[j] = 0.0
                xs[j] = 0.0
                vs[j] = 0.0
                _restart(es, j)
        if pc[P_IDEAL] != 0.0:
            for j in range(4):
                if okf[j] != 0.0:
                    vj = ws_rate[j]
                    if math.isfinite(vj):
                        vs[j] = vj
                    else:
                        okf[j] = 0.0
                        vs[j] = 0.0
                        xs[j] = 0.0
        law = pc[P_LAW]
        fn = out[1]
        surf = out[3]
        for j in range(4):
            fn[j] = 0.0
            surf[j] = 0.0
        if law == _ARP:
            fl, sl = _anti_roll_pitch(xs, vs, pc[P_KROLL], pc[P_CROLL], pc[P_KPITCH],
                                      pc[P_CPITCH], pc[P_LF], pc[P_LR], pc[P_TRACK], pc[P_MU])
            for j in range(4):
                fn[j] = fl[j]
                surf[j] = sl[j]
        elif law != _PASSIVE:
            for j in range(4):
                if okf[j] != 0.0:
                    fn[j], surf[j] = _corner_law(law, pc, cc, j, xs[j], vs[j], pressure[j],
                                                 body_acc[j], body_vel[j], wheel_vel[j])
        any_act = False
        dbx = pc[P_DBX]
        dbv = pc[P_DBV]
        db_or = pc[P_DB_OR] != 0.0
        act = out[2]
        for j in range(4):
            f = fn[j]
            if not (okf[j] != 0.0 and cc[j, C_MASK] != 0.0) or not math.isfinite(f) or f <= 0.0:
                f = 0.0
            else:
                in_x = abs(xs[j]) < dbx
                in_v = abs(vs[j]) < dbv
                if (in_x or in_v) if db_or else (in_x and in_v):
                    f = 0.0
            f = _pmin(f, cc[j, C_FN_MAX])
            fn[j] = f
            if f > 0.0:
                act[j] = 1.0
                any_act = True
            else:
                act[j] = 0.0
            if not math.isfinite(surf[j]):
                surf[j] = 0.0
        cur = out[0]
        shared = pc[P_SHARED] != 0.0
        for j in range(4):
            if any_act:
                cur[j] = _current(cc, tp, tz, j, fn[j], shared)
            else:
                cur[j] = cc[j, C_I_ZERO]
        if pc[P_DITHER_A] > 0.0 and pc[P_DITHER_F] > 0.0:
            dither = pc[P_DITHER_A] * math.sin(2.0 * math.pi * pc[P_DITHER_F] * t)
            for j in range(4):
                if okf[j] != 0.0 and cc[j, C_MASK] != 0.0:
                    cur[j] = _saturate(cc, j, cur[j] + dither)

    return compile_kernel(_sample)


_restart = compile_kernel(_restart)
_pmin = compile_kernel(_pmin)
_pmax = compile_kernel(_pmax)
_estimate = compile_kernel(_estimate)
_saturate = compile_kernel(_saturate)
_table_spool = compile_kernel(_table_spool)
_np_interp = compile_kernel(_np_interp)
_current = compile_kernel(_current)
_corner_law = _make_law(_fingerprint())
sample = _make_sample(_fingerprint())


# ------------------------------------------------------------------------------ arrays
def supported(ctrl: Any) -> bool:
    """True when :func:`arrays` can represent ``ctrl`` (filters up to 2nd order)."""
    return len(ctrl._est._a) - 1 <= 2


#: id of a table list of the static map's cache -> (that list, its table, as float64 arrays)
_TABLES: dict[int, tuple[Any, Any, np.ndarray, np.ndarray]] = {}


def _table_arrays(tab_p: Any, tab_z: Any) -> tuple[np.ndarray, np.ndarray]:
    """The inverse-map table ``(tab_p, tab_z)`` (lists of thousands of floats, from the
    static map's cache, which returns the same lists for the same drive) as float64 arrays,
    converted once per table, not once per run."""
    hit = _TABLES.get(id(tab_p))
    if hit is not None and hit[0] is tab_p and hit[1] is tab_z:
        return hit[2], hit[3]
    arr = (np.array(tab_p, dtype=float), np.array(tab_z, dtype=float))
    if len(_TABLES) > 64:
        _TABLES.clear()
    _TABLES[id(tab_p)] = (tab_p, tab_z, *arr)   # holds the lists: their ids stay theirs
    return arr


def arrays(ctrl: Any) -> tuple[np.ndarray, ...]:
    """``(pc, cc, tp, tz, fb, fa, es)`` of a :class:`~.controller.Controller` (its present
    parameters, maps and rate-estimator state; the state is copied)."""
    p = ctrl.params
    est = ctrl._est
    if not supported(ctrl):
        raise ValueError('velocity filter of order > 2')
    pc = np.zeros(N_PC)
    pc[P_LAW] = LAW_CODES[p.law]
    pc[P_CONVENTIONAL] = 0.0 if p.smc_surface == 'thesis' else 1.0
    pc[P_C1] = p.c1
    pc[P_FT_SIGNED] = 0.0 if p.ft_reference == 'magnitude' else 1.0
    pc[P_B] = p.b
    pc[P_Z1] = p.z1
    pc[P_Z2] = p.z2
    pc[P_KS] = p.ks
    pc[P_M1] = p.m1
    pc[P_SCALE] = ctrl._scale
    pc[P_CV] = ctrl._c_v
    pc[P_BMV] = p.b_mv
    pc[P_CSKY] = p.c_sky
    pc[P_CGROUND] = p.c_ground
    pc[P_KROLL] = p.k_roll
    pc[P_CROLL] = p.c_roll
    pc[P_KPITCH] = p.k_pitch
    pc[P_CPITCH] = p.c_pitch
    pc[P_LF] = p.lever_front
    pc[P_LR] = p.lever_rear
    pc[P_TRACK] = p.track
    pc[P_MU] = p.mu_assumed
    pc[P_IDEAL] = 1.0 if p.ideal_velocity else 0.0
    pc[P_DBX] = p.dead_band_x
    pc[P_DBV] = p.dead_band_v
    pc[P_DB_OR] = 0.0 if p.dead_band_logic == 'and' else 1.0
    pc[P_DITHER_A] = p.dither_amplitude
    pc[P_DITHER_F] = p.dither_frequency
    pc[P_RATE] = est.rate
    pc[P_MAX_GAP] = est.max_gap
    pc[P_ORDER] = len(est._a) - 1
    pc[P_SHARED] = 1.0 if ctrl._shared_map is not None else 0.0
    tabs = []
    cc = np.zeros((4, N_CC))
    for j, m in enumerate(ctrl._maps):
        d = m.drive
        cc[j, C_MASK] = 1.0 if ctrl._mask[j] else 0.0
        cc[j, C_FN_MAX] = ctrl._fn_max[j]
        cc[j, C_I_ZERO] = ctrl._i_zero[j]
        cc[j, C_K] = p.k_corner[j]
        cc[j, C_AREA] = m.area
        cc[j, C_I_SAT] = m.i_sat
        cc[j, C_I_BIAS] = m.i_bias
        cc[j, C_LIN] = m._lin
        cc[j, C_I_NAN] = m._i_nan
        cc[j, C_INVERSE] = 1.0 if m.use_inverse_map else 0.0
        cc[j, C_KZ] = d.kz
        cc[j, C_RATED] = d.rated_current
        cc[j, C_PAD_AREA] = d.pad_area
        if m.use_inverse_map:
            lo, hi, tab_p, tab_z = _ctx(d, _leak(d, None), None)
            cc[j, C_LO], cc[j, C_HI] = lo, hi
            tabs.append(_table_arrays(tab_p, tab_z))
        else:
            tabs.append(([0.0], [0.0]))
        cc[j, C_NTAB] = len(tabs[-1][0])
    n = max(len(tb[0]) for tb in tabs)
    tp = np.zeros((4, n))
    tz = np.zeros((4, n))
    for j, (tab_p, tab_z) in enumerate(tabs):
        tp[j, :len(tab_p)] = tab_p
        tz[j, :len(tab_z)] = tab_z
    fb = np.zeros(3)
    fa = np.zeros(3)
    fb[:len(est._b)] = est._b
    fa[:len(est._a)] = est._a
    es = np.zeros((4, N_ES))
    for j in range(4):
        es[j, S_X] = est.x_prev[j]
        es[j, S_T] = est.t_prev[j]
        es[j, S_HAS] = 1.0 if est.has_prev[j] else 0.0
        es[j, S_V] = est.v[j]
        for i, z in enumerate(est.zi[j]):
            es[j, S_Z0 + i] = z
    return pc, cc, tp, tz, fb, fa, es


_NAN4 = np.full(4, np.nan)


def _extra_array(values: Any) -> np.ndarray:
    if values is None:
        return _NAN4
    out = np.full(4, np.nan)
    for j in range(4):
        try:
            out[j] = float(values[j])
        except (IndexError, TypeError, ValueError):
            pass
    return out


class CompiledController:
    """:meth:`update` of a :class:`~.controller.Controller` through :func:`sample`.

    Takes the controller's parameters and rate-estimator state at construction and keeps its
    own state from there (the wrapped controller is not advanced). Same arguments, same
    :class:`~.controller.ControlOutput`, same bits.
    """

    def __init__(self, ctrl: Any) -> None:
        self.params = ctrl.params
        self.pc, self.cc, self.tp, self.tz, self.fb, self.fa, self.es = arrays(ctrl)
        self.out = np.zeros((7, 4))

    def update(self, t: float, x_meas: Any, valid: Any = None, extras: Any = None) -> Any:
        x = np.asarray(x_meas, dtype=float)
        if x.shape != (4,):
            raise ValueError(f'x_meas: expected 4 corners, got {len(x_meas)}')
        ok = np.ones(4) if valid is None else np.array([1.0 if bool(v) else 0.0
                                                        for v in valid])
        ex = (None,) * 5 if extras is None else (extras.pressure, extras.body_acc,
                                                 extras.body_vel, extras.wheel_vel,
                                                 extras.ws_rate)
        o = self.out
        sample(float(t), x, ok, *[_extra_array(e) for e in ex], self.pc, self.cc, self.tp,
               self.tz, self.fb, self.fa, self.es, o)
        return ControlOutput(current=o[0].copy(), fn_demand=o[1].copy(), active=o[2] != 0.0,
                             surface=o[3].copy(), x=o[4].copy(), x_dot=o[5].copy(),
                             law=self.params.law, valid=o[6] != 0.0)
