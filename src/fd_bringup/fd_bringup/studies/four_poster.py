"""Chapter 3: ``thesis-four-poster``, the passive four-poster tests of the 7-DOF car (figs
3.4-3.16), and the car-rig machinery the chapter 6 car tests (:mod:`fd_bringup.studies.car_tests`)
share: the car scenario, the sine job and its reduction, harmonic content, the grids.

No rclpy here; SI units in every JSON value and CSV column.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from fd_plant.core.models import linear_model, modal_analysis
from fd_plant.core.params import params_from_flat

from fd_bringup.analysis.metrics import from_time, rms
from fd_bringup.batch import engine as batch
from fd_bringup.batch.sweep import Job
from fd_bringup.studies.common import (
    RL,
    RR,
    Ctx,
    curves_png,
    fmt,
    run_batch,
    sine_timing,
    table,
    write_csv,
)

CORNER_INDEX = {'fl': 0, 'fr': 1, 'rl': RL, 'rr': RR}
#: The car-test scenario of chapter 6 (rear-right friction damper, balance logic b = 2.5);
#: its ``passive`` variant is the passively damped car of chapter 3 (c = 400 N s/m).
CAR = 'car_rr_sine_7mm'


# ============================================================================ helpers
def harmonic_content(x: np.ndarray, t: np.ndarray, f: float, n: int = 8) -> float:
    """Total harmonic distortion of ``x`` at fundamental ``f`` [Hz]: the RMS of harmonics 2..n
    over the fundamental's amplitude (least-squares fit of a Fourier series with mean) [-]."""
    w = 2.0 * math.pi * f
    cols = [np.ones_like(t)]
    for k in range(1, n + 1):
        cols += [np.sin(k * w * t), np.cos(k * w * t)]
    a = np.linalg.lstsq(np.column_stack(cols), np.asarray(x, float), rcond=None)[0]
    amp = np.hypot(a[1::2], a[2::2])
    return float(np.sqrt(np.sum(amp[1:] ** 2)) / amp[0]) if amp[0] > 0 else math.inf


def local_maxima(freqs: Sequence[float], y: Sequence[float]) -> list[float]:
    """Frequencies of the interior local maxima of a sampled response curve."""
    y = np.asarray(y, float)
    return [float(freqs[i]) for i in range(1, len(y) - 1) if y[i] > y[i - 1] and y[i] >= y[i + 1]]


def _wheel_acc(run: Mapping[str, Any], c: int) -> np.ndarray:
    return np.gradient(np.asarray(run['unsprung_vel'])[:, c], np.asarray(run['t']))


def model_frequencies(scenario: str = CAR, variant: str | None = 'passive') -> dict[str, Any]:
    """Undamped natural frequencies [Hz] of the scenario's plant (K phi = w^2 M phi), with the
    dominant coordinate of each mode (body z/pitch/roll or a wheel)."""

    flat = batch.load(scenario, variant).nodes['/plant']
    model = str(flat['model'])
    p = params_from_flat(model, flat)
    freqs, modes = modal_analysis(p)
    # coordinates of the 7-DOF model (fd_plant p_matrix): body z, front wheels, rear axle
    # bounce, pitch, roll, rear-axle roll
    names = {'full_car': ('bounce', 'wheel_fl', 'wheel_fr', 'axle_bounce', 'pitch', 'roll',
                          'axle_roll'),
             'quarter_car': ('body', 'wheel'), 'one_dof': ('body',)}[model]
    mass = np.diag(linear_model(p).mass)
    dom = [names[int(np.argmax(mass * modes[:, i] ** 2))] for i in range(len(freqs))]
    return {'freq_hz': [float(f) for f in freqs], 'dominant': dom}


# ============================================================================ reductions
def red_car(run: Mapping[str, Any], freq: float, t_start: float,
            corners: Sequence[str] = ('rr', 'rl')) -> dict[str, Any]:
    """Steady sine responses of the car (window t >= t_start, about the mean).

    Per corner: ``body_wheel`` = rms(body corner acc) / rms(wheel acc) (eq 3.21's ratio),
    ``wheel_road`` = rms(wheel acc) / rms(road acc), ``body_road`` = rms(body corner acc) /
    rms(road acc) (road acc of the sine = w^2 z0), ``ws_road`` = rms(working space) /
    rms(z0); ``ws_rms`` [m], ``wheel_acc_rms``/``body_acc_rms`` [m/s^2]. Car-level: rms
    pitch, roll [rad] and CG acceleration; at RR: harmonic content of the body acceleration
    and working space, peak jerk [m/s^3] and peak |acceleration|.
    """
    m = from_time(run['t'], t_start)
    t = np.asarray(run['t'])[m]
    w2 = (2.0 * math.pi * freq) ** 2
    out: dict[str, Any] = {}
    for name in corners:
        c = CORNER_INDEX[name]
        z0 = np.asarray(run['road'])[m, c]
        rz = rms(z0, remove_mean=True)
        body = np.asarray(run['corner_acc'])[m, c]
        wheel = _wheel_acc(run, c)[m]
        ws = np.asarray(run['working_space'])[m, c]
        rb, rw = rms(body, remove_mean=True), rms(wheel, remove_mean=True)
        out[name] = {'body_wheel': rb / rw if rw > 0 else math.nan,
                     'wheel_road': rw / (w2 * rz) if rz > 0 else math.nan,
                     'body_road': rb / (w2 * rz) if rz > 0 else math.nan,
                     'ws_road': rms(ws, remove_mean=True) / rz if rz > 0 else math.nan,
                     'ws_rms': rms(ws, remove_mean=True), 'body_acc_rms': rb, 'wheel_acc_rms': rw}
    body = np.asarray(run['corner_acc'])[m, RR]
    out['pitch'] = rms(np.asarray(run['pitch'])[m], remove_mean=True)
    out['roll'] = rms(np.asarray(run['roll'])[m], remove_mean=True)
    out['cg_acc'] = rms(np.asarray(run['cg_acc'])[m], remove_mean=True)
    out['thd_body'] = harmonic_content(body, t, freq)
    out['thd_ws'] = harmonic_content(np.asarray(run['working_space'])[m, RR], t, freq)
    out['jerk_peak'] = float(np.max(np.abs(np.gradient(body, t))))
    out['acc_peak'] = float(np.max(np.abs(body - body.mean())))
    return out


# ============================================================================ chapter 3
def car_sine_job(f: float, pattern: str, amp: float, variant: str | None, settle: float,
                 periods: int, win: float, extra: Mapping[str, Mapping[str, Any]] | None = None
                 ) -> Job:
    dur, t0 = sine_timing(f, settle, periods, win)
    ov: dict[str, dict[str, Any]] = {'road': {'mode': 'four_poster', 'pattern': pattern,
                                              'single_corner': 'rr', 'amplitude': amp,
                                              'frequency': f}}
    for k, v in (extra or {}).items():
        ov.setdefault(k, {}).update(v)
    return Job(CAR, variant, ov, duration=dur, reduce=red_car,
               reduce_args={'freq': f, 't_start': t0})


def grid(lo: float, hi: float, step: float) -> list[float]:
    return [round(lo + step * i, 3) for i in range(int(round((hi - lo) / step)) + 1)]


def series(res: Sequence[Mapping[str, Any]], corner: str | None, key: str) -> list[float]:
    return [float(r[corner][key] if corner else r[key]) for r in res]


FP_AMPS = (0.003, 0.005, 0.007)          # §3.6.4 linearity check, fig 3.6
ROLL_AMPS = (0.00274, 0.00411, 0.00548)  # fig 3.11 (2.74, 4.11, 5.48 mm)
C_VALUES = (350.0, 375.0, 400.0, 425.0)  # §3.7.2 sensitivity
#: Settling time of the bounce, pitch and roll sweeps (figs 3.9-3.12) [s]: the passive car's
#: bounce and roll modes have zeta 0.059 and 0.078 (time constants 2.3 and 1.4 s), so after
#: the common 2 s the start transient was still 42 % / 25 % of its size and moved the roll
#: peak ratio by 10 %; after 6 s it is 7 % / 1.5 %.
MODES_SETTLE_S = 6.0


def modes_grid() -> list[float]:
    """Frequencies of the bounce, pitch and roll sweeps (figs 3.9-3.12) [Hz]: §3.6.4 limits
    them to 6 Hz; 0.1 Hz steps over 1-3 Hz resolve the model's body resonances (bounce 1.17
    Hz at zeta 0.059, a peak ~0.15 Hz wide, which the 0.5 Hz grid put on its first point;
    roll 1.44, pitch 2.38 Hz), 0.5 Hz above, where the model has no mode before the 13 Hz
    wheel hop."""
    return grid(1.0, 3.0, 0.1) + grid(3.5, 6.0, 0.5)


def study_four_poster(ctx: Ctx) -> dict[str, Any]:
    """Chapter 3: passive four-poster tests of the 7-DOF car (figs 3.4-3.16)."""
    if ctx.quick:
        single, lin, six = [3.0, 15.0], [3.0], [3.0]
        modes = six
        settle, periods, win = 0.5, 2, 0.4
        tim_modes = (settle, periods, win)
    else:
        single, six = grid(1.0, 22.0, 1.0), grid(1.0, 6.0, 0.5)
        modes = modes_grid()
        lin = [1.0, 2.0, 3.0, 5.0, 8.0, 12.0, 18.0]
        settle, periods, win = 2.0, 3, 1.5
        tim_modes = (MODES_SETTLE_S, periods, win)
    tim = (settle, periods, win)
    groups: list[tuple[str, list[float], list[Job]]] = []
    groups.append(('single_3mm', single, [car_sine_job(f, 'single', 0.003, 'passive', *tim)
                                         for f in single]))
    for a in FP_AMPS[1:]:
        groups.append((f'single_{a * 1e3:g}mm', lin,
                       [car_sine_job(f, 'single', a, 'passive', *tim) for f in lin]))
    # §3.6.4: bounce "applied to all four wheels" (in phase), pitch front/rear in antiphase
    # (fig 3.10: "pitch input to all wheels; amplitude: 3 mm"), roll left/right in antiphase
    # (fd_road PATTERN_SIGNS); 1-6 Hz ("the frequency range was limited to 6 Hz")
    for pat in ('bounce', 'pitch'):
        groups.append((pat, modes, [car_sine_job(f, pat, 0.003, 'passive', *tim_modes)
                                    for f in modes]))
    for a in ROLL_AMPS:
        groups.append((f'roll_{a * 1e3:g}mm', modes,
                       [car_sine_job(f, 'roll', a, 'passive', *tim_modes) for f in modes]))
    for c in C_VALUES:
        cc = [400.0, 400.0, 400.0, c]
        groups.append((f'c_{c:g}', six, [car_sine_job(
            f, 'single', 0.007, 'passive', *tim, extra={'plant': {'full_car.c_corner': cc}})
            for f in six]))
    jobs = [j for _, _, js in groups for j in js]
    res = run_batch(ctx, jobs, 'four-poster')
    out: dict[str, Any] = {'model_modes': model_frequencies()}
    i = 0
    rows = []
    for name, freqs, js in groups:
        rs = res[i:i + len(js)]
        i += len(js)
        g = {'freq_hz': freqs,
             'rr_body_wheel': series(rs, 'rr', 'body_wheel'),
             'rr_wheel_road': series(rs, 'rr', 'wheel_road'),
             'rr_body_road': series(rs, 'rr', 'body_road'),
             'rr_ws_road': series(rs, 'rr', 'ws_road'),
             'rl_body_wheel': series(rs, 'rl', 'body_wheel'),
             'rl_body_road': series(rs, 'rl', 'body_road'),
             'roll': series(rs, None, 'roll'), 'pitch': series(rs, None, 'pitch'),
             'thd_body': series(rs, None, 'thd_body'), 'thd_ws': series(rs, None, 'thd_ws')}
        out[name] = g
        keys = [k for k in g if k != 'freq_hz']
        rows += [[name, f] + [g[k][j] for k in keys] for j, f in enumerate(freqs)]
    write_csv(os.path.join(ctx.out, 'four_poster.csv'), ['case', 'freq_hz'] + keys, rows)
    files = []
    s3 = out['single_3mm']
    files.append(curves_png(
        os.path.join(ctx.out, 'fig3_4-5_single_wheel.png'),
        'Passive car, rear-right wheel shaken, 3 mm (figs 3.4, 3.5)',
        [('rr_body_wheel', 'RR body/wheel acc [-]'), ('rr_wheel_road', 'RR wheel/road acc [-]'),
         ('rr_body_road', 'RR body/road acc [-]')], single, {'3 mm': s3}))
    lin_curves = {f'{a * 1e3:g} mm': {'rr_body_wheel': [
        s3['rr_body_wheel'][single.index(f)] if a == 0.003 else
        out[f'single_{a * 1e3:g}mm']['rr_body_wheel'][lin.index(f)] for f in lin]}
        for a in FP_AMPS}
    files.append(curves_png(os.path.join(ctx.out, 'fig3_6_linearity.png'),
                            'Linearity check, 3/5/7 mm single wheel (fig 3.6)',
                            [('rr_body_wheel', 'RR body/wheel acc [-]')], lin, lin_curves))
    files.append(curves_png(
        os.path.join(ctx.out, 'fig3_9-10_bounce_pitch.png'),
        'Bounce and pitch, 3 mm, all wheels (figs 3.9, 3.10)',
        [('rr_body_wheel', 'RR body/wheel acc [-]'), ('rl_body_wheel', 'RL body/wheel acc [-]')],
        modes, {'bounce': out['bounce'], 'pitch': out['pitch']}))
    files.append(curves_png(
        os.path.join(ctx.out, 'fig3_11-12_roll.png'), 'Roll, three amplitudes (figs 3.11, 3.12)',
        [('rr_body_wheel', 'RR body/wheel acc [-]'), ('rr_ws_road', 'RR working space/input [-]'),
         ('roll', 'roll [rad]')], modes,
        {f'{a * 1e3:g} mm': out[f'roll_{a * 1e3:g}mm'] for a in ROLL_AMPS}))
    files.append(curves_png(
        os.path.join(ctx.out, 'fig3_16_c_sensitivity.png'),
        'Rear-right viscous coefficient 350-425 N s/m, 7 mm (fig 3.16)',
        [('rr_body_wheel', 'RR body/wheel acc [-]'), ('rr_body_road', 'RR body/road acc [-]')],
        six, {f'c={c:g}': out[f'c_{c:g}'] for c in C_VALUES}))
    out['files'] = [os.path.basename(p) for p in files]
    mm = out['model_modes']
    ctx.text.write(table('Passive 7-DOF car: undamped natural frequencies',
                         ['mode', 'f [Hz]'],
                         [[d, fmt(f, 2)] for d, f in zip(mm['dominant'], mm['freq_hz'])]) + '\n')
    ctx.text.write(table('Single rear-right wheel 3 mm: RR body/wheel and wheel/road acc ratio',
                         ['f [Hz]', 'body/wheel', 'wheel/road'],
                         [[f'{f:g}', fmt(a), fmt(b)] for f, a, b in
                          zip(single, s3['rr_body_wheel'], s3['rr_wheel_road'])]))
    return out
