"""The rest of the thesis's simulation work as studies (chapters 3, 4 and 6).

``thesis-four-poster`` (ch. 3: passive four-poster tests of the 7-DOF car),
``thesis-sliding-mode`` (ch. 4: sliding-mode control of the 1-DOF and 2-DOF systems, force
tracking, Lyapunov switching) and ``thesis-car-tests`` (ch. 6: the single-wheel car tests,
their controllers, friction states and model sensitivities, the rig's filtered white noise
and offset bump). They use the machinery of :mod:`fd_bringup.studies.catalog` (registered there in
``STUDIES``). ``fdsim study thesis`` (:mod:`fd_bringup.studies.thesis_report`) runs them with the
chapter 5 and 7 studies and writes ``thesis-report.md``.

No rclpy here; SI units in every JSON value and CSV column.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

from fd_bringup.analysis.metrics import from_time, rms
from fd_bringup.analysis.plots import figure
from fd_bringup.batch.sweep import Job
from fd_bringup.studies.catalog import (
    RL,
    RR,
    Ctx,
    _curves_png,
    _f,
    _jobs,
    _table,
    _write_csv,
    sine_timing,
)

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


def white_noise_csv(path: str, duration: float, level: float = WHITE_NOISE_RMS,
                    fc: float = RIG_BANDWIDTH, rate: float = 1000.0, seed: int = 7) -> str:
    """The rig's pseudo-random input of §3.6.4: white noise through a 2nd-order Butterworth
    low-pass at ``fc`` [Hz], scaled to the RMS ``level`` [m], written as time rows ``t, z``."""
    from scipy.signal import butter, sosfilt
    n = int(round(duration * rate)) + 1
    rng = np.random.default_rng(seed)
    sos = butter(2, fc, fs=rate, output='sos')
    z = sosfilt(sos, rng.standard_normal(n + 2000))[2000:]
    z = (z - z.mean()) * (level / rms(z - z.mean()))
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

    from fd_bringup.batch import engine as batch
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


def red_car_transient(run: Mapping[str, Any], t_start: float = 0.0) -> dict[str, Any]:
    """Random / bump responses at RR: rms, peaks and half-oscillation count of the body
    corner acceleration, rms working space; the road input's rms."""
    m = from_time(run['t'], t_start)
    body = np.asarray(run['corner_acc'])[m, RR]
    return {'rms_acc': rms(body), 'max_acc': float(body.max()), 'min_acc': float(body.min()),
            'oscillations': count_oscillations(body),
            'rms_ws': rms(np.asarray(run['working_space'])[m, RR]),
            'input_rms': rms(np.asarray(run['road'])[m, RR])}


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
    return {'overshoot': float(-x.min() / x0) if x0 > 0 else math.nan,
            'crossings': int(np.sum(np.sign(x[1:]) * np.sign(x[:-1]) < 0)),
            'switch_rate': float(np.sum(on[1:] != on[:-1]) / span),
            'jerk_peak': float(np.max(np.abs(np.gradient(acc, t)))),
            'ws_mean': float(x.mean()), 'ws_rms': rms(x, remove_mean=True),
            'acc_mean': float(acc.mean()),
            'acc_rms': rms(acc, remove_mean=True), 'fn_two_state': float(np.mean(two)),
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
        [('free_1dof_passive', '--'), ('free_1dof_smc', '-'), ('free_1dof_smc_no_floor', ':')]),
    'fig4_18_phase_plane_forced_1dof': (
        '1-DOF forced response, 3 cm / 1 Hz (figs 4.18-4.20)',
        [('forced_1dof_passive', '--'), ('forced_1dof_smc', '-')]),
    'fig4_21-22_phase_plane_free_2dof': (
        '2-DOF free response, road step 0.2 m (figs 4.21, 4.22)',
        [('free_2dof_passive', '--'), ('free_2dof_smc', '-'), ('free_2dof_smc_no_floor', ':')]),
}


def sliding_surface(c1: float, surface: str = 'thesis') -> Callable[[Any, Any], np.ndarray]:
    """The relay law's switching function sigma(x, v) as the controller computes it
    (:func:`fd_controller.core.laws.relay_smc` with the controller's ``c1`` and
    ``smc_surface``), elementwise over arrays of x [m] and v [m/s]."""
    from fd_controller.core.laws import relay_smc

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
    |v| < V_CLAMP and the demand on: the pad holds the mass to the base or wheel); a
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
    # name -> (plant model, law (None: passive), road, duration, window start, drive overrides)
    cases: dict[str, tuple[str, str | None, Mapping[str, Any], float, float, dict]] = {
        'free_1dof_passive': ('one_dof', None, free_road, free_dur, 0.0, {}),
        'free_1dof_smc': ('one_dof', 'relay_smc', free_road, free_dur, 0.0, {}),
        'forced_1dof_passive': ('one_dof', None, sine3, forced_dur, forced_t0, {}),
        'forced_1dof_smc': ('one_dof', 'relay_smc', sine3, forced_dur, forced_t0, {}),
        'free_2dof_passive': ('quarter_car', None, free_road, free_dur, 0.0, {}),
        'free_2dof_smc': ('quarter_car', 'relay_smc', free_road, free_dur, 0.0, {}),
        # §4.4: "when the voltage demand assumes a negative value, the pressure is set to
        # zero and there is no control force": the free SMC runs also without the drive's
        # back-pressure floor, whose friction (about 58 N) holds the mass within
        # mu*Fn_floor/k (about 5 mm) of the origin
        'free_1dof_smc_no_floor': ('one_dof', 'relay_smc', free_road, free_dur, 0.0,
                                   {'leakage': False}),
        'free_2dof_smc_no_floor': ('quarter_car', 'relay_smc', free_road, free_dur, 0.0,
                                   {'leakage': False}),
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
    # the line of the phase planes: the relay law's own c1 and surface, as the SMC runs get
    # them (scenario defaults and study-wide --set overrides)
    from fd_bringup.batch import engine as batch
    from fd_bringup.studies.catalog import _merged
    v_smc, ov_smc = _smc_ov('one_dof', 'relay_smc', free_road)
    cpar = batch.load('quarter_car_random_50', v_smc,
                      _merged(ctx.overrides, ov_smc)).nodes['/controller']
    c1, surface = float(cpar['c1']), str(cpar['smc_surface'])
    band = PHASE_BAND * abs(float(sliding_surface(c1, surface)(X0_SMC, 0.0)))
    x_tol = PHASE_X_TOL * X0_SMC
    phase_cases = {c for _, cs in PHASE_FIGURES.values() for c, _ in cs}
    jobs = []
    for name, (model, law, road, dur, t0, drive) in cases.items():
        variant, ov = _smc_ov(model, law, road)
        if drive:
            ov['drive'] = dict(drive)
        args: dict[str, Any] = {'t_start': t0, 'x0': X0_SMC if road is free_road else 0.0}
        reduce: Any = red_smc
        if name in phase_cases:
            reduce = red_phase
            args.update(c1=c1, surface=surface, band=band, x_tol=x_tol,
                        period=1.0 / float(road.get('frequency', 1.0)))
        jobs.append(Job('quarter_car_random_50', variant, ov, duration=dur, reduce=reduce,
                        reduce_args=args))
    res = _jobs(ctx, jobs, 'sliding mode')
    out = dict(zip(cases, res))
    phase = {k: r.pop('phase') for k, r in out.items() if 'phase' in r}
    rows = [[k] + [r[q] for q in r] for k, r in out.items()]
    _write_csv(os.path.join(ctx.out, 'sliding_mode.csv'), ['case'] + list(res[0]), rows)
    ctx.text.write(_table('Chapter 4: sliding-mode runs (RR working space x, body acc)',
                          ['case', 'overshoot', 'x crossings', 'switch/s', 'jerk peak',
                           'x mean [m]', 'two-state'],
                          [[k, _f(r['overshoot']), str(r['crossings']), _f(r['switch_rate'], 1),
                            _f(r['jerk_peak'], 1), _f(r['ws_mean'], 4), _f(r['fn_two_state'])]
                           for k, r in out.items()]))
    fig, axes = figure(1, 1, (6.0, 3.6))
    ks = [k for k in out if k.startswith('free')]
    axes[0].bar(range(len(ks)), [out[k]['crossings'] for k in ks])
    axes[0].set_xticks(range(len(ks)), ks, rotation=20, fontsize='small')
    axes[0].set_ylabel('sign changes of x')
    axes[0].set_title('Free response from x(0) = 0.2 m (figs 4.13-4.17, 4.21-4.28)')
    fig.savefig(os.path.join(ctx.out, 'fig4_13-28_free_response.png'), dpi=110)
    # phase planes: traces in one CSV, the regime's numbers in the JSON (without the traces)
    cols = ('t', 'x', 'v', 'sigma', 'body', 'body_v', 'demand')
    _write_csv(os.path.join(ctx.out, 'fig4_phase_plane.csv'),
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
    ctx.text.write('\n' + _table(
        f'Chapter 4 phase planes (sigma = 0: {surface} surface, c1 = {c1:g}; band '
        f'|sigma| <= {band:.3g}; B = first reach, C = sliding onset)',
        ['case', 'B [s]', 'C [s]', 'reaches before C', 'band exits', 'x(C) [mm]',
         '|x| rise after C [mm]', 'decay', 'tau [s]', 'sigma crossings/period',
         'slides (longest [s])', 'clamped', 'holds'],
        [[k, _f(p['first_reach_s']), _f(p['slide_start_s']), str(p['reaches_before_slide']),
          str(p['band_exits']), _f(1e3 * p['x_slide'], 2), _f(1e3 * p['x_rise_after'], 3),
          _f(p['decay']), _f(p['tau_s']), _f(p['sigma_crossings_per_period'], 1),
          f'{p["slide_stretches"]} ({_f(p["longest_slide_s"], 2)})',
          _f(p['clamp_fraction'], 2), str(p['holds'])]
         for k, p in pc.items()]))
    out['files'] = (['fig4_13-28_free_response.png', 'sliding_mode.csv',
                     'fig4_phase_plane.csv'] + files)
    return out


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
    from fd_drive.core import DriveParams
    return float((ctx.overrides or {}).get('drive', {}).get('mu', DriveParams().mu))


def _lockup_job(f: float, b: float, mu_static: float, settle: float, periods: int,
                win: float, drive: Mapping[str, Any] | None = None,
                k_tang: float | None = None) -> Job:
    from fd_bringup.studies.catalog import PILOT_AMPLITUDE, _pilot_overrides
    dur, t0 = sine_timing(f, settle, periods, win)
    ov = _pilot_overrides(PILOT_AMPLITUDE, f, b)
    ov['drive'] = {**ov['drive'], 'friction_model': 'seven_parameter', 'mu_static': mu_static,
                   **(drive or {})}
    from fd_drive.core import DriveParams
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
    from fd_bringup.studies.catalog import PILOT_AMPLITUDE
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
    res = _jobs(ctx, [_lockup_job(f, b, cases[c], settle, periods, win, extra.get(c), k_tang)
                      for c, f, b in keys], 'pilot lock-up')
    by = dict(zip(keys, res))
    out: dict[str, Any] = {'mu': mu, 'mu_static': cases, 'b': list(bs), 'freq_hz': list(freqs),
                           'v_threshold': LOCK_V, 't_min': LOCK_T,
                           'period_fraction': LOCK_PERIOD,
                           'amplitude': PILOT_AMPLITUDE, 'fast_dwell_s': PILOT_FAST_DWELL}
    q = ('lockup_fraction', 'stuck_fraction', 'episodes', 'longest_s', 'acc', 'on_fraction',
         'fn_at_reversal', 'fn_max')
    for c in cases:
        out[c] = {f'{f:g}': {k: [by[(c, f, b)][k] for b in bs] for k in q} for f in freqs}
    _write_csv(os.path.join(ctx.out, 'pilot_rig_lockup.csv'),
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
        ctx.text.write(_table(
            f'Pilot rig at {f:g} Hz: time locked to the table [%] / acceleration ratio '
            f'(mu {mu:g}, stiction mu_s {cases["stiction"]:g})',
            ['b', 'no stiction lock', 'stiction lock', 'fast stiction lock', 'no stiction acc',
             'stiction acc', 'fast stiction acc'],
            [[f'{b:g}'] + [_f(100 * by[(c, f, b)]['lockup_fraction'], 1) for c in cases]
             + [_f(by[(c, f, b)]['acc']) for c in cases] for b in bs]) + '\n')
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
    _write_csv(path, ['t', 'z'], rows)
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
    from fd_bringup.studies.catalog import _pilot_overrides
    dur = 2.5 if ctx.quick else 5.0
    path = _pulse_csv(os.path.join(ctx.out, 'table_pulse.csv'))
    road = {'mode': 'csv', 'csv_path': os.path.abspath(path), 'csv_kind': 'time',
            'pattern': 'single', 'single_corner': 'rr', 'enforce_limits': False}
    jobs = []
    for b in (None, TRANSIENT_B):
        ov = _pilot_overrides(0.0, 1.0, b)
        ov['road'] = dict(road)
        jobs.append(Job('quarter_car_random_50', 'passive' if b is None else None, ov,
                        duration=TRANSIENT_START + TRANSIENT_PULSE + dur,
                        reduce=red_transient,
                        reduce_args={'t_start': TRANSIENT_START + TRANSIENT_PULSE}))
    res = _jobs(ctx, jobs, 'pilot transient')
    out: dict[str, Any] = {'passive': res[0], 'balance_logic': res[1], 'b': TRANSIENT_B,
                           'lift': TRANSIENT_LIFT, 'pulse_s': TRANSIENT_PULSE}
    zeta = 0.2
    out['passive_ratio_theory'] = math.exp(-zeta * math.pi / math.sqrt(1.0 - zeta * zeta))
    rows = []
    for k in ('passive', 'balance_logic'):
        tr = out[k]['trace']
        rows += [[k, a, b_, c, d] for a, b_, c, d in zip(tr['t'], tr['x'], tr['v'],
                                                         tr['demand'])]
    _write_csv(os.path.join(ctx.out, 'fig5_22_transient.csv'),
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
    ctx.text.write(_table('Pilot rig transient (fig 5.22)',
                          ['case', 'pos overshoot [mm]', 'neg overshoot [mm]', 'neg/pos',
                           'structure changes', 'ends off'],
                          [[k, _f(1e3 * out[k]['positive_overshoot'], 2),
                            _f(1e3 * out[k]['negative_overshoot'], 2), _f(out[k]['ratio']),
                            str(out[k]['structure_changes']), str(out[k]['ends_off'])]
                           for k in ('passive', 'balance_logic')]))
    out['files'] = ['fig5_22_transient.png', 'fig5_22_transient.csv']
    return out


# ============================================================================ §5.2 power
#: Underlaps of the dissipation sweep [m] (0.1 mm App. D / §6.2 fit; 0.6 mm the §6.2 initial
#: guess) and the supply pressures [Pa] (the §5.2 estimate's 15 bar, App. D's 60 bar).
POWER_UNDERLAPS = (0.05e-3, 0.1e-3, 0.2e-3, 0.4e-3, 0.6e-3)
POWER_PRESSURES = (1.5e6, 6.0e6)


def valve_power_run(underlap: float, ps: float, *, freq: float = 2.0, duration: float = 2.0,
                    dt: float = 2e-3, settle: float = 0.2) -> dict[str, float]:
    """Drive core alone (ideal supply at ``ps`` [Pa], Appendix D otherwise, ``underlap``
    [m]): held at the centre current for ``settle`` s, then a sine current of the rated
    amplitude at ``freq`` [Hz] (spool over +-u) for ``duration`` s. Returns the mean power
    dissipated in the valve lands [W], the mean leakage (actuator -> tank) flow and the
    largest supply flow [m^3/s], and the mean actuator pressure [Pa] over the sine."""
    import dataclasses

    from fd_drive.core import Drive, DriveParams
    from fd_drive.core import power as pw
    p = dataclasses.replace(DriveParams(), underlap=underlap, cracking_pressure=ps)
    d = Drive(p, current=0.0)
    n0 = int(round(settle / dt))
    for _ in range(n0):
        d.advance(0.0, 0.0, dt)
    w, q3, q1max, pa = [], [], 0.0, []
    for k in range(int(round(duration / dt))):
        i = p.rated_current * math.sin(2.0 * math.pi * freq * (k + 1) * dt)
        d.advance(i, 0.0, dt)
        s = d.state()
        w.append(pw.valve_dissipation(s.q1, s.q3, s.ps, s.pa, p.tank_pressure))
        q3.append(s.q3)
        pa.append(s.pa)
        q1max = max(q1max, s.q1)
    return {'dissipation_w': float(np.mean(w)), 'leakage_flow': float(np.mean(q3)),
            'max_supply_flow': q1max, 'mean_pa': float(np.mean(pa))}


def study_power(ctx: Ctx) -> dict[str, Any]:
    """§5.2, eqs 5.10-5.11: pump power per damper from the supply parameters, and the power
    the underlapped valve dissipates against the underlap (eq. 4.30), drive core alone."""
    from fd_drive.core import DriveParams
    from fd_drive.core import power as pw
    p = DriveParams()
    eta = pw.pump_efficiency()
    est = {}
    for name, ps in (('thesis_15bar', pw.THESIS_PRESSURE), ('pilot_10bar', 1.0e6),
                     ('project_supply', p.cracking_pressure)):
        w = pw.pump_power(ps, p.pump_flow)
        est[name] = {'ps_pa': ps, 'pump_flow': p.pump_flow, 'mechanical_w': w,
                     'electrical_w': pw.electrical_power(w)}
    implied = {'mechanical': pw.pump_flow_for_power(pw.THESIS_POWER, pw.THESIS_PRESSURE),
               'electrical': pw.pump_flow_for_power(pw.THESIS_POWER * pw.MOTOR_EFFICIENCY,
                                                    pw.THESIS_PRESSURE)}
    us = POWER_UNDERLAPS[:3] if ctx.quick else POWER_UNDERLAPS
    dur = 0.5 if ctx.quick else 2.0
    sweep: dict[str, Any] = {}
    for ps in POWER_PRESSURES:
        runs = [valve_power_run(u, ps, duration=dur) for u in us]
        sweep[f'{ps / 1e5:g}bar'] = {
            'ps_pa': ps, 'underlap': list(us),
            **{k: [r[k] for r in runs] for k in runs[0]},
            'centre_bridge_flow': [pw.centre_bridge_flow(u, ps) for u in us],
            'pump_w_at_max_flow': [pw.pump_power(ps, r['max_supply_flow']) for r in runs]}
    out = {'efficiency': {'volumetric': pw.PUMP_VOLUMETRIC_EFFICIENCY,
                          'mechanical': pw.PUMP_MECHANICAL_EFFICIENCY, 'pump': eta,
                          'motor': pw.MOTOR_EFFICIENCY},
           'thesis_w': pw.THESIS_POWER, 'estimate': est, 'implied_pump_flow': implied,
           'valve': sweep}
    rows = [[k, e['ps_pa'], e['pump_flow'], e['mechanical_w'], e['electrical_w']]
            for k, e in est.items()]
    _write_csv(os.path.join(ctx.out, 'power_estimate.csv'),
               ['case', 'ps_pa', 'pump_flow_m3_s', 'mechanical_w', 'electrical_w'], rows)
    _write_csv(os.path.join(ctx.out, 'valve_dissipation.csv'),
               ['ps_pa', 'underlap_m', 'dissipation_w', 'leakage_flow_m3_s',
                'max_supply_flow_m3_s', 'centre_bridge_flow_m3_s', 'pump_w_at_max_flow'],
               [[s['ps_pa'], u, s['dissipation_w'][j], s['leakage_flow'][j],
                 s['max_supply_flow'][j], s['centre_bridge_flow'][j],
                 s['pump_w_at_max_flow'][j]]
                for s in sweep.values() for j, u in enumerate(s['underlap'])])
    fig, axes = figure(1, 2, (10.0, 3.6))
    for k, s in sweep.items():
        u_mm = 1e3 * np.asarray(s['underlap'])
        axes[0].plot(u_mm, s['dissipation_w'], 'o-', ms=3, label=f'Ps {k}')
        axes[1].plot(u_mm, 6e4 * np.asarray(s['leakage_flow']), 'o-', ms=3, label=f'Ps {k}')
    axes[1].axhline(6e4 * p.pump_flow, color='0.5', ls='--', label='App. D pump flow')
    axes[0].set_ylabel('valve dissipation [W]')
    axes[1].set_ylabel('mean leakage flow [l/min]')
    for ax in axes:
        ax.set_xlabel('underlap u [mm]')
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize='small')
    fig.suptitle('Power dissipated by the underlapped valve (sine current over +-u, 2 Hz)')
    fig.savefig(os.path.join(ctx.out, 'fig5_power_underlap.png'), dpi=110)
    ctx.text.write(_table('§5.2 pump power per damper (App. D pump flow '
                          f'{p.pump_flow * 6e4:.2f} l/min, eta {eta:.3f}, motor '
                          f'{pw.MOTOR_EFFICIENCY:g})', ['case', 'Ps [bar]', 'W [W]', 'W_el [W]'],
                          [[k, _f(e['ps_pa'] / 1e5, 3), _f(e['mechanical_w'], 4),
                            _f(e['electrical_w'], 4)] for k, e in est.items()]))
    ctx.text.write(_table('Valve dissipation against the underlap', ['Ps', 'u [mm]', 'W [W]',
                                                                     'leak [l/min]'],
                          [[k, _f(1e3 * u, 3), _f(s['dissipation_w'][j], 4),
                            _f(6e4 * s['leakage_flow'][j], 3)]
                           for k, s in sweep.items() for j, u in enumerate(s['underlap'])]))
    out['files'] = ['power_estimate.csv', 'valve_dissipation.csv', 'fig5_power_underlap.png']
    return out
