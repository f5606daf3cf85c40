"""Deterministic road modes against their definitions: patterns, sweeps, road sine, bump."""

from __future__ import annotations

import math

import numpy as np
import pytest
from fd_road.core import CORNERS, MODES, RoadModel, RoadParams

A = 0.007
F = 2.0

SIGNS = {
    'bounce': (1, 1, 1, 1),
    'pitch': (1, 1, -1, -1),
    'roll': (1, -1, 1, -1),
    'warp': (1, -1, -1, 1),
}


def _numeric_rate(m: RoadModel, t: np.ndarray, h: float = 1e-6) -> np.ndarray:
    zp, _ = m.sample_many(t + h)
    zm, _ = m.sample_many(t - h)
    return (zp - zm) / (2.0 * h)


@pytest.mark.parametrize('pattern', sorted(SIGNS))
def test_pattern_signs_per_corner(pattern):
    m = RoadModel(RoadParams(mode='four_poster', pattern=pattern, amplitude=A, frequency=F,
                             phase=0.3))
    t = np.linspace(0.0, 1.0, 101)
    z, zd = m.sample_many(t)
    s = A * np.sin(2 * math.pi * F * t + 0.3)
    sd = A * 2 * math.pi * F * np.cos(2 * math.pi * F * t + 0.3)
    np.testing.assert_allclose(z, s[:, None] * np.array(SIGNS[pattern]), atol=1e-15)
    np.testing.assert_allclose(zd, sd[:, None] * np.array(SIGNS[pattern]), atol=1e-13)


@pytest.mark.parametrize('corner', CORNERS)
def test_single_pattern_drives_one_corner(corner):
    m = RoadModel(RoadParams(mode='four_poster', pattern='single', single_corner=corner))
    z, _ = m.sample_many(np.linspace(0.0, 1.0, 57))
    j = CORNERS.index(corner)
    others = [k for k in range(4) if k != j]
    assert np.all(z[:, others] == 0.0)
    assert math.isclose(np.abs(z[:, j]).max(), A, rel_tol=1e-3)


def test_ramp_fades_in_smoothly():
    tr = 1.5
    p = RoadParams(mode='four_poster', pattern='bounce', ramp_time=tr, frequency=F)
    m = RoadModel(p)
    m0 = RoadModel(RoadParams(mode='four_poster', pattern='bounce', frequency=F))
    z, zd = m.sample(0.0)
    assert np.all(z == 0.0) and np.all(zd == 0.0)
    t = np.linspace(tr, tr + 2.0, 50)
    np.testing.assert_allclose(m.sample_many(t)[0], m0.sample_many(t)[0], atol=1e-15)
    # inside the ramp the envelope is below 1 and the rate is the product-rule derivative
    t = np.linspace(0.01, tr - 0.01, 200)
    assert np.all(np.abs(m.sample_many(t)[0]) <= np.abs(m0.sample_many(t)[0]) + 1e-15)
    np.testing.assert_allclose(m.sample_many(t)[1], _numeric_rate(m, t), atol=1e-6)


def test_stepped_sweep_is_phase_continuous_and_periodic_in_each_dwell():
    steps = (1.0, 2.5, 4.0)
    dwell = 3.0
    m = RoadModel(RoadParams(mode='sine_sweep', pattern='bounce', sweep_steps=steps,
                             sweep_dwell=dwell))
    for k, f in enumerate(steps):
        t = k * dwell + np.linspace(0.1, dwell - 1.0 / f - 0.1, 20)
        np.testing.assert_allclose(m.sample_many(t)[0], m.sample_many(t + 1.0 / f)[0],
                                   atol=1e-12)
        _, zd = m.sample_many(t)
        assert math.isclose(np.abs(zd[:, 0]).max(), A * 2 * math.pi * f, rel_tol=0.2)
    for k in range(1, len(steps)):
        tb = k * dwell
        z1, _ = m.sample(tb - 1e-9)
        z2, _ = m.sample(tb + 1e-9)
        np.testing.assert_allclose(z1, z2, atol=1e-9 * A * 2 * math.pi * max(steps) * 2)


@pytest.mark.parametrize('kind', ['linear', 'log'])
def test_chirp_cycle_count(kind):
    f0, f1, dur = 1.0, 5.0, 20.0
    m = RoadModel(RoadParams(mode='sine_sweep', pattern='bounce', sweep_kind=kind, sweep_f0=f0,
                             sweep_f1=f1, sweep_duration=dur, phase=0.0))
    t = np.linspace(0.0, dur, 200001)
    z, _ = m.sample_many(t)
    crossings = np.count_nonzero(np.diff(np.signbit(z[1:, 0])))
    if kind == 'linear':
        cycles = 0.5 * (f0 + f1) * dur
    else:
        cycles = f0 * dur * (f1 / f0 - 1.0) / math.log(f1 / f0)
    assert abs(crossings - 2 * cycles) <= 2
    # after the end the sweep continues at f1 without a jump
    z_end, _ = m.sample(dur)
    np.testing.assert_allclose(m.sample(dur + 1e-9)[0], z_end, atol=1e-9)
    t2 = dur + np.linspace(0.1, 1.0, 10)
    np.testing.assert_allclose(m.sample_many(t2)[0], m.sample_many(t2 + 1.0 / f1)[0],
                               atol=1e-12)


@pytest.mark.parametrize('rear', ['steady', 'zero'])
def test_road_sine_rear_is_front_delayed_by_wheelbase_over_speed(rear):
    v, wb = 10.0, 2.5
    m = RoadModel(RoadParams(mode='road_sine', speed=v, wheelbase=wb, amplitude=0.02,
                             frequency=1.3, rear_before_arrival=rear))
    T = wb / v
    assert math.isclose(m.rear_delay, T)
    t = np.linspace(T, T + 3.0, 301)
    z, zd = m.sample_many(t)
    zf, zdf = m.sample_many(t - T)
    np.testing.assert_allclose(z[:, 2:], zf[:, :2], atol=1e-15)
    np.testing.assert_allclose(zd[:, 2:], zdf[:, :2], atol=1e-13)
    np.testing.assert_array_equal(z[:, 0], z[:, 1])
    early = np.linspace(0.0, T * 0.999, 20)
    ze, _ = m.sample_many(early)
    if rear == 'zero':
        assert np.all(ze[:, 2:] == 0.0)
    else:
        np.testing.assert_allclose(ze[:, 2], 0.02 * np.sin(2 * math.pi * 1.3 * (early - T)),
                                   atol=1e-15)


@pytest.mark.parametrize('reading', ['literal', 'geometric'])
def test_bump_shape_peak_and_duration(reading):
    """§5.3: "half a sinusoid having a frequency of 11.11 Hz (... the car forward velocity
    divided by the bump span)": literal 1 / (2 * 11.11 Hz) = 0.045 s; geometric: the half-sine
    spans the 0.5 m, 0.09 s."""
    v = 20.0 / 3.6
    p = RoadParams(mode='bump', speed=v, bump_start=0.5, bump_reading=reading)
    m = RoadModel(p)
    f_thesis = v / 0.5
    assert math.isclose(f_thesis, 11.11, rel_tol=1e-3)
    tb = 0.5 / f_thesis if reading == 'literal' else 1.0 / f_thesis
    assert math.isclose(tb, 0.045 if reading == 'literal' else 0.09)
    assert math.isclose(p.bump_duration, tb, rel_tol=1e-12)
    assert math.isclose(m.bump_duration, tb, rel_tol=1e-12)
    t = np.linspace(0.0, 1.0, 1_000_001)
    z, zd = m.sample_many(t)
    assert np.all(z[:, :3] == 0.0)  # rear-right only
    rr = z[:, 3]
    assert math.isclose(rr.max(), 0.05, rel_tol=1e-9)
    assert math.isclose(t[np.argmax(rr)], 0.5 + tb / 2, abs_tol=2e-6)
    support = t[rr > 0.0]
    assert math.isclose(support[-1] - support[0], tb, abs_tol=3e-6)
    dt = t[1] - t[0]
    assert math.isclose(rr.sum() * dt, 2 * 0.05 * tb / math.pi, rel_tol=1e-4)
    assert np.all(rr >= 0.0)


def test_bump_follow_reaches_rear_after_delay():
    v, wb = 5.0, 2.5
    m = RoadModel(RoadParams(mode='bump', speed=v, wheelbase=wb, bump_corners='fl,fr',
                             bump_follow=True, bump_start=0.2))
    t = np.linspace(0.0, 1.5, 15001)
    z, _ = m.sample_many(t)
    T = wb / v
    for front, rear in ((0, 2), (1, 3)):
        onset_f = t[np.argmax(z[:, front] > 0)]
        onset_r = t[np.argmax(z[:, rear] > 0)]
        assert math.isclose(onset_r - onset_f, T, abs_tol=2e-4)
    tt = np.linspace(T, 1.5, 500)
    np.testing.assert_allclose(m.sample_many(tt)[0][:, 2:], m.sample_many(tt - T)[0][:, :2],
                               atol=1e-12)


CHECK_RATE = {
    'four_poster': dict(pattern='warp', frequency=3.0),
    'sine_sweep': dict(sweep_kind='log', sweep_duration=2.0),
    'road_sine': dict(frequency=1.7),
    'pseudo_random': dict(),
    'iso8608': dict(iso_harmonics=200, coherence='exponential'),
}


@pytest.mark.parametrize('mode', sorted(CHECK_RATE))
def test_rate_is_derivative_of_displacement(mode):
    m = RoadModel(RoadParams(mode=mode, **CHECK_RATE[mode]))
    t = np.linspace(0.013, 2.9, 777)
    _, zd = m.sample_many(t)
    num = _numeric_rate(m, t)
    scale = np.abs(zd).max()
    assert scale > 0
    np.testing.assert_allclose(zd, num, atol=1e-6 * scale + 1e-9)


def test_bump_rate_is_derivative_inside_the_bump():
    m = RoadModel(RoadParams(mode='bump', speed=5.0, bump_start=0.1))
    t = np.linspace(0.1 + 1e-4, 0.1 + 0.1 - 1e-4, 300)
    np.testing.assert_allclose(m.sample_many(t)[1], _numeric_rate(m, t, 1e-7), atol=1e-5)


@pytest.mark.parametrize('mode', [m for m in MODES if m != 'csv'])
def test_sample_equals_sample_many(mode):
    m = RoadModel(RoadParams(mode=mode, ramp_time=0.4, bump_start=0.0,
                             rear_before_arrival='zero'))
    t = np.array([-0.3, 0.0, 0.02, 0.1, 0.2, 0.31, 0.5, 1.7, 9.3])
    z, zd = m.sample_many(t)
    for i, ti in enumerate(t):
        z1, zd1 = m.sample(float(ti))
        np.testing.assert_allclose(z1, z[i], rtol=1e-12, atol=1e-14)
        np.testing.assert_allclose(zd1, zd[i], rtol=1e-12, atol=1e-14)
