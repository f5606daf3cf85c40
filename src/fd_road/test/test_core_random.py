"""Random roads against their spectra: RMS, PSD level and slope, delay, determinism."""

from __future__ import annotations

import math

import numpy as np
import pytest
from fd_road.core import (
    ISO8608_N0,
    SPEED_50KMH,
    RoadModel,
    RoadParams,
    iso8608_psd,
    iso8608_rms,
    iso8608_spatial_psd,
    pseudo_random_rms,
    right_track_phases,
    road_psd,
)
from scipy import signal

V = SPEED_50KMH
GENERIC_C = 3.89e-6   # a level for the n = 2 / 2.5 checks that stays inside the rig's +-125 mm


def _rms(x: np.ndarray) -> float:
    return float(np.sqrt(np.mean(x * x)))


def test_default_pseudo_random_rms_is_188_mm_at_50_kmh():
    m = RoadModel(RoadParams(mode='pseudo_random', speed=V))
    fs = 400.0
    t = np.arange(0.0, 4.0, 1.0 / fs)  # one period 1/df
    z, _ = m.sample_many(t)
    assert math.isclose(_rms(z[:, 0]), 0.0188, abs_tol=5e-5)


@pytest.mark.parametrize('n', [2.0, 2.5])
def test_pseudo_random_rms_matches_psd_sum(n):
    p = RoadParams(mode='pseudo_random', speed=V, roughness_n=n, harmonics=60,
                   roughness_c=GENERIC_C)
    m = RoadModel(p)
    t = np.arange(0.0, 4.0, 1.0 / 200.0)
    z, _ = m.sample_many(t)
    # mean square over one period = sum of line powers S(f_i) df (Parseval)
    f = 0.25 * np.arange(1, 61)
    expect = math.sqrt(float(np.sum(road_psd(f, V, p.roughness_c, n) * 0.25)))
    assert math.isclose(_rms(z[:, 0]), expect, rel_tol=1e-9)
    assert math.isclose(pseudo_random_rms(V, p.roughness_c, n, 0.25, 60), expect, rel_tol=1e-12)


def test_pseudo_random_rms_closed_form_for_n2():
    # n = 2: mean square = (C V / df) sum 1/i^2, and
    # pi^2/6 - 1/N < sum_{i=1..N} 1/i^2 < pi^2/6 - 1/(N+1)
    c, df, count = 4e-6, 0.25, 400
    ms = pseudo_random_rms(V, c, 2.0, df, count) ** 2
    lo = c * V / df * (math.pi ** 2 / 6 - 1.0 / count)
    hi = c * V / df * (math.pi ** 2 / 6 - 1.0 / (count + 1))
    assert lo < ms < hi


@pytest.mark.parametrize('n', [2.0, 2.5])
def test_pseudo_random_welch_psd_level_and_slope(n):
    p = RoadParams(mode='pseudo_random', speed=V, roughness_n=n, roughness_c=GENERIC_C,
                   harmonics=100)
    m = RoadModel(p)
    fs = 100.0
    t = np.arange(0.0, 40.0, 1.0 / fs)
    z, _ = m.sample_many(t)
    # boxcar segments of one signal period put each line into its own bin
    f, pxx = signal.welch(z[:, 0], fs=fs, window='boxcar', nperseg=int(4.0 * fs))
    on = (f > 0.1) & (f <= 25.0 - 1e-9)
    np.testing.assert_allclose(pxx[on], road_psd(f[on], V, p.roughness_c, n), rtol=1e-6)
    slope = np.polyfit(np.log(f[on]), np.log(pxx[on]), 1)[0]
    assert math.isclose(slope, -n, abs_tol=1e-6)


def _iso_params(**kw) -> RoadParams:
    base = dict(mode='iso8608', speed=V, iso_harmonics=200, iso_n_max=2.83, iso_class='C',
                limit_frequency=100.0)
    base.update(kw)
    return RoadParams(**base)


def test_iso_classes_and_temporal_psd():
    assert math.isclose(iso8608_psd('A'), 16e-6)
    for a, b in zip('ABCDEFG', 'BCDEFGH'):
        assert math.isclose(iso8608_psd(b) / iso8608_psd(a), 4.0)
    # with w = 2, Gd(f/V)/V equals S(f) = C V f^-2 with C = Gd(n0) n0^2
    f = np.array([0.5, 2.0, 10.0])
    s_iso = iso8608_spatial_psd(f / V, 'D') / V
    np.testing.assert_allclose(s_iso, road_psd(f, V, iso8608_psd('D') * ISO8608_N0 ** 2, 2.0),
                               rtol=1e-12)


@pytest.mark.parametrize('w', [2.0, 1.5])
def test_iso_rms_matches_band_integral(w):
    p = _iso_params(iso_waviness=w)
    m = RoadModel(p)
    assert m.warnings == []
    dn = p.iso_n_max / p.iso_harmonics
    period = 1.0 / (dn * V)  # one spatial period 1/dn
    t = np.linspace(0.0, period, 8192, endpoint=False)
    z, _ = m.sample_many(t)
    expect = iso8608_rms('C', p.iso_n_min, p.iso_n_max, w)
    # analytic band integral for w = 2: Gd(n0) n0^2 (1/n_min - 1/n_max)
    if w == 2.0:
        gd = iso8608_psd('C')
        assert math.isclose(expect ** 2, gd * 0.01 * (1 / p.iso_n_min - 1 / p.iso_n_max))
    assert math.isclose(_rms(z[:, 0]), expect, rel_tol=1e-9)


def test_iso_welch_slope_and_level():
    p = _iso_params(iso_harmonics=800)
    m = RoadModel(p)
    fs = 100.0
    t = np.arange(0.0, 200.0, 1.0 / fs)
    z, _ = m.sample_many(t)
    f, pxx = signal.welch(z[:, 0], fs=fs, nperseg=1024)  # Hann, bins wider than line spacing
    band = (f > 1.0) & (f < 30.0)
    slope = np.polyfit(np.log(f[band]), np.log(pxx[band]), 1)[0]
    assert math.isclose(slope, -2.0, abs_tol=0.15)
    s_ref = iso8608_spatial_psd(f[band] / V, 'C') / V
    ratio = np.exp(np.mean(np.log(pxx[band] / s_ref)))
    assert 0.8 < ratio < 1.25


@pytest.mark.parametrize('mode', ['pseudo_random', 'iso8608'])
def test_rear_is_front_delayed_exactly(mode):
    wb = 2.5
    m = RoadModel(RoadParams(mode=mode, speed=V, wheelbase=wb, iso_harmonics=300,
                             coherence='independent'))
    T = wb / V
    assert math.isclose(m.rear_delay, T)
    t = np.linspace(0.0, 5.0, 1001)
    z, zd = m.sample_many(t)
    zf, zdf = m.sample_many(t - T)
    np.testing.assert_allclose(z[:, 2:], zf[:, :2], atol=1e-14)
    np.testing.assert_allclose(zd[:, 2:], zdf[:, :2], atol=1e-12)
    if mode == 'pseudo_random':
        np.testing.assert_array_equal(z[:, 0], z[:, 1])


@pytest.mark.parametrize('mode', ['pseudo_random', 'iso8608'])
def test_rear_zero_before_arrival(mode):
    m = RoadModel(RoadParams(mode=mode, rear_before_arrival='zero', iso_harmonics=100))
    T = m.rear_delay
    z, zd = m.sample_many(np.linspace(0.0, 0.999 * T, 30))
    assert np.all(z[:, 2:] == 0.0) and np.all(zd[:, 2:] == 0.0)
    assert np.any(z[:, :2] != 0.0)


@pytest.mark.parametrize('mode', ['pseudo_random', 'iso8608'])
def test_determinism(mode):
    t = np.linspace(0.0, 3.0, 301)
    a = RoadModel(RoadParams(mode=mode, seed=7, iso_harmonics=100)).sample_many(t)
    b = RoadModel(RoadParams(mode=mode, seed=7, iso_harmonics=100)).sample_many(t)
    c = RoadModel(RoadParams(mode=mode, seed=8, iso_harmonics=100)).sample_many(t)
    np.testing.assert_array_equal(a[0], b[0])
    np.testing.assert_array_equal(a[1], b[1])
    assert np.max(np.abs(a[0] - c[0])) > 1e-3


def test_iso_coherence_options():
    t = np.linspace(0.0, 10.0, 2001)
    z_id, _ = RoadModel(_iso_params(coherence='identical')).sample_many(t)
    np.testing.assert_array_equal(z_id[:, 0], z_id[:, 1])
    z_in, _ = RoadModel(_iso_params(coherence='independent')).sample_many(t)
    np.testing.assert_array_equal(z_in[:, 0], z_id[:, 0])  # left track shared by the seed
    assert np.max(np.abs(z_in[:, 0] - z_in[:, 1])) > 1e-3
    # exponential model: limits are the identical and independent cases
    # (phase error ~ sqrt(2 n / coherence_n) rad per line)
    z_big, _ = RoadModel(_iso_params(coherence='exponential', coherence_n=1e9)).sample_many(t)
    np.testing.assert_allclose(z_big, z_id, atol=2e-3 * np.abs(z_id).max())
    z_small, _ = RoadModel(_iso_params(coherence='exponential', coherence_n=1e-6)).sample_many(t)
    np.testing.assert_allclose(z_small, z_in, atol=1e-12)
    # each line keeps its amplitude, so both tracks have the same PSD
    m = RoadModel(_iso_params(coherence='exponential'))
    assert m.lines is not None
    np.testing.assert_allclose(np.abs(np.exp(1j * m.lines.phase_right)), 1.0)


def test_right_track_phases_mean_correlation_falls_with_gamma():
    rng = np.random.default_rng(1)
    ph = rng.uniform(-math.pi, math.pi, 20000)
    psi = rng.uniform(-math.pi, math.pi, 20000)
    means = [np.mean(np.cos(right_track_phases(ph, psi, np.full(ph.size, g)) - ph))
             for g in (1.0, 0.8, 0.5, 0.2, 0.0)]
    assert means[0] == pytest.approx(1.0)
    assert all(a > b for a, b in zip(means, means[1:]))
    assert abs(means[-1]) < 0.03
