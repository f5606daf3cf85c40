"""§5.4 pilot-rig studies: ``pilot-rig`` (1-DOF rig, balance logic up to 3.2 Hz and the b
sweep), ``pilot-rig-lockup`` (lock-up of the mass by stiction, seven-parameter friction law)
and ``pilot-rig-transient`` (figure 5.22, controlled transient).

No rclpy here; SI units in every JSON value and CSV column.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from typing import Any

import numpy as np
from fd_drive.core import DriveParams

from fd_bringup.analysis import plots
from fd_bringup.analysis.metrics import from_time, rms
from fd_bringup.analysis.plots import figure
from fd_bringup.batch.sweep import Job
from fd_bringup.studies.common import RR, Ctx, fmt, run_batch, sine_timing, table, write_csv
from fd_bringup.studies.quarter_car import red_transmissibility

#: Shaker amplitude of the pilot-rig runs [m] (not given in the thesis; team choice).
PILOT_AMPLITUDE = 0.005
#: Velocity source of the controlled ``pilot-rig`` runs (figures 5.21, 5.23, 5.24): the rig
#: "measured [the relative velocity] with a velocity transducer (Schaevitz VT-Z series
#: inductive transducer)" (§5.4), so the controller takes the plant's working-space rate
#: (``controller.velocity_source`` plant) instead of differentiating the displacement at
#: 100 Hz, and keeps the project's demand map (inverse static map; ``signal_chain``
#: project). A study-wide ``--set controller.velocity_source=...`` replaces it.
PILOT_VELOCITY_SOURCE = 'plant'


# ============================================================================ pilot rig
def _pilot_overrides(amp: float, f: float, b: float | None,
                     velocity_source: str | None = None) -> dict[str, Any]:
    ov: dict[str, Any] = {
        'plant': {'model': 'one_dof', 'preset': 'pilot_rig', 'one_dof': {'corner': RR}},
        'road': {'mode': 'four_poster', 'pattern': 'single', 'single_corner': 'rr',
                 'amplitude': amp, 'frequency': f},
        # rig-like supply: 10 bar (first bench tests) and no back-pressure floor, so that the
        # "off" state leaves no residual friction on the 33 kg mass (team choice)
        'drive': {'cracking_pressure': 1.0e6, 'leakage': False},
    }
    if b is not None:
        ov['controller'] = {'law': 'balance_logic', 'b': b, 'ks': 2400.0, 'm1': 33.0,
                            'corners': [0.0, 0.0, 0.0, 1.0],
                            # 3 % dead-band (§5.4) read as 3 % of the 5 cm transducer half range
                            'dead_band_x': 0.03 * 0.05, 'dead_band_v': 0.0,
                            'dead_band_logic': 'or'}
        if velocity_source is not None:
            ov['controller']['velocity_source'] = velocity_source
    return ov


def _velocity_source(ctx: Ctx) -> str:
    """The velocity source of the controlled pilot-rig runs: PILOT_VELOCITY_SOURCE unless a
    study-wide ``--set controller.velocity_source`` gives another."""
    return str((ctx.overrides or {}).get('controller', {}).get('velocity_source',
                                                               PILOT_VELOCITY_SOURCE))


def _pilot_job(f: float, b: float | None, settle: float, periods: int, win: float,
               velocity_source: str | None = None) -> Job:
    dur, t0 = sine_timing(f, settle, periods, win)
    return Job('quarter_car_random_50', 'passive' if b is None else None,
               _pilot_overrides(PILOT_AMPLITUDE, f, b, velocity_source), duration=dur,
               reduce=red_transmissibility, reduce_args={'freq': f, 't_start': t0})


def study_pilot_rig(ctx: Ctx) -> dict[str, Any]:
    """§5.4: 1-DOF pilot rig, balance logic vs passive up to 3.2 Hz, and the b sweep; the
    controlled runs take the rig's transducer velocity (PILOT_VELOCITY_SOURCE, §5.4)."""
    if ctx.quick:
        freqs = [1.5, 3.0]
        bs = [1.0, 2.5]
        settle, periods, win = 0.5, 2, 0.5
    else:
        freqs = [0.5, 0.75, 1.0, 1.2, 1.35, 1.5, 1.75, 2.0, 2.25, 2.5, 2.75, 3.0, 3.2]
        bs = [0.0, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 4.0, 5.0]
        settle, periods, win = 4.0, 4, 3.0
    b_nom = 2.5
    vs = _velocity_source(ctx)
    jobs = [_pilot_job(f, None, settle, periods, win) for f in freqs]
    jobs += [_pilot_job(f, b_nom, settle, periods, win, vs) for f in freqs]
    jobs += [_pilot_job(1.5, b, settle, periods, win, vs) for b in bs]
    jobs.append(_pilot_job(1.5, None, settle, periods, win))
    res = run_batch(ctx, jobs, 'pilot rig')
    nf = len(freqs)
    passive = [r['acc'] for r in res[:nf]]
    bl = [r['acc'] for r in res[nf:2 * nf]]
    ratio_b = [r['acc'] for r in res[2 * nf:2 * nf + len(bs)]]
    passive_15 = res[-1]['acc']
    rows = [['passive', f, a] for f, a in zip(freqs, passive)]
    rows += [[f'balance_logic b={b_nom:g}', f, a] for f, a in zip(freqs, bl)]
    rows += [[f'b={b:g} at 1.5 Hz', 1.5, a] for b, a in zip(bs, ratio_b)]
    write_csv(os.path.join(ctx.out, 'pilot_rig.csv'), ['case', 'freq_hz', 'acc_ratio'], rows)
    plots.plot_transmissibility(
        os.path.join(ctx.out, 'fig5_21_pilot_rig.png'),
        {'passive': (freqs, passive), f'balance logic b={b_nom:g}': (freqs, bl)},
        ylabel='rms(mass acc)/rms(shaker acc) [-]',
        title=f'Pilot rig (33 kg, 2400 N/m, zeta 0.2), {PILOT_AMPLITUDE * 1e3:g} mm shaker')
    fig, (ax,) = figure(1, 1, (6.0, 3.6))
    ax.plot(bs, ratio_b, marker='o', label='balance logic')
    ax.axhline(passive_15, color='0.5', ls='--', label='passive')
    ax.set_xlabel('b [-]')
    ax.set_ylabel('acceleration ratio at 1.5 Hz [-]')
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize='small')
    fig.savefig(os.path.join(ctx.out, 'fig5_24_b_sweep.png'), dpi=110)
    t1 = table(f'Pilot rig: RMS acceleration transmissibility ({PILOT_AMPLITUDE * 1e3:g} mm '
               'shaker sine)', ['f [Hz]', 'passive', f'balance logic b={b_nom:g}'],
               [[f'{f:g}', fmt(p), fmt(c)] for f, p, c in zip(freqs, passive, bl)])
    t2 = table(f'Pilot rig: acceleration ratio at 1.5 Hz against b (passive {passive_15:.3f})',
               ['b', 'ratio'], [[f'{b:g}', fmt(r)] for b, r in zip(bs, ratio_b)])
    ctx.text.write(t1 + '\n' + t2)
    return {'freq_hz': freqs, 'passive': passive, 'balance_logic': bl,
            'b_sweep': {'b': bs, 'ratio_at_1p5hz': ratio_b}}


# ============================================================================ §5.4 lock-up
#: Lock-up measure (team choice): the mass counts as locked to the shaker table where the
#: relative velocity stays below LOCK_V [m/s] for at least max(LOCK_T, LOCK_PERIOD/f) [s]
#: while the table moves (|table velocity| >= LOCK_V). A sliding reversal of a relative
#: motion of amplitude X at f crosses the band in 2*LOCK_V/((2*pi*f)^2*X): with 5 % of the
#: period it counts only for X below about 1 mm/f[Hz] (a fifth of the 5 mm table motion at
#: 1 Hz), whereas a fixed 20 ms counted the slow reversals of 2 mm relative motions at
#: 0.75 Hz with an unloaded pad.
LOCK_V = 1e-3
LOCK_T = 0.02
LOCK_PERIOD = 0.05
#: Least lock-up fraction that counts as "lock-up from time to time" in the check [-].
LOCK_MIN = 0.01
#: Static (breakaway) friction coefficient of the stiction runs (not in the thesis; team
#: choice: 1.5 times the dynamic 0.4). The no-stiction runs use the same seven-parameter law
#: with mu_static = mu, so the two differ only in the static excess.
PILOT_MU_STATIC = 0.6
#: Dwell time constant gamma [s] of the fast-rising stiction sensitivity (the drive default,
#: 0.1 s, lets the static excess build up over about 0.1 s of sticking; not in the thesis).
PILOT_FAST_DWELL = 0.01
LOCK_FREQS = (0.75, 1.0, 1.5)
LOCK_B = (0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 3.5, 4.0, 5.0)


def lockup_mask(t: np.ndarray, v_rel: np.ndarray, v_table: np.ndarray,
                v_th: float = LOCK_V, t_min: float = LOCK_T) -> np.ndarray:
    """Samples at which the mass is locked to the table: inside a run of consecutive samples
    with ``|v_rel| < v_th`` [m/s] that lasts at least ``t_min`` [s] (a run of n samples lasts
    n times the sample spacing), where the table moves (``|v_table| >= v_th``)."""
    t = np.asarray(t, float)
    slow = np.abs(np.asarray(v_rel, float)) < v_th
    out = np.zeros(slow.shape, bool)
    if len(t) < 2:
        return out
    dt = float(np.median(np.diff(t)))
    edges = np.diff(np.concatenate(([0], slow.astype(np.int8), [0])))
    starts, ends = np.nonzero(edges == 1)[0], np.nonzero(edges == -1)[0]
    for a, b in zip(starts, ends):
        if (b - a) * dt >= t_min - 1e-9 * dt:
            out[a:b] = True
    return out & (np.abs(np.asarray(v_table, float)) >= v_th)


def pad_stuck(x: np.ndarray, fd: np.ndarray, fn: np.ndarray, k_tang: float,
              fn_min: float = 1.0) -> np.ndarray:
    """Samples at which a seven-parameter pad is stuck (pre-sliding) and loaded: from one
    sample to the next its force changed as the pre-sliding spring, ``dFd = -k_tang*dx``
    (sliding forces follow Fn and sgn(v) instead), and ``Fn > fn_min`` [N] (an unloaded pad
    holds nothing). The friction law's own state, for information beside the kinematic
    :func:`lockup_mask`."""
    x, fd, fn = (np.asarray(a, float) for a in (x, fd, fn))
    if len(x) < 2:
        return np.zeros(len(x), bool)
    res = np.abs(np.diff(fd) + k_tang * np.diff(x))
    spring = np.concatenate(([False], res <= 1e-6 * (1.0 + np.abs(fd[1:]))))
    return spring & (np.nan_to_num(fn) > fn_min)


def red_lockup(run: Mapping[str, Any], freq: float, t_start: float, corner: int = RR,
               v_th: float = LOCK_V, t_min: float = LOCK_T,
               k_tang: float | None = None) -> dict[str, Any]:
    """Pilot-rig sine run: ``lockup_fraction`` (share of the window locked, see
    :func:`lockup_mask`, stretches of at least ``max(t_min, LOCK_PERIOD/freq)``),
    ``episodes`` (locked stretches), ``longest_s`` [s], ``acc`` (RMS acceleration
    transmissibility), ``on_fraction`` (share of time with a demand) and, with
    ``k_tang`` (the seven-parameter law's pre-sliding stiffness [N/m]), ``stuck_fraction``
    (share of time the loaded pad is stuck, :func:`pad_stuck`), ``fn_at_reversal`` (mean
    normal force at the sign changes of the relative velocity [N], where stiction can act)
    and ``fn_max`` [N]."""
    m = from_time(run['t'], t_start)
    t = np.asarray(run['t'])[m]
    lock = lockup_mask(t, np.asarray(run['working_space_rate'])[m, corner],
                       np.asarray(run['road_rate'])[m, corner], v_th,
                       max(t_min, LOCK_PERIOD / freq))
    edges = np.diff(np.concatenate(([0], lock.astype(np.int8), [0])))
    starts, ends = np.nonzero(edges == 1)[0], np.nonzero(edges == -1)[0]
    dt = float(np.median(np.diff(t))) if len(t) > 1 else 0.0
    z0 = np.asarray(run['road'])[m, corner]
    w2 = (2.0 * math.pi * freq) ** 2
    dem = np.nan_to_num(np.asarray(run['fn_demand'])[m, corner])
    stuck = math.nan
    if k_tang is not None and len(t):
        stuck = float(np.mean(pad_stuck(np.asarray(run['working_space'])[m, corner],
                                        np.asarray(run['friction_force'])[m, corner],
                                        np.asarray(run['normal_force'])[m, corner], k_tang)))
    vr = np.asarray(run['working_space_rate'])[m, corner]
    fn = np.nan_to_num(np.asarray(run['normal_force'])[m, corner])
    rev = np.nonzero(np.sign(vr[1:]) != np.sign(vr[:-1]))[0]
    return {'lockup_fraction': float(np.mean(lock)) if len(lock) else 0.0,
            'stuck_fraction': stuck,
            'fn_at_reversal': float(np.mean(fn[rev])) if len(rev) else math.nan,
            'fn_max': float(fn.max()) if len(fn) else 0.0,
            'episodes': int(len(starts)),
            'longest_s': float(max(((b - a) * dt for a, b in zip(starts, ends)), default=0.0)),
            'acc': (rms(np.asarray(run['cg_acc'])[m], remove_mean=True)
                    / (w2 * rms(z0, remove_mean=True))),
            'on_fraction': float(np.mean(dem > 1e-6)) if len(dem) else 0.0}


def _dyn_mu(ctx: Ctx) -> float:
    """The dynamic friction coefficient the runs use (a study-wide ``--set drive.mu``)."""
    return float((ctx.overrides or {}).get('drive', {}).get('mu', DriveParams().mu))


def _lockup_job(f: float, b: float, mu_static: float, settle: float, periods: int,
                win: float, drive: Mapping[str, Any] | None = None,
                k_tang: float | None = None, velocity_source: str | None = None) -> Job:
    dur, t0 = sine_timing(f, settle, periods, win)
    ov = _pilot_overrides(PILOT_AMPLITUDE, f, b, velocity_source)
    ov['drive'] = {**ov['drive'], 'friction_model': 'seven_parameter', 'mu_static': mu_static,
                   **(drive or {})}
    k = float(ov['drive'].get('tangential_stiffness', k_tang if k_tang is not None
                              else DriveParams().tangential_stiffness))
    return Job('quarter_car_random_50', None, ov, duration=dur, reduce=red_lockup,
               reduce_args={'freq': f, 't_start': t0, 'k_tang': k})


def study_pilot_lockup(ctx: Ctx) -> dict[str, Any]:
    """§5.4: lock-up of the pilot-rig mass by stiction, a b sweep with and without stiction.

    The pilot rig of ``pilot-rig`` (33 kg, 2400 N/m, zeta 0.2, balance logic, 3 % dead-band,
    5 mm shaker sines, 10 bar supply) with the seven-parameter friction law (pre-sliding
    spring, breakaway at (mu + mu_s)*Fn, rising static friction): ``no_stiction`` with
    mu_static = mu, ``stiction`` with mu_static = PILOT_MU_STATIC; every other
    seven-parameter setting is the drive default (study overrides, the defaults of the
    drive do not change); ``stiction_fast`` is the same stiction rising in
    PILOT_FAST_DWELL instead of the default 0.1 s (sensitivity).
    """
    if ctx.quick:
        freqs, bs, settle, periods, win = (1.0,), (1.0, 4.0), 1.0, 2, 2.0
    else:
        freqs, bs, settle, periods, win = LOCK_FREQS, LOCK_B, 4.0, 8, 30.0
    mu = _dyn_mu(ctx)
    ms = max(PILOT_MU_STATIC, mu)
    cases = {'no_stiction': mu, 'stiction': ms, 'stiction_fast': ms}
    extra = {'stiction_fast': {'dwell_time_constant': PILOT_FAST_DWELL}}
    keys = [(c, f, b) for c in cases for f in freqs for b in bs]
    k_tang = (ctx.overrides or {}).get('drive', {}).get('tangential_stiffness')
    vs = _velocity_source(ctx)     # the rig's velocity transducer (§5.4), as pilot-rig
    res = run_batch(ctx, [_lockup_job(f, b, cases[c], settle, periods, win, extra.get(c), k_tang,
                                      vs) for c, f, b in keys], 'pilot lock-up')
    by = dict(zip(keys, res))
    out: dict[str, Any] = {'mu': mu, 'mu_static': cases, 'b': list(bs), 'freq_hz': list(freqs),
                           'v_threshold': LOCK_V, 't_min': LOCK_T,
                           'period_fraction': LOCK_PERIOD,
                           'amplitude': PILOT_AMPLITUDE, 'fast_dwell_s': PILOT_FAST_DWELL}
    q = ('lockup_fraction', 'stuck_fraction', 'episodes', 'longest_s', 'acc', 'on_fraction',
         'fn_at_reversal', 'fn_max')
    for c in cases:
        out[c] = {f'{f:g}': {k: [by[(c, f, b)][k] for b in bs] for k in q} for f in freqs}
    write_csv(os.path.join(ctx.out, 'pilot_rig_lockup.csv'),
              ['friction', 'mu_static', 'dwell_time_constant_s', 'freq_hz', 'b'] + list(q),
              [[c, cases[c], extra.get(c, {}).get('dwell_time_constant', 'default'), f, b]
               + [by[(c, f, b)][k] for k in q] for c, f, b in keys])
    nf = len(freqs)
    fig, axes = figure(3, nf, (4.2 * nf, 8.4))
    for j, f in enumerate(freqs):
        top, mid, bot = axes[j], axes[nf + j], axes[2 * nf + j]
        for c, st_ in (('no_stiction', 'o-'), ('stiction', 's--'), ('stiction_fast', '^:')):
            lbl = f'{c.replace("_", " ")} (mu_s {cases[c]:g}' + (
                f', gamma {PILOT_FAST_DWELL:g} s)' if c in extra else ')')
            r = out[c][f'{f:g}']
            top.plot(bs, 100 * np.asarray(r['lockup_fraction']), st_, ms=3, label=lbl)
            mid.plot(bs, 100 * np.asarray(r['stuck_fraction']), st_, ms=3, label=lbl)
            bot.plot(bs, r['acc'], st_, ms=3, label=lbl)
        for ax in (top, mid, bot):
            ax.axvline(1.0 / mu, color='0.5', ls=':', lw=1.0)
            ax.grid(True, alpha=0.3)
        top.set_title(f'{f:g} Hz, {PILOT_AMPLITUDE * 1e3:g} mm (dotted: b = 1/mu)')
        top.set_ylabel('time locked to the table [%]')
        mid.set_ylabel('loaded pad stuck (law state) [%]')
        bot.set_ylabel('acceleration ratio [-]')
        bot.set_xlabel('b [-]')
    axes[0].legend(fontsize='small')
    fig.suptitle(f'Pilot rig lock-up (|v_rel| < {LOCK_V * 1e3:g} mm/s for >= '
                 f'max({LOCK_T * 1e3:g} ms, {LOCK_PERIOD:.0%} of the period), table moving)')
    fig.savefig(os.path.join(ctx.out, 'fig5_24_lockup.png'), dpi=110)
    for f in freqs:
        ctx.text.write(table(
            f'Pilot rig at {f:g} Hz: time locked to the table [%] / acceleration ratio '
            f'(mu {mu:g}, stiction mu_s {cases["stiction"]:g})',
            ['b', 'no stiction lock', 'stiction lock', 'fast stiction lock', 'no stiction acc',
             'stiction acc', 'fast stiction acc'],
            [[f'{b:g}'] + [fmt(100 * by[(c, f, b)]['lockup_fraction'], 1) for c in cases]
             + [fmt(by[(c, f, b)]['acc']) for c in cases] for b in bs]) + '\n')
    out['files'] = ['pilot_rig_lockup.csv', 'fig5_24_lockup.png']
    return out


# ============================================================================ §5.4 transient
#: Shaker move of the controlled transient (figure 5.22; its input is not in the thesis,
#: team choice): a half-sine lift of the table of TRANSIENT_LIFT [m] lasting TRANSIENT_PULSE
#: [s] (short against the 0.74 s period), starting at TRANSIENT_START [s]. At its end the mass
#: moves away from equilibrium (x and x_dot of one sign: control off), as in the thesis's
#: description: off, then on, then off again.
TRANSIENT_LIFT = 0.02
TRANSIENT_PULSE = 0.1
TRANSIENT_START = 0.5
#: Balance-logic gain of the transient: below full cancellation (b*mu = 0.8), as §5.4 advises
#: ("not to lie extremely close to the maximum theoretical value that produces full
#: cancellation"); at b*mu = 1 the Coulomb pad holds the spring force exactly and the mass
#: creeps to rest away from equilibrium (team choice, the thesis's b is not given).
TRANSIENT_B = 2.0


def _pulse_csv(path: str) -> str:
    ts = np.linspace(0.0, TRANSIENT_PULSE, 41)
    rows = [[0.0, 0.0]] + [[TRANSIENT_START + float(t),
                            TRANSIENT_LIFT * math.sin(math.pi * float(t) / TRANSIENT_PULSE)]
                           for t in ts] + [[1e3, 0.0]]
    write_csv(path, ['t', 'z'], rows)
    return path


def overshoots(x: np.ndarray) -> tuple[float, float]:
    """(positive overshoot, negative overshoot) of a transient that first swings positive:
    the largest x, and the magnitude of the most negative x after it [same unit as x]."""
    x = np.asarray(x, float)
    i = int(np.argmax(x))
    return float(x[i]), float(-np.min(x[i:])) if i < len(x) else 0.0


def red_transient(run: Mapping[str, Any], t_start: float = 0.0, corner: int = RR,
                  trace_every: int = 5) -> dict[str, Any]:
    """Controlled transient of the pilot rig: overshoots, their ratio, the structure changes
    (on/off reversals of the normal-force demand), whether the demand ends off, and a
    decimated trace (t, x, v, demand, Fn) for the figure."""
    m = from_time(run['t'], t_start)
    t = np.asarray(run['t'])[m]
    x = np.asarray(run['working_space'])[m, corner]
    v = np.asarray(run['working_space_rate'])[m, corner]
    dem = np.nan_to_num(np.asarray(run['fn_demand'])[m, corner])
    fn = np.nan_to_num(np.asarray(run['normal_force'])[m, corner])
    on = dem > 1e-6
    pos, neg = overshoots(x)
    tail = t >= t[-1] - 0.5
    s = slice(None, None, trace_every)
    return {'positive_overshoot': pos, 'negative_overshoot': neg,
            'ratio': neg / pos if pos > 0 else math.nan,
            'structure_changes': int(np.sum(on[1:] != on[:-1])),
            'ends_off': bool(not on[tail].any()), 'on_fraction': float(np.mean(on)),
            'trace': {'t': (t[s] - t[0]).tolist(), 'x': x[s].tolist(), 'v': v[s].tolist(),
                      'demand': dem[s].tolist(), 'normal_force': fn[s].tolist()}}


def study_pilot_transient(ctx: Ctx) -> dict[str, Any]:
    """§5.4, figure 5.22: controlled transient of the pilot rig against the passive one."""
    dur = 2.5 if ctx.quick else 5.0
    path = _pulse_csv(os.path.join(ctx.out, 'table_pulse.csv'))
    road = {'mode': 'csv', 'csv_path': os.path.abspath(path), 'csv_kind': 'time',
            'pattern': 'single', 'single_corner': 'rr', 'enforce_limits': False}
    jobs = []
    vs = _velocity_source(ctx)     # the rig's velocity transducer (§5.4), as pilot-rig
    for b in (None, TRANSIENT_B):
        ov = _pilot_overrides(0.0, 1.0, b, vs)
        ov['road'] = dict(road)
        jobs.append(Job('quarter_car_random_50', 'passive' if b is None else None, ov,
                        duration=TRANSIENT_START + TRANSIENT_PULSE + dur,
                        reduce=red_transient,
                        reduce_args={'t_start': TRANSIENT_START + TRANSIENT_PULSE}))
    res = run_batch(ctx, jobs, 'pilot transient')
    out: dict[str, Any] = {'passive': res[0], 'balance_logic': res[1], 'b': TRANSIENT_B,
                           'lift': TRANSIENT_LIFT, 'pulse_s': TRANSIENT_PULSE}
    zeta = 0.2
    out['passive_ratio_theory'] = math.exp(-zeta * math.pi / math.sqrt(1.0 - zeta * zeta))
    rows = []
    for k in ('passive', 'balance_logic'):
        tr = out[k]['trace']
        rows += [[k, a, b_, c, d] for a, b_, c, d in zip(tr['t'], tr['x'], tr['v'],
                                                         tr['demand'])]
    write_csv(os.path.join(ctx.out, 'fig5_22_transient.csv'),
              ['case', 't_s', 'x_m', 'v_m_s', 'fn_demand_n'], rows)
    fig, axes = figure(3, 1, (7.0, 7.0))
    for k, ls in (('passive', '--'), ('balance_logic', '-')):
        tr = out[k]['trace']
        axes[0].plot(tr['t'], 1e3 * np.asarray(tr['x']), ls, label=k.replace('_', ' '))
        axes[1].plot(tr['t'], tr['v'], ls)
    tr = out['balance_logic']['trace']
    axes[2].plot(tr['t'], tr['demand'], label='demand')
    axes[2].plot(tr['t'], tr['normal_force'], label='Fn')
    late = np.asarray(out['balance_logic']['trace']['t']) >= 0.05
    vlim = max(float(np.max(np.abs(np.asarray(out[k]['trace']['v'])[late])))
               for k in ('passive', 'balance_logic')) if late.any() else 0.0
    if vlim > 0.0:   # the table pulse's end is a velocity step: scale to what follows it
        axes[1].set_ylim(-1.2 * vlim, 1.2 * vlim)
    axes[0].set_ylabel('x [mm]')
    axes[1].set_ylabel('x_dot [m/s]')
    axes[2].set_ylabel('normal force [N]')
    axes[2].set_xlabel('t [s] (from the end of the table pulse)')
    for ax in axes:
        ax.grid(True, alpha=0.3)
    axes[0].legend(fontsize='small')
    axes[2].legend(fontsize='small')
    fig.suptitle(f'Pilot rig transient (fig 5.22): table lifted {TRANSIENT_LIFT * 1e3:g} mm '
                 f'(half sine, {TRANSIENT_PULSE:g} s), balance logic b = {TRANSIENT_B:g}')
    fig.savefig(os.path.join(ctx.out, 'fig5_22_transient.png'), dpi=110)
    ctx.text.write(table('Pilot rig transient (fig 5.22)',
                         ['case', 'pos overshoot [mm]', 'neg overshoot [mm]', 'neg/pos',
                          'structure changes', 'ends off'],
                         [[k, fmt(1e3 * out[k]['positive_overshoot'], 2),
                           fmt(1e3 * out[k]['negative_overshoot'], 2), fmt(out[k]['ratio']),
                           str(out[k]['structure_changes']), str(out[k]['ends_off'])]
                          for k in ('passive', 'balance_logic')]))
    out['files'] = ['fig5_22_transient.png', 'fig5_22_transient.csv']
    return out
