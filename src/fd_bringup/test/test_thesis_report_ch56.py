"""Set-ups and checks behind the chapter-5 and chapter-6 rows of ``thesis-report.md``: the
chapter-5 simulation set-up (no back-pressure floor, thesis signal chain), the car tests'
40 Hz accelerometer conditioning (§3.6.3) on synthetic signals, the §6.4 validation baseline
(mu 0.15) of figs 6.43-6.45, and the checks built on them."""

import math

import numpy as np
import pytest
from fd_bringup.studies import car_tests as ct
from fd_bringup.studies import quarter_car as qc
from fd_bringup.studies import thesis_report as tr
from fd_bringup.studies import time_histories as sth

DT = 0.002   # the batch engine's 500 Hz record


# ============================================================================ chapter 5 set-up
def test_chapter5_setup_only_on_controlled_runs():
    """§5.3: controlled quarter-car runs without the back-pressure floor, the demand map the
    project's (linear range, §2.5.5); the passive runs unchanged; a run's own overrides
    win."""
    ov = qc.ch5_overrides(None)
    assert ov == {'drive': {'leakage': False}}
    assert 'signal_chain' not in qc.CH5_CONTROLLER
    assert qc.ch5_overrides('passive') == {}
    ov = qc.ch5_overrides('z1z2', {'drive': {'mu': 0.3}, 'road': {'amplitude': 0.02}})
    assert ov['drive'] == {'leakage': False, 'mu': 0.3}
    assert ov['road'] == {'amplitude': 0.02}
    assert qc.ch5_overrides(None, {'drive': {'leakage': True}})['drive']['leakage'] is True


def test_chapter5_jobs_carry_the_setup():
    job = qc._qc_sine_job(2.0, 0.02, 'z2', 0.5, 0.5, 2, 0.5, 1.0)
    assert job.overrides['drive'] == {'leakage': False, 'mu': 0.5}
    assert 'drive' not in qc._qc_sine_job(2.0, 0.02, 'passive', None, 0.5, 2, 0.5,
                                          1.0).overrides
    job = sth._qc_job('z1', 1.5, 0.5, 2)
    assert job.overrides['drive'] == qc.CH5_DRIVE
    assert 'drive' not in sth._qc_job('passive', 1.5, 0.5, 2).overrides


# ============================================================================ chapter 6 set-up
def test_instrument_filter_is_a_40hz_second_order_butterworth():
    """Steady sines through the causal filter: unity at DC, -3 dB at 40 Hz, -12 dB/octave
    above (2nd order): 200 Hz chatter passes at about (40/200)^2 = 4 %."""
    t = np.arange(0.0, 4.0, DT)

    def gain(f):
        y = ct.instrument_filter(np.sin(2 * math.pi * f * t), DT)
        return float(np.sqrt(2.0) * np.sqrt(np.mean(y[t > 2.0] ** 2)))
    assert gain(2.0) == pytest.approx(1.0, abs=0.01)
    assert gain(40.0) == pytest.approx(1.0 / math.sqrt(2.0), rel=0.03)
    assert gain(200.0) < 0.06
    # 2-D input: column by column
    x = np.column_stack([np.sin(2 * math.pi * 2.0 * t), np.zeros_like(t)])
    y = ct.instrument_filter(x, DT)
    assert y.shape == x.shape and not np.any(y[:, 1])


def _car_run(chatter=0.0):
    """A sine run as the batch engine records it: body and wheel of RR at 3 Hz, the body
    acceleration with optional 200 Hz chatter of amplitude ``chatter`` [m/s^2]."""
    t = np.arange(0.0, 3.0, DT)
    w = 2 * math.pi * 3.0
    z0 = 0.007 * np.sin(w * t)
    body = 0.5 * w ** 2 * 0.007 * np.sin(w * t) + chatter * np.sin(2 * math.pi * 200.0 * t)
    z = np.zeros((len(t), 4))

    def col(x):
        out = z.copy()
        out[:, 3] = x
        return out
    return {'t': t, 'road': col(z0), 'corner_acc': col(body),
            'unsprung_vel': col(0.007 * w * np.cos(w * t)),
            'working_space': col(0.5 * z0), 'pitch': t * 0, 'roll': t * 0, 'cg_acc': t * 0}


def test_measured_ratio_ignores_chatter_the_instrument_does_not_pass():
    clean = ct.red_car_measured(_car_run(), 3.0, 1.0)['rr']['body_wheel']
    noisy = ct.red_car_measured(_car_run(2.0), 3.0, 1.0)['rr']['body_wheel']
    raw = ct.red_car(_car_run(2.0), 3.0, 1.0)['rr']['body_wheel']
    # the 3 Hz ratio is 0.5 (the filter's phase and gain at 3 Hz are the same for both)
    assert clean == pytest.approx(0.5, rel=0.01)
    assert noisy == pytest.approx(clean, rel=0.03)
    assert raw > 1.5 * clean          # unfiltered, the 2 m/s^2 chatter dominates


def test_car_test_jobs_use_the_measured_reduction_and_the_validation_baseline():
    job = ct.car_test_job(2.0, 0.007, None, 0.5, 2, 0.5)
    assert job.reduce is ct.red_car_measured
    assert ct.SENS_CASES['validation mu=0.15']['drive'] == {'mu': ct.VALIDATION_MU}
    for k in ('tauL-50%', 'tauL+50%', 'volume x10', 'back-pressure +2 bar'):
        assert ct.SENS_CASES[k]['drive']['mu'] == ct.VALIDATION_MU == 0.15
    for k in ('mu=0.1', 'underlap x2', 'kls=0.5'):
        assert ct.SENS_CASES[k]['drive'].get('mu', 0.1) != ct.VALIDATION_MU


# ============================================================================ checks
def _ct62(p, x):
    f = [1.0, 1.5, 2.0, 2.5, 3.0, 4.0, 5.0]
    return {'thesis-car-tests': {'freq_hz': f, 'cases': {
        'passive': {'body_wheel': p}, 'X': {'body_wheel': x}}}}


def test_c622_a_tie_is_no_passive_advantage():
    p = [1.0, 1.4, 1.6, 1.8, 1.0, 0.4, 0.235]
    x = [1.5, 0.6, 0.8, 0.9, 0.7, 0.3, 0.2352]      # 5 Hz: +0.1 %, the curves coincide
    ok, detail = tr.c622(_ct62(p, x))
    assert ok and 'at [1.0] Hz' in detail
    x[-1] = 0.25                                     # +6 %: the passive is better there
    assert not tr.c622(_ct62(p, x))[0]


def _sens(base, **cases):
    f = [1.0, 2.0, 3.0, 4.0, 5.0]
    s = {'nominal': {'body_wheel': [9.0] * 5}, 'validation mu=0.15': {'body_wheel': base}}
    s.update({k.replace('_', ' '): {'body_wheel': v} for k, v in cases.items()})
    return {'thesis-car-tests': {'sensitivity_freq_hz': f, 'sensitivity': s}}


def test_sensitivity_checks_use_the_validation_baseline():
    base = [1.0, 1.0, 1.0, 1.0, 1.0]
    r = _sens(base, **{'tauL-50%': [1.3, 1.02, 1.0, 0.98, 1.0],
                       'tauL+50%': [0.8, 1.0, 1.03, 1.0, 1.0]})
    ok, detail = tr.c643(r)
    assert ok and 'validation mu=0.15' in detail        # 'nominal' (9.0) would fail
    r = _sens(base, volume_x10=[1.0, 1.01, 1.3, 1.4, 1.2],
              **{'back-pressure +2 bar': [1.2, 1.0, 1.05, 1.05, 1.05]})
    assert tr.c644(r)[0] and tr.c645(r)[0]
    # an older result without the validation case falls back to 'nominal'
    r['thesis-car-tests']['sensitivity'].pop('validation mu=0.15')
    assert 'nominal' in tr.c644(r)[1]


def test_no_floor_cases_drop_only_the_floor():
    for label in ct.NO_FLOOR_CASES:
        v, ov, a = ct._no_floor(label)
        v0, ov0, a0 = ct.CAR_CASES[label]
        assert (v, a) == (v0, a0) and ov['drive']['leakage'] is False
        assert {k: x for k, x in ov.items() if k != 'drive'} == ov0
    assert 'drive' not in ct.CAR_CASES['XV'][1]       # the table itself is not changed


def _laws(x, xv, xvv, p=(0.9, 0.9, 0.9)):
    f = [1.0, 2.0, 3.0]

    def c(bw, wr=None):
        return {'body_wheel': list(bw), 'wheel_road': list(wr if wr is not None else bw)}
    return {'thesis-car-tests': {'freq_hz': f, 'cases': {
        'passive': c(p), 'X': c(x), 'XV': c(xv), 'XVV': c(xvv)}}}


def test_c626_names_identical_laws_and_c627_reads_ties_as_ties():
    ok, detail = tr.c626(_laws([0.5, 0.6, 0.3], [0.5, 0.6, 0.3], [0.6, 0.7, 0.4]))
    assert not ok and 'XV identical to X' in detail
    assert tr.c626(_laws([0.5, 0.6, 0.3], [0.52, 0.6, 0.3], [0.6, 0.7, 0.4]))[0]
    # wheel/road: passive 1.0 at 1 Hz equals the controllers' (the wheel follows the road)
    r = _laws([1.0, 1.3, 1.2], [1.0, 1.3, 1.2], [1.0, 1.4, 1.3], p=(1.0, 0.9, 0.9))
    assert tr.c627(r)[0]
    r = _laws([0.95, 1.3, 1.2], [1.0, 1.3, 1.2], [1.0, 1.4, 1.3], p=(1.0, 0.9, 0.9))
    assert not tr.c627(r)[0]                          # X visibly below passive at 1 Hz


def test_c624_reports_the_no_floor_spread():
    f = [1.0, 2.0]
    cases = {'X_3mm': {'body_wheel': [1.0, 0.3]}, 'X_5mm': {'body_wheel': [1.0, 0.5]},
             'X': {'body_wheel': [1.0, 0.6]}}
    nf = {k: {'body_wheel': [1.0, 0.6]} for k in cases}
    ok, detail = tr.c624({'thesis-car-tests': {'freq_hz': f, 'cases': cases, 'no_floor': nf}})
    assert not ok and 'without the back-pressure floor' in detail and '0%' in detail


def _fn(rise, fall, off=0.3, jerk=2.0):
    return {'fn': {'rise_index': rise, 'fall_index': fall, 'jerk_index': jerk},
            'fn_off_share': off}


def _nf(**kw):
    base = {'b=2.5,z1=0,z2=0': _fn(8.0, 3.6), 'b=2.5,z1=0.2,z2=0': _fn(8.2, 6.6),
            'b=2.5,z1=0,z2=0.2': _fn(8.7, 3.4), 'b=2.5,z1=0.2,z2=0.2': _fn(8.9, 2.9, 0.0)}
    base.update(kw)
    return {'thesis-time-histories': {'normal_force': base}}


def test_c57_10_compares_z1_with_the_pure_position_law():
    """z1=0.2,z2=0 need not rise faster than z1=z2=0.2 (same on transition): sharper than X on
    both and the largest rise + fall is what §5.3 says."""
    ok, detail = tr.c57_10(_nf())
    assert ok and 'sharpest in rise + fall: True' in detail
    # z1 not sharper than X on the off transition
    assert not tr.c57_10(_nf(**{'b=2.5,z1=0.2,z2=0': _fn(8.2, 3.0)}))[0]
    # z2's fall index within 1 % of X's: no smoothing
    assert not tr.c57_10(_nf(**{'b=2.5,z1=0,z2=0.2': _fn(8.7, 3.58)}))[0]
    # z1=z2=0.2 resting at its off level
    assert not tr.c57_10(_nf(**{'b=2.5,z1=0.2,z2=0.2': _fn(8.9, 2.9, 0.2)}))[0]
