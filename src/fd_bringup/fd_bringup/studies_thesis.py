"""The rest of the thesis's simulation work as studies (chapters 3, 4 and 6).

``thesis-four-poster`` (ch. 3: passive four-poster tests of the 7-DOF car),
``thesis-sliding-mode`` (ch. 4: sliding-mode control of the 1-DOF and 2-DOF systems, force
tracking, Lyapunov switching) and ``thesis-car-tests`` (ch. 6: the single-wheel car tests,
their controllers, friction states and model sensitivities, the rig's filtered white noise
and offset bump). They use the machinery of :mod:`fd_bringup.studies` (registered there in
``STUDIES``). ``fdsim study thesis`` (:mod:`fd_bringup.thesis_report`) runs them with the
chapter 5 and 7 studies and writes ``thesis-report.md``.

No rclpy here; SI units in every JSON value and CSV column.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from fd_bringup.studies import (
    RL,
    RR,
    Ctx,
    _curves_png,
    _f,
    _figure,
    _jobs,
    _rms,
    _table,
    _window,
    _write_csv,
    sine_timing,
)
from fd_bringup.sweep import Job

CORNER_INDEX = {'fl': 0, 'fr': 1, 'rl': RL, 'rr': RR}
#: The car-test scenario of chapter 6 (rear-right friction damper, balance logic b = 2.5);
#: its ``passive`` variant is the passively damped car of chapter 3 (c = 400 N s/m).
CAR = 'car_rr_sine_7mm'
#: Rig actuator bandwidth used to filter the generated rig inputs (§3.6.3: 0-25 Hz) [Hz].
RIG_BANDWIDTH = 25.0
#: RMS of the generated 25 Hz filtered white noise [m] (its level is not in the thesis).
WHITE_NOISE_RMS = 0.003
#: Height of the offset bump [m] and its three durations [s] (§3.6.4: "three different
#: periods ... to emulate different speeds"; the values are lost, team choice).
OFFSET_BUMP_HEIGHT = 0.02
OFFSET_BUMP_PERIODS = (0.1, 0.2, 0.4)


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


def count_oscillations(x: np.ndarray, frac: float = 0.1) -> int:
    """Number of half-oscillations of a transient: extrema whose magnitude exceeds ``frac`` of
    the largest one (a sign change of the derivative counts an extremum)."""
    x = np.asarray(x, float)
    peak = float(np.max(np.abs(x))) if len(x) else 0.0
    if peak == 0.0:
        return 0
    d = np.diff(x)
    idx = np.nonzero(np.sign(d[1:]) * np.sign(d[:-1]) < 0)[0] + 1
    return int(np.sum(np.abs(x[idx]) > frac * peak))


def _wheel_acc(run: Mapping[str, Any], c: int) -> np.ndarray:
    return np.gradient(np.asarray(run['unsprung_vel'])[:, c], np.asarray(run['t']))


def _first_order(z: np.ndarray, dt: float, fc: float) -> np.ndarray:
    """The rig actuator as a first-order lag with corner ``fc`` [Hz] (exact discretisation)."""
    a = math.exp(-2.0 * math.pi * fc * dt)
    out = np.empty_like(z)
    y = 0.0
    for i, v in enumerate(z):
        y = a * y + (1.0 - a) * v
        out[i] = y
    return out


def white_noise_csv(path: str, duration: float, rms: float = WHITE_NOISE_RMS,
                    fc: float = RIG_BANDWIDTH, rate: float = 1000.0, seed: int = 7) -> str:
    """The rig's pseudo-random input of §3.6.4: white noise through a 2nd-order Butterworth
    low-pass at ``fc`` [Hz], scaled to ``rms`` [m], written as time rows ``t, z``."""
    from scipy.signal import butter, sosfilt
    n = int(round(duration * rate)) + 1
    rng = np.random.default_rng(seed)
    sos = butter(2, fc, fs=rate, output='sos')
    z = sosfilt(sos, rng.standard_normal(n + 2000))[2000:]
    z = (z - z.mean()) * (rms / _rms(z - z.mean()))
    t = np.arange(n) / rate
    _write_csv(path, ['t', 'z'], [[float(a), float(b)] for a, b in zip(t, z)])
    return path


def offset_bump_csv(path: str, period: float, height: float = OFFSET_BUMP_HEIGHT,
                    start: float = 1.0, duration: float = 4.0, rate: float = 1000.0) -> str:
    """The rig bump of §3.6.4: one period ``period`` [s] of a sinusoid offset by its amplitude
    (a raised cosine of ``height`` [m], "a sinusoidal bump with a slight offset"), filtered
    by the rig actuator (first-order lag at 25 Hz, "filtered by actuator dynamics")."""
    t = np.arange(int(round(duration * rate)) + 1) / rate
    s = (t - start) / period
    z = np.where((s >= 0.0) & (s <= 1.0), 0.5 * height * (1.0 - np.cos(2.0 * math.pi * s)), 0.0)
    z = _first_order(z, 1.0 / rate, RIG_BANDWIDTH)
    _write_csv(path, ['t', 'z'], [[float(a), float(b)] for a, b in zip(t, z)])
    return path


def model_frequencies(scenario: str = CAR, variant: str | None = 'passive') -> dict[str, Any]:
    """Undamped natural frequencies [Hz] of the scenario's plant (K phi = w^2 M phi), with the
    dominant coordinate of each mode (body z/pitch/roll or a wheel)."""
    from fd_plant.core.models import modal_analysis
    from fd_plant.core.params import params_from_flat

    from fd_bringup import batch
    flat = batch.load(scenario, variant).nodes['/plant']
    model = str(flat['model'])
    p = params_from_flat(model, flat)
    freqs, modes = modal_analysis(p)
    # coordinates of the 7-DOF model (fd_plant p_matrix): body z, front wheels, rear axle
    # bounce, pitch, roll, rear-axle roll
    names = {'full_car': ('bounce', 'wheel_fl', 'wheel_fr', 'axle_bounce', 'pitch', 'roll',
                          'axle_roll'),
             'quarter_car': ('body', 'wheel'), 'one_dof': ('body',)}[model]
    from fd_plant.core.models import linear_model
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
    m = _window(run, t_start)
    t = np.asarray(run['t'])[m]
    w2 = (2.0 * math.pi * freq) ** 2
    out: dict[str, Any] = {}
    for name in corners:
        c = CORNER_INDEX[name]
        z0 = np.asarray(run['road'])[m, c]
        rz = _rms(z0, True)
        body = np.asarray(run['corner_acc'])[m, c]
        wheel = _wheel_acc(run, c)[m]
        ws = np.asarray(run['working_space'])[m, c]
        rb, rw = _rms(body, True), _rms(wheel, True)
        out[name] = {'body_wheel': rb / rw if rw > 0 else math.nan,
                     'wheel_road': rw / (w2 * rz) if rz > 0 else math.nan,
                     'body_road': rb / (w2 * rz) if rz > 0 else math.nan,
                     'ws_road': _rms(ws, True) / rz if rz > 0 else math.nan,
                     'ws_rms': _rms(ws, True), 'body_acc_rms': rb, 'wheel_acc_rms': rw}
    body = np.asarray(run['corner_acc'])[m, RR]
    out['pitch'] = _rms(np.asarray(run['pitch'])[m], True)
    out['roll'] = _rms(np.asarray(run['roll'])[m], True)
    out['cg_acc'] = _rms(np.asarray(run['cg_acc'])[m], True)
    out['thd_body'] = harmonic_content(body, t, freq)
    out['thd_ws'] = harmonic_content(np.asarray(run['working_space'])[m, RR], t, freq)
    out['jerk_peak'] = float(np.max(np.abs(np.gradient(body, t))))
    out['acc_peak'] = float(np.max(np.abs(body - body.mean())))
    return out


def red_car_transient(run: Mapping[str, Any], t_start: float = 0.0) -> dict[str, Any]:
    """Random / bump responses at RR: rms, peaks and half-oscillation count of the body
    corner acceleration, rms working space; the road input's rms."""
    m = _window(run, t_start)
    body = np.asarray(run['corner_acc'])[m, RR]
    return {'rms_acc': _rms(body), 'max_acc': float(body.max()), 'min_acc': float(body.min()),
            'oscillations': count_oscillations(body),
            'rms_ws': _rms(np.asarray(run['working_space'])[m, RR]),
            'input_rms': _rms(np.asarray(run['road'])[m, RR])}


# ============================================================================ chapter 3
def _car_sine_job(f: float, pattern: str, amp: float, variant: str | None, settle: float,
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


def _grid(lo: float, hi: float, step: float) -> list[float]:
    return [round(lo + step * i, 3) for i in range(int(round((hi - lo) / step)) + 1)]


def _series(res: Sequence[Mapping[str, Any]], corner: str | None, key: str) -> list[float]:
    return [float(r[corner][key] if corner else r[key]) for r in res]


FP_AMPS = (0.003, 0.005, 0.007)          # §3.6.4 linearity check, fig 3.6
ROLL_AMPS = (0.00274, 0.00411, 0.00548)  # fig 3.11 (2.74, 4.11, 5.48 mm)
C_VALUES = (350.0, 375.0, 400.0, 425.0)  # §3.7.2 sensitivity


def study_four_poster(ctx: Ctx) -> dict[str, Any]:
    """Chapter 3: passive four-poster tests of the 7-DOF car (figs 3.4-3.16)."""
    if ctx.quick:
        single, lin, six = [3.0, 15.0], [3.0], [3.0]
        settle, periods, win = 0.5, 2, 0.4
    else:
        single, six = _grid(1.0, 22.0, 1.0), _grid(1.0, 6.0, 0.5)
        lin = [1.0, 2.0, 3.0, 5.0, 8.0, 12.0, 18.0]
        settle, periods, win = 2.0, 3, 1.5
    tim = (settle, periods, win)
    groups: list[tuple[str, list[float], list[Job]]] = []
    groups.append(('single_3mm', single, [_car_sine_job(f, 'single', 0.003, 'passive', *tim)
                                         for f in single]))
    for a in FP_AMPS[1:]:
        groups.append((f'single_{a * 1e3:g}mm', lin,
                       [_car_sine_job(f, 'single', a, 'passive', *tim) for f in lin]))
    for pat in ('bounce', 'pitch'):
        groups.append((pat, six, [_car_sine_job(f, pat, 0.003, 'passive', *tim) for f in six]))
    for a in ROLL_AMPS:
        groups.append((f'roll_{a * 1e3:g}mm', six,
                       [_car_sine_job(f, 'roll', a, 'passive', *tim) for f in six]))
    for c in C_VALUES:
        cc = [400.0, 400.0, 400.0, c]
        groups.append((f'c_{c:g}', six, [_car_sine_job(
            f, 'single', 0.007, 'passive', *tim, extra={'plant': {'full_car.c_corner': cc}})
            for f in six]))
    jobs = [j for _, _, js in groups for j in js]
    res = _jobs(ctx, jobs, 'four-poster')
    out: dict[str, Any] = {'model_modes': model_frequencies()}
    i = 0
    rows = []
    for name, freqs, js in groups:
        rs = res[i:i + len(js)]
        i += len(js)
        g = {'freq_hz': freqs,
             'rr_body_wheel': _series(rs, 'rr', 'body_wheel'),
             'rr_wheel_road': _series(rs, 'rr', 'wheel_road'),
             'rr_body_road': _series(rs, 'rr', 'body_road'),
             'rr_ws_road': _series(rs, 'rr', 'ws_road'),
             'rl_body_wheel': _series(rs, 'rl', 'body_wheel'),
             'rl_body_road': _series(rs, 'rl', 'body_road'),
             'roll': _series(rs, None, 'roll'), 'pitch': _series(rs, None, 'pitch'),
             'thd_body': _series(rs, None, 'thd_body'), 'thd_ws': _series(rs, None, 'thd_ws')}
        out[name] = g
        keys = [k for k in g if k != 'freq_hz']
        rows += [[name, f] + [g[k][j] for k in keys] for j, f in enumerate(freqs)]
    _write_csv(os.path.join(ctx.out, 'four_poster.csv'), ['case', 'freq_hz'] + keys, rows)
    files = []
    s3 = out['single_3mm']
    files.append(_curves_png(
        os.path.join(ctx.out, 'fig3_4-5_single_wheel.png'),
        'Passive car, rear-right wheel shaken, 3 mm (figs 3.4, 3.5)',
        [('rr_body_wheel', 'RR body/wheel acc [-]'), ('rr_wheel_road', 'RR wheel/road acc [-]'),
         ('rr_body_road', 'RR body/road acc [-]')], single, {'3 mm': s3}))
    lin_curves = {f'{a * 1e3:g} mm': {'rr_body_wheel': [
        s3['rr_body_wheel'][single.index(f)] if a == 0.003 else
        out[f'single_{a * 1e3:g}mm']['rr_body_wheel'][lin.index(f)] for f in lin]}
        for a in FP_AMPS}
    files.append(_curves_png(os.path.join(ctx.out, 'fig3_6_linearity.png'),
                             'Linearity check, 3/5/7 mm single wheel (fig 3.6)',
                             [('rr_body_wheel', 'RR body/wheel acc [-]')], lin, lin_curves))
    files.append(_curves_png(
        os.path.join(ctx.out, 'fig3_9-10_bounce_pitch.png'),
        'Bounce and pitch, 3 mm, all wheels (figs 3.9, 3.10)',
        [('rr_body_wheel', 'RR body/wheel acc [-]'), ('rl_body_wheel', 'RL body/wheel acc [-]')],
        six, {'bounce': out['bounce'], 'pitch': out['pitch']}))
    files.append(_curves_png(
        os.path.join(ctx.out, 'fig3_11-12_roll.png'), 'Roll, three amplitudes (figs 3.11, 3.12)',
        [('rr_body_wheel', 'RR body/wheel acc [-]'), ('rr_ws_road', 'RR working space/input [-]'),
         ('roll', 'roll [rad]')], six,
        {f'{a * 1e3:g} mm': out[f'roll_{a * 1e3:g}mm'] for a in ROLL_AMPS}))
    files.append(_curves_png(
        os.path.join(ctx.out, 'fig3_16_c_sensitivity.png'),
        'Rear-right viscous coefficient 350-425 N s/m, 7 mm (fig 3.16)',
        [('rr_body_wheel', 'RR body/wheel acc [-]'), ('rr_body_road', 'RR body/road acc [-]')],
        six, {f'c={c:g}': out[f'c_{c:g}'] for c in C_VALUES}))
    out['files'] = [os.path.basename(p) for p in files]
    mm = out['model_modes']
    ctx.text.write(_table('Passive 7-DOF car: undamped natural frequencies',
                          ['mode', 'f [Hz]'],
                          [[d, _f(f, 2)] for d, f in zip(mm['dominant'], mm['freq_hz'])]) + '\n')
    ctx.text.write(_table('Single rear-right wheel 3 mm: RR body/wheel and wheel/road acc ratio',
                          ['f [Hz]', 'body/wheel', 'wheel/road'],
                          [[f'{f:g}', _f(a), _f(b)] for f, a, b in
                           zip(single, s3['rr_body_wheel'], s3['rr_wheel_road'])]))
    return out


# ============================================================================ chapter 6
def _ctrl(**kw: Any) -> dict[str, dict[str, Any]]:
    return {'controller': kw}


#: The car-test cases on the full frequency grid: label -> (variant, overrides, amplitude).
CAR_CASES: dict[str, tuple[str | None, dict[str, dict[str, Any]], float]] = {
    'passive': ('passive', {}, 0.007),
    'X': (None, {}, 0.007),
    'b=2': (None, _ctrl(b=2.0), 0.007),
    'b=3.33': (None, _ctrl(b=3.33), 0.007),
    'XV': (None, _ctrl(law='switched_state_feedback', b=2.5, z1=0.0, z2=0.1), 0.007),
    'XVV': (None, _ctrl(law='switched_state_feedback', b=2.5, z1=0.1, z2=0.1), 0.007),
    'X_3mm': (None, {}, 0.003),
    'X_5mm': (None, {}, 0.005),
    'lubricated': ('lubricated', {}, 0.007),
}
#: Sensitivities of §6.4 (figs 6.42-6.45) and of the drive fit (figs 6.13-6.14), coarse grid.
SENS_CASES: dict[str, dict[str, dict[str, Any]]] = {
    'mu=0.1': {'drive': {'mu': 0.1}}, 'mu=0.2': {'drive': {'mu': 0.2}},
    'mu=0.3': {'drive': {'mu': 0.3}},
    'tauL-50%': {'drive': {'tau_l': 0.02}}, 'tauL+50%': {'drive': {'tau_l': 0.06}},
    'volume x10': {'drive': {'actuator_volume': 1e-3}},
    'back-pressure +2 bar': {'drive': {'tank_pressure': 2e5}},
    'underlap x0.5': {'drive': {'underlap': 5e-5}}, 'underlap x2': {'drive': {'underlap': 2e-4}},
    'kls=0.5': {'drive': {'leakage_coefficient': 0.5}},
    'kls=2.5': {'drive': {'leakage_coefficient': 2.5}},
}


def _csv_job(path: str, variant: str | None, duration: float, t_start: float) -> Job:
    ov = {'road': {'mode': 'csv', 'csv_path': os.path.abspath(path), 'csv_kind': 'time',
                   'pattern': 'single', 'single_corner': 'rr'}}
    return Job(CAR, variant, ov, duration=duration, reduce=red_car_transient,
               reduce_args={'t_start': t_start})


def study_car_tests(ctx: Ctx) -> dict[str, Any]:
    """Chapter 6: car tests and validation cases (figs 6.22-6.45), white noise, offset bump."""
    if ctx.quick:
        freqs = [2.0, 3.0]
        settle, periods, win = 0.6, 2, 0.5
        noise_dur, noise_t0, bump_dur = 1.5, 0.5, 1.6
        periods_b = OFFSET_BUMP_PERIODS[:1]
        coarse = [2.0, 3.0]
        sens = SENS_CASES
    else:
        freqs, coarse = sorted(_grid(1.0, 5.0, 0.5) + [2.2]), _grid(1.0, 5.0, 1.0)
        settle, periods, win = 2.5, 4, 2.5
        noise_dur, noise_t0, bump_dur = 10.0, 2.0, 3.0
        periods_b = OFFSET_BUMP_PERIODS
        sens = SENS_CASES
    tim = (settle, periods, win)
    jobs: list[Job] = []
    for v, ov, a in CAR_CASES.values():
        jobs += [_car_sine_job(f, 'single', a, v, *tim, extra=ov) for f in freqs]
    for ov in sens.values():
        jobs += [_car_sine_job(f, 'single', 0.007, None, *tim, extra=ov) for f in coarse]
    noise = white_noise_csv(os.path.join(ctx.out, 'white_noise_25hz.csv'), noise_dur + 0.5)
    for v in ('passive', None):
        jobs.append(_csv_job(noise, v, noise_dur, noise_t0))
    for T in periods_b:
        path = offset_bump_csv(os.path.join(ctx.out, f'offset_bump_{T * 1e3:g}ms.csv'), T,
                               duration=bump_dur + 0.5)
        for v in ('passive', None):
            jobs.append(_csv_job(path, v, bump_dur, 0.0))
    res = _jobs(ctx, jobs, 'car tests')
    out: dict[str, Any] = {'freq_hz': freqs, 'sensitivity_freq_hz': coarse, 'cases': {},
                           'sensitivity': {}}
    i = 0
    keys = ('body_wheel', 'body_road', 'wheel_road', 'ws_road', 'body_acc_rms', 'wheel_acc_rms')
    rows = []

    def take(n: int) -> list[Any]:
        nonlocal i
        rs = res[i:i + n]
        i += n
        return rs

    def case(group: str, label: str, fs: Sequence[float]) -> dict[str, Any]:
        rs = take(len(fs))
        c = {k: _series(rs, 'rr', k) for k in keys}
        c.update({k: _series(rs, None, k) for k in ('thd_body', 'thd_ws', 'jerk_peak',
                                                    'acc_peak')})
        out[group][label] = c
        rows.extend([label, f] + [c[k][j] for k in c] for j, f in enumerate(fs))
        return c

    for label in CAR_CASES:
        c = case('cases', label, freqs)
    ck = list(c)
    for label in sens:
        case('sensitivity', label, coarse)
    _write_csv(os.path.join(ctx.out, 'car_tests.csv'), ['case', 'freq_hz'] + ck, rows)
    nz = take(2)
    out['white_noise'] = {'passive': nz[0], 'X': nz[1], 'rms_input_m': WHITE_NOISE_RMS,
                          'cutoff_hz': RIG_BANDWIDTH}
    out['offset_bump'] = {}
    for T in periods_b:
        b = take(2)
        out['offset_bump'][f'{T:g}'] = {'passive': b[0], 'X': b[1]}
    # the baseline of the sensitivities on their coarse grid
    base = {k: [out['cases']['X'][k][freqs.index(f)] for f in coarse] for k in ck}
    out['sensitivity']['nominal'] = base
    cs = out['cases']
    files = []
    for name, labels, title in (
            ('fig6_22-23_passive_vs_X', ['passive', 'X'], 'Passive vs balance logic (figs '
             '6.22, 6.23)'),
            ('fig6_24_amplitudes', ['X_3mm', 'X_5mm', 'X'], 'Balance logic, 3/5/7 mm (fig 6.24)'),
            ('fig6_25_b', ['passive', 'b=2', 'b=3.33'], 'Gain b = 2 and 3.33 (fig 6.25)'),
            ('fig6_26-27_laws', ['passive', 'X', 'XV', 'XVV'], 'X, XV, XVV (figs 6.26, 6.27)'),
            ('fig6_28_lubricated', ['passive', 'X', 'lubricated'], 'Dry vs lubricated (fig '
             '6.28)')):
        files.append(_curves_png(
            os.path.join(ctx.out, name + '.png'), title + ', RR wheel 7 mm',
            [('body_wheel', 'RR body/wheel acc [-]'), ('ws_road', 'RR working space/input [-]'),
             ('wheel_road', 'RR wheel/road acc [-]'), ('thd_body', 'harmonic content [-]')],
            freqs, {k: cs[k] for k in labels}))
    for name, labels, title in (
            ('fig6_42_mu', ['nominal', 'mu=0.1', 'mu=0.2', 'mu=0.3'], 'mu 0.1-0.3 (fig 6.42)'),
            ('fig6_43_tauL', ['nominal', 'tauL-50%', 'tauL+50%'], 'tauL +-50 % (fig 6.43)'),
            ('fig6_44-45_volume_backpressure', ['nominal', 'volume x10', 'back-pressure +2 bar'],
             'volume x10, back-pressure (figs 6.44, 6.45)'),
            ('fig6_13-14_underlap_leakage', ['nominal', 'underlap x0.5', 'underlap x2',
                                             'kls=0.5', 'kls=2.5'],
             'underlap and leakage coefficient (figs 6.13, 6.14)')):
        present = [k for k in labels if k in out['sensitivity']]
        if len(present) > 1:
            files.append(_curves_png(
                os.path.join(ctx.out, name + '.png'), title + ', RR wheel 7 mm',
                [('body_wheel', 'RR body/wheel acc [-]')], coarse,
                {k: out['sensitivity'][k] for k in present}))
    out['files'] = [os.path.basename(p) for p in files]
    ctx.text.write(_table('Car test, RR wheel 7 mm: RR body/wheel acceleration ratio',
                          ['f [Hz]'] + list(CAR_CASES),
                          [[f'{f:g}'] + [_f(cs[k]['body_wheel'][j]) for k in CAR_CASES]
                           for j, f in enumerate(freqs)]) + '\n')
    ctx.text.write(_table('Sensitivities (balance logic b = 2.5): RR body/wheel ratio',
                          ['f [Hz]'] + list(out['sensitivity']),
                          [[f'{f:g}'] + [_f(out['sensitivity'][k]['body_wheel'][j])
                                         for k in out['sensitivity']]
                           for j, f in enumerate(coarse)]))
    return out


# ============================================================================ chapter 4
def _step_csv(path: str, x0: float) -> str:
    """A base held at -x0 from t = 0: the relative coordinate starts at x(0) = x0 at rest."""
    _write_csv(path, ['t', 'z'], [[0.0, -x0], [1e3, -x0]])
    return path


def red_smc(run: Mapping[str, Any], t_start: float = 0.0, x0: float = 0.0) -> dict[str, Any]:
    """Sliding-mode run at RR: working space x, body acceleration, normal force.

    ``overshoot`` = -min(x)/x0 of a free response from x0 > 0; ``crossings`` = sign changes of
    x; ``switch_rate`` = reversals of the normal-force demand's on/off state per second;
    ``jerk_peak``; ``ws_mean``/``ws_rms``; ``acc_mean``/``acc_rms``; ``fn_two_state`` =
    fraction of time the normal force is within 10 % of 0 or of its maximum;
    ``on_with_xv_neg`` = fraction of the "on" time with x v < 0; ``fn_fs_corr`` =
    correlation of Fn with ks|x| while on; ``wheel_crossings`` = sign changes of the
    dynamic tyre force (2-DOF).
    """
    m = _window(run, t_start)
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
    return {'overshoot': float(-x.min() / x0) if x0 > 0 else math.nan,
            'crossings': int(np.sum(np.sign(x[1:]) * np.sign(x[:-1]) < 0)),
            'switch_rate': float(np.sum(on[1:] != on[:-1]) / span),
            'jerk_peak': float(np.max(np.abs(np.gradient(acc, t)))),
            'ws_mean': float(x.mean()), 'ws_rms': _rms(x, True), 'acc_mean': float(acc.mean()),
            'acc_rms': _rms(acc, True), 'fn_two_state': float(np.mean(two)),
            'on_with_xv_neg': float(np.mean((x * v)[on] < 0.0)) if on.any() else math.nan,
            'fn_fs_corr': corr, 'on_fraction': float(np.mean(on)),
            'wheel_crossings': int(np.sum(np.sign(tf[1:]) * np.sign(tf[:-1]) < 0)),
            'x_final': float(abs(x[-1]))}


def _smc_ov(model: str, law: str | None, road: Mapping[str, Any], **ctrl: Any
            ) -> tuple[str | None, dict[str, Any]]:
    ov: dict[str, Any] = {'road': dict(road)}
    if model == 'one_dof':
        ov['plant'] = {'model': 'one_dof',
                       'preset': 'study_4_4' if law is None else 'study_4_4_controlled',
                       'one_dof': {'corner': RR}}
    if law is None:
        return 'passive', ov
    ov['controller'] = {'law': law, 'corners': [0.0, 0.0, 0.0, 1.0], 'ks': 12000.0,
                        'm1': 165.0, **ctrl}
    return None, ov


X0_SMC = 0.2   # §4.4 free response from x(0) = 0.2 m


def study_sliding_mode(ctx: Ctx) -> dict[str, Any]:
    """Chapter 4: SMC of the 1-DOF (165 kg, 12000 N/m) and 2-DOF systems (figs 4.11-4.30)."""
    free_dur, forced_dur, ft_dur = (1.0, 2.0, 2.0) if ctx.quick else (3.0, 6.0, 6.0)
    forced_t0 = 1.0 if ctx.quick else 3.0
    step = _step_csv(os.path.join(ctx.out, 'step_0p2m.csv'), X0_SMC)
    free_road = {'mode': 'csv', 'csv_path': os.path.abspath(step), 'csv_kind': 'time',
                 'pattern': 'single', 'single_corner': 'rr', 'enforce_limits': False}
    sine3 = {'mode': 'four_poster', 'pattern': 'single', 'single_corner': 'rr',
             'amplitude': 0.03, 'frequency': 1.0}
    sine1 = dict(sine3, amplitude=0.01)
    # name -> (plant model, law (None: passive), road, duration, window start, drive overrides)
    cases: dict[str, tuple[str, str | None, Mapping[str, Any], float, float, dict]] = {
        'free_1dof_passive': ('one_dof', None, free_road, free_dur, 0.0, {}),
        'free_1dof_smc': ('one_dof', 'relay_smc', free_road, free_dur, 0.0, {}),
        'forced_1dof_passive': ('one_dof', None, sine3, forced_dur, forced_t0, {}),
        'forced_1dof_smc': ('one_dof', 'relay_smc', sine3, forced_dur, forced_t0, {}),
        'free_2dof_passive': ('quarter_car', None, free_road, free_dur, 0.0, {}),
        'free_2dof_smc': ('quarter_car', 'relay_smc', free_road, free_dur, 0.0, {}),
        'ft_2dof_passive': ('quarter_car', None, sine1, ft_dur, forced_t0, {}),
        'ft_2dof_force_tracking': ('quarter_car', 'force_tracking_smc', sine1, ft_dur,
                                   forced_t0, {}),
        'ft_2dof_lyapunov': ('quarter_car', 'lyapunov_force_tracking', sine1, ft_dur,
                             forced_t0, {}),
        # the same without the drive's back-pressure floor (leakage law off): at 1 cm the
        # floor's normal force (about 145 N) exceeds ks|x| and the tracking laws never switch
        'ft_2dof_force_tracking_no_floor': ('quarter_car', 'force_tracking_smc', sine1, ft_dur,
                                            forced_t0, {'leakage': False}),
        'ft_2dof_lyapunov_no_floor': ('quarter_car', 'lyapunov_force_tracking', sine1, ft_dur,
                                      forced_t0, {'leakage': False}),
    }
    jobs = []
    for model, law, road, dur, t0, drive in cases.values():
        variant, ov = _smc_ov(model, law, road)
        if drive:
            ov['drive'] = dict(drive)
        jobs.append(Job('quarter_car_random_50', variant, ov, duration=dur, reduce=red_smc,
                        reduce_args={'t_start': t0,
                                     'x0': X0_SMC if road is free_road else 0.0}))
    res = _jobs(ctx, jobs, 'sliding mode')
    out = dict(zip(cases, res))
    rows = [[k] + [r[q] for q in r] for k, r in out.items()]
    _write_csv(os.path.join(ctx.out, 'sliding_mode.csv'), ['case'] + list(res[0]), rows)
    ctx.text.write(_table('Chapter 4: sliding-mode runs (RR working space x, body acc)',
                          ['case', 'overshoot', 'x crossings', 'switch/s', 'jerk peak',
                           'x mean [m]', 'two-state'],
                          [[k, _f(r['overshoot']), str(r['crossings']), _f(r['switch_rate'], 1),
                            _f(r['jerk_peak'], 1), _f(r['ws_mean'], 4), _f(r['fn_two_state'])]
                           for k, r in out.items()]))
    fig, axes = _figure(1, 1, (6.0, 3.6))
    ks = [k for k in out if k.startswith('free')]
    axes[0].bar(range(len(ks)), [out[k]['crossings'] for k in ks])
    axes[0].set_xticks(range(len(ks)), ks, rotation=20, fontsize='small')
    axes[0].set_ylabel('sign changes of x')
    axes[0].set_title('Free response from x(0) = 0.2 m (figs 4.13-4.17, 4.21-4.28)')
    fig.savefig(os.path.join(ctx.out, 'fig4_13-28_free_response.png'), dpi=110)
    out['files'] = ['fig4_13-28_free_response.png', 'sliding_mode.csv']
    return out
