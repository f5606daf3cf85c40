"""The compiled harmonic road: ``sample_each`` is ``sample`` bit for bit in every mode, the
kernel is the sum of sines it stands for, and ``sample_many`` agrees to rounding."""

from __future__ import annotations

import math

import numpy as np
import pytest
from fd_road.core import SPEED_50KMH, RoadModel, RoadParams, kernel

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


def test_kernel_is_the_two_track_sum_of_sines():
    rng = np.random.default_rng(5)
    n = 37
    w = rng.uniform(1.0, 150.0, n)
    a = rng.uniform(0.0, 0.01, n)
    ph_l, ph_r = rng.uniform(-math.pi, math.pi, (2, n))
    m = np.empty((2 * n, 4))
    for col, ph in ((0, ph_l), (1, ph_r)):
        m[:n, col], m[n:, col] = a * np.cos(ph), a * np.sin(ph)
        m[:n, col + 2], m[n:, col + 2] = -a * w * np.sin(ph), a * w * np.cos(ph)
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
