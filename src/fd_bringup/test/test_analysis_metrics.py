"""Ride metrics against analytic signals and linear-system physics."""

import math

import numpy as np
import pytest
from fd_bringup.analysis import iso2631 as iso
from fd_bringup.analysis import metrics as mt
from fd_bringup.analysis.iso2631 import AnalysisError
from scipy import signal as sps


def _t(fs, duration):
    return np.arange(int(round(duration * fs))) / fs


def test_rms_peaks_crest():
    fs, f, amp = 1000.0, 2.0, 3.0
    t = _t(fs, 5.0)
    x = amp * np.sin(2 * np.pi * f * t)
    assert mt.rms(x) == pytest.approx(amp / math.sqrt(2), rel=1e-9)
    hi, lo = mt.peaks(x)
    assert hi == pytest.approx(amp, rel=1e-6) and lo == pytest.approx(-amp, rel=1e-6)
    assert mt.crest_factor(x) == pytest.approx(math.sqrt(2), rel=1e-6)
    assert mt.crest_factor(np.sign(x + 1e-12)) == pytest.approx(1.0)
    assert mt.crest_factor(np.zeros(10)) == 0.0
    assert mt.rms(x + 10.0, remove_mean=True) == pytest.approx(amp / math.sqrt(2), rel=1e-9)
    np.testing.assert_allclose(mt.rms(np.c_[x, 2 * x]), [amp / math.sqrt(2),
                                                         2 * amp / math.sqrt(2)])


def test_jerk_rms_of_sine():
    fs, f, amp = 1000.0, 3.0, 0.5
    t = _t(fs, 4.0)
    a = amp * np.sin(2 * np.pi * f * t)
    w = 2 * np.pi * f
    assert mt.jerk_rms(a, fs) == pytest.approx(amp * w / math.sqrt(2), rel=2e-3)


def test_psd_integrates_to_variance():
    fs, f, amp = 200.0, 5.0, 2.0
    t = _t(fs, 40.0)
    x = amp * np.sin(2 * np.pi * f * t) + 1.0
    freq, p = mt.psd(x, fs)
    assert freq[np.argmax(p)] == pytest.approx(f, abs=0.25)
    assert np.trapezoid(p, freq) == pytest.approx(amp ** 2 / 2, rel=0.02)
    rng = np.random.default_rng(0)
    sigma = 0.7
    freq, p = mt.psd(sigma * rng.standard_normal(40000), fs)
    # white noise: one-sided level sigma^2 / (fs/2)
    assert np.median(p[5:-5]) == pytest.approx(sigma ** 2 / (fs / 2), rel=0.1)


def test_sine_fit_recovers_parameters():
    t = _t(500.0, 3.0)
    y = 0.2 + 1.7 * np.sin(2 * np.pi * 1.5 * t - 0.9)
    amp, ph, off = mt.sine_fit(t, y, 1.5)
    assert amp == pytest.approx(1.7, rel=1e-9)
    assert ph == pytest.approx(-0.9, abs=1e-9)
    assert off == pytest.approx(0.2, abs=1e-9)


def _sdof_transmissibility(r, zeta):
    """Displacement transmissibility of a base-excited linear oscillator."""
    return math.sqrt((1 + (2 * zeta * r) ** 2) / ((1 - r * r) ** 2 + (2 * zeta * r) ** 2))


def _sdof_run(f, fn=1.2, zeta=0.25, fs=200.0, duration=14.0, amp=0.01):
    wn = 2 * np.pi * fn
    sys = sps.lti([2 * zeta * wn, wn * wn], [1.0, 2 * zeta * wn, wn * wn])  # z0 -> x1
    t = _t(fs, duration)
    u = amp * np.sin(2 * np.pi * f * t)
    _, y, _ = sps.lsim(sys, u, t)
    return t, u, y


def test_transmissibility_of_linear_oscillator():
    fn, zeta = 1.2, 0.25
    freqs = [0.6, 1.2, 2.0, 4.0]
    segs = [(f, *_sdof_run(f, fn, zeta)) for f in freqs]
    want = np.array([_sdof_transmissibility(f / fn, zeta) for f in freqs])
    f_fit, tr_fit = mt.stepped_sine_transmissibility(reversed(segs), method='fit', settle=8.0)
    np.testing.assert_allclose(f_fit, freqs)
    np.testing.assert_allclose(tr_fit, want, rtol=5e-3)
    _, tr_rms = mt.stepped_sine_transmissibility(segs, method='rms', settle=8.0)
    np.testing.assert_allclose(tr_rms, want, rtol=0.02)
    # phase at resonance of the base-excited oscillator: atan(2 zeta) - pi/2
    t, u, y = segs[1][1:]
    _, ph = mt.transmissibility_sine(t, u, y, fn, t_start=8.0)
    assert ph == pytest.approx(math.atan(2 * zeta) - math.pi / 2, abs=0.01)
    with pytest.raises(AnalysisError):
        mt.stepped_sine_transmissibility(segs, method='nope')


def test_h1_estimate_of_known_filter():
    fs = 200.0
    rng = np.random.default_rng(3)
    u = rng.standard_normal(int(120 * fs))
    b, a = sps.butter(2, 10.0, fs=fs)
    y = sps.lfilter(b, a, u)
    f, g, _, coh = mt.transmissibility_h1(u, y, fs, resolution=0.5)
    _, h = sps.freqz(b, a, worN=f, fs=fs)
    band = (f > 1.0) & (f < 20.0)
    np.testing.assert_allclose(g[band], np.abs(h[band]), rtol=0.05)
    assert np.all(coh[band] > 0.95)


def test_performance_index_constants_and_sine():
    t = _t(100.0, 10.0 + 0.01)  # 0..10 s inclusive
    duration = t[-1] - t[0]
    n = t.size
    x2, z0 = np.full(n, 0.003), np.zeros(n)
    x1 = x2 + 0.02
    acc = np.full(n, 0.5)
    j = mt.performance_index(t, x1, x2, z0, acc, alpha_w=100.0, beta_w=30.0)
    assert j == pytest.approx(duration * ((100 * 0.003) ** 2 + (30 * 0.02) ** 4 + 0.25),
                              rel=1e-9)
    # body acceleration only: integral of (A sin)^2 over whole periods = A^2 T / 2
    zero = np.zeros(n)
    j = mt.performance_index(t, zero, zero, zero, 2.0 * np.sin(2 * np.pi * t))
    assert j == pytest.approx(4.0 * duration / 2, rel=1e-3)


def test_hydraulic_energy():
    t = _t(100.0, 5.01)
    p = np.column_stack([np.full(t.size, 100.0), np.full(t.size, 50.0), t, np.zeros(t.size)])
    e = mt.hydraulic_energy(t, p)
    np.testing.assert_allclose(e, [500.0, 250.0, 12.5, 0.0], rtol=1e-9)
    assert isinstance(mt.hydraulic_energy(t, p[:, 0]), float)


def test_percent_change_and_compare_runs():
    assert mt.percent_change(2.0, 3.0) == pytest.approx(50.0)
    assert mt.percent_change(-2.0, -1.0) == pytest.approx(50.0)
    assert math.isnan(mt.percent_change(0.0, 1.0))
    # round-off is not a baseline: the roll of a car on a road equal under both tracks
    assert math.isnan(mt.percent_change(6.2e-18, 1.7e-17))
    assert mt.percent_change(1e-6, 2e-6) == pytest.approx(100.0)
    runs = {'passive': {'a': 2.0, 'b': 4.0, 'c': 1.0},
            'semi': {'a': 1.0, 'b': 5.0}}
    pct = mt.compare_runs(runs)
    assert pct['passive'] == {'a': 0.0, 'b': 0.0, 'c': 0.0}
    assert pct['semi'] == pytest.approx({'a': -50.0, 'b': 25.0})
    assert mt.compare_runs(runs, baseline='semi')['passive']['a'] == pytest.approx(100.0)
    with pytest.raises(AnalysisError, match='nope'):
        mt.compare_runs(runs, baseline='nope')


def test_as_uniform_resamples_jittered_time():
    rng = np.random.default_rng(5)
    t = np.cumsum(0.01 + 0.003 * rng.random(1000))
    x = 2.0 * t + 1.0  # linear: interpolation is exact
    tu, fs, (xu,) = mt.as_uniform(t, x)
    assert np.allclose(np.diff(tu), 1.0 / fs)
    np.testing.assert_allclose(xu, 2.0 * tu + 1.0, rtol=1e-12)
    with pytest.raises(AnalysisError):
        mt.as_uniform(np.array([0.0, 0.0, 1.0]), np.zeros(3))


def test_comfort_metrics_analytic_car():
    fs, f, amp = 500.0, 4.0, 1.2
    t = _t(fs, 16.0)
    w = 2 * np.pi * f
    s = np.sin(w * t)
    ws_amp = np.array([0.01, 0.02, 0.03, 0.04])
    tf_amp = np.array([300.0, 400.0, 500.0, 600.0])
    signals = {
        'cg_acc': amp * s,
        'working_space': s[:, None] * ws_amp,
        'tyre_force': 2500.0 + s[:, None] * tf_amp,
        'pitch': 0.01 * s,
        'roll': -0.02 * s,
        'hydraulic_power': np.tile([10.0, 20.0, 30.0, 40.0], (t.size, 1)),
        'normal_force': None,  # absent keys and unknown keys are ignored
    }
    m = mt.comfort_metrics(t, signals, t_start=4.0)
    dur = t[-1] - 4.0
    assert m['duration'] == pytest.approx(dur)
    assert m['fs'] == pytest.approx(fs)
    assert m['rms_cg_acc'] == pytest.approx(amp / math.sqrt(2), rel=1e-3)
    assert m['max_cg_acc'] == pytest.approx(amp, rel=1e-3)
    assert m['min_cg_acc'] == pytest.approx(-amp, rel=1e-3)
    assert m['crest_cg_acc'] == pytest.approx(math.sqrt(2), rel=1e-3)
    assert m['rms_jerk_cg'] == pytest.approx(amp * w / math.sqrt(2), rel=1e-2)
    wk = iso.weighting_gain('Wk', f)
    assert m['wk_rms_cg_acc'] == pytest.approx(wk * amp / math.sqrt(2), rel=0.01)
    assert m['mtvv_cg_acc'] == pytest.approx(wk * amp / math.sqrt(2), rel=0.01)
    assert m['vdv_cg_acc'] == pytest.approx(wk * amp * (3 * dur / 8) ** 0.25, rel=0.01)
    # sine: MTVV/aw = 1 and VDV/(aw T^1/4) = (3/8)^(1/4) * sqrt(2)
    assert m['mtvv_ratio_cg_acc'] == pytest.approx(1.0, rel=0.01)
    assert m['vdv_ratio_cg_acc'] == pytest.approx((3 / 8) ** 0.25 * math.sqrt(2), rel=0.01)
    for j, c in enumerate(mt.CORNERS):
        assert m[f'rms_ws_{c}'] == pytest.approx(ws_amp[j] / math.sqrt(2), rel=1e-3)
        assert m[f'max_ws_{c}'] == pytest.approx(ws_amp[j], rel=1e-3)
        assert m[f'rms_tyre_force_{c}'] == pytest.approx(tf_amp[j] / math.sqrt(2), rel=1e-3)
        assert m[f'min_tyre_force_{c}'] == pytest.approx(2500.0 - tf_amp[j], rel=1e-3)
        assert m[f'hydraulic_energy_{c}'] == pytest.approx(10.0 * (j + 1) * dur, rel=1e-3)
    assert m['rms_pitch'] == pytest.approx(0.01 / math.sqrt(2), rel=1e-3)
    assert m['min_roll'] == pytest.approx(-0.02, rel=1e-3)
    assert m['hydraulic_energy'] == pytest.approx(100.0 * dur, rel=1e-3)
    assert m['mean_hydraulic_power'] == pytest.approx(100.0, rel=1e-3)
    assert all(isinstance(v, float) for v in m.values())


def test_comfort_metrics_partial_and_quarter_car():
    t = _t(100.0, 5.0)
    m = mt.comfort_metrics(t, {'working_space': 0.01 * np.ones(t.size)})
    assert m['rms_ws'] == pytest.approx(0.01)
    assert 'rms_cg_acc' not in m and 'hydraulic_energy' not in m
    assert set(mt.comfort_metrics(t, {})) == {'duration', 'fs'}
    with pytest.raises(AnalysisError, match='working_space'):
        mt.comfort_metrics(t, {'working_space': np.zeros((t.size, 3))})


def test_liftoff_count_and_fraction_of_a_sinusoidal_tyre_force():
    """Ft = A sin(2 pi f t) with A = 2 W: the dynamic force exceeds the static load W for
    (pi - 2 asin(W/A))/(2 pi) = 1/3 of the time, once per cycle."""
    fs, f, w = 1000.0, 2.0, 1500.0
    t = np.arange(0, 5.0, 1 / fs)
    ft = np.zeros((t.size, 4))
    ft[:, 3] = 2 * w * np.sin(2 * np.pi * f * t)
    ft[:, 2] = 0.5 * w * np.sin(2 * np.pi * f * t)        # never lifts
    m = mt.comfort_metrics(t, {'tyre_force': ft}, static_tyre_load=[None, None, w, w])
    assert m['liftoff_fraction_rr'] == pytest.approx(1 / 3, abs=2e-3)
    assert m['liftoff_count_rr'] == 5 * f
    assert m['liftoff_fraction_rl'] == 0.0 and m['liftoff_count_rl'] == 0.0
    assert 'liftoff_count_fl' not in m
    assert 'liftoff_count_rr' not in mt.comfort_metrics(t, {'tyre_force': ft})
