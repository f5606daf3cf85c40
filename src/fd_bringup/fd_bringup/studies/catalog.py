"""``ros2_ws/fdsim study NAME``: the thesis studies, reproduced with the batch engine.

Each study builds on the shipped scenarios (with parameter overrides), runs its jobs in
parallel (:mod:`fd_bringup.batch.sweep`), prints its table(s) laid out like the thesis tables,
writes CSV and PNG files into ``--out`` (default ``runs/study-<name>``) and with ``--json``
prints one JSON object on stdout (everything else goes to stderr). ``--quick`` runs a short
variant (for tests). ``--list`` lists the studies. Which of the thesis ambiguities each
study depends on is in ``src/fd_bringup/STUDIES.md``.

No rclpy here; SI units in every JSON value and CSV column (the printed tables use cm where
the thesis does).
"""

from __future__ import annotations

import csv
import dataclasses
import json
import math
import os
import sys
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, TextIO

import numpy as np

from fd_bringup.analysis.metrics import from_time, rms
from fd_bringup.analysis.plots import figure
from fd_bringup.batch import engine as batch
from fd_bringup.batch.sweep import Job, map_parallel, run_jobs

__all__ = ['STUDIES', 'main', 'run_study', 'SWEEP_AMPLITUDE', 'PILOT_AMPLITUDE']

#: Amplitude of the quarter-car transmissibility sines [m]. The thesis's figure captions
#: with the value are lost; 2 cm is the amplitude of its chapter-7 sine inputs. With
#: balance logic (Fn proportional to |x|) the response is amplitude-independent except for
#: the drive's pressure floor and ceiling, which weigh less at larger amplitudes.
SWEEP_AMPLITUDE = 0.02
#: Shaker amplitude of the pilot-rig runs [m] (not given in the thesis; team choice).
PILOT_AMPLITUDE = 0.005

QC_CONTROLLERS = (('passive', 'passive'), ('b=2.5,z1=0,z2=0', None),
                  ('b=2.5,z1=0.2,z2=0', 'z1'), ('b=2.5,z1=0,z2=0.2', 'z2'),
                  ('b=2.5,z1=0.2,z2=0.2', 'z1z2'))
MU_VALUES = (0.3, 0.4, 0.5)
RR = 3   # rear-right corner index (the quarter car and the 1-DOF rig sit there)
RL = 2


@dataclass
class Ctx:
    """Options of one study invocation."""

    out: str
    jobs: int | None
    quick: bool
    progress: bool
    text: TextIO
    #: ``{section: {param: value}}`` added to every job's overrides (``--set``); a job's
    #: own value of the same parameter wins
    overrides: Mapping[str, Mapping[str, Any]] | None = None
    #: address of an existing Dask scheduler (``--scheduler tcp://HOST:8786``); None: a
    #: local cluster of ``jobs`` processes (see :mod:`fd_bringup.batch.sweep`)
    scheduler: str | None = None
    #: study-specific settings (``monte-carlo``: ``n``, ``seed``, ``duration``)
    options: Mapping[str, Any] = dataclasses.field(default_factory=dict)


# ============================================================================ helpers
def _stats(x: np.ndarray, suffix: str) -> dict[str, float]:
    x = np.asarray(x, dtype=float)
    return {f'rms_{suffix}': rms(x), f'max_{suffix}': float(x.max()),
            f'min_{suffix}': float(x.min())}


def sine_timing(f: float, settle: float, periods: int, min_window: float) -> tuple[float, float]:
    """(duration, t_start) [s] of a sine run at ``f`` [Hz]: ``settle`` s, then a window of a
    whole number of periods (at least ``periods`` and ``min_window`` s)."""
    n = max(periods, int(math.ceil(min_window * f - 1e-9)))
    win = n / f
    return settle + win, settle


def _write_csv(path: str, header: Sequence[str], rows: Sequence[Sequence[Any]]) -> str:
    os.makedirs(os.path.dirname(path) or '.', exist_ok=True)
    with open(path, 'w', newline='') as fh:
        w = csv.writer(fh)
        w.writerow(header)
        for r in rows:
            w.writerow([f'{v:.9g}' if isinstance(v, float) else v for v in r])
    return path


def _curves_png(path: str, title: str, panels: Sequence[tuple[str, str]],
                freq: Sequence[float], curves: Mapping[str, Mapping[str, Sequence[float]]]
                ) -> str:
    """One PNG with one panel per (key, ylabel); ``curves[label][key]`` over ``freq``."""
    n = len(panels)
    ncols = 2 if n > 1 else 1
    nrows = int(math.ceil(n / ncols))
    fig, axes = figure(nrows, ncols, (5.0 * ncols, 3.4 * nrows))
    for ax, (key, ylabel) in zip(axes, panels):
        for label, c in curves.items():
            ax.plot(freq, c[key], marker='o', ms=3, lw=1.0, label=label)
        ax.set_xlabel('frequency [Hz]')
        ax.set_ylabel(ylabel)
        ax.grid(True, alpha=0.3)
    for ax in axes[n:]:
        ax.set_visible(False)
    axes[0].legend(fontsize='small')
    fig.suptitle(title)
    fig.savefig(path, dpi=110)
    return path


def _table(title: str, header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    widths = [max(len(str(r[i])) for r in [header, *rows]) for i in range(len(header))]
    line = '  '.join('-' * w for w in widths)
    out = [title, line, '  '.join(str(h).ljust(w) if i == 0 else str(h).rjust(w)
                                  for i, (h, w) in enumerate(zip(header, widths))), line]
    for r in rows:
        out.append('  '.join(str(c).ljust(w) if i == 0 else str(c).rjust(w)
                             for i, (c, w) in enumerate(zip(r, widths))))
    out.append(line)
    return '\n'.join(out) + '\n'


def _f(v: float, nd: int = 3) -> str:
    return 'n/a' if v is None or not math.isfinite(v) else f'{v:.{nd}f}'


def _merged(base: Mapping[str, Mapping[str, Any]] | None,
            own: Mapping[str, Mapping[str, Any]] | None) -> dict[str, dict[str, Any]] | None:
    if not base:
        return None if own is None else {k: dict(v) for k, v in own.items()}
    out = {k: dict(v) for k, v in base.items()}
    for k, v in (own or {}).items():
        out.setdefault(k, {}).update(v)
    return out


def _jobs(ctx: Ctx, jobs: Sequence[Job], label: str) -> list[Any]:
    if ctx.overrides:
        jobs = [dataclasses.replace(j, overrides=_merged(ctx.overrides, j.overrides))
                for j in jobs]
    return run_jobs(jobs, ctx.jobs, progress=ctx.progress, label=label,
                    scheduler=ctx.scheduler)


def parse_set(items: Sequence[str]) -> dict[str, dict[str, Any]]:
    """``['drive.friction_memory=velocity_sign', ...]`` -> ``{'drive': {...}}`` (values
    parsed as YAML scalars / lists)."""
    import yaml
    out: dict[str, dict[str, Any]] = {}
    for item in items:
        key, sep, val = item.partition('=')
        sec, dot, name = key.strip().partition('.')
        if not sep or not dot or not name:
            raise batch.BatchError(f'--set {item!r}: expected SECTION.PARAM=VALUE')
        out.setdefault(sec, {})[name] = yaml.safe_load(val)
    return out


# ============================================================================ reductions
# Module-level so that spawn workers can import them ('fd_bringup.studies.catalog:<name>').
def red_quarter(run: Mapping[str, Any], t_start: float = 0.0, corner: int = RR
                ) -> dict[str, Any]:
    """Quarter-car table entry: body acceleration and working space (and the road input)."""
    m = from_time(run['t'], t_start)
    out = _stats(run['cg_acc'][m], 'acc')
    out.update(_stats(run['working_space'][m, corner], 'ws'))
    out['input'] = _stats(run['road'][m, corner], 'ws')
    return out


def red_transmissibility(run: Mapping[str, Any], freq: float, t_start: float,
                         corner: int = RR, kt: float = 1.0) -> dict[str, float]:
    """RMS transmissibilities of a steady sine run at ``freq`` [Hz] (window t >= t_start):
    ``acc`` = rms(body acc) / rms(road acc) [-] (road acc of the sine = w^2 z0),
    ``ws`` = rms(working space) / rms(z0) [-], ``tyre_force`` = rms(dynamic tyre force) /
    (kt rms(z0)) [-]."""
    m = from_time(run['t'], t_start)
    z0 = run['road'][m, corner]
    rz = rms(z0, remove_mean=True)
    w2 = (2.0 * math.pi * freq) ** 2
    return {'acc': rms(run['cg_acc'][m], remove_mean=True) / (w2 * rz),
            'ws': rms(run['working_space'][m, corner], remove_mean=True) / rz,
            'tyre_force': rms(run['tyre_force'][m, corner], remove_mean=True) / (kt * rz)}


def red_full_random(run: Mapping[str, Any], t_start: float = 0.0) -> dict[str, Any]:
    """Table 7.1 entry: CG acceleration and displacement; the input is the front-left road
    displacement and its acceleration (numerical derivative of the road rate)."""
    m = from_time(run['t'], t_start)
    out = _stats(run['cg_acc'][m], 'cg_acc')
    out.update(_stats(run['cg_disp'][m], 'cg_disp'))
    t = np.asarray(run['t'])
    acc_in = np.gradient(np.asarray(run['road_rate'])[:, 0], t)
    inp = _stats(acc_in[m], 'cg_acc')
    inp.update(_stats(run['road'][m, 0], 'cg_disp'))
    out['input'] = inp
    return out


def red_full_bump(run: Mapping[str, Any]) -> dict[str, float]:
    """Table 7.2 entry: rear-right and rear-left corner acceleration peaks."""
    a = np.asarray(run['corner_acc'])
    return {'rr_max_acc': float(a[:, RR].max()), 'rr_min_acc': float(a[:, RR].min()),
            'rl_max_acc': float(a[:, RL].max()), 'rl_min_acc': float(a[:, RL].min())}


def red_full_sine(run: Mapping[str, Any], t_start: float) -> dict[str, float]:
    """RMS responses of a full-car sine run (about the mean, window t >= t_start)."""
    m = from_time(run['t'], t_start)
    return {'cg_acc': rms(run['cg_acc'][m], remove_mean=True),
            'cg_disp': rms(run['cg_disp'][m], remove_mean=True),
            'pitch': rms(run['pitch'][m], remove_mean=True),
            'roll': rms(run['roll'][m], remove_mean=True),
            'rr_acc': rms(run['corner_acc'][m, RR], remove_mean=True),
            'rr_ws': rms(run['working_space'][m, RR], remove_mean=True),
            'rr_tyre_force': rms(run['tyre_force'][m, RR], remove_mean=True)}


# ============================================================================ quarter car
def study_quarter_car(ctx: Ctx) -> dict[str, Any]:
    """Tables 5.1-5.3: random road 50 km/h and bump 20 km/h, passive and four benchmarks."""
    if ctx.quick:
        roads = {'pseudo_random': ('quarter_car_random_50', 1.5, 0.5),
                 'bump': ('quarter_car_bump_20', 1.5, 0.0)}
    else:
        # one period of the pseudo-random road (1/df = 4 s) after a 4 s run-in
        roads = {'pseudo_random': ('quarter_car_random_50', 8.0, 4.0),
                 'bump': ('quarter_car_bump_20', 3.0, 0.0)}
    jobs, keys = [], []
    for road, (scn, dur, t0) in roads.items():
        for label, variant in QC_CONTROLLERS:
            jobs.append(Job(scn, variant, duration=dur, reduce=red_quarter,
                            reduce_args={'t_start': t0}))
            keys.append((road, label))
    res = _jobs(ctx, jobs, 'quarter car')
    out: dict[str, Any] = {road: {} for road in roads}
    rows = []
    for (road, label), r in zip(keys, res):
        if 'input' not in out[road]:
            out[road]['input'] = r['input']
        out[road][label] = {k: r[k] for k in ('rms_acc', 'max_acc', 'min_acc', 'rms_ws',
                                              'max_ws', 'min_ws')}
        e = out[road][label]
        rows.append([road, label] + [e[k] for k in ('rms_acc', 'max_acc', 'min_acc', 'rms_ws',
                                                   'max_ws', 'min_ws')])
    for road in roads:
        i = out[road]['input']
        rows.append([road, 'input', '', '', '', i['rms_ws'], i['max_ws'], i['min_ws']])
    _write_csv(os.path.join(ctx.out, 'quarter_car_tables.csv'),
               ['road', 'controller', 'rms_acc_m_s2', 'max_acc_m_s2', 'min_acc_m_s2',
                'rms_ws_m', 'max_ws_m', 'min_ws_m'], rows)
    pr, bu = out['pseudo_random'], out['bump']
    names = [lab for lab, _ in QC_CONTROLLERS]
    t1 = _table('Table 5.1: RMS and peak acceleration for a pseudo-random input (50 km/h)',
                ['controller', 'RMS acc [m/s2]', 'max peak [m/s2]', 'min peak [m/s2]'],
                [[n, _f(pr[n]['rms_acc']), _f(pr[n]['max_acc']), _f(pr[n]['min_acc'])]
                 for n in names])
    t2 = _table('Table 5.2: RMS and peak working space for a pseudo-random input',
                ['controller', 'RMS ws [cm]', 'max peak [cm]', 'min peak [cm]'],
                [['input', _f(100 * pr['input']['rms_ws'], 2), _f(100 * pr['input']['max_ws'], 2),
                  _f(100 * pr['input']['min_ws'], 2)]]
                + [[n, _f(100 * pr[n]['rms_ws'], 2), _f(100 * pr[n]['max_ws'], 2),
                    _f(100 * pr[n]['min_ws'], 2)] for n in names])
    t3 = _table('Table 5.3: peak acceleration for a bump input (5 cm x 0.5 m, 20 km/h)',
                ['controller', 'max peak [m/s2]', 'min peak [m/s2]'],
                [[n, _f(bu[n]['max_acc']), _f(bu[n]['min_acc'])] for n in names])
    ctx.text.write(t1 + '\n' + t2 + '\n' + t3)
    return out


# ============================================================================ transmissibility
def _qc_sine_job(f: float, amp: float, variant: str | None, mu: float | None, settle: float,
                 periods: int, min_window: float, kt: float,
                 scenario: str = 'quarter_car_random_50') -> Job:
    dur, t0 = sine_timing(f, settle, periods, min_window)
    ov: dict[str, Any] = {'road': {'mode': 'four_poster', 'pattern': 'single',
                                   'single_corner': 'rr', 'amplitude': amp, 'frequency': f}}
    if mu is not None:
        ov['drive'] = {'mu': mu}
    return Job(scenario, variant, ov, duration=dur, reduce=red_transmissibility,
               reduce_args={'freq': f, 't_start': t0, 'kt': kt})


def study_transmissibility(ctx: Ctx) -> dict[str, Any]:
    """Figures 5.1-5.6: RMS transmissibility 1-5 Hz, controllers and mu = 0.3/0.4/0.5."""
    if ctx.quick:
        freqs = [1.5, 3.0]
        settle, periods, win = 0.5, 2, 0.5
    else:
        freqs = [round(1.0 + 0.25 * i, 2) for i in range(17)]
        settle, periods, win = 3.0, 4, 3.0
    kt = float(batch.load('quarter_car_random_50').nodes['/plant']['quarter_car.kt'])
    amp = SWEEP_AMPLITUDE
    cases: list[tuple[str, str | None, float | None]] = [
        (label, variant, None) for label, variant in QC_CONTROLLERS]
    cases += [(f'mu={mu:g}', None, mu) for mu in MU_VALUES if mu != 0.4]
    jobs = [_qc_sine_job(f, amp, v, mu, settle, periods, win, kt)
            for _, v, mu in cases for f in freqs]
    res = _jobs(ctx, jobs, 'transmissibility')
    nf = len(freqs)
    curves: dict[str, dict[str, list[float]]] = {}
    for i, (label, _, _) in enumerate(cases):
        rs = res[i * nf:(i + 1) * nf]
        curves[label] = {k: [r[k] for r in rs] for k in ('acc', 'ws', 'tyre_force')}
    curves['mu=0.4'] = curves['b=2.5,z1=0,z2=0']
    ctrl_sets = ['passive'] + [lab for lab, _ in QC_CONTROLLERS[1:]]
    mu_sets = ['passive'] + [f'mu={mu:g}' for mu in MU_VALUES]
    rows = []
    for label in ctrl_sets + mu_sets[1:]:
        for j, f in enumerate(freqs):
            c = curves[label]
            rows.append([label, f, c['acc'][j], c['ws'][j], c['tyre_force'][j]])
    files = [_write_csv(os.path.join(ctx.out, 'transmissibility.csv'),
                        ['case', 'freq_hz', 'acc_ratio', 'ws_ratio', 'tyre_force_ratio'], rows)]
    from fd_bringup.analysis import plots
    quantities = (('acc', 'body acceleration', 'rms(x1_ddot)/rms(z0_ddot) [-]'),
                  ('ws', 'working space', 'rms(x1-x2)/rms(z0) [-]'),
                  ('tyre_force', 'dynamic tyre force', 'rms(Ft)/(kt rms(z0)) [-]'))
    for n0, sets, what in ((1, mu_sets, 'mu sensitivity, b=2.5, z1=z2=0'),
                           (4, ctrl_sets, 'benchmark controllers, mu=0.4')):
        for i, (key, name, ylabel) in enumerate(quantities):
            path = os.path.join(ctx.out, f'fig5_{n0 + i}_{key}.png')
            files.append(plots.plot_transmissibility(
                path, {s: (freqs, curves[s][key]) for s in sets}, ylabel=ylabel,
                title=f'RMS transmissibility of {name}: {what} ({amp * 100:g} cm sine)'))
    hdr = ['f [Hz]'] + ctrl_sets
    for key, name, _ in quantities:
        ctx.text.write(_table(f'RMS transmissibility of {name} (quarter car, {amp * 100:g} cm)',
                              hdr, [[f'{f:g}'] + [_f(curves[s][key][j]) for s in ctrl_sets]
                                    for j, f in enumerate(freqs)]) + '\n')
    ctx.text.write(_table('RMS acceleration transmissibility, b=2.5 z1=z2=0, mu sensitivity',
                          ['f [Hz]'] + mu_sets,
                          [[f'{f:g}'] + [_f(curves[s]['acc'][j]) for s in mu_sets]
                           for j, f in enumerate(freqs)]))
    return {'amplitude_m': amp, 'freq_hz': freqs,
            'controllers': {s: curves[s] for s in ctrl_sets},
            'mu': {f'{mu:g}': curves[f'mu={mu:g}'] for mu in MU_VALUES},
            'files': [os.path.basename(p) for p in files]}


# ============================================================================ full car
def study_full_car(ctx: Ctx) -> dict[str, Any]:
    """Tables 7.1-7.2 and figures 7.1-7.8 (road-following and roll sine sweeps)."""
    if ctx.quick:
        rnd_dur, rnd_t0, bump_dur = 1.5, 0.5, 1.2
        freqs = [1.5, 3.0]
        settle, periods, win = 0.5, 2, 0.5
    else:
        rnd_dur, rnd_t0, bump_dur = 8.0, 4.0, 3.0
        freqs = [1.0 + 0.5 * i for i in range(9)]
        settle, periods, win = 3.0, 4, 3.0
    ctrl = (('passive', 'passive'), ('semi_active', None))
    jobs: list[Job] = []
    for _, v in ctrl:
        jobs.append(Job('full_car_random_50', v, duration=rnd_dur, reduce=red_full_random,
                        reduce_args={'t_start': rnd_t0}))
    for _, v in ctrl:
        jobs.append(Job('full_car_bump_rr_20', v, duration=bump_dur, reduce=red_full_bump))
    sweeps = (('road_following', 'full_car_road_sine_2cm'), ('roll', 'full_car_roll_sine_2cm'))
    for _, scn in sweeps:
        for _, v in ctrl:
            for f in freqs:
                dur, t0 = sine_timing(f, settle, periods, win)
                jobs.append(Job(scn, v, {'road': {'frequency': f}}, duration=dur,
                                reduce=red_full_sine, reduce_args={'t_start': t0}))
    res = _jobs(ctx, jobs, 'full car')
    keys6 = ('rms_cg_acc', 'max_cg_acc', 'min_cg_acc', 'rms_cg_disp', 'max_cg_disp',
             'min_cg_disp')
    rnd = {'input': {k: res[0]['input'][k] for k in keys6}}
    for i, (name, _) in enumerate(ctrl):
        rnd[name] = {k: res[i][k] for k in keys6}
    bump = {name: res[2 + i] for i, (name, _) in enumerate(ctrl)}
    nf = len(freqs)
    curves: dict[str, dict[str, dict[str, list[float]]]] = {}
    i0 = 4
    for sname, _ in sweeps:
        curves[sname] = {}
        for name, _ in ctrl:
            rs = res[i0:i0 + nf]
            i0 += nf
            curves[sname][name] = {k: [r[k] for r in rs] for k in rs[0]}
    rows = []
    for sname in curves:
        for name, c in curves[sname].items():
            for j, f in enumerate(freqs):
                rows.append([sname, name, f] + [c[k][j] for k in c])
    ck = list(next(iter(curves['roll'].values())))
    files = [_write_csv(os.path.join(ctx.out, 'full_car_sine_sweeps.csv'),
                        ['input', 'controller', 'freq_hz'] + [f'rms_{k}' for k in ck], rows)]
    trows = [['random', name] + [e[k] for k in keys6] for name, e in rnd.items()]
    trows += [['bump', name] + [e[k] for k in ('rr_max_acc', 'rr_min_acc', 'rl_max_acc',
                                             'rl_min_acc')] for name, e in bump.items()]
    files.append(_write_csv(os.path.join(ctx.out, 'full_car_tables.csv'),
                            ['test', 'controller', 'c1', 'c2', 'c3', 'c4', 'c5', 'c6'], trows))
    files.append(_curves_png(
        os.path.join(ctx.out, 'fig7_1-4_road_following.png'),
        'Road-following 2 cm sine, 50 km/h: RMS responses (figs 7.1-7.4)',
        [('cg_acc', 'CG acceleration [m/s$^2$]'), ('cg_disp', 'CG displacement [m]'),
         ('pitch', 'pitch [rad]'), ('rr_tyre_force', 'RR dynamic tyre force [N]')],
        freqs, curves['road_following']))
    files.append(_curves_png(
        os.path.join(ctx.out, 'fig7_5-8_roll.png'),
        'Pure roll 2 cm sine: RMS responses (figs 7.5-7.8)',
        [('roll', 'roll [rad]'), ('rr_acc', 'RR corner acceleration [m/s$^2$]'),
         ('rr_ws', 'RR working space [m]'), ('rr_tyre_force', 'RR dynamic tyre force [N]')],
        freqs, curves['roll']))
    t1 = _table('Table 7.1: RMS and peak CG acceleration and displacement, random input 50 km/h',
                ['controller', 'RMS acc [m/s2]', 'max [m/s2]', 'min [m/s2]', 'RMS disp [cm]',
                 'max [cm]', 'min [cm]'],
                [[n, _f(e['rms_cg_acc']), _f(e['max_cg_acc']), _f(e['min_cg_acc']),
                  _f(100 * e['rms_cg_disp'], 2), _f(100 * e['max_cg_disp'], 2),
                  _f(100 * e['min_cg_disp'], 2)] for n, e in rnd.items()])
    t2 = _table('Table 7.2: peak acceleration for the bump under the rear-right wheel (20 km/h)',
                ['controller', 'max peak [m/s2]', 'min peak [m/s2]'],
                [[f'{n} (right)', _f(e['rr_max_acc']), _f(e['rr_min_acc'])]
                 for n, e in bump.items()]
                + [[f'{n} (left)', _f(e['rl_max_acc']), _f(e['rl_min_acc'])]
                   for n, e in bump.items()])
    t3 = _table('Road-following sine (2 cm): RMS CG acceleration [m/s2]',
                ['f [Hz]', 'passive', 'semi_active'],
                [[f'{f:g}', _f(curves['road_following']['passive']['cg_acc'][j]),
                  _f(curves['road_following']['semi_active']['cg_acc'][j])]
                 for j, f in enumerate(freqs)])
    t4 = _table('Roll sine (2 cm): RMS roll angle [mrad]', ['f [Hz]', 'passive', 'semi_active'],
                [[f'{f:g}', _f(1e3 * curves['roll']['passive']['roll'][j], 2),
                  _f(1e3 * curves['roll']['semi_active']['roll'][j], 2)]
                 for j, f in enumerate(freqs)])
    ctx.text.write(t1 + '\n' + t2 + '\n' + t3 + '\n' + t4)
    return {'random': rnd, 'bump': bump}


# ============================================================================ pilot rig
def _pilot_overrides(amp: float, f: float, b: float | None) -> dict[str, Any]:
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
    return ov


def _pilot_job(f: float, b: float | None, settle: float, periods: int, win: float) -> Job:
    dur, t0 = sine_timing(f, settle, periods, win)
    return Job('quarter_car_random_50', 'passive' if b is None else None,
               _pilot_overrides(PILOT_AMPLITUDE, f, b), duration=dur,
               reduce=red_transmissibility, reduce_args={'freq': f, 't_start': t0})


def study_pilot_rig(ctx: Ctx) -> dict[str, Any]:
    """§5.4: 1-DOF pilot rig, balance logic vs passive up to 3.2 Hz, and the b sweep."""
    if ctx.quick:
        freqs = [1.5, 3.0]
        bs = [1.0, 2.5]
        settle, periods, win = 0.5, 2, 0.5
    else:
        freqs = [0.5, 0.75, 1.0, 1.2, 1.35, 1.5, 1.75, 2.0, 2.25, 2.5, 2.75, 3.0, 3.2]
        bs = [0.0, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 4.0, 5.0]
        settle, periods, win = 4.0, 4, 3.0
    b_nom = 2.5
    jobs = [_pilot_job(f, None, settle, periods, win) for f in freqs]
    jobs += [_pilot_job(f, b_nom, settle, periods, win) for f in freqs]
    jobs += [_pilot_job(1.5, b, settle, periods, win) for b in bs]
    jobs.append(_pilot_job(1.5, None, settle, periods, win))
    res = _jobs(ctx, jobs, 'pilot rig')
    nf = len(freqs)
    passive = [r['acc'] for r in res[:nf]]
    bl = [r['acc'] for r in res[nf:2 * nf]]
    ratio_b = [r['acc'] for r in res[2 * nf:2 * nf + len(bs)]]
    passive_15 = res[-1]['acc']
    rows = [['passive', f, a] for f, a in zip(freqs, passive)]
    rows += [[f'balance_logic b={b_nom:g}', f, a] for f, a in zip(freqs, bl)]
    rows += [[f'b={b:g} at 1.5 Hz', 1.5, a] for b, a in zip(bs, ratio_b)]
    _write_csv(os.path.join(ctx.out, 'pilot_rig.csv'), ['case', 'freq_hz', 'acc_ratio'], rows)
    from fd_bringup.analysis import plots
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
    t1 = _table(f'Pilot rig: RMS acceleration transmissibility ({PILOT_AMPLITUDE * 1e3:g} mm '
                'shaker sine)', ['f [Hz]', 'passive', f'balance logic b={b_nom:g}'],
                [[f'{f:g}', _f(p), _f(c)] for f, p, c in zip(freqs, passive, bl)])
    t2 = _table(f'Pilot rig: acceleration ratio at 1.5 Hz against b (passive {passive_15:.3f})',
                ['b', 'ratio'], [[f'{b:g}', _f(r)] for b, r in zip(bs, ratio_b)])
    ctx.text.write(t1 + '\n' + t2)
    return {'freq_hz': freqs, 'passive': passive, 'balance_logic': bl,
            'b_sweep': {'b': bs, 'ratio_at_1p5hz': ratio_b}}


# ============================================================================ drive response
def _bode_case(item: tuple[float, bool, list[float], int]) -> dict[str, Any]:
    from fd_drive.response import bench_params, frequency_response
    bar, quick, freqs, cycles = item
    p = bench_params(bar * 1e5)
    r = frequency_response(p, freqs, 0.0, 0.03, cycles=cycles,
                           settle=0.1 if quick else 0.3)
    return {'freq_hz': [float(v) for v in r['freq']], 'gain_pa_per_a': r['gain'].tolist(),
            'gain_db': r['gain_db'].tolist(), 'phase_deg': r['phase'].tolist(),
            'bandwidth_hz': float(r['bandwidth']), 'pa0_pa': float(r['pa0'])}


def study_drive_response(ctx: Ctx) -> dict[str, Any]:
    """Figure 4.8 (static pressure gain) and figures 6.13-6.17 (current -> pressure Bode)."""
    from fd_drive.core import DriveParams, static_pressure, static_supply_pressure
    from fd_drive.response import bench_params
    n = 21 if ctx.quick else 101
    cur = np.linspace(-1.0, 1.0, n)
    cases = {'appendix_d_60bar': DriveParams(),
             'appendix_d_60bar_no_leakage': DriveParams(leakage=False),
             'bench_10bar': bench_params(1e6), 'bench_60bar': bench_params(6e6)}
    static: dict[str, Any] = {'current_a': cur.tolist()}
    rows = []
    for name, p in cases.items():
        z = p.kz * cur
        ps = np.asarray(static_supply_pressure(z, p), dtype=float)
        pa = np.asarray(static_pressure(z, p), dtype=float)
        static[name] = {'pressure_pa': pa.tolist(), 'supply_pa': ps.tolist(),
                        'normal_force_n': (p.pad_area * np.maximum(pa, 0.0)).tolist()}
        rows += [[name, float(i), float(a), float(s)] for i, a, s in zip(cur, pa, ps)]
    files = [_write_csv(os.path.join(ctx.out, 'static_gain.csv'),
                        ['case', 'current_a', 'pressure_pa', 'supply_pa'], rows)]
    fig, (ax,) = figure(1, 1, (6.5, 4.0))
    for name in cases:
        ax.plot(cur, np.asarray(static[name]['pressure_pa']) / 1e5, label=name)
    ax.set_xlabel('drive current [A]')
    ax.set_ylabel('static actuator pressure [bar]')
    ax.set_title('Static pressure gain (fig. 4.8)')
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize='small')
    path = os.path.join(ctx.out, 'fig4_8_static_gain.png')
    fig.savefig(path, dpi=110)
    files.append(path)
    if ctx.quick:
        freqs = [1.0, 5.0, 30.0]
        cycles = 2
    else:
        freqs = np.logspace(math.log10(0.5), math.log10(200.0), 25).tolist()
        cycles = 4
    bars = [10.0, 60.0]
    res = map_parallel(_bode_case, [(b, ctx.quick, freqs, cycles) for b in bars], ctx.jobs,
                       progress=ctx.progress, label='drive response', scheduler=ctx.scheduler)
    bode = {f'{b:g}bar': r for b, r in zip(bars, res)}
    rows = [[k, f, g, gd, ph] for k, r in bode.items()
            for f, g, gd, ph in zip(r['freq_hz'], r['gain_pa_per_a'], r['gain_db'],
                                    r['phase_deg'])]
    files.append(_write_csv(os.path.join(ctx.out, 'bode.csv'),
                            ['supply', 'freq_hz', 'gain_pa_per_a', 'gain_db', 'phase_deg'], rows))
    fig, axes = figure(2, 1, (6.5, 6.0))
    for k, r in bode.items():
        axes[0].semilogx(r['freq_hz'], r['gain_db'], marker='.',
                         label=f'{k} (-3 dB {r["bandwidth_hz"]:.1f} Hz)')
        axes[1].semilogx(r['freq_hz'], r['phase_deg'], marker='.', label=k)
    axes[0].axhline(-3.0, color='0.6', ls='--', lw=0.8)
    axes[0].set_ylabel('|PA/i| [dB re low f]')
    axes[1].set_ylabel('phase [deg]')
    axes[1].set_xlabel('frequency [Hz]')
    axes[0].set_title('Current -> actuator pressure, bench set (dissolving air; figs 6.13-6.17)')
    for ax in axes:
        ax.grid(True, which='both', alpha=0.3)
        ax.legend(fontsize='small')
    path = os.path.join(ctx.out, 'fig6_13-17_bode.png')
    fig.savefig(path, dpi=110)
    files.append(path)
    pick = [0, n // 4, n // 2, 3 * n // 4, n - 1]
    t1 = _table('Static actuator pressure [bar] against drive current (fig. 4.8)',
                ['case'] + [f'i={cur[i]:+.2f} A' for i in pick],
                [[name] + [_f(static[name]['pressure_pa'][i] / 1e5, 2) for i in pick]
                 for name in cases])
    t2 = _table('Current -> pressure response (bench set, bias 0 A, 0.03 A sine)',
                ['supply', 'PA0 [bar]', '-3 dB bandwidth [Hz]'],
                [[k, _f(r['pa0_pa'] / 1e5, 2), _f(r['bandwidth_hz'], 2)] for k, r in bode.items()])
    ctx.text.write(t1 + '\n' + t2)
    return {'static': static, 'bode': bode,
            'files': [os.path.basename(p) for p in files]}


# ============================================================================ tuning
def _terms(run: Mapping[str, Any], t_start: float) -> tuple[np.ndarray, ...]:
    """(t, x1, x2, z0, x1_ddot) of a quarter-car run over t >= t_start."""
    m = from_time(run['t'], t_start)
    q = np.asarray(run['q'])
    return (np.asarray(run['t'])[m], q[m, 0], q[m, 1], np.asarray(run['road'])[m, RR],
            np.asarray(run['cg_acc'])[m])


def performance_terms(run: Mapping[str, Any], t_start: float) -> tuple[float, float, float]:
    """The three integrals of J (eq 5.9) with unit weights: tyre deflection squared
    [m^2 s], working space to the fourth [m^4 s], body acceleration squared [m^2/s^3]."""
    from scipy.integrate import trapezoid
    t, x1, x2, z0, acc = _terms(run, t_start)
    return (float(trapezoid((x2 - z0) ** 2, t)), float(trapezoid((x1 - x2) ** 4, t)),
            float(trapezoid(acc ** 2, t)))


def _tune_case(item: dict[str, Any]) -> dict[str, Any]:
    """One optimisation of J(b, z1, z2) for one road and mu (runs in a worker)."""
    from scipy.optimize import minimize

    from fd_bringup.analysis.metrics import performance_index
    scn, dur, t0, mu, maxfev = (item['scenario'], item['duration'], item['t_start'],
                                item['mu'], item['maxfev'])
    drive = {'drive': {'mu': mu}}
    passive = batch.simulate(batch.load(scn, 'passive', duration=dur))
    i_ty, i_ws, i_acc = performance_terms(passive, t0)
    # weights: each term of the passive run equals its acceleration term (J_passive = 3 I_acc)
    alpha_w = math.sqrt(i_acc / i_ty)
    beta_w = (i_acc / i_ws) ** 0.25
    j_pass = 3.0 * i_acc
    evals: list[tuple[float, float, float, float]] = []

    def j_of(x: np.ndarray) -> float:
        b, z1, z2 = (float(v) for v in np.clip(x, [0.0, 0.0, 0.0], [6.0, 1.0, 1.0]))
        run = batch.simulate(batch.load(
            scn, None, {**drive, 'controller': {'b': b, 'z1': z1, 'z2': z2}}, duration=dur))
        t, x1, x2, z0, acc = _terms(run, t0)
        j = performance_index(t, x1, x2, z0, acc, alpha_w=alpha_w, beta_w=beta_w) / j_pass
        evals.append((b, z1, z2, j))
        return j

    x0 = np.array([2.5, 0.0, 0.0])
    j_bench = j_of(x0)
    simplex = np.array([x0, [3.5, 0.0, 0.0], [2.5, 0.2, 0.0], [2.5, 0.0, 0.2]])
    res = minimize(j_of, x0, method='Nelder-Mead',
                   bounds=[(0.0, 6.0), (0.0, 1.0), (0.0, 1.0)],
                   options={'maxfev': maxfev, 'initial_simplex': simplex, 'xatol': 0.02,
                            'fatol': 1e-4})
    best = min(evals, key=lambda e: e[3])
    return {'road': item['road'], 'mu': mu, 'b': best[0], 'z1': best[1], 'z2': best[2],
            'J_rel': best[3], 'J_rel_benchmark': j_bench, 'evaluations': len(evals),
            'alpha_w': alpha_w, 'beta_w': beta_w, 'J_passive': j_pass,
            'converged': bool(res.success)}


def study_controller_tuning(ctx: Ctx) -> dict[str, Any]:
    """Minimise J(b, z1, z2) (eq 5.9) with Nelder-Mead on the quarter car, per road and mu."""
    if ctx.quick:
        roads = {'pseudo_random': ('quarter_car_random_50', 1.0, 0.25)}
        mus = (0.3, 0.5)
        maxfev = 5
    else:
        roads = {'pseudo_random': ('quarter_car_random_50', 5.0, 1.0),
                 'bump': ('quarter_car_bump_20', 2.0, 0.0)}
        mus = MU_VALUES
        maxfev = 36
    items = [{'road': road, 'scenario': s, 'duration': d, 't_start': t0, 'mu': mu,
              'maxfev': maxfev} for road, (s, d, t0) in roads.items() for mu in mus]
    res = map_parallel(_tune_case, items, ctx.jobs, progress=ctx.progress,
                       label='controller tuning', scheduler=ctx.scheduler)
    rows = [[r['road'], r['mu'], r['b'], r['z1'], r['z2'], r['J_rel'], r['J_rel_benchmark'],
             r['evaluations']] for r in res]
    _write_csv(os.path.join(ctx.out, 'controller_tuning.csv'),
               ['road', 'mu', 'b', 'z1', 'z2', 'J_over_J_passive', 'J_benchmark_over_J_passive',
                'evaluations'], rows)
    ctx.text.write(_table(
        'Optimum of J(b, z1, z2) (eq 5.9), quarter car; J relative to the passive car '
        '(weights make the three passive terms equal)',
        ['road', 'mu', 'b', 'z1', 'z2', 'J/J_passive', 'J(2.5,0,0)/J_passive', 'evals'],
        [[r['road'], f'{r["mu"]:g}', _f(r['b'], 2), _f(r['z1'], 3), _f(r['z2'], 3),
          _f(r['J_rel']), _f(r['J_rel_benchmark']), str(r['evaluations'])] for r in res]))
    out: dict[str, Any] = {}
    for r in res:
        out.setdefault(r['road'], {})[f'{r["mu"]:g}'] = {
            k: r[k] for k in ('b', 'z1', 'z2', 'J_rel', 'J_rel_benchmark', 'evaluations',
                              'alpha_w', 'beta_w', 'converged')}
    return out


# ============================================================================ CLI
STUDIES: dict[str, tuple[Callable[[Ctx], dict[str, Any]], str]] = {
    'thesis-quarter-car': (study_quarter_car, 'Tables 5.1-5.3: quarter car, random road and '
                           'bump, passive and the four b=2.5 benchmarks'),
    'thesis-transmissibility': (study_transmissibility, 'Figures 5.1-5.6: RMS transmissibility '
                                '1-5 Hz, controllers and mu = 0.3/0.4/0.5'),
    'thesis-full-car': (study_full_car, 'Tables 7.1-7.2, figures 7.1-7.8: 7-DOF car, '
                        'multivariable balance logic against passive'),
    'pilot-rig': (study_pilot_rig, '§5.4: 1-DOF pilot rig, balance logic up to 3.2 Hz and the '
                  'b sweep at 1.5 Hz'),
    'drive-response': (study_drive_response, 'Figure 4.8 static pressure gain and figures '
                       '6.13-6.17 current -> pressure Bode plots'),
    'controller-tuning': (study_controller_tuning, 'Minimise J(b, z1, z2) (eq 5.9) with '
                          'scipy.optimize per road and mu'),
}


def _lazy(module: str, name: str) -> Callable[[Ctx], dict[str, Any]]:
    """A study defined in another module (imported when it runs; those modules import this
    one)."""
    def run(ctx: Ctx) -> dict[str, Any]:
        import importlib
        return getattr(importlib.import_module(module), name)(ctx)
    run.__name__ = name
    return run


STUDIES.update({
    'thesis-four-poster': (_lazy('fd_bringup.studies.thesis', 'study_four_poster'),
                           'Chapter 3, figs 3.4-3.16: passive four-poster tests of the 7-DOF '
                           'car (single wheel 1-22 Hz, bounce, pitch, roll, 3/5/7 mm, c)'),
    'thesis-sliding-mode': (_lazy('fd_bringup.studies.thesis', 'study_sliding_mode'),
                            'Chapter 4, figs 4.11-4.30: sliding-mode control, 1-DOF and 2-DOF, '
                            'force tracking, Lyapunov switching'),
    'thesis-car-tests': (_lazy('fd_bringup.studies.thesis', 'study_car_tests'),
                         'Chapter 6, figs 6.13-6.45: RR wheel 7 mm car tests, controllers, dry '
                         'vs lubricated, sensitivities, white noise, offset bump'),
    'pilot-rig-lockup': (_lazy('fd_bringup.studies.thesis', 'study_pilot_lockup'),
                         '§5.4: lock-up of the pilot-rig mass by stiction, b sweep with and '
                         'without stiction (seven-parameter law)'),
    'pilot-rig-transient': (_lazy('fd_bringup.studies.thesis', 'study_pilot_transient'),
                            'Figure 5.22: controlled transient of the pilot rig against the '
                            'passive one'),
    'thesis-power': (_lazy('fd_bringup.studies.thesis', 'study_power'),
                     '§5.2, eqs 5.10-5.11: pump power per damper and the valve dissipation '
                     'against the underlap (drive core)'),
    'thesis-time-histories': (_lazy('fd_bringup.studies.time_histories', 'study_time_histories'),
                              'Figures 5.7-5.10, 5.13-5.16, 7.9-7.12: time trends and their '
                              'smoothness (Fn rate, jerk index, >5 Hz share)'),
    'thesis': (_lazy('fd_bringup.studies.thesis_report', 'study_thesis'),
               'every thesis study (chapters 3-7) and thesis-report.md: each table and figure '
               'of chapters 3-7 with the thesis finding and whether it holds'),
    'monte-carlo': (_lazy('fd_bringup.studies.monte_carlo', 'study_monte_carlo'),
                    'rank passive, the four benchmarks, skyhook, groundhook and the '
                    'multivariable law over N random ISO 8608 roads, speeds, mu and seeds '
                    '(mean, 95 % CI, share of wins); --n --seed --duration'),
})


def run_study(name: str, *, out: str | None = None, jobs: int | None = None,
              quick: bool = False, progress: bool = True,
              text: TextIO | None = None,
              overrides: Mapping[str, Mapping[str, Any]] | None = None,
              scheduler: str | None = None,
              options: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """Run one study; returns its JSON object (tables written to ``text``).

    ``overrides`` (``{section: {param: value}}``) are added to every batch job of the
    studies that run scenarios (quarter car, transmissibility, full car, pilot rig), e.g.
    ``{'drive': {'friction_memory': 'velocity_sign'}}`` to run one under the other
    frictional-memory reading; the keys of the result do not change. ``scheduler`` is
    the address of an existing Dask scheduler for the sweeps (default: a local cluster of
    ``jobs`` processes). ``options`` are study-specific settings (``monte-carlo``: ``n``,
    ``seed``, ``duration``).
    """
    if name not in STUDIES:
        raise batch.BatchError(f'unknown study {name!r} (studies: {", ".join(STUDIES)})')
    out_dir = out or os.path.join('runs', f'study-{name}')
    os.makedirs(out_dir, exist_ok=True)
    ctx = Ctx(out=out_dir, jobs=jobs, quick=quick, progress=progress,
              text=sys.stdout if text is None else text, overrides=overrides,
              scheduler=scheduler, options=dict(options or {}))
    result = STUDIES[name][0](ctx)
    from fd_bringup.analysis.report import _jsonable
    clean = _jsonable(result)
    with open(os.path.join(out_dir, f'{name}.json'), 'w') as fh:
        json.dump(clean, fh, indent=1, allow_nan=False)
    return clean


def main(argv: list[str]) -> int:
    from fd_bringup.cli import parser
    ap = parser('study', 'Reproduce a thesis study with the batch engine.\n\nstudies:\n'
                + '\n'.join(f'  {k:24s} {d}' for k, (_, d) in STUDIES.items()))
    ap.add_argument('name', nargs='?', help='study name (see --list)')
    ap.add_argument('--list', action='store_true', help='list the studies and exit')
    ap.add_argument('--json', action='store_true',
                    help='print one JSON object on stdout (tables go to stderr)')
    ap.add_argument('--out', default=None, help='output folder (default runs/study-NAME)')
    ap.add_argument('--jobs', type=int, default=None,
                    help='worker processes (default: all CPUs)')
    ap.add_argument('--scheduler', default=None, metavar='tcp://HOST:8786',
                    help='run the sweeps on an existing Dask cluster (default: a local '
                         'cluster of --jobs processes)')
    ap.add_argument('--quick', action='store_true', help='short variant (for tests)')
    ap.add_argument('--n', type=int, default=None,
                    help='monte-carlo: number of random cases')
    ap.add_argument('--seed', type=int, default=None,
                    help='monte-carlo: seed of the case generator')
    ap.add_argument('--duration', type=float, default=None,
                    help='monte-carlo: simulated time of each run [s]')
    ap.add_argument('--no-progress', action='store_true', help='no progress bar')
    ap.add_argument('--set', action='append', default=[], metavar='SECTION.PARAM=VALUE',
                    help='parameter override for every run of the study (repeatable), e.g. '
                         'drive.friction_memory=velocity_sign or controller.signal_chain=thesis')
    a = ap.parse_args(argv)
    if a.list or not a.name:
        for k, (_, d) in STUDIES.items():
            print(f'{k:24s} {d}')
        return 0 if a.list else 2
    text = sys.stderr if a.json else sys.stdout
    opts = {k: v for k, v in (('n', a.n), ('seed', a.seed), ('duration', a.duration))
            if v is not None}
    res = run_study(a.name, out=a.out, jobs=a.jobs, quick=a.quick,
                    progress=not a.no_progress, text=text, overrides=parse_set(a.set),
                    scheduler=a.scheduler, options=opts)
    out_dir = a.out or os.path.join('runs', f'study-{a.name}')
    print(f'study {a.name}: results in {out_dir}', file=sys.stderr)
    if a.json:
        print(json.dumps(res, allow_nan=False))
    return 0


if __name__ == '__main__':
    raise SystemExit(main(sys.argv[1:]))
