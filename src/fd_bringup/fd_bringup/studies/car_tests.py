"""Chapter 6: ``thesis-car-tests``, the single-wheel car tests on the rig of chapter 3
(:mod:`fd_bringup.studies.four_poster`): their controllers, friction states and model
sensitivities, the rig's filtered white noise and offset bump (§3.6.4 inputs).

No rclpy here; SI units in every JSON value and CSV column.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from scipy.signal import butter, sosfilt, sosfiltfilt

from fd_bringup.analysis.metrics import from_time, rms
from fd_bringup.batch.sweep import Job
from fd_bringup.studies.common import RR, Ctx, curves_png, fmt, run_batch, table, write_csv
from fd_bringup.studies.four_poster import CAR, car_sine_job, grid, red_car, series

#: Rig actuator bandwidth used to filter the generated rig inputs (§3.6.3: 0-25 Hz) [Hz].
RIG_BANDWIDTH = 25.0
#: RMS of the generated 25 Hz filtered white noise [m] (its level is not in the thesis).
WHITE_NOISE_RMS = 0.003
#: Height of the offset bump [m] and its three durations [s] (§3.6.4: "three different
#: periods ... to emulate different speeds"; the values are lost, team choice).
OFFSET_BUMP_HEIGHT = 0.02
OFFSET_BUMP_PERIODS = (0.1, 0.2, 0.4)
#: The accelerometer conditioning of the car tests [Hz]: §3.6.3 "a second order Butterworth
#: filter with a break frequency of 40 Hz was chosen" (analogue, so causal), and §6.3 "The
#: instrumentation is the same employed in the tests on the passively-damped car". The
#: chapter-6 accelerations (ratios, harmonic content, jerk, random RMS and bump peaks) are
#: taken through it, as the thesis measured them; the raw simulated accelerations carry the
#: 170-250 Hz alternation of the friction force, which the instrument did not pass.
INSTRUMENT_CUTOFF_HZ = 40.0
#: The friction coefficient of the §6.4 validation runs: "a trade-off value of 0.15 has been
#: chosen" from the mu sweep of fig 6.42, before the tauL, volume and back-pressure
#: sensitivities of figs 6.43-6.45 (the controller stays referred to the rated 0.4).
VALIDATION_MU = 0.15


# ============================================================================ helpers
#: Relative threshold of a half-oscillation in :func:`half_cycles` / :func:`count_oscillations`:
#: a swing counts when it passes this fraction of the record's largest |value| on the other
#: side of zero (team choice) [-].
OSC_FRACTION = 0.1
#: Cut-off of the zero-phase low-pass in :func:`count_oscillations` (above the model car's
#: 13 Hz rear wheel hop, so the wheel-hop swings a reader sees in the plot stay; below the
#: 170-250 Hz alternation of the friction force while the pad holds the corner, which a
#: reader sees as a thickened trace, not as oscillations; team choice) [Hz].
OSC_CUTOFF_HZ = 30.0


def half_cycles(x: np.ndarray, frac: float = OSC_FRACTION) -> int:
    """Half-oscillations of a transient as a Schmitt trigger counts them: with the thresholds
    +-``frac`` times the largest |x|, one count each time x passes the threshold on the side
    opposite to the last one counted (the first pass of either counts too). A ripple smaller
    than the threshold band never counts; swings below ``frac`` of the peak do not count."""
    x = np.asarray(x, float)
    peak = float(np.max(np.abs(x))) if len(x) else 0.0
    if peak == 0.0:
        return 0
    th = frac * peak
    state = np.where(x > th, 1, np.where(x < -th, -1, 0))
    lv = state[state != 0]
    return int(len(lv) and 1 + np.sum(lv[1:] != lv[:-1]))


def count_oscillations(x: np.ndarray, dt: float, frac: float = OSC_FRACTION,
                       cutoff: float = OSC_CUTOFF_HZ) -> int:
    """"The number of oscillations after the bump" (§3.5.2, §3.6.4, §6.3.2) as a reader counts
    them on the plot: :func:`half_cycles` of ``x`` (sampled every ``dt`` [s]) after a
    zero-phase low-pass at ``cutoff`` [Hz] (2nd-order Butterworth run forwards and backwards),
    so that chatter and switching spikes ("some spikes are present because of the switching
    logic", §5.3, told apart from the oscillations there) do not count as oscillations."""
    x = np.asarray(x, float)
    if len(x) > 12 and 0.0 < cutoff < 0.5 / dt:
        x = sosfiltfilt(butter(2, cutoff, fs=1.0 / dt, output='sos'), x)
    return half_cycles(x, frac)


def instrument_filter(x: np.ndarray, dt: float, cutoff: float = INSTRUMENT_CUTOFF_HZ
                      ) -> np.ndarray:
    """``x`` (sampled every ``dt`` [s], from the start of the run) through the car tests'
    accelerometer conditioning: a 2nd-order Butterworth low-pass at ``cutoff`` [Hz], causal
    (an analogue filter), along the first axis."""
    x = np.asarray(x, float)
    if len(x) < 3 or not 0.0 < cutoff < 0.5 / dt:
        return x
    return sosfilt(butter(2, cutoff, fs=1.0 / dt, output='sos'), x, axis=0)


def measured(run: Mapping[str, Any], cutoff: float = INSTRUMENT_CUTOFF_HZ) -> dict[str, Any]:
    """A copy of ``run`` whose body corner accelerations and wheel velocities (the wheel
    accelerometers' signal after differentiation, a linear operation the filter commutes
    with) passed :func:`instrument_filter`."""
    t = np.asarray(run['t'], float)
    dt = float(np.median(np.diff(t)))
    out = dict(run)
    for k in ('corner_acc', 'unsprung_vel'):
        out[k] = instrument_filter(np.asarray(run[k], float), dt, cutoff)
    return out


def red_car_measured(run: Mapping[str, Any], freq: float, t_start: float) -> dict[str, Any]:
    """:func:`fd_bringup.studies.four_poster.red_car` of the accelerations as the car tests
    measured them (:func:`measured`, 40 Hz conditioning, §3.6.3); same keys."""
    return red_car(measured(run), freq, t_start)


def car_test_job(f: float, amp: float, variant: str | None, settle: float, periods: int,
                 win: float, extra: Mapping[str, Mapping[str, Any]] | None = None) -> Job:
    """A chapter-6 single-wheel sine run at RR, reduced by :func:`red_car_measured`."""
    job = car_sine_job(f, 'single', amp, variant, settle, periods, win, extra=extra)
    job.reduce = red_car_measured
    return job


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
    n = int(round(duration * rate)) + 1
    rng = np.random.default_rng(seed)
    sos = butter(2, fc, fs=rate, output='sos')
    z = sosfilt(sos, rng.standard_normal(n + 2000))[2000:]
    z = (z - z.mean()) * (level / rms(z - z.mean()))
    t = np.arange(n) / rate
    write_csv(path, ['t', 'z'], [[float(a), float(b)] for a, b in zip(t, z)])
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
    write_csv(path, ['t', 'z'], [[float(a), float(b)] for a, b in zip(t, z)])
    return path


# ============================================================================ reductions
def red_car_transient(run: Mapping[str, Any], t_start: float = 0.0) -> dict[str, Any]:
    """Random / bump responses at RR: rms, peaks and half-oscillation count of the body
    corner acceleration as measured (:func:`measured`, the 40 Hz conditioning of §3.6.3),
    rms working space; the road input's rms."""
    m = from_time(run['t'], t_start)
    body = np.asarray(measured(run)['corner_acc'])[m, RR]
    return {'rms_acc': rms(body), 'max_acc': float(body.max()), 'min_acc': float(body.min()),
            'oscillations': count_oscillations(body, float(np.median(np.diff(
                np.asarray(run['t'])[m])))),
            'rms_ws': rms(np.asarray(run['working_space'])[m, RR]),
            'input_rms': rms(np.asarray(run['road'])[m, RR])}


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
#: Figs 6.43-6.45 vary one parameter of the validation model, whose friction coefficient §6.4
#: set to VALIDATION_MU after fig 6.42; their baseline is ``validation mu=0.15``. The drive-fit
#: cases (underlap, kls) stay around ``X`` (``nominal``, mu 0.4).
_VAL = {'mu': VALIDATION_MU}
SENS_CASES: dict[str, dict[str, dict[str, Any]]] = {
    'mu=0.1': {'drive': {'mu': 0.1}}, 'mu=0.2': {'drive': {'mu': 0.2}},
    'mu=0.3': {'drive': {'mu': 0.3}},
    'validation mu=0.15': {'drive': dict(_VAL)},
    'tauL-50%': {'drive': {**_VAL, 'tau_l': 0.02}},
    'tauL+50%': {'drive': {**_VAL, 'tau_l': 0.06}},
    'volume x10': {'drive': {**_VAL, 'actuator_volume': 1e-3}},
    'back-pressure +2 bar': {'drive': {**_VAL, 'tank_pressure': 2e5}},
    'underlap x0.5': {'drive': {'underlap': 5e-5}}, 'underlap x2': {'drive': {'underlap': 2e-4}},
    'kls=0.5': {'drive': {'leakage_coefficient': 0.5}},
    'kls=2.5': {'drive': {'leakage_coefficient': 2.5}},
}


#: Cases of CAR_CASES repeated on the coarse grid without the drive's back-pressure floor
#: (``drive.leakage`` false), the diagnosis of figs 6.24 and 6.26 (``no_floor`` in the JSON):
#: the real car had the floor (§6.2: "A 2-bar back pressure is present"), so this is the
#: alternative reading, not the set-up.
NO_FLOOR_CASES = ('X_3mm', 'X_5mm', 'X', 'XV', 'XVV')


def _no_floor(label: str) -> tuple[str | None, dict[str, dict[str, Any]], float]:
    v, ov, a = CAR_CASES[label]
    out = {k: dict(x) for k, x in ov.items()}
    out['drive'] = {**out.get('drive', {}), 'leakage': False}
    return v, out, a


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
        freqs, coarse = sorted(grid(1.0, 5.0, 0.5) + [2.2]), grid(1.0, 5.0, 1.0)
        settle, periods, win = 2.5, 4, 2.5
        noise_dur, noise_t0, bump_dur = 10.0, 2.0, 3.0
        periods_b = OFFSET_BUMP_PERIODS
        sens = SENS_CASES
    tim = (settle, periods, win)
    jobs: list[Job] = []
    for v, ov, a in CAR_CASES.values():
        jobs += [car_test_job(f, a, v, *tim, extra=ov) for f in freqs]
    for ov in sens.values():
        jobs += [car_test_job(f, 0.007, None, *tim, extra=ov) for f in coarse]
    for label in NO_FLOOR_CASES:
        v, ov, a = _no_floor(label)
        jobs += [car_test_job(f, a, v, *tim, extra=ov) for f in coarse]
    noise = white_noise_csv(os.path.join(ctx.out, 'white_noise_25hz.csv'), noise_dur + 0.5)
    for v in ('passive', None):
        jobs.append(_csv_job(noise, v, noise_dur, noise_t0))
    for T in periods_b:
        path = offset_bump_csv(os.path.join(ctx.out, f'offset_bump_{T * 1e3:g}ms.csv'), T,
                               duration=bump_dur + 0.5)
        for v in ('passive', None):
            jobs.append(_csv_job(path, v, bump_dur, 0.0))
    res = run_batch(ctx, jobs, 'car tests')
    out: dict[str, Any] = {'freq_hz': freqs, 'sensitivity_freq_hz': coarse, 'cases': {},
                           'sensitivity': {}, 'no_floor': {}}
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
        c = {k: series(rs, 'rr', k) for k in keys}
        c.update({k: series(rs, None, k) for k in ('thd_body', 'thd_ws', 'jerk_peak',
                                                   'acc_peak')})
        out[group][label] = c
        name = f'{label} no floor' if group == 'no_floor' else label
        rows.extend([name, f] + [c[k][j] for k in c] for j, f in enumerate(fs))
        return c

    for label in CAR_CASES:
        c = case('cases', label, freqs)
    ck = list(c)
    for label in sens:
        case('sensitivity', label, coarse)
    for label in NO_FLOOR_CASES:
        case('no_floor', label, coarse)
    write_csv(os.path.join(ctx.out, 'car_tests.csv'), ['case', 'freq_hz'] + ck, rows)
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
        files.append(curves_png(
            os.path.join(ctx.out, name + '.png'), title + ', RR wheel 7 mm',
            [('body_wheel', 'RR body/wheel acc [-]'), ('ws_road', 'RR working space/input [-]'),
             ('wheel_road', 'RR wheel/road acc [-]'), ('thd_body', 'harmonic content [-]')],
            freqs, {k: cs[k] for k in labels}))
    for name, labels, title in (
            ('fig6_42_mu', ['nominal', 'mu=0.1', 'mu=0.2', 'mu=0.3'], 'mu 0.1-0.3 (fig 6.42)'),
            ('fig6_43_tauL', ['validation mu=0.15', 'tauL-50%', 'tauL+50%'],
             'tauL +-50 %, mu 0.15 (fig 6.43)'),
            ('fig6_44-45_volume_backpressure', ['validation mu=0.15', 'volume x10',
                                                'back-pressure +2 bar'],
             'volume x10, back-pressure, mu 0.15 (figs 6.44, 6.45)'),
            ('fig6_13-14_underlap_leakage', ['nominal', 'underlap x0.5', 'underlap x2',
                                             'kls=0.5', 'kls=2.5'],
             'underlap and leakage coefficient (figs 6.13, 6.14)')):
        present = [k for k in labels if k in out['sensitivity']]
        if len(present) > 1:
            files.append(curves_png(
                os.path.join(ctx.out, name + '.png'), title + ', RR wheel 7 mm',
                [('body_wheel', 'RR body/wheel acc [-]')], coarse,
                {k: out['sensitivity'][k] for k in present}))
    out['files'] = [os.path.basename(p) for p in files]
    ctx.text.write(table('Car test, RR wheel 7 mm: RR body/wheel acceleration ratio',
                         ['f [Hz]'] + list(CAR_CASES),
                         [[f'{f:g}'] + [fmt(cs[k]['body_wheel'][j]) for k in CAR_CASES]
                          for j, f in enumerate(freqs)]) + '\n')
    ctx.text.write(table('Sensitivities (balance logic b = 2.5): RR body/wheel ratio',
                         ['f [Hz]'] + list(out['sensitivity']),
                         [[f'{f:g}'] + [fmt(out['sensitivity'][k]['body_wheel'][j])
                                        for k in out['sensitivity']]
                          for j, f in enumerate(coarse)]))
    return out
