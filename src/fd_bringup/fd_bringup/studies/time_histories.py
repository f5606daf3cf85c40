"""``thesis-time-histories``: the time-trend figures of chapters 5 and 7 (figs 5.7-5.10,
5.13-5.16, 7.9-7.12) with smoothness measures.

The thesis judges these traces by eye ("sharp transitions", "relatively smooth", "jerkier",
"spiky"). The project puts numbers on them:

* :func:`peak_rate_index` -- the largest |dx/dt| over that of a sine of the same peak at the
  fundamental ``f`` (``max|x'| / (2 pi f max|x - mean|)``): 1 for a pure sine, large for a
  step or a switching transition;
* :func:`jerk_index` -- ``rms(x') / (2 pi f rms(x - mean))``: 1 for a pure sine at ``f``;
  harmonic k of relative amplitude a_k adds ``k^2 a_k^2`` under the root;
* :func:`hf_share` -- the RMS of the content above ``f_cut`` [Hz] over the RMS of the
  signal (about its mean), from the FFT of a whole number of periods;
* :func:`step_share` -- the share of sample steps with |dx/dt| above ``k`` times the sine
  rate ``2 pi f max|x - mean|``.

No rclpy here; SI units in every JSON value and CSV column.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from fd_bringup.analysis.metrics import from_time, rms
from fd_bringup.analysis.plots import figure
from fd_bringup.batch.sweep import Job
from fd_bringup.studies.common import RR, Ctx, run_batch, sine_timing, table, write_csv
from fd_bringup.studies.quarter_car import QC_CONTROLLERS, SWEEP_AMPLITUDE, ch5_overrides

#: Frequency of the sine time trends [Hz]: §7.5 states 1.5 Hz for figs 7.9-7.12; the
#: captions of figs 5.7-5.10 with theirs are lost, the same 1.5 Hz is used (team choice).
TREND_FREQ = 1.5
#: Cut-off of the high-frequency share [Hz] (well above the 1.5 Hz fundamental and the
#: 1-3 Hz body modes, below the ~10-18 Hz wheel hop).
HF_CUT = 5.0
#: A sample step of Fn is "sharp" above this multiple of the sine rate 2 pi f max|Fn|.
STEP_K = 5.0
#: Periods shown / analysed and settling time of the sine runs.
TREND_PERIODS = 3
TREND_SETTLE = 3.0


# ============================================================================ measures
def _rate(x: np.ndarray, t: np.ndarray) -> np.ndarray:
    return np.gradient(np.asarray(x, float), np.asarray(t, float))


def peak_rate_index(x: np.ndarray, t: np.ndarray, f: float) -> float:
    """``max|dx/dt| / (2 pi f max|x - mean|)`` [-]: 1 for a sine at ``f``."""
    x = np.asarray(x, float)
    a = float(np.max(np.abs(x - x.mean())))
    return float(np.max(np.abs(_rate(x, t)))) / (2.0 * math.pi * f * a) if a > 0 else math.nan


def jerk_index(x: np.ndarray, t: np.ndarray, f: float) -> float:
    """``rms(dx/dt) / (2 pi f rms(x - mean))`` [-]: 1 for a sine at ``f`` (applied to an
    acceleration, the RMS jerk over that of the sine of the same RMS)."""
    r = rms(x, remove_mean=True)
    return rms(_rate(x, t)) / (2.0 * math.pi * f * r) if r > 0 else math.nan


def hf_share(x: np.ndarray, t: np.ndarray, f_cut: float = HF_CUT) -> float:
    """RMS of the content of ``x`` above ``f_cut`` [Hz] over the RMS of ``x`` (both about the
    mean) [-]; ``x`` should span a whole number of periods."""
    x = np.asarray(x, float) - float(np.mean(x))
    dt = float(np.mean(np.diff(t)))
    spec = np.fft.rfft(x)
    fr = np.fft.rfftfreq(len(x), dt)
    p = np.abs(spec) ** 2
    tot = float(p[1:].sum())
    return float(math.sqrt(p[fr > f_cut].sum() / tot)) if tot > 0 else math.nan


def step_share(x: np.ndarray, t: np.ndarray, f: float, k: float = STEP_K) -> float:
    """Share of samples with ``|dx/dt| > k 2 pi f max|x - mean|`` [-]."""
    x = np.asarray(x, float)
    a = float(np.max(np.abs(x - x.mean())))
    if a <= 0:
        return 0.0
    return float(np.mean(np.abs(_rate(x, t)) > k * 2.0 * math.pi * f * a))


def rise_fall_index(x: np.ndarray, t: np.ndarray, f: float) -> tuple[float, float]:
    """(largest rising rate, largest falling rate) of ``x`` over the sine rate
    ``2 pi f max|x - mean|`` [-]: the on and off transitions of a switched force."""
    x = np.asarray(x, float)
    a = 2.0 * math.pi * f * float(np.max(np.abs(x - x.mean())))
    if a <= 0:
        return math.nan, math.nan
    d = _rate(x, t)
    return float(max(d.max(), 0.0)) / a, float(max(-d.min(), 0.0)) / a


def floor_share(x: np.ndarray, t: np.ndarray, f: float, frac: float = 0.02,
                flat: float = 0.05) -> float:
    """Share of samples where ``x`` rests at its minimum (a switched force at its off level,
    the drive's pressure floor) [-]: within ``frac`` of the range above the minimum and
    changing slower than ``flat`` times the sine rate ``2 pi f max|x - mean|`` (the trough
    of a sine counts for about 1.6 %)."""
    x = np.asarray(x, float)
    lo, span = float(x.min()), float(x.max() - x.min())
    if span <= 0:
        return 1.0
    a = 2.0 * math.pi * f * float(np.max(np.abs(x - x.mean())))
    return float(np.mean((x <= lo + frac * span) & (np.abs(_rate(x, t)) < flat * a)))


def smoothness(x: np.ndarray, t: np.ndarray, f: float) -> dict[str, float]:
    """Every measure of one trace."""
    rise, fall = rise_fall_index(x, t, f)
    return {'peak_rate_index': peak_rate_index(x, t, f), 'jerk_index': jerk_index(x, t, f),
            'hf_share': hf_share(x, t), 'step_share': step_share(x, t, f),
            'rise_index': rise, 'fall_index': fall, 'floor_share': floor_share(x, t, f)}


# ============================================================================ reductions
def red_trace(run: Mapping[str, Any], t_start: float, signals: Sequence[str],
              freq: float | None = None) -> dict[str, Any]:
    """The window ``t >= t_start`` of the named signals (``cg_acc``, ``cg_disp``, ``roll``,
    ``rr_acc``, ``rr_ws``, ``rr_fn``, ``rr_spring``), each with its smoothness measures at
    ``freq`` (none when ``freq`` is None)."""
    m = from_time(run['t'], t_start)
    t = np.asarray(run['t'])[m]
    ks = run['meta']['ks']
    k_rr = float(ks[RR] if isinstance(ks, (list, tuple)) else ks)
    src = {'cg_acc': lambda: run['cg_acc'], 'cg_disp': lambda: run['cg_disp'],
           'roll': lambda: run['roll'], 'rr_acc': lambda: np.asarray(run['corner_acc'])[:, RR],
           'rr_ws': lambda: np.asarray(run['working_space'])[:, RR],
           'rr_fn': lambda: np.asarray(run['normal_force'])[:, RR],
           'rr_spring': lambda: k_rr * np.asarray(run['working_space'])[:, RR]}
    out: dict[str, Any] = {'t': (t - t[0]).tolist(), 'signals': {}, 'measures': {}}
    for s in signals:
        x = np.asarray(src[s](), float)[m]
        out['signals'][s] = x.tolist()
        if freq is not None:
            out['measures'][s] = smoothness(x, t, freq)
    if freq is None:
        for s in signals:
            x = np.asarray(out['signals'][s])
            out['measures'][s] = {'rms': rms(x), 'max': float(x.max()), 'min': float(x.min()),
                                  'hf_share': hf_share(x, t),
                                  'jerk_rms': rms(_rate(x, t))}
    return out


# ============================================================================ study
def _qc_job(label_variant: str | None, f: float, settle: float, periods: int) -> Job:
    dur, t0 = sine_timing(f, settle, periods, 0.0)
    ov = {'road': {'mode': 'four_poster', 'pattern': 'single', 'single_corner': 'rr',
                   'amplitude': SWEEP_AMPLITUDE, 'frequency': f}}
    return Job('quarter_car_random_50', label_variant, ch5_overrides(label_variant, ov),
               duration=dur, reduce=red_trace,
               reduce_args={'t_start': t0, 'signals': ['rr_fn', 'rr_spring', 'cg_acc'],
                            'freq': f})


def _fc_job(scenario: str, variant: str | None, f: float, settle: float, periods: int,
            signals: Sequence[str]) -> Job:
    dur, t0 = sine_timing(f, settle, periods, 0.0)
    return Job(scenario, variant, {'road': {'frequency': f}}, duration=dur, reduce=red_trace,
               reduce_args={'t_start': t0, 'signals': list(signals), 'freq': f})


#: Columns of ``time_histories.csv`` after ``case, t_s`` (empty where a case lacks one).
TRACE_COLUMNS = ('rr_fn', 'rr_spring', 'cg_acc', 'cg_disp', 'roll', 'rr_acc', 'rr_ws')


def _trace_rows(name: str, r: Mapping[str, Any]) -> list[list[Any]]:
    sig = r['signals']
    return [[name, float(tt)] + [float(sig[k][i]) if k in sig else '' for k in TRACE_COLUMNS]
            for i, tt in enumerate(r['t'])]


def study_time_histories(ctx: Ctx) -> dict[str, Any]:
    """Figs 5.7-5.10 (Fn and spring force, four benchmarks, 2 cm sine), 5.13-5.16 (passive
    and b=2.5 z1=z2=0 on the pseudo-random road, 50 km/h) and 7.9-7.12 (7-DOF car, 1.5 Hz
    2 cm road-following and roll sines, multivariable balance logic)."""
    f = TREND_FREQ
    if ctx.quick:
        settle, periods, rnd = 0.5, 2, (1.5, 0.5)
    else:
        settle, periods, rnd = TREND_SETTLE, TREND_PERIODS, (8.0, 4.0)
    bench = [(lab, v) for lab, v in QC_CONTROLLERS if lab != 'passive']
    jobs = [_qc_job(v, f, settle, periods) for _, v in bench]
    rnd_ctrl = (('passive', 'passive'), ('b=2.5,z1=0,z2=0', None))
    jobs += [Job('quarter_car_random_50', v, ch5_overrides(v), duration=rnd[0],
                 reduce=red_trace,
                 reduce_args={'t_start': rnd[1], 'signals': ['rr_ws', 'cg_acc']})
             for _, v in rnd_ctrl]
    fc = (('road', 'full_car_road_sine_2cm', ('cg_acc', 'cg_disp', 'rr_acc')),
          ('roll', 'full_car_roll_sine_2cm', ('roll', 'rr_acc')))
    fc_ctrl = (('passive', 'passive'), ('semi_active', None))
    keys_fc = [(inp, c) for inp, _, _ in fc for c, _ in fc_ctrl]
    jobs += [_fc_job(scn, v, f, settle, periods, sig) for _, scn, sig in fc for _, v in fc_ctrl]
    res = run_batch(ctx, jobs, 'time histories')
    nb = len(bench)
    qc = {lab: r for (lab, _), r in zip(bench, res[:nb])}
    rq = {lab: r for (lab, _), r in zip(rnd_ctrl, res[nb:nb + 2])}
    full: dict[str, dict[str, Any]] = {}
    for (inp, c), r in zip(keys_fc, res[nb + 2:]):
        full.setdefault(inp, {})[c] = r
    files = []
    # --- CSV of every trace (long format)
    rows: list[list[Any]] = []
    for lab, r in qc.items():
        rows += _trace_rows(f'fig5_7-10 {lab}', r)
    for lab, r in rq.items():
        rows += _trace_rows(f'fig5_13-16 {lab}', r)
    for inp, d in full.items():
        for c, r in d.items():
            rows += _trace_rows(f'fig7_9-12 {inp} {c}', r)
    files.append(write_csv(os.path.join(ctx.out, 'time_histories.csv'),
                           ['case', 't_s', *TRACE_COLUMNS], rows))
    # --- figs 5.7-5.10
    fig, axes = figure(2, 2, (10.0, 6.4))
    for ax, (lab, r) in zip(axes, qc.items()):
        t = np.asarray(r['t'])
        ax.plot(t, r['signals']['rr_spring'], lw=1.0, label='spring force ks(x1-x2)')
        ax.plot(t, r['signals']['rr_fn'], lw=1.0, label='normal force Fn')
        mz = r['measures']['rr_fn']
        ax.set_title(f'{lab}: Fn rise/fall index {mz["rise_index"]:.2f}/'
                     f'{mz["fall_index"]:.2f}, off {mz["floor_share"]:.0%}', fontsize='small')
        ax.set_xlabel('t [s]')
        ax.set_ylabel('force [N]')
        ax.grid(True, alpha=0.3)
    axes[0].legend(fontsize='small')
    fig.suptitle(f'Spring and normal force, quarter car, {SWEEP_AMPLITUDE * 100:g} cm sine '
                 f'{f:g} Hz (figs 5.7-5.10)')
    p = os.path.join(ctx.out, 'fig5_7-10_normal_force.png')
    fig.savefig(p, dpi=110)
    files.append(p)
    # --- figs 5.13-5.16
    fig, axes = figure(2, 2, (10.0, 6.4))
    for i, (lab, r) in enumerate(rq.items()):
        t = np.asarray(r['t'])
        axes[i].plot(t, 100 * np.asarray(r['signals']['rr_ws']), lw=0.8)
        axes[i].set_ylabel('working space [cm]')
        axes[i + 2].plot(t, r['signals']['cg_acc'], lw=0.8)
        axes[i + 2].set_ylabel('body acceleration [m/s$^2$]')
        for ax in (axes[i], axes[i + 2]):
            ax.set_title(lab, fontsize='small')
            ax.set_xlabel('t [s]')
            ax.grid(True, alpha=0.3)
    fig.suptitle('Pseudo-random road, 50 km/h: working space and acceleration (figs 5.13-5.16)')
    p = os.path.join(ctx.out, 'fig5_13-16_random.png')
    fig.savefig(p, dpi=110)
    files.append(p)
    # --- figs 7.9-7.12
    panels = (('road', 'cg_acc', 'CG acceleration [m/s$^2$] (fig 7.9)'),
              ('road', 'cg_disp', 'CG displacement [m] (fig 7.10)'),
              ('road', 'rr_acc', 'RR acceleration [m/s$^2$], road sine'),
              ('roll', 'roll', 'roll angle [rad] (fig 7.11)'),
              ('roll', 'rr_acc', 'RR acceleration [m/s$^2$], roll sine (fig 7.12)'))
    fig, axes = figure(3, 2, (10.0, 8.4))
    for ax, (inp, s, ylabel) in zip(axes, panels):
        for c, r in full[inp].items():
            ax.plot(r['t'], r['signals'][s], lw=1.0, label=c)
        m = full[inp]['semi_active']['measures'][s]
        ax.set_title(f'jerk index {m["jerk_index"]:.2f}, >{HF_CUT:g} Hz share '
                     f'{m["hf_share"]:.2f} (semi-active)', fontsize='small')
        ax.set_ylabel(ylabel, fontsize='small')
        ax.set_xlabel('t [s]')
        ax.grid(True, alpha=0.3)
    axes[0].legend(fontsize='small')
    axes[-1].set_visible(False)
    fig.suptitle(f'7-DOF car, 2 cm sines at {f:g} Hz, multivariable balance logic (figs '
                 '7.9-7.12)')
    p = os.path.join(ctx.out, 'fig7_9-12_time_histories.png')
    fig.savefig(p, dpi=110)
    files.append(p)
    # --- JSON: measures only (the traces are in the CSV)
    out: dict[str, Any] = {
        'freq_hz': f, 'amplitude_m': SWEEP_AMPLITUDE, 'hf_cut_hz': HF_CUT, 'step_k': STEP_K,
        'normal_force': {lab: {'fn': r['measures']['rr_fn'], 'spring': r['measures']['rr_spring'],
                               'acc': r['measures']['cg_acc'],
                               'fn_min': float(np.min(r['signals']['rr_fn'])),
                               'fn_max': float(np.max(r['signals']['rr_fn'])),
                               'fn_off_share': r['measures']['rr_fn']['floor_share']}
                         for lab, r in qc.items()},
        'random': {lab: r['measures'] for lab, r in rq.items()},
        'full_car': {inp: {c: r['measures'] for c, r in d.items()} for inp, d in full.items()},
        'files': [os.path.basename(x) for x in files]}
    nf = out['normal_force']
    ctx.text.write(table(f'Figs 5.7-5.10: normal force Fn, {SWEEP_AMPLITUDE * 100:g} cm sine '
                         f'{f:g} Hz', ['controller', 'rise idx', 'fall idx', 'jerk idx',
                                       f'>{HF_CUT:g} Hz share', 'sharp steps', 'off share'],
                         [[k, f'{v["fn"]["rise_index"]:.2f}', f'{v["fn"]["fall_index"]:.2f}',
                           f'{v["fn"]["jerk_index"]:.2f}', f'{v["fn"]["hf_share"]:.3f}',
                           f'{v["fn"]["step_share"]:.3f}', f'{v["fn_off_share"]:.2f}']
                          for k, v in nf.items()]) + '\n')
    ctx.text.write(table(f'Figs 7.9-7.12: semi-active smoothness at {f:g} Hz',
                         ['input/signal', 'jerk idx', f'>{HF_CUT:g} Hz share'],
                         [[f'{inp} {s}', f'{m["jerk_index"]:.2f}', f'{m["hf_share"]:.3f}']
                          for inp, d in out['full_car'].items()
                          for s, m in d['semi_active'].items()]))
    return out
