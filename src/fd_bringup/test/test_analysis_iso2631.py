"""ISO 2631-1 weightings and comfort measures against analytic results and the standard's table."""

import math

import numpy as np
import pytest
from fd_bringup.analysis import iso2631 as iso
from fd_bringup.analysis.iso2631 import AnalysisError
from scipy import signal as sps

CENTRES = np.array([0.5, 0.63, 0.8, 1.0, 1.25, 1.6, 2.0, 2.5, 3.15, 4.0, 5.0, 6.3, 8.0, 10.0,
                    12.5, 16.0, 20.0, 25.0, 31.5, 40.0, 50.0, 63.0, 80.0])

# ISO 2631-1:1997 Table 3 (Wk) and Table 4 (Wd) weighting factors x 1000 at the nominal
# third-octave centres above, as recalled from the standard (3 significant figures).
WK_TABLE = np.array([418, 459, 477, 482, 484, 494, 531, 631, 804, 967, 1039, 1054, 1036, 988,
                     902, 768, 636, 513, 405, 314, 246, 186, 132]) / 1000.0
WD_TABLE = np.array([853, 944, 992, 1011, 1008, 968, 890, 776, 642, 512, 409, 323, 253, 202,
                     161, 125, 100, 80.0, 63.2, 49.4, 38.8, 29.5, 21.1]) / 1000.0

# Table A.2 parameters typed in again here, independently of the module.
PARAMS = {
    'Wk': dict(f1=0.4, f2=100.0, f3=12.5, f4=12.5, q4=0.63, f5=2.37, q5=0.91, f6=3.35,
               q6=0.91),
    'Wd': dict(f1=0.4, f2=100.0, f3=2.0, f4=2.0, q4=0.63, f5=None, q5=None, f6=None, q6=None),
    'Wf': dict(f1=0.08, f2=0.63, f3=None, f4=0.25, q4=0.86, f5=0.0625, q5=0.80, f6=0.1,
               q6=0.80),
}


def _quad(r, q):
    """|1 - r^2 + j r/q| for a normalised frequency r."""
    return math.hypot(1.0 - r * r, r / q)


def annex_a_gain(name, f):
    """Product of the four Annex A stage magnitudes, in real arithmetic."""
    p = PARAMS[name]
    q12 = 1.0 / math.sqrt(2.0)
    r1, r2 = f / p['f1'], f / p['f2']
    g = r1 * r1 / _quad(r1, q12)  # high-pass
    g *= 1.0 / _quad(r2, q12)  # low-pass
    r4 = f / p['f4']
    num = math.hypot(1.0, f / p['f3']) if p['f3'] else 1.0
    g *= num / _quad(r4, p['q4'])  # acceleration-velocity transition
    if p['f5']:
        r5, r6 = f / p['f5'], f / p['f6']
        g *= (p['f5'] / p['f6']) ** 2 * _quad(r5, p['q5']) / _quad(r6, p['q6'])  # upward step
    return g


@pytest.mark.parametrize('name', ['Wk', 'Wd', 'Wf'])
def test_gain_matches_annex_a_stage_product(name):
    freqs = np.concatenate([CENTRES, [0.02, 0.1, 0.2, 150.0, 400.0]])
    got = iso.weighting_gain(name, freqs)
    want = np.array([annex_a_gain(name, f) for f in freqs])
    np.testing.assert_allclose(got, want, rtol=1e-10)


@pytest.mark.parametrize('name, table', [('Wk', WK_TABLE), ('Wd', WD_TABLE)])
def test_gain_matches_standard_table(name, table):
    # The table is rounded to 3 significant figures: allow one unit of the third figure.
    got = iso.weighting_gain(name, CENTRES)
    unit = 10.0 ** (np.floor(np.log10(table)) - 2)
    assert np.all(np.abs(got - table) <= unit), np.c_[CENTRES, got, table]


@pytest.mark.parametrize('name', ['Wk', 'Wd', 'Wf'])
def test_tf_polynomials_give_the_same_gain(name):
    num, den = iso.weighting_tf(name)
    assert den[0] == pytest.approx(1.0)
    _, h = sps.freqs(num, den, worN=2.0 * np.pi * CENTRES)
    np.testing.assert_allclose(np.abs(h), iso.weighting_gain(name, CENTRES), rtol=1e-8)
    # stable: all poles in the left half-plane
    assert np.all(np.roots(den).real < 0.0)


def test_scalar_gain_and_unknown_name():
    assert isinstance(iso.weighting_gain('Wk', 4.0), float)
    with pytest.raises(AnalysisError, match='Wz'):
        iso.weighting_gain('Wz', 1.0)
    with pytest.raises(AnalysisError, match='bogus'):
        iso.weight_signal(np.zeros(10), 100.0, 'Wk', method='bogus')


def _sine(f, fs, settle=4.0, hold=8.0, amp=1.0):
    """Sine with `settle` seconds of transient followed by a whole number of periods."""
    periods = max(1, math.ceil(hold * f))
    n_settle = int(round(settle * fs))
    n = n_settle + int(round(periods / f * fs))
    t = np.arange(n) / fs
    return amp * np.sin(2.0 * np.pi * f * t), settle


@pytest.mark.parametrize('fs, method', [(500.0, 'fft'), (500.0, 'iir'), (1000.0, 'fft'),
                                        (1000.0, 'iir')])
@pytest.mark.parametrize('name', ['Wk', 'Wd'])
def test_weighted_rms_of_sine(fs, method, name):
    amp = 2.0
    for f in CENTRES:
        a, settle = _sine(f, fs, amp=amp)
        got = iso.weighted_rms(a, fs, name, settle=settle, method=method)
        want = amp / math.sqrt(2.0) * annex_a_gain(name, f)
        assert got == pytest.approx(want, rel=0.01), (f, got, want)


def test_weighting_below_nyquist_at_low_rate():
    fs = 100.0  # the thesis logging rate: only bands well below 50 Hz are meaningful
    for f in CENTRES[CENTRES <= 31.5]:
        a, settle = _sine(f, fs)
        for method in ('fft', 'iir'):
            got = iso.weighted_rms(a, fs, 'Wk', settle=settle, method=method)
            assert got == pytest.approx(annex_a_gain('Wk', f) / math.sqrt(2.0), rel=0.01)


def test_weighting_is_linear_and_causal():
    fs = 500.0
    rng = np.random.default_rng(1)
    x = rng.standard_normal(2000)
    y = rng.standard_normal(2000)
    for method in ('fft', 'iir'):
        w = iso.weight_signal(2.0 * x + 3.0 * y, fs, 'Wk', method=method)
        ref = 2.0 * iso.weight_signal(x, fs, 'Wk', method=method) + \
            3.0 * iso.weight_signal(y, fs, 'Wk', method=method)
        np.testing.assert_allclose(w, ref, atol=1e-9)
    # Filter at rest before the input starts: 'iir' is causal up to the few samples of the
    # resampling FIR; 'fft' samples H(j w) exactly, so its only pre-response is the ringing
    # from the cut at Nyquist, small when |H(fs/2)| is small.
    imp = np.zeros(2000)
    imp[1000] = 1.0
    for method, tol in (('iir', 1e-12), ('fft', 1e-4)):
        w = iso.weight_signal(imp, fs, 'Wk', method=method)
        assert np.sum(w[:990] ** 2) <= tol * np.sum(w ** 2), method


def test_vdv_of_sine_closed_form():
    fs, f, amp, periods = 1000.0, 2.0, 1.5, 20
    t = np.arange(int(periods / f * fs)) / fs
    a = amp * np.sin(2 * np.pi * f * t)
    duration = periods / f
    # integral of sin^4 over whole periods is 3/8 of the duration
    assert iso.vdv(a, fs) == pytest.approx(amp * (3.0 * duration / 8.0) ** 0.25, rel=1e-9)
    assert iso.vibration_dose(a, fs) == pytest.approx(amp ** 4 * 3.0 * duration / 8.0, rel=1e-9)


def test_vdv_of_weighted_sine():
    fs, f, amp = 500.0, 5.0, 1.0
    a, settle = _sine(f, fs, hold=10.0, amp=amp)
    aw = iso.weight_signal(a, fs, 'Wk')[int(settle * fs):]
    duration = aw.size / fs
    want = annex_a_gain('Wk', f) * amp * (3.0 * duration / 8.0) ** 0.25
    assert iso.vdv(aw, fs) == pytest.approx(want, rel=0.01)


def test_running_rms_and_mtvv_of_burst():
    fs, f, amp = 500.0, 10.0, 2.0
    t = np.arange(int(8.0 * fs)) / fs
    burst = (t >= 3.0) & (t < 6.0)
    aw = np.where(burst, amp * np.sin(2 * np.pi * f * (t - 3.0)), 0.0)
    r = iso.running_rms(aw, fs, 1.0)
    assert r.shape == aw.shape
    assert r[int(2.5 * fs)] == 0.0
    # any full 1 s window inside the burst holds whole periods
    assert r[int(5.5 * fs)] == pytest.approx(amp / math.sqrt(2.0), rel=1e-3)
    assert iso.mtvv(aw, fs) == pytest.approx(amp / math.sqrt(2.0), rel=1e-3)
    # exponential averaging converges to the same level; ripple at 2f is ~1/(4 pi f tau)
    re = iso.running_rms(aw, fs, 1.0, method='exponential')
    assert re[int(5.99 * fs)] == pytest.approx(amp / math.sqrt(2.0), rel=0.05)
    with pytest.raises(AnalysisError):
        iso.running_rms(aw, fs, 0.0)


def test_mtvv_short_record_and_constant():
    fs = 100.0
    aw = np.full(50, 0.3)  # shorter than tau: running RMS over what exists
    assert iso.mtvv(aw, fs) == pytest.approx(0.3 * math.sqrt(0.5), rel=1e-9)
    aw = np.full(500, 0.3)
    assert iso.mtvv(aw, fs) == pytest.approx(0.3, rel=1e-9)


def test_weighted_crest_factor_of_sine():
    fs = 500.0
    a, settle = _sine(6.3, fs)
    assert iso.crest_factor_weighted(a, fs, 'Wk', settle=settle) == pytest.approx(
        math.sqrt(2.0), rel=0.01)
    assert iso.crest_factor_weighted(np.zeros(1000), fs) == 0.0
