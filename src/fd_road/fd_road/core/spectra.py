"""Road spectra: the speed-dependent PSD of th. 3.16 and the ISO 8608 classes.

Conventions: one-sided PSDs. A temporal PSD ``S(f)`` is in m^2/Hz; a spatial PSD ``G(n)``
with ``n`` in cycles/m is in m^3 (m^2 per cycle/m). A road of spatial PSD ``G`` driven at
speed ``V`` has the temporal PSD ``S(f) = G(f / V) / V`` (model-notes N18).
"""

from __future__ import annotations

import math

import numpy as np
from fd_common.schema import ParameterError
from numpy.typing import ArrayLike

ISO8608_N0 = 0.1
"""ISO 8608 reference spatial frequency n0 [cycles/m]."""

# Geometric mean Gd(n0) of each ISO 8608 class [m^3]; each class is a factor 4 above the last.
ISO8608_GD0: dict[str, float] = {c: 16e-6 * 4.0 ** i for i, c in enumerate('ABCDEFGH')}


def road_psd(f: ArrayLike, speed: float, C: float, n: float = 2.0) -> np.ndarray:
    """Temporal road PSD of th. 3.16 in the reconstructed form (model-notes N18).

    ``S(f) = C V^(n-1) f^-n``, i.e. the spatial PSD ``G(Omega) = C Omega^-n`` seen at speed V.

    Parameters
    ----------
    f : array_like
        Temporal frequency [Hz], > 0.
    speed : float
        Forward speed V [m/s].
    C : float
        Roughness coefficient [m^(3-n)].
    n : float
        Exponent [-].

    Returns
    -------
    numpy.ndarray
        One-sided PSD [m^2/Hz], same shape as ``f``.
    """
    f = np.asarray(f, dtype=float)
    return C * speed ** (n - 1.0) * f ** (-n)


def iso8608_psd(road_class: str) -> float:
    """ISO 8608 class geometric mean Gd(n0) at n0 = 0.1 cycles/m [m^3].

    Parameters
    ----------
    road_class : str
        ``'A'`` .. ``'H'`` (case-insensitive).
    """
    key = str(road_class).upper()
    if key not in ISO8608_GD0:
        raise ParameterError(f'iso_class: {road_class!r} is not one of A..H')
    return ISO8608_GD0[key]


def iso8608_spatial_psd(n: ArrayLike, road_class: str, waviness: float = 2.0) -> np.ndarray:
    """ISO 8608 spatial PSD ``Gd(n) = Gd(n0) (n / n0)^-w`` [m^3].

    Parameters
    ----------
    n : array_like
        Spatial frequency [cycles/m], > 0.
    road_class : str
        ``'A'`` .. ``'H'``.
    waviness : float
        Exponent w [-] (2 in ISO 8608's simplified form).
    """
    n = np.asarray(n, dtype=float)
    return iso8608_psd(road_class) * (n / ISO8608_N0) ** (-waviness)


def power_law_integral(lo: ArrayLike, hi: ArrayLike, coeff: float, w: float) -> np.ndarray:
    """Exact integral of ``coeff * x^-w`` from ``lo`` to ``hi`` (elementwise, 0 < lo <= hi)."""
    lo = np.asarray(lo, dtype=float)
    hi = np.asarray(hi, dtype=float)
    if abs(w - 1.0) < 1e-12:
        return coeff * np.log(hi / lo)
    return coeff * (hi ** (1.0 - w) - lo ** (1.0 - w)) / (1.0 - w)


def pseudo_random_amplitudes(speed: float, C: float, n: float, df: float,
                             count: int) -> tuple[np.ndarray, np.ndarray]:
    """Lines of the pseudo-random road of th. 5.12 (model-notes N19-N20).

    Returns
    -------
    f : numpy.ndarray, shape (count,)
        Line frequencies ``f_i = i df`` [Hz], i = 1..count.
    a : numpy.ndarray, shape (count,)
        Amplitudes ``a_i = sqrt(2 S(f_i) df)`` [m].
    """
    f = df * np.arange(1, count + 1, dtype=float)
    a = np.sqrt(2.0 * road_psd(f, speed, C, n) * df)
    return f, a


def pseudo_random_rms(speed: float, C: float, n: float, df: float, count: int) -> float:
    """RMS of the pseudo-random road over one period, ``sqrt(sum S(f_i) df)`` [m]."""
    _, a = pseudo_random_amplitudes(speed, C, n, df, count)
    return float(math.sqrt(0.5 * float(np.sum(a * a))))


def iso8608_lines(road_class: str, waviness: float, n_min: float, n_max: float,
                  count: int) -> tuple[np.ndarray, np.ndarray]:
    """Spatial lines of the ISO road: ``n_k = k dn``, ``dn = n_max / count``.

    Each line carries exactly the power of its bin ``[n_k - dn/2, n_k + dn/2]`` clipped to
    ``[n_min, n_max]``: ``a_k = sqrt(2 * integral of Gd over the bin)``, so the profile's
    mean square over one period 1/dn equals the integral of Gd over the band. Lines whose bin
    lies outside the band are omitted.

    Returns
    -------
    n : numpy.ndarray
        Spatial frequencies of the kept lines [cycles/m].
    a : numpy.ndarray
        Their amplitudes [m].
    """
    dn = n_max / count
    nk = dn * np.arange(1, count + 1, dtype=float)
    lo = np.clip(nk - 0.5 * dn, n_min, n_max)
    hi = np.clip(nk + 0.5 * dn, n_min, n_max)
    keep = hi > lo
    coeff = iso8608_psd(road_class) * ISO8608_N0 ** waviness
    power = power_law_integral(lo[keep], hi[keep], coeff, waviness)
    return nk[keep], np.sqrt(2.0 * power)


def iso8608_rms(road_class: str, n_min: float, n_max: float, waviness: float = 2.0) -> float:
    """RMS of an ISO 8608 profile band-limited to [n_min, n_max] [m] (analytic integral)."""
    coeff = iso8608_psd(road_class) * ISO8608_N0 ** waviness
    return float(math.sqrt(float(power_law_integral(n_min, n_max, coeff, waviness))))
