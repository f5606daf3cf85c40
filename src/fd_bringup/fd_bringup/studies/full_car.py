"""Chapter 7 full-car study: ``thesis-full-car`` (tables 7.1-7.2, figures 7.1-7.8: the 7-DOF
car, multivariable balance logic against passive), with its reductions.

No rclpy here; SI units in every JSON value and CSV column (the printed tables use cm where
the thesis does).
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from typing import Any

import numpy as np
from fd_plant.core.params import FullCarParams

from fd_bringup.analysis.metrics import from_time, rms
from fd_bringup.analysis.plots import figure
from fd_bringup.batch.sweep import Job
from fd_bringup.studies.car_tests import count_oscillations
from fd_bringup.studies.common import (
    RL,
    RR,
    Ctx,
    curves_png,
    fmt,
    run_batch,
    sine_timing,
    stats,
    table,
    write_csv,
)

#: Settling time before the RMS window of the full-car sine sweeps [s] (see study_full_car).
SINE_SETTLE_S = 10.0

#: Table 7.2's passive peaks (model-notes §10): rear-right max/min, rear-left max/min [m/s^2]
TABLE_7_2_PASSIVE = {'rr_max_acc': 14.36, 'rr_min_acc': -15.61, 'rl_max_acc': 10.87,
                     'rl_min_acc': -15.18}

#: The rear-axle map of the passive bump (``axle_map``): axle masses m2 [kg] and axle roll
#: inertias J_beta_ax [kg*m^2] around Appendix D's printed pair (50 kg, 5.343 kg*m^2; 26.7 is
#: m2*E^2/4 of the printed mass, the two rear wheels as point masses at the axle ends).
AXLE_MASSES = (20.0, 25.0, 30.0, 35.0, 40.0, 45.0, 50.0, 55.0, 60.0)
AXLE_INERTIAS = (3.0, 4.0, 5.343, 6.5, 8.0, 10.0, 12.0, 15.0, 20.0, 26.7)


# ============================================================================ reductions
# Module-level so that spawn workers can import them ('fd_bringup.studies.full_car:<name>').
def red_full_random(run: Mapping[str, Any], t_start: float = 0.0) -> dict[str, Any]:
    """Table 7.1 entry: CG acceleration and displacement; the input is the front-left road
    displacement and its acceleration (numerical derivative of the road rate)."""
    m = from_time(run['t'], t_start)
    out = stats(run['cg_acc'][m], 'cg_acc')
    out.update(stats(run['cg_disp'][m], 'cg_disp'))
    t = np.asarray(run['t'])
    acc_in = np.gradient(np.asarray(run['road_rate'])[:, 0], t)
    inp = stats(acc_in[m], 'cg_acc')
    inp.update(stats(run['road'][m, 0], 'cg_disp'))
    out['input'] = inp
    return out


def red_full_bump(run: Mapping[str, Any]) -> dict[str, float]:
    """Table 7.2 entry: rear-right and rear-left corner acceleration peaks, and the number of
    half-oscillations of each trace (§7.7: "the number of oscillations is the same";
    :func:`~fd_bringup.studies.car_tests.count_oscillations`)."""
    a = np.asarray(run['corner_acc'])
    dt = float(np.median(np.diff(np.asarray(run['t']))))
    return {'rr_max_acc': float(a[:, RR].max()), 'rr_min_acc': float(a[:, RR].min()),
            'rl_max_acc': float(a[:, RL].max()), 'rl_min_acc': float(a[:, RL].min()),
            'rr_osc': count_oscillations(a[:, RR], dt), 'rl_osc': count_oscillations(a[:, RL], dt)}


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


def table_7_2_error(peaks: Mapping[str, float]) -> float:
    """Largest relative deviation of the four passive bump peaks from Table 7.2 [-]."""
    return max(abs(float(peaks[k]) / v - 1.0) for k, v in TABLE_7_2_PASSIVE.items())


def _axle_map_png(path: str, masses: list[float], inertias: list[float],
                  err: np.ndarray, printed: tuple[float, float], axle_length: float) -> str:
    """Worst deviation from Table 7.2 over (m2, J_beta_ax), the grid points within 10 %, the
    printed pair and the uniform-rod line J = m2 E^2/12."""
    fig, axes = figure(1, 1, (6.4, 4.6))
    ax = axes[0]
    m, j = np.meshgrid(masses, inertias, indexing='ij')
    pc = ax.pcolormesh(m, j, 100.0 * err, shading='nearest', cmap='viridis_r',
                       vmin=0.0, vmax=max(30.0, float(np.nanmax(100.0 * err))))
    fig.colorbar(pc, ax=ax, label='worst |peak / Table 7.2 - 1| [%]')
    ok = err <= 0.10
    if ok.any():   # grid points, not a contour: the worst of four deviations has kinks
        ax.plot(m[ok], j[ok], 'wo', ms=5, mec='k', label='all four peaks within 10 %')
    mm = np.linspace(min(masses), max(masses), 50)
    ax.plot(mm, mm * axle_length ** 2 / 12.0, 'w--', lw=1.0,
            label='uniform rod of length E: J = m2 E$^2$/12')
    ax.plot(*printed, 'r*', ms=12, label=f'Appendix D: {printed[0]:g} kg, {printed[1]:g} kg m$^2$')
    ax.set_xlim(min(masses), max(masses))
    ax.set_ylim(min(inertias), max(inertias))
    ax.set_xlabel('rear axle mass m2 [kg]')
    ax.set_ylabel('rear axle roll inertia J_beta_ax [kg m$^2$]')
    ax.set_title('Passive bump under the rear-right wheel against Table 7.2\n(the worst of '
                 'the four peaks; grid points, no interpolation)', fontsize='small')
    ax.legend(fontsize='x-small', loc='upper right')
    fig.savefig(path, dpi=110)
    return path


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
        # 10 s before the RMS window: the passive car's bounce mode (zeta ~0.06 at 1.17 Hz,
        # time constant ~2.3 s) decays to ~1 %, so the figs 7.1-7.8 ratios compare steady
        # states (after 3 s the start transient was still ~27 % and tripled the passive
        # 5 Hz CG displacement, where the road-following input hardly excites bounce)
        settle, periods, win = SINE_SETTLE_S, 4, 3.0
    ctrl = (('passive', 'passive'), ('semi_active', None))
    jobs: list[Job] = []
    for _, v in ctrl:
        jobs.append(Job('full_car_random_50', v, duration=rnd_dur, reduce=red_full_random,
                        reduce_args={'t_start': rnd_t0}))
    for _, v in ctrl:
        jobs.append(Job('full_car_bump_rr_20', v, duration=bump_dur, reduce=red_full_bump))
    # §7.4: "an input resembling that applied to the tyres when the vehicle is driven on a
    # straight road" (eq 7.9-7.10: left = right, the rear delayed by T = (a+b)/V; no speed is
    # given for the sine, 50 km/h as the random test), then "a 2-cm sinusoidal pure roll input"
    # (left/right in antiphase); four dampers, a = diag(k1|x1|, k1|x2|, k2|x3|, k2|x4|)
    sweeps = (('road_following', 'full_car_road_sine_2cm'), ('roll', 'full_car_roll_sine_2cm'))
    for _, scn in sweeps:
        for _, v in ctrl:
            for f in freqs:
                dur, t0 = sine_timing(f, settle, periods, win)
                jobs.append(Job(scn, v, {'road': {'frequency': f}}, duration=dur,
                                reduce=red_full_sine, reduce_args={'t_start': t0}))
    # the rear-axle map of the passive bump (Table 7.2): which (m2, J_beta_ax) give the
    # thesis's four peaks; the printed pair does not (STUDIES.md, "Table 7.2")
    masses = [30.0, 50.0] if ctx.quick else list(AXLE_MASSES)
    inertias = [5.343, 10.0] if ctx.quick else list(AXLE_INERTIAS)
    n_main = len(jobs)
    for m2 in masses:
        for jax in inertias:
            jobs.append(Job('full_car_bump_rr_20', 'passive',
                            {'plant': {'full_car': {'m2': m2, 'j_beta_ax': jax}}},
                            duration=bump_dur, reduce=red_full_bump))
    res = run_batch(ctx, jobs, 'full car')
    amap = res[n_main:]
    res = res[:n_main]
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
    files = [write_csv(os.path.join(ctx.out, 'full_car_sine_sweeps.csv'),
                       ['input', 'controller', 'freq_hz'] + [f'rms_{k}' for k in ck], rows)]
    trows = [['random', name] + [e[k] for k in keys6] for name, e in rnd.items()]
    trows += [['bump', name] + [e[k] for k in ('rr_max_acc', 'rr_min_acc', 'rl_max_acc',
                                             'rl_min_acc')] for name, e in bump.items()]
    files.append(write_csv(os.path.join(ctx.out, 'full_car_tables.csv'),
                           ['test', 'controller', 'c1', 'c2', 'c3', 'c4', 'c5', 'c6'], trows))
    files.append(curves_png(
        os.path.join(ctx.out, 'fig7_1-4_road_following.png'),
        'Road-following 2 cm sine, 50 km/h: RMS responses (figs 7.1-7.4)',
        [('cg_acc', 'CG acceleration [m/s$^2$]'), ('cg_disp', 'CG displacement [m]'),
         ('pitch', 'pitch [rad]'), ('rr_tyre_force', 'RR dynamic tyre force [N]')],
        freqs, curves['road_following']))
    files.append(curves_png(
        os.path.join(ctx.out, 'fig7_5-8_roll.png'),
        'Pure roll 2 cm sine: RMS responses (figs 7.5-7.8)',
        [('roll', 'roll [rad]'), ('rr_acc', 'RR corner acceleration [m/s$^2$]'),
         ('rr_ws', 'RR working space [m]'), ('rr_tyre_force', 'RR dynamic tyre force [N]')],
        freqs, curves['roll']))
    t1 = table('Table 7.1: RMS and peak CG acceleration and displacement, random input 50 km/h',
               ['controller', 'RMS acc [m/s2]', 'max [m/s2]', 'min [m/s2]', 'RMS disp [cm]',
                'max [cm]', 'min [cm]'],
               [[n, fmt(e['rms_cg_acc']), fmt(e['max_cg_acc']), fmt(e['min_cg_acc']),
                 fmt(100 * e['rms_cg_disp'], 2), fmt(100 * e['max_cg_disp'], 2),
                 fmt(100 * e['min_cg_disp'], 2)] for n, e in rnd.items()])
    t2 = table('Table 7.2: peak acceleration for the bump under the rear-right wheel (20 km/h)',
               ['controller', 'max peak [m/s2]', 'min peak [m/s2]'],
               [[f'{n} (right)', fmt(e['rr_max_acc']), fmt(e['rr_min_acc'])]
                for n, e in bump.items()]
               + [[f'{n} (left)', fmt(e['rl_max_acc']), fmt(e['rl_min_acc'])]
                  for n, e in bump.items()])
    t3 = table('Road-following sine (2 cm): RMS CG acceleration [m/s2]',
               ['f [Hz]', 'passive', 'semi_active'],
               [[f'{f:g}', fmt(curves['road_following']['passive']['cg_acc'][j]),
                 fmt(curves['road_following']['semi_active']['cg_acc'][j])]
                for j, f in enumerate(freqs)])
    t4 = table('Roll sine (2 cm): RMS roll angle [mrad]', ['f [Hz]', 'passive', 'semi_active'],
               [[f'{f:g}', fmt(1e3 * curves['roll']['passive']['roll'][j], 2),
                 fmt(1e3 * curves['roll']['semi_active']['roll'][j], 2)]
                for j, f in enumerate(freqs)])
    err = np.array([table_7_2_error(r) for r in amap]).reshape(len(masses), len(inertias))
    fc = FullCarParams()
    printed = (float(fc.m2), float(fc.j_beta_ax))
    files.append(write_csv(
        os.path.join(ctx.out, 'fig7_15_axle_map.csv'),
        ['m2_kg', 'j_beta_ax_kg_m2', 'rr_max_acc', 'rr_min_acc', 'rl_max_acc', 'rl_min_acc',
         'worst_error'],
        [[m2, jax] + [amap[i * len(inertias) + k][q] for q in TABLE_7_2_PASSIVE]
         + [float(err[i, k])] for i, m2 in enumerate(masses)
         for k, jax in enumerate(inertias)]))
    files.append(_axle_map_png(os.path.join(ctx.out, 'fig7_15_axle_map.png'), masses,
                               inertias, err, printed, float(fc.track_rear)))
    within = [[m2, jax] for i, m2 in enumerate(masses) for k, jax in enumerate(inertias)
              if err[i, k] <= 0.10]
    t5 = table('Table 7.2 passive peaks against the rear axle: worst deviation [%] '
               '(rows m2 [kg], columns J_beta_ax [kg m2])',
               ['m2 \\ J'] + [f'{j:g}' for j in inertias],
               [[f'{m2:g}'] + [fmt(100.0 * err[i, k], 1) for k in range(len(inertias))]
                for i, m2 in enumerate(masses)])
    ctx.text.write(t1 + '\n' + t2 + '\n' + t3 + '\n' + t4 + '\n' + t5)
    return {'random': rnd, 'bump': bump,
            'axle_map': {'m2': masses, 'j_beta_ax': inertias,
                         'worst_error': err.tolist(), 'within_10_percent': within,
                         'printed': list(printed), 'targets': dict(TABLE_7_2_PASSIVE)}}
