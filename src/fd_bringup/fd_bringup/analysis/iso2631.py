"""ISO 2631-1:1997 frequency weightings and the comfort measures built on them.

The weightings are the Annex A filter definitions of ISO 2631-1:1997, as a product of four
analogue stages in the Laplace variable ``s`` [rad/s]:

* high-pass band limit   ``Hh = s^2 / (s^2 + w1 s / Q1 + w1^2)``
* low-pass band limit    ``Hl = w2^2 / (s^2 + w2 s / Q2 + w2^2)``
* a-v transition         ``Ht = (1 + s/w3) / (1 + s/(Q4 w4) + s^2/w4^2)``
* upward step            ``Hs = (s^2 + w5 s/Q5 + w5^2) / (s^2 + w6 s/Q6 + w6^2)``

with ``wi = 2 pi fi`` and Q1 = Q2 = 1/sqrt(2). An infinite frequency drops the factor it
appears in (``w3 = inf`` removes the zero of ``Ht``; ``w5 = w6 = inf`` removes ``Hs``).
Note that ``Hs`` tends to ``(f5/f6)^2`` below ``f5`` and to 1 above ``f6``: this is why
Wk is about 0.48 at 1 Hz.

Weightings provided: ``'Wk'`` (vertical, seated, z axis), ``'Wd'`` (horizontal, x/y axes)
and ``'Wf'`` (motion sickness, vertical).

Filtering a time signal (:func:`weight_signal`) has two methods:

* ``'fft'`` (default): the signal is zero-padded (by 30 time constants of the slowest pole,
  so circular wrap-around is below ``e^-30``) and multiplied in the frequency domain by the
  exact complex response ``H(j 2 pi f)``. It is exact at every FFT bin up to Nyquist and
  approximates the analogue filter started at rest at the first sample; being a
  frequency-sampling filter it is not strictly causal: the cut at Nyquist adds a small
  ringing on both sides of sharp events (about 4e-6 of an impulse's energy before it at
  fs = 500 Hz, 1e-3 at fs = 100 Hz).
* ``'iir'``: each stage is discretised by the bilinear transform, prewarped at the stage's
  own characteristic frequency, after the signal has been upsampled (polyphase) to at least
  ``iir_min_fs`` (4 kHz by default); the filtered signal is taken back at the original
  rate. This is causal apart from the few samples of the resampling FIR. Upsampling keeps
  the bilinear frequency warping below about 0.2 % at 80 Hz, which a single prewarp
  frequency at fs = 500 Hz cannot do (80 Hz is only 6 samples a period).

Both are accurate to better than 1 % at the third-octave centres from 0.5 Hz to 80 Hz for
``fs >= 500 Hz``. Components above Nyquist are of course absent.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from fd_common.schema import FdError
from scipy import fft as spfft
from scipy import signal as sps

__all__ = [
    'AnalysisError', 'WeightingDef', 'WEIGHTINGS', 'weighting_def', 'weighting_tf',
    'weighting_gain', 'weighting_response', 'weight_signal', 'weighted_rms', 'running_rms',
    'mtvv', 'vdv', 'vibration_dose', 'crest_factor_weighted', 'THIRD_OCTAVE_CENTRES',
]

#: Nominal third-octave band centre frequencies from 0.5 Hz to 80 Hz [Hz].
THIRD_OCTAVE_CENTRES = (0.5, 0.63, 0.8, 1.0, 1.25, 1.6, 2.0, 2.5, 3.15, 4.0, 5.0, 6.3, 8.0,
                        10.0, 12.5, 16.0, 20.0, 25.0, 31.5, 40.0, 50.0, 63.0, 80.0)

_INF = math.inf
_Q_BUTTER = 1.0 / math.sqrt(2.0)


class AnalysisError(FdError):
    """Bad input to an analysis function; the message names the value."""


@dataclass(frozen=True)
class WeightingDef:
    """Annex A parameters of one weighting (frequencies in Hz, Q factors dimensionless).

    ``math.inf`` for a frequency removes the factor it belongs to.
    """

    f1: float  # high-pass band-limit corner [Hz]
    f2: float  # low-pass band-limit corner [Hz]
    f3: float  # a-v transition zero [Hz]
    f4: float  # a-v transition pole pair [Hz]
    q4: float  # a-v transition Q [-]
    f5: float  # upward step zero pair [Hz]
    q5: float  # upward step zero Q [-]
    f6: float  # upward step pole pair [Hz]
    q6: float  # upward step pole Q [-]
    q1: float = _Q_BUTTER  # high-pass Q [-]
    q2: float = _Q_BUTTER  # low-pass Q [-]


#: ISO 2631-1:1997 Table A.2 (band limiting and weighting parameters).
WEIGHTINGS: dict[str, WeightingDef] = {
    'Wk': WeightingDef(f1=0.4, f2=100.0, f3=12.5, f4=12.5, q4=0.63,
                       f5=2.37, q5=0.91, f6=3.35, q6=0.91),
    'Wd': WeightingDef(f1=0.4, f2=100.0, f3=2.0, f4=2.0, q4=0.63,
                       f5=_INF, q5=1.0, f6=_INF, q6=1.0),
    'Wf': WeightingDef(f1=0.08, f2=0.63, f3=_INF, f4=0.25, q4=0.86,
                       f5=0.0625, q5=0.80, f6=0.1, q6=0.80),
}


def weighting_def(name: str) -> WeightingDef:
    """Return the Annex A parameters of weighting ``name`` ('Wk', 'Wd' or 'Wf')."""
    try:
        return WEIGHTINGS[name]
    except KeyError:
        raise AnalysisError(f'unknown frequency weighting {name!r} '
                            f'(known: {", ".join(WEIGHTINGS)})') from None


def _stages(name: str) -> list[tuple[np.ndarray, np.ndarray, float]]:
    """Analogue stages as (num, den, characteristic frequency [Hz]) in descending powers of s."""
    d = weighting_def(name)
    w = 2.0 * math.pi
    st: list[tuple[np.ndarray, np.ndarray, float]] = []
    w1 = w * d.f1
    st.append((np.array([1.0, 0.0, 0.0]), np.array([1.0, w1 / d.q1, w1 * w1]), d.f1))
    if math.isfinite(d.f2):
        w2 = w * d.f2
        st.append((np.array([w2 * w2]), np.array([1.0, w2 / d.q2, w2 * w2]), d.f2))
    if math.isfinite(d.f4):
        w4 = w * d.f4
        num = np.array([1.0 / (w * d.f3), 1.0]) if math.isfinite(d.f3) else np.array([1.0])
        st.append((num, np.array([1.0 / (w4 * w4), 1.0 / (d.q4 * w4), 1.0]), d.f4))
    if math.isfinite(d.f5) and math.isfinite(d.f6):
        w5, w6 = w * d.f5, w * d.f6
        st.append((np.array([1.0, w5 / d.q5, w5 * w5]), np.array([1.0, w6 / d.q6, w6 * w6]),
                   math.sqrt(d.f5 * d.f6)))
    return st


def weighting_tf(name: str) -> tuple[np.ndarray, np.ndarray]:
    """Analogue transfer function of a weighting.

    Parameters
    ----------
    name : str
        'Wk', 'Wd' or 'Wf'.

    Returns
    -------
    num, den : ndarray
        Polynomial coefficients in ``s`` [rad/s], highest power first (``scipy.signal``
        convention), normalised so that ``den[0] == 1``.
    """
    num = np.array([1.0])
    den = np.array([1.0])
    for b, a in ((b, a) for b, a, _ in _stages(name)):
        num = np.polymul(num, b)
        den = np.polymul(den, a)
    return num / den[0], den / den[0]


def weighting_response(name: str, f: np.ndarray | float) -> np.ndarray:
    """Complex response ``H(j 2 pi f)`` of a weighting at frequencies ``f`` [Hz]."""
    s = 2j * math.pi * np.asarray(f, dtype=float)
    h = np.ones_like(s)
    for b, a, _ in _stages(name):  # stage by stage: better conditioned than the full product
        h = h * np.polyval(b, s) / np.polyval(a, s)
    return h


def weighting_gain(name: str, f: np.ndarray | float) -> np.ndarray | float:
    """Gain ``|H(j 2 pi f)|`` [-] of a weighting at frequencies ``f`` [Hz]."""
    g = np.abs(weighting_response(name, f))
    return float(g) if np.ndim(f) == 0 else g


def _check_signal(a: np.ndarray, fs: float) -> np.ndarray:
    a = np.asarray(a, dtype=float)
    if a.ndim != 1:
        raise AnalysisError(f'signal must be 1-D, got shape {a.shape}')
    if not (fs > 0.0 and math.isfinite(fs)):
        raise AnalysisError(f'sampling rate must be positive, got fs={fs}')
    if not np.all(np.isfinite(a)):
        raise AnalysisError('signal contains NaN or inf')
    return a


def _slowest_decay(name: str) -> float:
    """Smallest |Re(pole)| of the weighting [1/s]."""
    _, den = weighting_tf(name)
    return float(np.min(np.abs(np.roots(den).real)))


def _weight_fft(a: np.ndarray, fs: float, name: str) -> np.ndarray:
    n = a.size
    pad = int(math.ceil(30.0 / _slowest_decay(name) * fs))
    nfft = spfft.next_fast_len(n + pad, real=True)
    spec = np.fft.rfft(a, nfft)
    h = weighting_response(name, np.fft.rfftfreq(nfft, 1.0 / fs))
    return np.fft.irfft(spec * h, nfft)[:n]


def _weight_iir(a: np.ndarray, fs: float, name: str, min_fs: float) -> np.ndarray:
    up = max(1, int(math.ceil(min_fs / fs)))
    fs_up = fs * up
    sos = []
    for b, den, f0 in _stages(name):
        fp = min(f0, 0.25 * fs_up)  # prewarp frequency [Hz], kept well below Nyquist
        wp = 2.0 * math.pi * fp
        k = wp / math.tan(wp / (2.0 * fs_up))  # s -> k (z-1)/(z+1)
        bz, az = sps.bilinear(b, den, fs=k / 2.0)
        sos.append(sps.tf2sos(bz, az))
    sos_all = np.vstack(sos)
    x = sps.resample_poly(a, up, 1) if up > 1 else a
    y = sps.sosfilt(sos_all, x)
    return y[::up] if up > 1 else y


def weight_signal(a: np.ndarray, fs: float, name: str = 'Wk', *, method: str = 'fft',
                  iir_min_fs: float = 4000.0) -> np.ndarray:
    """Frequency-weight an acceleration time history.

    Parameters
    ----------
    a : ndarray, shape (N,)
        Acceleration [m/s^2], uniformly sampled, filter taken at rest before the first sample.
    fs : float
        Sampling rate [Hz].
    name : str
        Weighting: 'Wk', 'Wd' or 'Wf'.
    method : {'fft', 'iir'}
        See the module docstring.
    iir_min_fs : float
        Internal rate the 'iir' method upsamples to [Hz].

    Returns
    -------
    ndarray, shape (N,)
        Weighted acceleration a_w [m/s^2].
    """
    a = _check_signal(a, fs)
    if a.size == 0:
        return a.copy()
    if method == 'fft':
        return _weight_fft(a, fs, name)
    if method == 'iir':
        return _weight_iir(a, fs, name, iir_min_fs)
    raise AnalysisError(f"unknown weighting method {method!r} (use 'fft' or 'iir')")


def _skip(a: np.ndarray, fs: float, settle: float) -> np.ndarray:
    n0 = int(round(settle * fs))
    if settle < 0.0 or n0 >= a.size:
        raise AnalysisError(f'settle={settle} s leaves no samples of a {a.size / fs:.3g} s signal')
    return a[n0:]


def weighted_rms(a: np.ndarray, fs: float, name: str = 'Wk', *, settle: float = 0.0,
                 method: str = 'fft') -> float:
    """Overall frequency-weighted RMS acceleration (ISO 2631-1 eq. 1) [m/s^2].

    ``settle`` [s] of the weighted signal are dropped before averaging (filter transient).
    """
    aw = _skip(weight_signal(a, fs, name, method=method), fs, settle)
    return float(np.sqrt(np.mean(aw * aw)))


def running_rms(aw: np.ndarray, fs: float, tau: float = 1.0, *,
                method: str = 'linear') -> np.ndarray:
    """Running RMS of an (already weighted) acceleration (ISO 2631-1 §6.3.1, eq. 2).

    Parameters
    ----------
    aw : ndarray, shape (N,)
        Weighted acceleration [m/s^2].
    fs : float
        Sampling rate [Hz].
    tau : float
        Integration time [s]; the standard recommends 1 s.
    method : {'linear', 'exponential'}
        'linear': ``sqrt(1/tau * integral_{t-tau}^{t} aw^2 dt)``, the signal taken as zero
        before the first sample (so the first ``tau`` seconds read low, as a meter started at
        t = 0 would). 'exponential': first-order averaging of aw^2 with time constant tau
        (ISO 8041 style), also started from zero.

    Returns
    -------
    ndarray, shape (N,)
        Running RMS [m/s^2] at every sample.
    """
    aw = _check_signal(aw, fs)
    if not tau > 0.0:
        raise AnalysisError(f'running RMS integration time must be positive, got tau={tau}')
    sq = aw * aw
    if method == 'linear':
        m = max(1, int(round(tau * fs)))
        c = np.concatenate(([0.0], np.cumsum(sq)))
        idx = np.arange(1, sq.size + 1)
        s = c[idx] - c[np.maximum(idx - m, 0)]
        return np.sqrt(np.maximum(s, 0.0) / (m))
    if method == 'exponential':
        alpha = 1.0 - math.exp(-1.0 / (tau * fs))
        return np.sqrt(sps.lfilter([alpha], [1.0, alpha - 1.0], sq))
    raise AnalysisError(f"unknown running RMS method {method!r} (use 'linear' or 'exponential')")


def mtvv(aw: np.ndarray, fs: float, tau: float = 1.0, *, method: str = 'linear') -> float:
    """Maximum transient vibration value (ISO 2631-1 eq. 3) [m/s^2].

    The maximum of :func:`running_rms` over the samples where a full window of ``tau`` is
    available (over the whole record if it is shorter than ``tau``).
    """
    r = running_rms(aw, fs, tau, method=method)
    if r.size == 0:
        return 0.0
    m = max(1, int(round(tau * fs)))
    return float(np.max(r[m - 1:])) if r.size >= m else float(np.max(r))


def vibration_dose(aw: np.ndarray, fs: float) -> float:
    """Fourth-power dose ``integral aw^4 dt`` [m^4/s^7] (the quantity printed in th. 3.18)."""
    aw = _check_signal(aw, fs)
    return float(np.sum(aw ** 4) / fs)


def vdv(aw: np.ndarray, fs: float) -> float:
    """Vibration dose value ``(integral aw^4 dt)^(1/4)`` [m/s^1.75] (ISO 2631-1 eq. 5).

    Rectangle rule over the samples (exact for a whole number of periods of a sampled sine).
    """
    return vibration_dose(aw, fs) ** 0.25


def crest_factor_weighted(a: np.ndarray, fs: float, name: str = 'Wk', *,
                          settle: float = 0.0, method: str = 'fft') -> float:
    """Crest factor of the weighted acceleration: ``max|aw| / rms(aw)`` [-] (ISO 2631-1 §6.2.1).

    Returns 0 for a signal that is identically zero.
    """
    aw = _skip(weight_signal(a, fs, name, method=method), fs, settle)
    r = math.sqrt(float(np.mean(aw * aw)))
    return float(np.max(np.abs(aw)) / r) if r > 0.0 else 0.0
