"""Working-space rate estimate: backward difference plus an optional discrete low-pass.

The thesis takes the velocity by numerical differentiation of the displacement transducer
signal sampled at 100 Hz (§5.4, App. C). Here that is the backward difference

    v_raw[k] = (x[k] - x[k-1]) / (t[k] - t[k-1])

followed by one of the named IIR low-pass filters, designed once at the nominal rate by the
bilinear transform with prewarping (exact -3 dB gain at the cut-off):

* ``none``: v = v_raw;
* ``first_order``: 1st-order Butterworth, H(s) = 1/(1 + s/wc);
* ``butterworth2``: 2nd-order Butterworth, H(s) = 1/(1 + sqrt(2) s/wc + (s/wc)^2).

The filters run in transposed direct form II with an explicit state per corner.
"""

from __future__ import annotations

import math

import numpy as np
from scipy import signal

FILTERS = ('none', 'first_order', 'butterworth2')


def design_filter(kind: str, cutoff: float, rate: float) -> tuple[list[float], list[float]]:
    """Coefficients ``(b, a)`` of the named low-pass (``a[0] == 1``).

    Parameters
    ----------
    kind : str
        ``none``, ``first_order`` or ``butterworth2``.
    cutoff : float
        Cut-off frequency [Hz], below ``rate/2``.
    rate : float
        Sampling rate [Hz].
    """
    if kind == 'none':
        return [1.0], [1.0]
    order = {'first_order': 1, 'butterworth2': 2}.get(kind)
    if order is None:
        raise ValueError(f'velocity_filter: {kind!r} is not one of {", ".join(FILTERS)}')
    b, a = signal.butter(order, cutoff, btype='low', fs=rate)
    return [float(v) for v in b / a[0]], [float(v) for v in a / a[0]]


def frequency_response(kind: str, cutoff: float, rate: float, f: np.ndarray) -> np.ndarray:
    """Complex response of backward difference + filter at frequencies ``f`` [Hz].

    Units: (m/s)/m = 1/s. The ideal differentiator is ``j*2*pi*f``.
    """
    b, a = design_filter(kind, cutoff, rate)
    zinv = np.exp(-2j * np.pi * np.asarray(f, dtype=float) / rate)
    diff = (1.0 - zinv) * rate
    num = sum(bk * zinv**k for k, bk in enumerate(b))
    den = sum(ak * zinv**k for k, ak in enumerate(a))
    return diff * num / den


class RateEstimator:
    """Per-corner backward difference with an optional low-pass, explicit state.

    Parameters
    ----------
    n : int
        Number of corners.
    rate : float
        Nominal sampling rate [Hz] at which the filter is designed.
    kind : str
        Filter name (see module docstring).
    cutoff : float
        Filter cut-off [Hz].
    max_gap : float
        Longest time between two valid samples of a corner that the difference bridges [s];
        after a longer gap the corner restarts (rate estimate 0, filter state cleared).
    """

    def __init__(self, n: int, rate: float, kind: str = 'none', cutoff: float = 20.0,
                 max_gap: float = 0.05) -> None:
        self.n = n
        self.rate = float(rate)
        self.kind = kind
        self.cutoff = float(cutoff)
        self.max_gap = float(max_gap)
        self._b, self._a = design_filter(kind, cutoff, rate)
        self._order = len(self._a) - 1
        self.reset()

    # --- state -----------------------------------------------------------------------
    def reset(self) -> None:
        """Forget all history."""
        self.x_prev = [0.0] * self.n      # last valid sample [m]
        self.t_prev = [0.0] * self.n      # its time [s]
        self.has_prev = [False] * self.n  # a valid previous sample exists
        self.v = [0.0] * self.n           # last filtered rate estimate [m/s]
        self.zi = [[0.0] * self._order for _ in range(self.n)]  # DF2T state [m/s]

    def restart(self, j: int) -> None:
        """Restart corner ``j`` (after an invalid sample or a long gap)."""
        self.has_prev[j] = False
        self.v[j] = 0.0
        self.zi[j] = [0.0] * self._order

    def _steady_state(self, y: float) -> list[float]:
        """DF2T state for which a constant input ``y`` gives the constant output ``y``."""
        b, a = self._b, self._a
        n = self._order
        # For constant u = y (unit DC gain): s_i = sum_{k>i} (b_k - a_k) * y.
        return [sum(b[k] - a[k] for k in range(i + 1, n + 1)) * y for i in range(n)]

    def reconfigure(self, rate: float, kind: str, cutoff: float, max_gap: float) -> None:
        """Change the filter without a bump: the new filter starts at the current estimate."""
        self.max_gap = float(max_gap)
        if (kind, float(cutoff), float(rate)) == (self.kind, self.cutoff, self.rate):
            return
        self.rate, self.kind, self.cutoff = float(rate), kind, float(cutoff)
        self._b, self._a = design_filter(kind, cutoff, rate)
        self._order = len(self._a) - 1
        self.zi = [self._steady_state(self.v[j]) for j in range(self.n)]

    # --- step ------------------------------------------------------------------------
    def update(self, j: int, t: float, x: float) -> float:
        """Feed a valid sample ``x`` [m] at time ``t`` [s] of corner ``j``; return rate [m/s]."""
        if self.has_prev[j]:
            dt = t - self.t_prev[j]
            if dt <= 0.0:          # repeated time stamp: hold the estimate
                return self.v[j]
            if dt > self.max_gap + 0.5 / self.rate:
                self.restart(j)
                raw = 0.0
            else:
                raw = (x - self.x_prev[j]) / dt
        else:
            raw = 0.0
        self.x_prev[j] = x
        self.t_prev[j] = t
        self.has_prev[j] = True
        b, a, s = self._b, self._a, self.zi[j]
        y = b[0] * raw + (s[0] if s else 0.0)
        n = self._order
        for i in range(n):
            s[i] = b[i + 1] * raw - a[i + 1] * y + (s[i + 1] if i + 1 < n else 0.0)
        if not math.isfinite(y):   # defensive: never let a NaN live in the state
            self.restart(j)
            y = 0.0
        self.v[j] = y
        return y
