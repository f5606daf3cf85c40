"""Chapter 4: ``thesis-sliding-mode``, sliding-mode control of the 1-DOF and 2-DOF systems,
force tracking, Lyapunov switching, and the phase planes of the free and forced responses.

No rclpy here; SI units in every JSON value and CSV column.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np
from fd_controller.core.laws import relay_smc
from scipy.signal import butter, sosfiltfilt

from fd_bringup.analysis.metrics import from_time, rms
from fd_bringup.analysis.plots import figure
from fd_bringup.batch import engine as batch
from fd_bringup.batch.sweep import Job
from fd_bringup.studies.car_tests import OSC_CUTOFF_HZ, half_cycles
from fd_bringup.studies.common import RR, Ctx, fmt, merged, run_batch, table, write_csv


# ============================================================================ chapter 4
def _step_csv(path: str, x0: float) -> str:
    """A base held at -x0 from t = 0: the relative coordinate starts at x(0) = x0 at rest."""
    write_csv(path, ['t', 'z'], [[0.0, -x0], [1e3, -x0]])
    return path


#: Split between the acceleration's mean level and its chatter in :func:`acc_chatter` (well
#: above the 1.36 Hz plant and its first-order decay on the line, below the 50 Hz Nyquist
#: frequency of the 100 Hz controller; team choice) [Hz].
CHATTER_SPLIT_HZ = 10.0
#: Controller period (App. C, §4.2.3: 100 Hz): the demand is held this long after a sample [s].
T_CTRL = 0.01


def _lowpass(y: np.ndarray, dt: float, fc: float) -> np.ndarray:
    """Zero-phase low-pass of ``y`` (sampled every ``dt`` [s]) at ``fc`` [Hz]: 2nd-order
    Butterworth forwards and backwards; ``y`` itself if too short or fc above Nyquist."""
    if len(y) <= 12 or fc >= 0.5 / dt:
        return np.asarray(y, float)
    return sosfiltfilt(butter(2, fc, fs=1.0 / dt, output='sos'), y)


def red_smc(run: Mapping[str, Any], t_start: float = 0.0, x0: float = 0.0) -> dict[str, Any]:
    """Sliding-mode run at RR: working space x, body acceleration, normal force.

    ``overshoot`` = -min(x)/x0 of a free response from x0 > 0; ``crossings`` = sign changes of
    x; ``switch_rate`` = reversals of the normal-force demand's on/off state per second;
    ``jerk_peak``; ``ws_mean``/``ws_rms``; ``acc_mean``/``acc_rms``; ``fn_two_state`` =
    fraction of time the normal force is within 10 % of 0 or of its maximum;
    ``fd_three_state`` = the same for the friction force (the control force at the plant)
    and its three levels 0, +-max|Fd| (§4.3, fig 4.10; fig 4.20); ``on_with_xv_neg`` =
    fraction of the "on" time with x v < 0; ``on_q24`` = the same, counting an "on" sample
    in quadrants 1/3 as in 2/4 while it lies within one controller period (``T_CTRL``) of
    the last sign change of x v (the demand is held between samples); ``fn_fs_corr`` =
    correlation of Fn with ks|x| while on; ``fd_right_sign`` = share of the friction impulse
    (integral of |Fd|) delivered against the spring force (Fd x > 0: the friction force
    cancels part of the spring force -ks x, §4.3 and fig 4.12); ``wheel_crossings`` = sign
    changes of the dynamic tyre force (2-DOF); ``acc_half_cycles`` = half-oscillations of
    the body acceleration's mean level (its zero-phase low-pass at CHATTER_SPLIT_HZ,
    :func:`~fd_bringup.studies.car_tests.half_cycles`), ``tyre_half_cycles`` = those of the
    dynamic tyre force (low-pass at car_tests.OSC_CUTOFF_HZ).
    """
    m = from_time(run['t'], t_start)
    t = np.asarray(run['t'])[m]
    x = np.asarray(run['working_space'])[m, RR]
    v = np.asarray(run['working_space_rate'])[m, RR]
    acc = np.asarray(run['cg_acc'])[m]
    fn = np.nan_to_num(np.asarray(run['normal_force'])[m, RR])
    dem = np.nan_to_num(np.asarray(run['fn_demand'])[m, RR])
    on = dem > 1e-6
    fmax = float(fn.max()) if fn.size else 0.0
    two = (np.abs(fn) <= 0.1 * fmax) | (np.abs(fn - fmax) <= 0.1 * fmax) if fmax > 0 else \
        np.ones_like(fn, bool)
    span = float(t[-1] - t[0]) if len(t) > 1 else 1.0
    ks = float(run['meta'].get('ks', 0.0)) if isinstance(run['meta'].get('ks'), float) else 0.0
    corr = math.nan
    if on.sum() > 10 and ks > 0:
        a, b = fn[on], ks * np.abs(x[on])
        if a.std() > 0 and b.std() > 0:
            corr = float(np.corrcoef(a, b)[0, 1])
    tf = np.asarray(run['tyre_force'])[m, RR]
    tf = np.nan_to_num(tf - tf.mean())
    fd = np.nan_to_num(np.asarray(run['friction_force'])[m, RR])
    umax = float(np.max(np.abs(fd))) if fd.size else 0.0
    three = (np.min(np.abs(fd[:, None] - np.array([-umax, 0.0, umax])[None, :]), axis=1)
             <= 0.1 * umax) if umax > 0 else np.ones_like(fd, bool)
    imp = float(np.sum(np.abs(fd)))
    xv = x * v
    neg = xv < 0.0
    flip = np.concatenate(([0], np.nonzero(neg[1:] != neg[:-1])[0] + 1))
    since = t - t[flip[np.searchsorted(flip, np.arange(len(t)), side='right') - 1]]
    q24 = neg | (since <= T_CTRL + 1e-9)
    dt = float(np.median(np.diff(t))) if len(t) > 1 else 1.0
    return {'overshoot': float(-x.min() / x0) if x0 > 0 else math.nan,
            'crossings': int(np.sum(np.sign(x[1:]) * np.sign(x[:-1]) < 0)),
            'switch_rate': float(np.sum(on[1:] != on[:-1]) / span),
            'jerk_peak': float(np.max(np.abs(np.gradient(acc, t)))),
            'ws_mean': float(x.mean()), 'ws_rms': rms(x, remove_mean=True),
            'acc_mean': float(acc.mean()),
            'acc_rms': rms(acc, remove_mean=True), 'fn_two_state': float(np.mean(two)),
            'fd_three_state': float(np.mean(three)),
            'on_with_xv_neg': float(np.mean((x * v)[on] < 0.0)) if on.any() else math.nan,
            'on_q24': float(np.mean(q24[on])) if on.any() else math.nan,
            'fn_fs_corr': corr, 'on_fraction': float(np.mean(on)),
            'fd_right_sign': float(np.sum(np.maximum(fd * np.sign(x), 0.0)) / imp)
            if imp > 0 else math.nan,
            'wheel_crossings': int(np.sum(np.sign(tf[1:]) * np.sign(tf[:-1]) < 0)),
            'acc_half_cycles': half_cycles(_lowpass(acc, dt, CHATTER_SPLIT_HZ)),
            'tyre_half_cycles': half_cycles(_lowpass(tf, dt, OSC_CUTOFF_HZ)),
            'x_final': float(abs(x[-1]))}


#: Chapter 4's simulation set-up as §4.2-4.6 describe it, applied to every controlled run of
#: this study (the ``*_default_drive`` runs repeat some of them with the project defaults):
#:
#: * drive without the back-pressure floor (``drive.leakage`` false, so PA falls to the tank
#:   pressure at -Vmax): §4.4 "when the voltage demand assumes a negative value, the pressure
#:   is set to zero and there is no control force" and, between B' and C, "the state evolves
#:   following a second order linear dynamics"; §4.5 "there is no frictional force
#:   superimposed to the system" from B to C; §4.6 "The control force is set to zero when it
#:   cannot physically track the spring force reference". With the default leakage law the
#:   ~2.3 bar floor (~145 N, ~58 N of friction) stays on, and at 1 cm it exceeds ks|x|, so
#:   the force-tracking laws never switch on.
#: * velocity as an ideal signal and the relay driving the valve across its range (+-Vmax):
#:   §4.2.3 "the velocity signal is modelled as a pure algebraic block"; §4.3 "the demand
#:   voltage signal to the valve switches between +-Vmax" (``controller.signal_chain``
#:   thesis).
#: * residual viscous damping zeta 0.1 when controlled (§4.4; ``study_4_4_controlled`` and the
#:   quarter-car scenario's zeta 0.1).
CH4_DRIVE: dict[str, Any] = {'leakage': False}
CH4_CONTROLLER: dict[str, Any] = {'signal_chain': 'thesis'}


def _smc_ov(model: str, law: str | None, road: Mapping[str, Any], chapter4: bool = True,
            *, body_x0: float = 0.0, **ctrl: Any) -> tuple[str | None, dict[str, Any]]:
    """Variant and overrides of one chapter-4 run; ``chapter4`` applies CH4_DRIVE and
    CH4_CONTROLLER to a controlled run (False: the project defaults); ``body_x0`` [m] starts
    the sprung mass that far from its equilibrium, the wheel at its own, at rest (plant
    ``initial_body_displacement``: the 2-DOF free response of §4.5)."""
    ov: dict[str, Any] = {'road': dict(road)}
    if model == 'one_dof':
        ov['plant'] = {'model': 'one_dof',
                       'preset': 'study_4_4' if law is None else 'study_4_4_controlled',
                       'one_dof': {'corner': RR}}
    if body_x0:
        ov.setdefault('plant', {})['initial_body_displacement'] = float(body_x0)
    if law is None:
        return 'passive', ov
    ov['controller'] = {'law': law, 'corners': [0.0, 0.0, 0.0, 1.0], 'ks': 12000.0,
                        'm1': 165.0, **(CH4_CONTROLLER if chapter4 else {}), **ctrl}
    if chapter4:
        ov['drive'] = dict(CH4_DRIVE)
    return None, ov


X0_SMC = 0.2   # §4.4 and §4.5 free responses from x(0) = 0.2 m

#: The 2-DOF free response's road: level at 0 all along. §4.5 displaces only the sprung
#: mass ("a non-zero initial condition for the displacement of the sprung mass"): the body
#: starts X0_SMC above its equilibrium, the wheel at its equilibrium, both at rest (plant
#: ``initial_body_displacement``; x(0) = x1 - x2 = X0_SMC). A road step would displace the
#: wheel by X0_SMC as well, and its hop would dominate the start. For the 1-DOF system
#: (§4.4) a base held at -X0_SMC (:func:`_step_csv`) is the same as the initial displacement.
FREE_ROAD_2DOF: dict[str, Any] = {'mode': 'zero'}

# ---------------------------------------------------------------------- phase plane
#: Width of the sliding band of the phase-plane check, as a fraction of |sigma| at the free
#: response's start (x0, 0): |sigma| <= PHASE_BAND*|sigma(x0, 0)| counts as "on the line"
#: (team choice; the thesis gives no boundary-layer width: with the thesis surface and
#: x0 = 0.2 m, 1 cm) [-].
PHASE_BAND = 0.05
#: |x| below which a sign change or a rise of |x| counts as chatter at the origin, as a
#: fraction of x0 (team choice: 1 mm at x0 = 0.2 m) [-].
PHASE_X_TOL = 0.005
#: Shortest stretch on the line that counts as sliding along it (ten 100 Hz controller
#: periods; team choice) [s].
T_SLIDE = 0.1
#: Relative speed below which the pad counts as holding the mass (clamped) in the phase-plane
#: numbers (team choice) [m/s].
V_CLAMP = 0.01
#: Start of the free response over which the reversals of dx/dt count the wheel-hop "loop"
#: of the 2-DOF trajectory (§4.5, fig 4.21; about two periods of the 14 Hz wheel hop) [s].
WHEEL_HOP_WINDOW = 0.15
#: Cases drawn in the phase plane: figure file stem -> (title, [(case, style)]).
PHASE_FIGURES: dict[str, tuple[str, list[tuple[str, str]]]] = {
    'fig4_13-14_phase_plane_free_1dof': (
        '1-DOF free response from x(0) = 0.2 m (figs 4.13, 4.14)',
        [('free_1dof_passive', '--'), ('free_1dof_smc', '-'),
         ('free_1dof_smc_default_drive', ':')]),
    'fig4_18_phase_plane_forced_1dof': (
        '1-DOF forced response, 3 cm / 1 Hz (figs 4.18-4.20)',
        [('forced_1dof_passive', '--'), ('forced_1dof_smc', '-')]),
    'fig4_21-22_phase_plane_free_2dof': (
        '2-DOF free response, body x1(0) = 0.2 m, wheel at equilibrium (figs 4.21, 4.22)',
        [('free_2dof_passive', '--'), ('free_2dof_smc', '-'),
         ('free_2dof_smc_default_drive', ':')]),
}


def sliding_surface(c1: float, surface: str = 'thesis') -> Callable[[Any, Any], np.ndarray]:
    """The relay law's switching function sigma(x, v) as the controller computes it
    (:func:`fd_controller.core.laws.relay_smc` with the controller's ``c1`` and
    ``smc_surface``), elementwise over arrays of x [m] and v [m/s]."""

    def sigma(x: Any, v: Any) -> np.ndarray:
        xs, vs = np.broadcast_arrays(np.asarray(x, float), np.asarray(v, float))
        out = [relay_smc(float(a), float(b), c1, 0.0, surface)[1]
               for a, b in zip(xs.ravel(), vs.ravel())]
        return np.asarray(out, float).reshape(xs.shape)
    return sigma


def sliding_line_slope(c1: float, surface: str = 'thesis') -> float:
    """Slope k of the line sigma = 0 in the (x, x_dot) plane, x_dot = k x [1/s], read off the
    law's (linear) switching function: k = -sigma(1, 0) / sigma(0, 1). On the line the motion
    is first order, x ~ exp(k t)."""
    s = sliding_surface(c1, surface)
    return float(-s(1.0, 0.0) / s(0.0, 1.0))


def sliding_regime(t: np.ndarray, x: np.ndarray, sigma: np.ndarray, band: float,
                   x_tol: float) -> dict[str, Any]:
    """The sliding regime of a phase-plane trajectory (§4.4: the state reaches the line at B
    without sliding, reaches it again at C and from C slides along it towards the origin with
    a first-order decay).

    ``first_reach_s``: first sign change of sigma (B) [s]; ``slide_start_s``: start of the
    final stretch with |sigma| <= ``band`` (C; NaN if the run does not end on the line);
    ``reaches_before_slide``: sign changes of sigma before it; ``band_exits``: times the
    state left the band after first entering it ("jumps"); ``sigma_max_after``: largest
    |sigma| from C on; ``x_rise_after`` [m]: largest rise of |x| above its running minimum
    from C on; ``x_sign_changes_after``: sign changes of x from C on while |x| > ``x_tol``;
    ``decay``: |x(end)|/|x(C)|; ``tau_s``: time constant of an exponential fit of |x| > x_tol
    from C on [s]; ``holds``: C exists after the first reach, and from C on |x| neither
    rises nor changes sign by more than ``x_tol`` and ends below |x(C)|, with |x(C)| >
    ``x_tol`` (a run that reaches the band only at the origin has not slid) and at least
    T_SLIDE on the line (a transit across the band at the end of the run is not a slide).
    """
    t, x, sigma = (np.asarray(a, float) for a in (t, x, sigma))
    nan = math.nan
    cross = np.nonzero(np.sign(sigma[1:]) * np.sign(sigma[:-1]) < 0)[0] + 1
    first = float(t[cross[0]]) if len(cross) else nan
    inb = np.abs(sigma) <= band
    enter = np.nonzero(inb[1:] & ~inb[:-1])[0] + 1
    leave = np.nonzero(~inb[1:] & inb[:-1])[0] + 1
    first_in = int(np.argmax(inb)) if inb.any() else len(t)
    out: dict[str, Any] = {
        'first_reach_s': first, 'slide_start_s': nan, 'reaches_before_slide': int(len(cross)),
        'band_exits': int(np.sum(leave > first_in)), 'sigma_max_after': nan,
        'x_slide': nan, 'x_rise_after': nan, 'x_sign_changes_after': -1, 'decay': nan,
        'tau_s': nan, 'band': float(band), 'x_tol': float(x_tol), 'holds': False}
    if not inb[-1]:
        return out
    i = int(enter[-1]) if len(enter) else 0      # no entry: on the line from the start
    xa = np.abs(x[i:])
    big = xa > x_tol
    sgn = np.sign(x[i:])[big]
    out.update({
        'slide_start_s': float(t[i]), 'reaches_before_slide': int(np.sum(cross < i)),
        'sigma_max_after': float(np.max(np.abs(sigma[i:]))), 'x_slide': float(x[i]),
        'x_rise_after': float(np.max(xa - np.minimum.accumulate(xa))),
        'x_sign_changes_after': int(np.sum(sgn[1:] != sgn[:-1])),
        'decay': float(xa[-1] / xa[0]) if xa[0] > 0 else nan})
    if big.sum() > 10:
        tt = t[i:][big]
        slope = np.polyfit(tt - tt[0], np.log(xa[big]), 1)[0]
        out['tau_s'] = float(-1.0 / slope) if slope < 0 else math.inf
    out['holds'] = bool(math.isfinite(first) and t[i] > first and xa[0] > x_tol
                        and t[-1] - t[i] >= T_SLIDE
                        and out['x_rise_after'] <= x_tol and out['x_sign_changes_after'] == 0
                        and out['decay'] < 1.0)
    return out


def sliding_stretches(t: np.ndarray, x: np.ndarray, sigma: np.ndarray, band: float,
                      x_tol: float, t_min: float = T_SLIDE) -> dict[str, Any]:
    """Stretches of sliding along the line: runs of |sigma| <= ``band`` lasting at least
    ``t_min`` [s] over which |x| falls by at least ``x_tol`` [m] (a state held still near the
    line, the pad clamping the mass, or a transit across the band does not count).
    ``slide_stretches`` (their number), ``longest_slide_s`` [s], ``slide_time_fraction``
    (their total time over the span)."""
    t, x, sigma = (np.asarray(a, float) for a in (t, x, sigma))
    inb = np.abs(sigma) <= band
    edges = np.diff(np.concatenate(([0], inb.astype(np.int8), [0])))
    starts, ends = np.nonzero(edges == 1)[0], np.nonzero(edges == -1)[0]
    runs = []
    for a, b in zip(starts, ends):
        xa = np.abs(x[a:b])
        if t[b - 1] - t[a] >= t_min and xa[0] - xa.min() >= x_tol:
            runs.append(float(t[b - 1] - t[a]))
    span = float(t[-1] - t[0]) if len(t) > 1 else 0.0
    return {'slide_stretches': len(runs), 'longest_slide_s': max(runs, default=0.0),
            'slide_time_fraction': sum(runs) / span if span > 0 else math.nan}




def acc_chatter(t: np.ndarray, acc: np.ndarray, t0: float, t1: float = math.inf,
                split: float = CHATTER_SPLIT_HZ) -> dict[str, float]:
    """Chatter of an acceleration over t0 <= t < t1 (§4.4, fig 4.16: "from C onwards ... the
    acceleration begins to chatter (with a frequency of around 100-150 Hz) with mean level
    decreasing exponentially"): the mean level is the zero-phase low-pass of ``acc`` at
    ``split`` [Hz] (2nd-order Butterworth run forwards and backwards over the whole record),
    the chatter what is left. ``rms`` [m/s^2]: RMS of the chatter; ``hz``: its dominant
    frequency (peak of the Hann-windowed spectrum above ``split``); ``level_rms``: RMS of
    the mean level over the window. NaN where the window holds fewer than 16 samples."""
    t, acc = np.asarray(t, float), np.asarray(acc, float)
    nan = {'rms': math.nan, 'hz': math.nan, 'level_rms': math.nan}
    if len(t) < 16:
        return nan
    fs = 1.0 / float(np.median(np.diff(t)))
    level = sosfiltfilt(butter(2, split, fs=fs, output='sos'), acc)
    m = (t >= t0) & (t < t1)
    if m.sum() < 16:
        return nan
    c = (acc - level)[m]
    spec = np.abs(np.fft.rfft(c * np.hanning(len(c))))
    f = np.fft.rfftfreq(len(c), 1.0 / fs)
    hi = f > split
    return {'rms': rms(c), 'hz': float(f[hi][np.argmax(spec[hi])]) if hi.any() else math.nan,
            'level_rms': rms(level[m])}


def red_phase(run: Mapping[str, Any], t_start: float = 0.0, x0: float = 0.0,
              c1: float = 0.2, surface: str = 'thesis', band: float = 0.0,
              x_tol: float = 0.0, period: float = 0.0, trace_every: int = 1
              ) -> dict[str, Any]:
    """:func:`red_smc` plus the phase plane at RR under ``'phase'``: the law's switching
    function sigma along the true working space x and its rate v (the line the controller
    switches on, :func:`sliding_surface`), :func:`sliding_regime` over the whole run (free
    responses; ``holds`` is None for the forced ones), ``extrema_ratios`` (successive |x|
    at the reversals of v) and ``v_reversals_first`` (reversals of v before
    WHEEL_HOP_WINDOW), and over the window t >= t_start the sign changes of sigma per
    ``period`` [s] (``sigma_crossings_per_period``; ``sigma_crossings_first_s``: in the
    first second, before the window), the sliding stretches of :func:`sliding_stretches`
    and ``clamp_fraction`` (share of time with
    |v| < V_CLAMP and the demand on: the pad holds the mass to the base or wheel);
    ``x_sign_changes`` (sign changes of x over the run where |x| > ``x_tol``);
    ``acc_chatter_rms_after``/``acc_chatter_hz_after``/``acc_level_rms_after`` (the
    :func:`acc_chatter` of the body acceleration from C on) and ``acc_chatter_rms_before``
    (between B and C; NaN without a C); a
    decimated trace (t, x, v, sigma, body displacement from its equilibrium x1 - z0 and its
    rate, demand) for the figure and the CSV. The first record (before the first road
    sample) is left out."""
    out = red_smc(run, t_start=t_start, x0=x0)
    t = np.asarray(run['t'])[1:]
    x = np.asarray(run['working_space'])[1:, RR]
    v = np.asarray(run['working_space_rate'])[1:, RR]
    sig = sliding_surface(c1, surface)(x, v)
    z0 = np.asarray(run['road'])[1:, RR]
    body = np.asarray(run['cg_disp'])[1:] - z0
    body_v = np.asarray(run['corner_vel'])[1:, RR] - np.asarray(run['road_rate'])[1:, RR]
    dem = np.nan_to_num(np.asarray(run['fn_demand'])[1:, RR])
    ph: dict[str, Any] = {'c1': c1, 'surface': surface,
                          'line_slope': sliding_line_slope(c1, surface),
                          **sliding_regime(t, x, sig, band, x_tol)}
    if x0 <= 0.0:
        ph['holds'] = None     # the sliding-regime check is of the free responses only
    # sign changes of x over the whole run where |x| > x_tol (figs 4.11, 4.15: "no
    # oscillation"; chatter around the origin does not count)
    sg = np.sign(x[np.abs(x) > x_tol])
    ph['x_sign_changes'] = int(np.sum(sg[1:] != sg[:-1]))
    # the acceleration's chatter from C on (on the line) and between B and C (fig 4.16)
    acc = np.asarray(run['cg_acc'])[1:]
    tb, tc = ph['first_reach_s'], ph['slide_start_s']
    after = acc_chatter(t, acc, tc) if math.isfinite(tc) else acc_chatter(t, acc, math.inf)
    before = (acc_chatter(t, acc, tb, tc) if math.isfinite(tb) and math.isfinite(tc)
              else acc_chatter(t, acc, math.inf))
    ph.update({'acc_chatter_rms_after': after['rms'], 'acc_chatter_hz_after': after['hz'],
               'acc_level_rms_after': after['level_rms'],
               'acc_chatter_rms_before': before['rms']})

    def crossings(m: np.ndarray) -> int:
        s = sig[m]
        return int(np.sum(np.sign(s[1:]) * np.sign(s[:-1]) < 0))
    rev = np.nonzero(np.sign(v[1:]) * np.sign(v[:-1]) < 0)[0] + 1
    ext = np.abs(x[rev])
    # successive |x| at the reversals of v (the extrema): constant for a logarithmic decay
    ph['extrema_ratios'] = (ext[1:] / ext[:-1]).tolist()[:8] if len(ext) > 1 else []
    ph['v_reversals_first'] = int(np.sum(t[rev] < WHEEL_HOP_WINDOW))
    win = t >= t_start
    early = t < min(1.0, t_start) if t_start > 0 else np.zeros_like(win)
    span = float(t[win][-1] - t[win][0]) if win.sum() > 1 else 0.0
    ph['sigma_crossings_per_period'] = (crossings(win) * period / span
                                        if period > 0 and span > 0 else math.nan)
    ph['sigma_crossings_first_s'] = crossings(early) if early.any() else 0
    slow = np.abs(v[win]) < V_CLAMP
    ph.update(sliding_stretches(t[win], x[win], sig[win], band, x_tol))
    ph['clamp_fraction'] = (float(np.mean(slow & (dem[win] > 1e-6)))
                            if win.any() else math.nan)
    s = slice(None, None, trace_every)
    ph['trace'] = {'t': t[s].tolist(), 'x': x[s].tolist(), 'v': v[s].tolist(),
                   'sigma': sig[s].tolist(), 'body': body[s].tolist(),
                   'body_v': body_v[s].tolist(), 'demand': dem[s].tolist()}
    out['phase'] = ph
    return out


def _phase_figures(ctx: Ctx, phase: Mapping[str, Mapping[str, Any]], c1: float,
                   surface: str, band: float) -> list[str]:
    """The phase-plane PNGs of :data:`PHASE_FIGURES`: x against x_dot with the line sigma = 0
    (dashed grey), the band |sigma| <= band (shaded) and the sliding onset C (dot)."""
    k = sliding_line_slope(c1, surface)
    dv = abs(band / sliding_surface(c1, surface)(0.0, 1.0))   # band half-width along v
    files = []
    for stem, (title, cases) in PHASE_FIGURES.items():
        present = [(c, st_) for c, st_ in cases if c in phase]
        if not present:
            continue
        fig, axes = figure(1, 2, (11.0, 4.6))
        xs = np.concatenate([np.asarray(phase[c]['trace']['x']) for c, _ in present])
        vs = np.concatenate([np.asarray(phase[c]['trace']['v']) for c, _ in present])
        zoom = max(0.15 * float(np.max(np.abs(xs))), 0.01)
        # the zoom's velocity range: the late part of the runs (past the large first swings)
        late = np.concatenate([np.asarray(phase[c]['trace']['t'])
                               >= 0.4 * phase[c]['trace']['t'][-1] for c, _ in present])
        near = (np.abs(xs) <= zoom) & late
        views = ((np.array([xs.min(), xs.max()]) * 1.1 + np.array([-1e-3, 1e-3]),
                  float(np.max(np.abs(vs))) * 1.1 + 1e-3, title),
                 (np.array([-zoom, zoom]),
                  float(np.max(np.abs(vs[near]))) * 1.1 + 1e-3 if near.any() else 1.0,
                  f'near the origin, |x| <= {zoom * 1e3:.3g} mm'))
        for ax, (xl, vr, ttl) in zip(axes, views):
            for c, st_ in present:
                tr = phase[c]['trace']
                ax.plot(tr['x'], tr['v'], st_, lw=1.0, label=c.replace('_', ' '))
                ax.plot(tr['x'][0], tr['v'][0], 'k^', ms=4)
                ts = phase[c]['slide_start_s']
                if (phase[c].get('holds') is not None and ts is not None and math.isfinite(ts)
                        and 'passive' not in c):
                    j = int(np.argmin(np.abs(np.asarray(tr['t']) - ts)))
                    ax.plot(tr['x'][j], tr['v'][j], 'ko', ms=4)
            ax.plot(xl, k * xl, color='0.4', ls='--', lw=1.0,
                    label=f'sigma = 0 ({surface}, c1 = {c1:g}): v = {k:.3g} x')
            ax.fill_between(xl, k * xl - dv, k * xl + dv, color='0.85', lw=0,
                            label=f'|sigma| <= {band:.3g}')
            ax.set_xlim(*xl)
            ax.set_ylim(-vr, vr)
            ax.axhline(0.0, color='0.7', lw=0.5)
            ax.axvline(0.0, color='0.7', lw=0.5)
            ax.set_xlabel('x: RR working space [m] (1-DOF: displacement from equilibrium)')
            ax.set_ylabel('dx/dt [m/s]')
            ax.set_title(ttl, fontsize='small')
            ax.grid(True, alpha=0.3)
        axes[0].legend(fontsize='x-small')
        fig.suptitle('Phase plane; triangle: start, dot: sliding onset C (free responses)',
                     fontsize='small')
        path = os.path.join(ctx.out, stem + '.png')
        fig.savefig(path, dpi=110)
        files.append(os.path.basename(path))
    return files


def study_sliding_mode(ctx: Ctx) -> dict[str, Any]:
    """Chapter 4: SMC of the 1-DOF (165 kg, 12000 N/m) and 2-DOF systems (figs 4.11-4.30),
    with the phase planes of the free and forced responses (:data:`PHASE_FIGURES`: x against
    its rate, the relay law's line sigma = 0 and the sliding regime of
    :func:`sliding_regime`; traces in ``fig4_phase_plane.csv``)."""
    free_dur, forced_dur, ft_dur = (1.0, 2.0, 2.0) if ctx.quick else (3.0, 6.0, 6.0)
    forced_t0 = 1.0 if ctx.quick else 3.0
    step = _step_csv(os.path.join(ctx.out, 'step_0p2m.csv'), X0_SMC)
    free_road = {'mode': 'csv', 'csv_path': os.path.abspath(step), 'csv_kind': 'time',
                 'pattern': 'single', 'single_corner': 'rr', 'enforce_limits': False}
    sine3 = {'mode': 'four_poster', 'pattern': 'single', 'single_corner': 'rr',
             'amplitude': 0.03, 'frequency': 1.0}
    sine1 = dict(sine3, amplitude=0.01)
    # name -> (plant model, law (None: passive), road, duration, window start, chapter-4
    # set-up (CH4_DRIVE, CH4_CONTROLLER; False: the project defaults))
    cases: dict[str, tuple[str, str | None, Mapping[str, Any], float, float, bool]] = {
        'free_1dof_passive': ('one_dof', None, free_road, free_dur, 0.0, True),
        'free_1dof_smc': ('one_dof', 'relay_smc', free_road, free_dur, 0.0, True),
        'forced_1dof_passive': ('one_dof', None, sine3, forced_dur, forced_t0, True),
        'forced_1dof_smc': ('one_dof', 'relay_smc', sine3, forced_dur, forced_t0, True),
        'free_2dof_passive': ('quarter_car', None, FREE_ROAD_2DOF, free_dur, 0.0, True),
        'free_2dof_smc': ('quarter_car', 'relay_smc', FREE_ROAD_2DOF, free_dur, 0.0, True),
        'ft_2dof_passive': ('quarter_car', None, sine1, ft_dur, forced_t0, True),
        'ft_2dof_force_tracking': ('quarter_car', 'force_tracking_smc', sine1, ft_dur,
                                   forced_t0, True),
        'ft_2dof_lyapunov': ('quarter_car', 'lyapunov_force_tracking', sine1, ft_dur,
                             forced_t0, True),
        # the same laws with the project defaults (back-pressure floor of the leakage law,
        # velocity from the 100 Hz backward difference, inverse static map): with the floor
        # its ~58 N of friction holds the free mass within mu*Fn_floor/k (~5 mm) of the
        # origin, and at 1 cm the floor's ~145 N exceeds ks|x| so that the force-tracking
        # laws never switch on
        'free_1dof_smc_default_drive': ('one_dof', 'relay_smc', free_road, free_dur, 0.0,
                                        False),
        'forced_1dof_smc_default_drive': ('one_dof', 'relay_smc', sine3, forced_dur,
                                          forced_t0, False),
        'free_2dof_smc_default_drive': ('quarter_car', 'relay_smc', FREE_ROAD_2DOF, free_dur,
                                        0.0, False),
        'ft_2dof_force_tracking_default_drive': ('quarter_car', 'force_tracking_smc', sine1,
                                                 ft_dur, forced_t0, False),
        'ft_2dof_lyapunov_default_drive': ('quarter_car', 'lyapunov_force_tracking', sine1,
                                           ft_dur, forced_t0, False),
    }
    # the line of the phase planes: the relay law's own c1 and surface, as the SMC runs get
    # them (scenario defaults and study-wide --set overrides)
    v_smc, ov_smc = _smc_ov('one_dof', 'relay_smc', free_road)
    cpar = batch.load('quarter_car_random_50', v_smc,
                      merged(ctx.overrides, ov_smc)).nodes['/controller']
    c1, surface = float(cpar['c1']), str(cpar['smc_surface'])
    band = PHASE_BAND * abs(float(sliding_surface(c1, surface)(X0_SMC, 0.0)))
    x_tol = PHASE_X_TOL * X0_SMC
    phase_cases = {c for _, cs in PHASE_FIGURES.values() for c, _ in cs}
    jobs = []
    for name, (model, law, road, dur, t0, ch4) in cases.items():
        free = name.startswith('free_')
        # 2-DOF free responses: the body displaced from rest over a level road (§4.5)
        body_x0 = X0_SMC if free and model == 'quarter_car' else 0.0
        variant, ov = _smc_ov(model, law, road, ch4, body_x0=body_x0)
        args: dict[str, Any] = {'t_start': t0, 'x0': X0_SMC if free else 0.0}
        reduce: Any = red_smc
        if name in phase_cases:
            reduce = red_phase
            args.update(c1=c1, surface=surface, band=band, x_tol=x_tol,
                        period=1.0 / float(road.get('frequency', 1.0)))
        jobs.append(Job('quarter_car_random_50', variant, ov, duration=dur, reduce=reduce,
                        reduce_args=args))
    res = run_batch(ctx, jobs, 'sliding mode')
    out = dict(zip(cases, res))
    phase = {k: r.pop('phase') for k, r in out.items() if 'phase' in r}
    rows = [[k] + [r[q] for q in r] for k, r in out.items()]
    write_csv(os.path.join(ctx.out, 'sliding_mode.csv'), ['case'] + list(res[0]), rows)
    ctx.text.write(table('Chapter 4: sliding-mode runs (RR working space x, body acc)',
                         ['case', 'overshoot', 'x crossings', 'switch/s', 'jerk peak',
                          'x mean [m]', 'two-state'],
                         [[k, fmt(r['overshoot']), str(r['crossings']), fmt(r['switch_rate'], 1),
                           fmt(r['jerk_peak'], 1), fmt(r['ws_mean'], 4), fmt(r['fn_two_state'])]
                          for k, r in out.items()]))
    fig, axes = figure(1, 1, (6.0, 3.6))
    ks = [k for k in out if k.startswith('free')]
    axes[0].bar(range(len(ks)), [out[k]['crossings'] for k in ks])
    axes[0].set_xticks(range(len(ks)), ks, rotation=20, fontsize='small')
    axes[0].set_ylabel('sign changes of x')
    axes[0].set_title('Free response from x(0) = 0.2 m (figs 4.13-4.17; 2-DOF: body '
                      'displaced, wheel at equilibrium, figs 4.21-4.28)', fontsize='small')
    fig.savefig(os.path.join(ctx.out, 'fig4_13-28_free_response.png'), dpi=110)
    # phase planes: traces in one CSV, the regime's numbers in the JSON (without the traces)
    cols = ('t', 'x', 'v', 'sigma', 'body', 'body_v', 'demand')
    write_csv(os.path.join(ctx.out, 'fig4_phase_plane.csv'),
              ['case', 't_s', 'x_m', 'v_m_s', f'sigma_{surface}', 'body_from_equilibrium_m',
               'body_rate_m_s', 'fn_demand_n'],
              [[k] + [p['trace'][c][j] for c in cols] for k, p in phase.items()
               for j in range(len(p['trace']['t']))])
    files = _phase_figures(ctx, phase, c1, surface, band)
    out['phase_plane'] = {'c1': c1, 'surface': surface, 'band': band, 'x_tol': x_tol,
                          't_slide': T_SLIDE, 'v_clamp': V_CLAMP,
                          'wheel_hop_window': WHEEL_HOP_WINDOW,
                          'line_slope': sliding_line_slope(c1, surface),
                          'cases': {k: {q: v for q, v in p.items() if q != 'trace'}
                                    for k, p in phase.items()}}
    pc = out['phase_plane']['cases']
    ctx.text.write('\n' + table(
        f'Chapter 4 phase planes (sigma = 0: {surface} surface, c1 = {c1:g}; band '
        f'|sigma| <= {band:.3g}; B = first reach, C = sliding onset)',
        ['case', 'B [s]', 'C [s]', 'reaches before C', 'band exits', 'x(C) [mm]',
         '|x| rise after C [mm]', 'decay', 'tau [s]', 'sigma crossings/period',
         'slides (longest [s])', 'clamped', 'holds'],
        [[k, fmt(p['first_reach_s']), fmt(p['slide_start_s']), str(p['reaches_before_slide']),
          str(p['band_exits']), fmt(1e3 * p['x_slide'], 2), fmt(1e3 * p['x_rise_after'], 3),
          fmt(p['decay']), fmt(p['tau_s']), fmt(p['sigma_crossings_per_period'], 1),
          f'{p["slide_stretches"]} ({fmt(p["longest_slide_s"], 2)})',
          fmt(p['clamp_fraction'], 2), str(p['holds'])]
         for k, p in pc.items()]))
    out['files'] = (['fig4_13-28_free_response.png', 'sliding_mode.csv',
                     'fig4_phase_plane.csv'] + files)
    return out
