"""Working-space (relative displacement) sensor model with fault hooks.

The thesis (App. C, §3.6) read the four working spaces with wire potentiometers through a
12-bit A/D converter (unipolar 0-10 V, calibration 1 V = 1 cm, i.e. a 10 cm span) sampled
at 100 Hz. With ``enabled`` the model applies, in this order: bias, Gaussian noise,
clipping to ``[-full_scale, full_scale - lsb]``, quantisation to ``lsb = 2 full_scale /
2**bits`` (mid-tread rounding) and sample-and-hold at ``sample_rate``. With ``enabled``
false the sensor is ideal: the true value is passed through at every call.

Fault hooks (per corner, for fault injection) act in both modes:

* ``bias[j]`` [m] added to the reading;
* ``noise_burst[j]`` [m] extra noise standard deviation (added in quadrature);
* ``freeze[j]``: the output holds its last value, still flagged valid;
* ``dropout[j]``: the output holds its last value and is flagged invalid.

Noise is drawn from a generator seeded at construction, four standard normals per sample
whatever the faults, so a run is reproducible from the seed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from fd_common.schema import ParameterError, pfield

__all__ = ['SensorParams', 'WorkingSpaceSensor']


@dataclass(frozen=True)
class SensorParams:
    """Parameters of the working-space sensor model (same values at all four corners)."""

    enabled: bool = pfield(False, 'apply the converter model (false: ideal, continuous '
                           'sensor; fault hooks still act)')
    full_scale: float = pfield(0.05, 'half range: readings span [-full_scale, +full_scale) '
                               '(thesis: 0-10 V at 1 V/cm = 10 cm span, centred here)',
                               unit='m', lo=0.0)
    bits: int = pfield(12, 'converter resolution (thesis DT2812: 12 bit)', lo=1, hi=24)
    noise_std: float = pfield(0.0, 'Gaussian noise standard deviation (not given; the '
                              'potentiometer signal was "very clean")', unit='m', lo=0.0)
    sample_rate: float = pfield(100.0, 'sample-and-hold rate (thesis: 100 Hz); 0 samples at '
                                'every call', unit='Hz', lo=0.0)

    @property
    def lsb(self) -> float:
        """Quantisation step ``2 full_scale / 2**bits`` [m]."""
        return 2.0 * self.full_scale / (1 << self.bits)

    def check(self) -> None:
        """Raise :class:`ParameterError` for a non-positive range or bad values."""
        if not (math.isfinite(self.full_scale) and self.full_scale > 0.0):
            raise ParameterError(f'full_scale: {self.full_scale!r} must be a finite number > 0')
        if not 1 <= self.bits <= 24:
            raise ParameterError(f'bits: {self.bits!r} must be between 1 and 24')
        for name in ('noise_std', 'sample_rate'):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0.0):
                raise ParameterError(f'{name}: {v!r} must be a finite number >= 0')


class WorkingSpaceSensor:
    """Four working-space sensors (corner order fl, fr, rl, rr).

    Parameters
    ----------
    params : SensorParams
    seed : int
        Seed of the noise generator.

    Attributes
    ----------
    bias : ndarray (4,)
        Added offset per corner [m].
    noise_burst : ndarray (4,)
        Extra noise standard deviation per corner [m].
    freeze, dropout : ndarray (4,) of bool
        Fault flags per corner (see the module docstring).
    """

    def __init__(self, params: SensorParams | None = None, seed: int = 0) -> None:
        self.params = SensorParams() if params is None else params
        self.params.check()
        self._seed = seed
        self.bias = np.zeros(4)
        self.noise_burst = np.zeros(4)
        self.freeze = np.zeros(4, dtype=bool)
        self.dropout = np.zeros(4, dtype=bool)
        self.reset()

    def reset(self) -> None:
        """Restart the generator from the seed and forget held samples (faults are kept)."""
        self._rng = np.random.default_rng(self._seed)
        self._held = np.zeros(4)
        self._sampled = np.zeros(4)
        self._next_sample = -math.inf
        self._started = False

    def clear_faults(self) -> None:
        """Remove all faults."""
        self.bias[:] = 0.0
        self.noise_burst[:] = 0.0
        self.freeze[:] = False
        self.dropout[:] = False

    def set_bias(self, corner: int, value: float) -> None:
        """Set the bias of one corner [m]."""
        self.bias[corner] = value

    def set_noise_burst(self, corner: int, sigma: float) -> None:
        """Set the extra noise standard deviation of one corner [m] (0 ends the burst)."""
        if not (math.isfinite(sigma) and sigma >= 0.0):
            raise ParameterError(f'noise_burst: {sigma!r} must be a finite number >= 0')
        self.noise_burst[corner] = sigma

    def set_freeze(self, corner: int, on: bool = True) -> None:
        """Freeze (hold) the output of one corner, still flagged valid."""
        self.freeze[corner] = on

    def set_dropout(self, corner: int, on: bool = True) -> None:
        """Drop one corner out: output held and flagged invalid."""
        self.dropout[corner] = on

    def _sample(self, x_true: np.ndarray) -> np.ndarray:
        p = self.params
        noise = self._rng.standard_normal(4)
        sigma = np.sqrt(p.noise_std ** 2 + self.noise_burst ** 2) if p.enabled \
            else self.noise_burst
        x = x_true + self.bias + sigma * noise
        if p.enabled:
            lsb = p.lsb
            x = np.clip(x, -p.full_scale, p.full_scale - lsb)
            x = np.round(x / lsb) * lsb
        return x

    def measure(self, t: float, x_true: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Read the sensors at time ``t``.

        Parameters
        ----------
        t : float
            Time [s]; with the converter enabled a new sample is taken when ``t`` reaches the
            next sample instant ``k / sample_rate`` (the first call always samples).
        x_true : array (4,)
            True working spaces [m].

        Returns
        -------
        x_meas : ndarray (4,)
            Measured working spaces [m].
        valid : ndarray (4,) of bool
            False where the corner has dropped out.
        """
        p = self.params
        x_true = np.asarray(x_true, dtype=float)
        take = True
        if p.enabled and p.sample_rate > 0.0:
            period = 1.0 / p.sample_rate
            take = t >= self._next_sample - 1e-9 * period
            if take:
                self._next_sample = (math.floor(t * p.sample_rate + 1e-9) + 1) * period
        if take:
            self._sampled = self._sample(x_true)
        hold = self.freeze | self.dropout
        if not self._started:
            self._held = self._sampled.copy()
            self._started = True
        else:
            self._held = np.where(hold, self._held, self._sampled)
        return self._held.copy(), ~self.dropout
