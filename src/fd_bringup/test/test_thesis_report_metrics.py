"""Metrics behind the chapter-4 and figure-6.40 rows of ``thesis-report.md`` on synthetic
signals with known answers: the bump's number of oscillations (chatter must not count), the
acceleration chatter of fig 4.16, the quadrant, sign and three-state shares of the
sliding-mode reduction, and the checks built on them."""

import math

import numpy as np
import pytest
from fd_bringup.studies import car_tests as ct
from fd_bringup.studies import sliding_mode as sm
from fd_bringup.studies import thesis_report as tr

DT = 0.002   # the batch engine's 500 Hz record


def _decaying_sine(ratio=0.5, f=2.0, dur=4.0, t0=0.5):
    """exp(-s t) sin(2 pi f t) from t0 on, zero before: successive extrema in the exact ratio
    ``ratio``, the first extremum the largest."""
    t = np.arange(0.0, dur, DT)
    s = -math.log(ratio) * 2.0 * f          # ratio = exp(-s / (2 f)) per half-period
    tt = np.clip(t - t0, 0.0, None)
    return t, np.where(t >= t0, np.exp(-s * tt) * np.sin(2.0 * math.pi * f * tt), 0.0)


def test_half_cycles_of_a_decaying_sine():
    # half-cycle peaks P, P/2, P/4, P/8, P/16...: four above 10 % of the peak (P/8 = 0.125)
    t, x = _decaying_sine(0.5)
    assert ct.half_cycles(x, 0.1) == 4
    assert ct.half_cycles(x, 0.2) == 3      # P/8 no longer counts
    assert ct.count_oscillations(x, DT) == 4
    assert ct.half_cycles(np.zeros(10)) == 0
    assert ct.half_cycles(-x) == 4
    # ratio 0.7: peaks 0.7^k > 0.1 for k = 0..6
    assert ct.count_oscillations(_decaying_sine(0.7)[1], DT) == 7


@pytest.mark.parametrize('amp,f_ch', [(0.05, 200.0), (0.3, 200.0), (0.3, 150.0),
                                      (0.5, 247.0)])
def test_chatter_does_not_count_as_oscillations(amp, f_ch):
    """A decaying sine with high-frequency chatter superimposed (amplitude ``amp`` of the peak,
    all along the record as on the controlled car) counts like the clean one."""
    t, x = _decaying_sine(0.5)
    clean = ct.count_oscillations(x, DT)
    noisy = x + amp * np.max(np.abs(x)) * np.sin(2.0 * math.pi * f_ch * t)
    assert ct.count_oscillations(noisy, DT) == clean == 4
    # the old rule (every extremum above 10 % of the peak) counted the chatter
    d = np.diff(noisy)
    idx = np.nonzero(np.sign(d[1:]) * np.sign(d[:-1]) < 0)[0] + 1
    assert int(np.sum(np.abs(noisy[idx]) > 0.1 * np.max(np.abs(noisy)))) > 50


def test_chatter_below_the_threshold_needs_no_filter():
    t, x = _decaying_sine(0.5)
    # a ripple of 2 % of the peak: it moves no half-cycle peak (P/8, P/16) across 10 % and is
    # far narrower than the +-10 % band around zero
    noisy = x + 0.02 * np.max(np.abs(x)) * np.sin(2.0 * math.pi * 200.0 * t)
    assert ct.half_cycles(noisy) == ct.half_cycles(x) == 4


def test_acc_chatter_measures_the_chatter_from_c_on():
    """Fig 4.16: an exponentially decaying mean level, smooth before C = 1 s, with a 120 Hz
    chatter of amplitude 2 m/s2 from C on."""
    t = np.arange(0.0, 3.0, DT)
    level = -3.0 * np.exp(-t / 0.3)
    acc = level + np.where(t >= 1.0, 2.0 * np.sin(2.0 * math.pi * 120.0 * t), 0.0)
    after = sm.acc_chatter(t, acc, 1.05)
    before = sm.acc_chatter(t, acc, 0.2, 0.95)
    assert after['hz'] == pytest.approx(120.0, abs=1.0)
    assert after['rms'] == pytest.approx(2.0 / math.sqrt(2.0), rel=0.05)
    assert before['rms'] < 0.02 * after['rms']
    assert math.isnan(sm.acc_chatter(t, acc, 5.0)['rms'])


def _run(t, x, v, dem, fd, acc=None, tyre=None):
    z4 = np.zeros((len(t), 4))

    def rr(a):
        out = z4.copy()
        out[:, 3] = a
        return out
    return {'t': t, 'working_space': rr(x), 'working_space_rate': rr(v),
            'cg_acc': np.zeros(len(t)) if acc is None else acc,
            'normal_force': rr(np.abs(fd) / 0.4), 'fn_demand': rr(dem), 'friction_force': rr(fd),
            'tyre_force': rr(np.zeros(len(t)) if tyre is None else tyre), 'meta': {}}


def test_quadrant_sign_and_three_state_shares():
    """Law (4.44) sampled at 100 Hz and held: on only where x v < 0 at the samples; the
    friction force +U sgn(x) while on opposes the spring force -ks x and has three levels."""
    t = np.arange(0.0, 2.0, DT)
    x = np.sin(2.0 * math.pi * t)
    v = 2.0 * math.pi * np.cos(2.0 * math.pi * t)
    k = np.floor(t / sm.T_CTRL + 1e-9).astype(int)            # sample index of each record
    ts = k * sm.T_CTRL
    on = np.sin(2.0 * math.pi * ts) * np.cos(2.0 * math.pi * ts) < 0.0   # decided at samples
    dem = np.where(on, 1000.0, 0.0)
    fd = np.where(on, 400.0 * np.sign(x), 0.0)
    r = sm.red_smc(_run(t, x, v, dem, fd))
    assert r['on_q24'] == pytest.approx(1.0)
    assert r['on_with_xv_neg'] < 0.99                          # the hold spills over
    assert r['fd_right_sign'] == pytest.approx(1.0, abs=0.02)
    assert r['fd_three_state'] == pytest.approx(1.0)
    # the wrong sign (friction with the spring force) and a ramping force
    r2 = sm.red_smc(_run(t, x, v, dem, -fd))
    assert r2['fd_right_sign'] == pytest.approx(0.0, abs=0.02)
    ramp = fd * np.clip((t % 0.25) / 0.25, 0.0, 1.0)
    assert sm.red_smc(_run(t, x, v, dem, ramp))['fd_three_state'] < 0.7   # square wave: 1
    # a law on in every quadrant
    r3 = sm.red_smc(_run(t, x, v, np.full(len(t), 1000.0), fd))
    assert r3['on_q24'] == pytest.approx(0.5, abs=0.05)


def test_half_cycles_of_the_body_acceleration_and_tyre_force():
    """c423's signals: an overdamped decay's acceleration (two lobes) with chatter on top and a
    lightly damped 14 Hz tyre force."""
    t = np.arange(0.0, 3.0, DT)
    acc = (-10.0 * np.exp(-((t - 0.1) / 0.05) ** 2) + 6.0 * np.exp(-((t - 0.4) / 0.15) ** 2)
           + 0.5 * np.sin(2.0 * math.pi * 200.0 * t))
    xs = 0.2 * np.exp(-t)
    tyre = 300.0 * np.exp(-3.0 * t) * np.sin(2.0 * math.pi * 14.0 * t)
    r = sm.red_smc(_run(t, xs, np.gradient(xs, t), np.zeros(len(t)), np.zeros(len(t)), acc,
                        tyre))
    assert r['acc_half_cycles'] == 2
    assert r['tyre_half_cycles'] >= 10


def test_chapter4_setup_follows_the_thesis_text():
    """§4.4-4.6 (no pressure when off), §4.2.3 (velocity as an algebraic block): the controlled
    chapter-4 runs get them, the passive ones and the *_default_drive runs do not."""
    road = {'mode': 'four_poster'}
    v, ov = sm._smc_ov('one_dof', 'relay_smc', road)
    assert v is None and ov['drive'] == {'leakage': False}
    assert ov['controller']['signal_chain'] == 'thesis'
    assert ov['plant']['preset'] == 'study_4_4_controlled'         # zeta 0.1, §4.4
    v, ov = sm._smc_ov('quarter_car', 'relay_smc', road, False)
    assert 'drive' not in ov and 'signal_chain' not in ov['controller']
    v, ov = sm._smc_ov('one_dof', None, road)
    assert v == 'passive' and 'drive' not in ov and 'controller' not in ov


def _bump(p_osc, x_osc, p_pk=3.0, x_pk=3.2):
    def one(n, pk):
        return {'max_acc': pk, 'min_acc': -pk / 2, 'oscillations': n}
    return {'thesis-car-tests': {'offset_bump': {
        '0.2': {'passive': one(p_osc, p_pk), 'X': one(x_osc, x_pk)}}}}


def test_c640_compares_counts_and_peaks():
    ok, detail = tr.c640(_bump(7, 7))
    assert ok and '7/7' in detail and '30 Hz' in detail
    assert tr.c640(_bump(7, 8))[0]                   # within one half-oscillation
    assert not tr.c640(_bump(7, 5))[0]
    assert not tr.c640(_bump(7, 7, 3.0, 2.5))[0]     # controlled better: not "worse"


def _sm_results(after, before, level, hz=120.0):
    case = {'acc_chatter_rms_after': after, 'acc_chatter_rms_before': before,
            'acc_level_rms_after': level, 'acc_chatter_hz_after': hz}
    return {'thesis-sliding-mode': {
        'free_1dof_smc': {'switch_rate': 40.0},
        'phase_plane': {'cases': {'free_1dof_smc': case, 'free_1dof_smc_default_drive': case}}}}


def test_c416_reads_the_acceleration_chatter():
    assert tr.c416(_sm_results(2.0, 0.1, 0.5))[0]
    assert not tr.c416(_sm_results(2.0, 1.5, 0.5))[0]     # chatters before C as much
    assert not tr.c416(_sm_results(0.2, 0.01, 0.5))[0]    # not visible over the mean level
    assert not tr.c416(_sm_results(None, 0.1, 0.5))[0]    # no C
    assert '120 Hz' in tr.c416(_sm_results(2.0, 0.1, 0.5))[1]
