"""Rate estimate (backward difference + named low-pass) against the analytic sine derivative."""

from __future__ import annotations

import math

import numpy as np
import pytest
from fd_controller.core.differentiator import RateEstimator, frequency_response

RATE = 100.0


def analog_filter(kind: str, f: float, fc: float) -> complex:
    """Continuous-time response of the named low-pass at f [Hz]."""
    s = 1j * f / fc
    if kind == 'none':
        return 1.0 + 0j
    if kind == 'first_order':
        return 1.0 / (1.0 + s)
    return 1.0 / (1.0 + math.sqrt(2.0) * s + s * s)


def measured_response(kind: str, f: float, fc: float, amp: float = 0.01) -> complex:
    """Feed x = amp*sin(w t) sampled at RATE; fit the steady-state output to a sinusoid
    and return its complex ratio to the exact derivative amp*w*cos(w t)."""
    est = RateEstimator(1, RATE, kind, fc)
    w = 2.0 * math.pi * f
    n = int(RATE * 12.0 / f) + 400
    t = np.arange(n) / RATE
    v = np.array([est.update(0, float(tk), amp * math.sin(w * tk)) for tk in t])
    keep = t > t[-1] - 6.0 / f              # whole periods after the transient
    basis = np.column_stack([np.cos(w * t[keep]), np.sin(w * t[keep])])
    (c, s), *_ = np.linalg.lstsq(basis, v[keep], rcond=None)
    # v = c cos + s sin = Re{(c - j s) e^{j w t}}; derivative = Re{amp*w e^{j w t}}
    return (c - 1j * s) / (amp * w)


@pytest.mark.parametrize('kind, f, fc', [('none', 1.0, 20.0), ('none', 5.0, 20.0),
                                         ('first_order', 2.0, 10.0),
                                         ('first_order', 5.0, 20.0),
                                         ('butterworth2', 2.0, 10.0),
                                         ('butterworth2', 5.0, 20.0)])
def test_sine_derivative_amplitude_and_phase(kind, f, fc):
    """Backward difference = ideal derivative with a half-sample delay and gain
    sinc(w T/2); the named filter adds the gain and phase of its analog prototype at the
    bilinear (prewarped) frequency f_w = fc*tan(pi f/fs)/tan(pi fc/fs)."""
    wt2 = math.pi * f / RATE
    f_w = fc * math.tan(wt2) / math.tan(math.pi * fc / RATE)
    expected = (math.sin(wt2) / wt2) * np.exp(-1j * wt2) * analog_filter(kind, f_w, fc)
    got = measured_response(kind, f, fc)
    assert abs(got) == pytest.approx(abs(expected), rel=0.002)
    assert math.degrees(abs(np.angle(got / expected))) < 0.1
    # without warping the analog filter is still within a few per cent / degrees here
    plain = (math.sin(wt2) / wt2) * np.exp(-1j * wt2) * analog_filter(kind, f, fc)
    assert abs(got) == pytest.approx(abs(plain), rel=0.03)
    assert math.degrees(abs(np.angle(got / plain))) < 5.0
    # and the closed-form discrete response used in the docs agrees with the simulation
    fr = frequency_response(kind, fc, RATE, np.array([f]))[0] / (2j * math.pi * f)
    assert abs(fr - got) < 1e-6


@pytest.mark.parametrize('kind', ['first_order', 'butterworth2'])
def test_gain_at_cutoff_is_minus_3_db(kind):
    """Bilinear with prewarping: the filter gain at the cut-off is exactly 1/sqrt(2)."""
    fc = 15.0
    wt2 = math.pi * fc / RATE
    got = abs(measured_response(kind, fc, fc)) / (math.sin(wt2) / wt2)
    assert got == pytest.approx(1.0 / math.sqrt(2.0), rel=1e-3)


def test_constant_slope_is_exact_and_first_sample_is_zero():
    est = RateEstimator(2, RATE, 'butterworth2', 10.0)
    assert est.update(0, 0.0, 0.3) == 0.0          # no history: no spike
    vs = [est.update(0, k / RATE, 0.3 + 0.2 * k / RATE) for k in range(1, 400)]
    assert vs[-1] == pytest.approx(0.2, rel=1e-9)  # unit DC gain
    assert est.v[1] == 0.0                         # the other corner is untouched


def test_gap_restarts_and_repeated_time_holds():
    est = RateEstimator(1, RATE, 'none', 10.0, max_gap=0.05)
    est.update(0, 0.0, 0.0)
    assert est.update(0, 0.01, 0.001) == pytest.approx(0.1)
    assert est.update(0, 0.01, 0.5) == pytest.approx(0.1)      # same time stamp: held
    assert est.update(0, 0.03, 0.003) == pytest.approx(0.1)    # short gap bridged
    assert est.update(0, 0.5, 0.9) == 0.0                      # long gap: restart
