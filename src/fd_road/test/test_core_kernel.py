"""The compiled harmonic road: ``sample_each`` is ``sample`` bit for bit in every mode, the
kernels are the sum of sines they stand for, and ``sample_many`` agrees to rounding.

Harmonic lines (the shipped roads) take the rotation recurrence, which must equal the direct
sum of sines to the bound stated in :mod:`fd_road.core.kernel`; other lines take the direct
kernel."""

from __future__ import annotations

import math

import numpy as np
import pytest
from fd_road.core import SPEED_50KMH, THESIS_CH7_ROAD, RoadModel, RoadParams, kernel
from fd_road.core.model import TWO_PI, _Harmonic, harmonic_spacing

V = SPEED_50KMH
T = (np.arange(0, 1500) * 2_000_000) * 1e-9      # 3 s of 500 Hz exchange instants [s]

CASES = {
    'pseudo_random': dict(mode='pseudo_random', speed=V, wheelbase=4.229),
    'pseudo_random_rear_zero': dict(mode='pseudo_random', speed=V, wheelbase=4.229,
                                    rear_before_arrival='zero'),
    'iso8608': dict(mode='iso8608', speed=V, iso_harmonics=120, iso_n_max=2.83,
                    limit_frequency=100.0, coherence='exponential'),
    'clipped': dict(mode='pseudo_random', speed=V, limit_displacement=0.02),
    'bump': dict(mode='bump', speed=5.5556, bump_height=0.05, bump_length=0.5,
                 bump_start=0.5, bump_follow=True),
    'four_poster_ramp': dict(mode='four_poster', pattern='roll', amplitude=0.02,
                             frequency=1.5, ramp_time=0.5),
}


@pytest.mark.parametrize('case', sorted(CASES))
def test_sample_each_is_sample_bit_for_bit(case):
    m = RoadModel(RoadParams(**CASES[case]))
    z, zd = m.sample_each(T)
    assert z.shape == zd.shape == (T.size, 4)
    ref = [m.sample(t) for t in T]
    assert np.array_equal(z, np.array([r[0] for r in ref]))
    assert np.array_equal(zd, np.array([r[1] for r in ref]))
    zm, zdm = m.sample_many(T)
    np.testing.assert_allclose(z, zm, rtol=0.0, atol=1e-13)
    np.testing.assert_allclose(zd, zdm, rtol=0.0, atol=1e-12)
    if case == 'clipped':
        assert np.abs(z).max() == pytest.approx(0.02) and m.warnings
    if case == 'pseudo_random_rear_zero':
        assert np.all(z[T < m.rear_delay, 2:] == 0.0)


def _lines(w, seed):
    """Amplitudes, the coefficient matrix (model layout) and the (left, right) phases of
    lines ``w`` [rad/s]."""
    rng = np.random.default_rng(seed)
    n = w.size
    a = rng.uniform(0.0, 0.01, n)
    ph_l, ph_r = rng.uniform(-math.pi, math.pi, (2, n))
    m = np.empty((2 * n, 4))
    for col, ph in ((0, ph_l), (1, ph_r)):
        m[:n, col], m[n:, col] = a * np.cos(ph), a * np.sin(ph)
        m[:n, col + 2], m[n:, col + 2] = -a * w * np.sin(ph), a * w * np.cos(ph)
    return a, m, (ph_l, ph_r)


def test_kernel_is_the_two_track_sum_of_sines():
    w = np.random.default_rng(5).uniform(1.0, 150.0, 37)
    a, m, (ph_l, ph_r) = _lines(w, seed=5)
    z, zd = np.empty(4), np.empty(4)
    delay = 0.3
    for t in (0.0, 0.1, 0.31, 2.7):
        kernel.harmonic_one(t, w, m, delay, True, z, zd)
        for j, (tt, ph) in enumerate(((t, ph_l), (t, ph_r), (t - delay, ph_l),
                                      (t - delay, ph_r))):
            if j >= 2 and t < delay:
                assert z[j] == 0.0 and zd[j] == 0.0
                continue
            assert z[j] == pytest.approx(np.sum(a * np.sin(w * tt + ph)), abs=1e-15)
            assert zd[j] == pytest.approx(np.sum(a * w * np.cos(w * tt + ph)), abs=1e-13)


# ------------------------------------------------------------------ the rotation recurrence
U = 2.0 ** -53   # unit roundoff of float64




def _bound(a, w, tau):
    """The kernel's bound 8 u sum_i |a_i| (i + 1 + |w_i tau|) per time (rows), z and zd."""
    steps = np.arange(1, a.size + 1)[None, :]
    wt = np.abs(np.multiply.outer(tau, w))
    weight = steps + wt
    return 8.0 * U * (weight * a).sum(axis=1), 8.0 * U * (weight * (a * w)).sum(axis=1)


def _direct(tau, w, m):
    """The direct double-precision sum of sines (numpy), columns zL, zR, zdL, zdR."""
    th = np.multiply.outer(tau, w)
    return np.concatenate((np.sin(th), np.cos(th)), axis=1) @ m


HARMONIC = {   # (lines N, spacing df [Hz], first multiple k0)
    'one_line': (1, 0.25, 1),
    'ch5': (21, 0.25, 1),
    'ch7': (100, 0.25, 1),
    'fine_1000': (1000, 0.05, 1),
    'wide_1000': (1000, 0.25, 1),          # up to 250 Hz
    'low_lines_omitted': (500, 0.0137 * SPEED_50KMH, 37),
}


@pytest.mark.parametrize('case', sorted(HARMONIC))
def test_rotation_kernel_is_the_direct_sum_within_the_bound(case):
    n, df, k0 = HARMONIC[case]
    w = TWO_PI * (df * np.arange(k0, k0 + n, dtype=float))
    w1 = harmonic_spacing(w)
    assert w1 == pytest.approx(TWO_PI * df, rel=1e-14)
    a, m, _ = _lines(w, seed=n + k0)
    rng = np.random.default_rng(n)
    ts = np.concatenate(([0.0, 1e-9, 0.3, 299.999], rng.uniform(0.0, 300.0, 400)))
    delay = 0.3
    z, zd = np.empty((ts.size, 4)), np.empty((ts.size, 4))
    kernel.rotation_each(ts, float(w[0]), w1, m, delay, False, z, zd)
    for axle, tau in ((0, ts), (2, ts - delay)):
        ref = _direct(tau, w, m)
        bz, bzd = _bound(a, w, tau)
        dz = np.abs(z[:, axle:axle + 2] - ref[:, :2]).max(axis=1)
        dzd = np.abs(zd[:, axle:axle + 2] - ref[:, 2:]).max(axis=1)
        assert np.all(dz <= bz), (dz / bz).max()
        assert np.all(dzd <= bzd), (dzd / bzd).max()
    # stateless in time: one evaluation is the same bits alone or inside a run
    z1, zd1 = np.empty(4), np.empty(4)
    kernel.rotation_one(ts[-1], float(w[0]), w1, m, delay, False, z1, zd1)
    assert np.array_equal(z1, z[-1]) and np.array_equal(zd1, zd[-1])


@pytest.mark.skipif(np.finfo(np.longdouble).eps >= np.finfo(float).eps,
                    reason='needs an extended-precision long double for the exact reference')
def test_rotation_is_as_close_to_the_exact_sum_as_the_direct_kernel():
    # the exact sum of sines at the stored frequencies and times (long double): the recurrence
    # errs by the same rounding of the angles as the direct sum, plus a little per line
    w = TWO_PI * (0.25 * np.arange(1, 101, dtype=float))     # chapter 7: 100 lines, 25 Hz
    a, m, _ = _lines(w, seed=7)
    ts = np.random.default_rng(7).uniform(0.0, 300.0, 300)
    zr, zdr = np.empty((ts.size, 4)), np.empty((ts.size, 4))
    zh, zdh = np.empty((ts.size, 4)), np.empty((ts.size, 4))
    kernel.rotation_each(ts, float(w[0]), float(w[0]), m, 0.0, False, zr, zdr)
    kernel.harmonic_each(ts, w, m, 0.0, False, zh, zdh)
    th = np.multiply.outer(ts.astype(np.longdouble), w.astype(np.longdouble))
    exact = np.concatenate((np.sin(th), np.cos(th)), axis=1) @ m.astype(np.longdouble)
    err_rot = float(np.abs(zr[:, :2] - exact[:, :2]).max())
    err_dir = float(np.abs(zh[:, :2] - exact[:, :2]).max())
    assert err_rot <= 2e-12 * a.sum()                  # 300 s x 25 Hz: a few 1e-13 sum|a|
    assert err_rot <= 4.0 * err_dir + 8.0 * U * w.size * a.sum()
    derr_rot = float(np.abs(zdr[:, :2] - exact[:, 2:]).max())
    assert derr_rot <= 2e-12 * (a * w).sum()


def test_shipped_roads_take_the_rotation_kernel():
    cases = [dict(mode='pseudo_random', speed=V),                         # chapter 5: 21
             dict(mode='pseudo_random', speed=V, **THESIS_CH7_ROAD),      # chapter 7: 100
             dict(mode='pseudo_random', speed=V, **THESIS_CH7_ROAD, limit_frequency=20.0),
             dict(mode='iso8608', speed=V),              # lowest lines omitted, top dropped
             dict(mode='iso8608', speed=V, iso_harmonics=120, limit_frequency=100.0,
                  coherence='identical')]
    for kw in cases:
        road = RoadModel(RoadParams(**kw))
        h = road._one.__self__
        assert isinstance(h, _Harmonic) and h.spacing is not None, kw
        w = TWO_PI * road.lines.frequency
        k = w / h.spacing
        assert np.allclose(k, np.round(k), rtol=0.0, atol=1e-9) and np.all(np.diff(k) > 0.5)
        # the model's samples are the rotation kernel's, bit for bit, in sample and sample_each
        z, zd = np.empty(4), np.empty(4)
        t = 12.345
        kernel.rotation_one(t, float(w[0]), h.spacing, h.matrix, road.rear_delay,
                            road.params.rear_before_arrival == 'zero', z, zd)
        zs, zds = road.sample(t)
        assert np.array_equal(z, zs) and np.array_equal(zd, zds)
        ze, zde = road.sample_each(np.array([t]))
        assert np.array_equal(ze[0], zs) and np.array_equal(zde[0], zds)
        # and the road they stand for: the lines' sum of sines at both axles
        for j, tau in ((0, t), (2, t - road.rear_delay)):
            ln = road.lines
            ref = np.sum(ln.amplitude * np.sin(w * tau + ln.phase_left))
            assert zs[j] == pytest.approx(ref, abs=1e-12 * ln.amplitude.sum())


NON_HARMONIC = {
    'random': lambda: np.sort(np.random.default_rng(2).uniform(1.0, 150.0, 40)),
    'gap': lambda: TWO_PI * 0.25 * np.r_[1:10, 12:30].astype(float),
    'not_integer_multiples': lambda: TWO_PI * 0.25 * (np.arange(1, 30) + 0.5),
    'off_by_1e-9': lambda: TWO_PI * 0.25 * np.arange(1, 30) * (1.0 + 1e-9 * (np.arange(29) == 7)),
    'decreasing': lambda: TWO_PI * 0.25 * np.arange(30, 0, -1).astype(float),
}


@pytest.mark.parametrize('case', sorted(NON_HARMONIC))
def test_non_harmonic_lines_take_the_direct_kernel(case):
    w = NON_HARMONIC[case]()
    assert harmonic_spacing(w) is None
    a, m, _ = _lines(w, seed=3)
    rng = np.random.default_rng(4)
    ph_l, ph_r = rng.uniform(-math.pi, math.pi, (2, w.size))
    h = _Harmonic(w, a, ph_l, ph_r, delay=0.3, rear_zero=True)
    assert h.spacing is None
    ts = np.array([0.0, 0.2, 0.3, 1.7, 250.0])
    z, zd = h.each(ts)
    for k, t in enumerate(ts):
        zk, zdk = np.empty(4), np.empty(4)
        kernel.harmonic_one(t, w, h.matrix, 0.3, True, zk, zdk)
        assert np.array_equal(z[k], zk) and np.array_equal(zd[k], zdk)
        assert np.array_equal(h.one(t)[0], zk)
        for j, (tau, ph) in enumerate(((t, ph_l), (t, ph_r), (t - 0.3, ph_l), (t - 0.3, ph_r))):
            if j >= 2 and t < 0.3:
                assert z[k, j] == 0.0 and zd[k, j] == 0.0
                continue
            tol = 8.0 * U * np.sum(a * (1.0 + np.abs(w * tau)))
            assert z[k, j] == pytest.approx(np.sum(a * np.sin(w * tau + ph)), abs=tol)
            assert zd[k, j] == pytest.approx(np.sum(a * w * np.cos(w * tau + ph)),
                                             abs=tol * w.max())


def test_harmonic_detection():
    w = TWO_PI * 0.25 * np.arange(1, 101)
    assert harmonic_spacing(w) == w[0]
    assert harmonic_spacing(w[4:]) == pytest.approx(w[0], rel=1e-15)    # starts at 5 w1
    assert harmonic_spacing(w[:1]) == w[0]
    assert harmonic_spacing(np.empty(0)) is None
    assert harmonic_spacing(np.array([0.0, 1.0, 2.0])) is None          # a line at rest
    # the tolerance is a few roundings, not a physical tolerance
    assert harmonic_spacing(w * (1.0 + 4.0 * U * np.cos(np.arange(100)))) is not None
    assert harmonic_spacing(w * (1.0 + 1e-12 * np.cos(np.arange(100)))) is None
