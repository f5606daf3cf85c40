"""Chapter 5 quarter-car studies: ``thesis-quarter-car`` (tables 5.1-5.3),
``thesis-transmissibility`` (figures 5.1-5.6) and ``controller-tuning`` (J(b, z1, z2),
eq 5.9), with their reductions.

No rclpy here; SI units in every JSON value and CSV column (the printed tables use cm where
the thesis does).
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from typing import Any

import numpy as np
from scipy.integrate import trapezoid
from scipy.optimize import minimize

from fd_bringup.analysis import plots
from fd_bringup.analysis.metrics import from_time, performance_index, rms
from fd_bringup.batch import engine as batch
from fd_bringup.batch.sweep import Job, map_parallel
from fd_bringup.studies.common import RR, Ctx, fmt, run_batch, sine_timing, stats, table, write_csv

#: Amplitude of the quarter-car transmissibility sines [m]. The thesis's figure captions
#: with the value are lost; 2 cm is the amplitude of its chapter-7 sine inputs. With
#: balance logic (Fn proportional to |x|) the response is amplitude-independent except for
#: the drive's pressure floor and ceiling, which weigh less at larger amplitudes.
SWEEP_AMPLITUDE = 0.02

#: The drive and signal chain of the thesis's chapter-5 simulations, applied to every
#: controlled run of thesis-quarter-car, thesis-transmissibility and the quarter-car traces
#: of thesis-time-histories (the passive runs have no pad). Chapter 5 simulates the chapter-4
#: model ("plotted with Simulink", §5.3; "the simulation circuit uses a 3-way 3-position
#: valve", §5.4), so it takes chapter 4's drive (sliding_mode.CH4_DRIVE), not its relay
#: chain:
#:
#: * no back-pressure floor (``drive.leakage`` false): §5.3 describes the off state of figs
#:   5.7-5.9 as Fn set to zero and singles out fig 5.10 because its "control force is never
#:   set to zero"; the ~2 bar back-pressure enters the thesis only with the measured
#:   pressure gain of the car's valve (§6.2, fig 6.5). With the leakage law the ~145 N floor
#:   stays on and masks the z2 term (2 z2 w1 M1 |x'| is about 110-170 N at 2 cm).
#: * the demand map stays the project's inverse static map (pressure proportional to the
#:   demand): the switched state feedback laws use "the linear range of the pressure gain
#:   characteristic of the valve" (§2.5.5; §5.1 "the valve mainly works in the linear zone
#:   of its characteristic"). The thesis chain's linear map across the whole rated drive
#:   (``controller.signal_chain`` thesis, used for the chapter-4 relays, which "switch
#:   between +-Vmax") puts the small z-term demands in the flat zone of eq 4.30 near z = -u,
#:   where they give almost no pressure; its results are the alternative reading of the
#:   rows (STUDIES.md, thesis-transmissibility).
CH5_DRIVE: dict[str, Any] = {'leakage': False}
CH5_CONTROLLER: dict[str, Any] = {}


def ch5_overrides(variant: str | None, ov: Mapping[str, Any] | None = None
                  ) -> dict[str, Any]:
    """``ov`` (``{section: {param: value}}``) with the chapter-5 set-up (CH5_DRIVE,
    CH5_CONTROLLER) added under a controlled ``variant`` (not ``'passive'``); ``ov``'s own
    values win."""
    out: dict[str, Any] = {k: dict(v) for k, v in (ov or {}).items()}
    if variant != 'passive':
        out['drive'] = {**CH5_DRIVE, **out.get('drive', {})}
        ctrl = {**CH5_CONTROLLER, **out.get('controller', {})}
        if ctrl:
            out['controller'] = ctrl
    return out


QC_CONTROLLERS = (('passive', 'passive'), ('b=2.5,z1=0,z2=0', None),
                  ('b=2.5,z1=0.2,z2=0', 'z1'), ('b=2.5,z1=0,z2=0.2', 'z2'),
                  ('b=2.5,z1=0.2,z2=0.2', 'z1z2'))
MU_VALUES = (0.3, 0.4, 0.5)


# ============================================================================ reductions

# Module-level so that spawn workers can import them ('fd_bringup.studies.quarter_car:<name>').
def red_quarter(run: Mapping[str, Any], t_start: float = 0.0, corner: int = RR
                ) -> dict[str, Any]:
    """Quarter-car table entry: body acceleration and working space (and the road input)."""
    m = from_time(run['t'], t_start)
    out = stats(run['cg_acc'][m], 'acc')
    out.update(stats(run['working_space'][m, corner], 'ws'))
    out['input'] = stats(run['road'][m, corner], 'ws')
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
            jobs.append(Job(scn, variant, ch5_overrides(variant), duration=dur,
                            reduce=red_quarter, reduce_args={'t_start': t0}))
            keys.append((road, label))
    res = run_batch(ctx, jobs, 'quarter car')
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
    write_csv(os.path.join(ctx.out, 'quarter_car_tables.csv'),
              ['road', 'controller', 'rms_acc_m_s2', 'max_acc_m_s2', 'min_acc_m_s2',
               'rms_ws_m', 'max_ws_m', 'min_ws_m'], rows)
    pr, bu = out['pseudo_random'], out['bump']
    names = [lab for lab, _ in QC_CONTROLLERS]
    t1 = table('Table 5.1: RMS and peak acceleration for a pseudo-random input (50 km/h)',
               ['controller', 'RMS acc [m/s2]', 'max peak [m/s2]', 'min peak [m/s2]'],
               [[n, fmt(pr[n]['rms_acc']), fmt(pr[n]['max_acc']), fmt(pr[n]['min_acc'])]
                for n in names])
    t2 = table('Table 5.2: RMS and peak working space for a pseudo-random input',
               ['controller', 'RMS ws [cm]', 'max peak [cm]', 'min peak [cm]'],
               [['input', fmt(100 * pr['input']['rms_ws'], 2), fmt(100 * pr['input']['max_ws'], 2),
                 fmt(100 * pr['input']['min_ws'], 2)]]
               + [[n, fmt(100 * pr[n]['rms_ws'], 2), fmt(100 * pr[n]['max_ws'], 2),
                   fmt(100 * pr[n]['min_ws'], 2)] for n in names])
    t3 = table('Table 5.3: peak acceleration for a bump input (5 cm x 0.5 m, 20 km/h)',
               ['controller', 'max peak [m/s2]', 'min peak [m/s2]'],
               [[n, fmt(bu[n]['max_acc']), fmt(bu[n]['min_acc'])] for n in names])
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
    return Job(scenario, variant, ch5_overrides(variant, ov), duration=dur,
               reduce=red_transmissibility,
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
    res = run_batch(ctx, jobs, 'transmissibility')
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
    files = [write_csv(os.path.join(ctx.out, 'transmissibility.csv'),
                       ['case', 'freq_hz', 'acc_ratio', 'ws_ratio', 'tyre_force_ratio'], rows)]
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
        ctx.text.write(table(f'RMS transmissibility of {name} (quarter car, {amp * 100:g} cm)',
                             hdr, [[f'{f:g}'] + [fmt(curves[s][key][j]) for s in ctrl_sets]
                                   for j, f in enumerate(freqs)]) + '\n')
    ctx.text.write(table('RMS acceleration transmissibility, b=2.5 z1=z2=0, mu sensitivity',
                         ['f [Hz]'] + mu_sets,
                         [[f'{f:g}'] + [fmt(curves[s]['acc'][j]) for s in mu_sets]
                          for j, f in enumerate(freqs)]))
    return {'amplitude_m': amp, 'freq_hz': freqs,
            'controllers': {s: curves[s] for s in ctrl_sets},
            'mu': {f'{mu:g}': curves[f'mu={mu:g}'] for mu in MU_VALUES},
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
    t, x1, x2, z0, acc = _terms(run, t_start)
    return (float(trapezoid((x2 - z0) ** 2, t)), float(trapezoid((x1 - x2) ** 4, t)),
            float(trapezoid(acc ** 2, t)))


def _tune_case(item: dict[str, Any]) -> dict[str, Any]:
    """One optimisation of J(b, z1, z2) for one road and mu (runs in a worker)."""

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
    write_csv(os.path.join(ctx.out, 'controller_tuning.csv'),
              ['road', 'mu', 'b', 'z1', 'z2', 'J_over_J_passive', 'J_benchmark_over_J_passive',
               'evaluations'], rows)
    ctx.text.write(table(
        'Optimum of J(b, z1, z2) (eq 5.9), quarter car; J relative to the passive car '
        '(weights make the three passive terms equal)',
        ['road', 'mu', 'b', 'z1', 'z2', 'J/J_passive', 'J(2.5,0,0)/J_passive', 'evals'],
        [[r['road'], f'{r["mu"]:g}', fmt(r['b'], 2), fmt(r['z1'], 3), fmt(r['z2'], 3),
          fmt(r['J_rel']), fmt(r['J_rel_benchmark']), str(r['evaluations'])] for r in res]))
    out: dict[str, Any] = {}
    for r in res:
        out.setdefault(r['road'], {})[f'{r["mu"]:g}'] = {
            k: r[k] for k in ('b', 'z1', 'z2', 'J_rel', 'J_rel_benchmark', 'evaluations',
                              'alpha_w', 'beta_w', 'converged')}
    return out
