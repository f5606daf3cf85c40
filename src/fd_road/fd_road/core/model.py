"""The road / four-poster emulator: road heights z0 and rates z0_dot at the four corners.

:class:`RoadModel` is a pure function of time built from :class:`~.params.RoadParams`:
``sample(t)`` returns the displacement ``z0`` [m] and rate ``z0_dot`` [m/s] at FL, FR, RL, RR.
Derivatives are analytic (the interpolant's slope for CSV playback). Random modes draw their
phases once from ``numpy.random.Generator(PCG64(seed))``, so a model is deterministic.

Modes (th. §3.6.3, §5.3, §7.4; model-notes §3)
-----------------------------------------------
zero
    All corners at rest.
four_poster
    ``s(t) = w(t) A sin(2 pi f t + phase)`` on the corners of ``pattern`` (bounce all +;
    pitch front +, rear -; roll left +, right -; warp FL+, FR-, RL-, RR+; single: one corner).
    ``w`` is the optional cosine fade-in over ``ramp_time``.
sine_sweep
    As four_poster with a phase-continuous stepped sine or a linear / logarithmic chirp.
road_sine
    Front ``A sin(2 pi f t + phase)``, rear the same delayed by ``T = wheelbase / V``
    (th. 7.9-7.10, N16-N17); left = right.
pseudo_random
    ``z(t) = sum_i a_i sin(2 pi i df t + phi_i)``, ``a_i = sqrt(2 S(f_i) df)``,
    ``S(f) = C V^(n-1) f^-n``, ``phi_i ~ U[-pi, pi]`` (th. 5.12, N18-N20); front wheels z(t),
    rear z(t - T), left = right. C, n and N are calibrated to the thesis's passive results
    (see :class:`~fd_road.core.params.RoadParams`).
iso8608
    Spatial sum of harmonics with the ISO 8608 class PSD, sampled at ``s = V t``; rear at
    ``s - wheelbase``. Left/right: identical, independent, or the exponential coherence model
    (see :func:`right_track_phases`).
bump
    Half-sine ``h sin(pi tau / Tb)``, ``0 <= tau <= Tb``, on the listed corners;
    ``Tb = L_b / (2 V)`` under ``bump_reading`` literal (§5.3: half a sinusoid of frequency
    V / L_b), ``Tb = L_b / V`` under geometric (N21); with ``bump_follow`` the rear wheel
    behind a listed front corner meets it T later.
csv
    Linear interpolation of a CSV profile (see :mod:`.profile`).

Rig limits
----------
With ``enforce_limits`` displacements beyond ``+-limit_displacement`` are clipped (the rate is
set to 0 while clipped) and a warning is recorded once; deterministic sinusoids above
``limit_frequency`` are refused by :meth:`RoadParams.check`; random-road lines above it are
dropped (warning once). Without ``enforce_limits`` each of these cases only records a warning.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.random import PCG64, Generator

from . import kernel
from .params import (
    CORNERS,
    RoadParams,
    parse_corners,
    pattern_signs,
)
from .profile import load_profile
from .spectra import (
    iso8608_lines,
    iso8608_psd,
    iso8608_rms,
    pseudo_random_amplitudes,
)

TWO_PI = 2.0 * math.pi
_CHUNK = 1_000_000  # max elements of one (times x lines) block in sample_many

Sample = tuple[np.ndarray, np.ndarray]


@dataclass(frozen=True)
class HarmonicLines:
    """The lines of a multiharmonic road (per track), as used by the model.

    Attributes
    ----------
    frequency : numpy.ndarray, shape (N,)
        Temporal line frequencies [Hz] at the model's speed.
    amplitude : numpy.ndarray, shape (N,)
        Line amplitudes [m].
    phase_left, phase_right : numpy.ndarray, shape (N,)
        Line phases of the left and right tracks [rad].
    """

    frequency: np.ndarray
    amplitude: np.ndarray
    phase_left: np.ndarray
    phase_right: np.ndarray

    @property
    def rms(self) -> float:
        """RMS of one track over a common period of its lines, sqrt(sum a^2 / 2) [m]."""
        return float(math.sqrt(0.5 * float(np.dot(self.amplitude, self.amplitude))))


def right_track_phases(phase_left: np.ndarray, psi: np.ndarray, gamma: np.ndarray) -> np.ndarray:
    """Right-track phases of the exponential coherence model.

    Each line of the right track keeps the left line's amplitude (so both tracks have exactly
    the same PSD) and takes the phase of ``gamma e^(i phi_L) + sqrt(1 - gamma^2) e^(i psi)``
    with an independent ``psi ~ U[-pi, pi]``: ``gamma = 1`` gives identical tracks,
    ``gamma = 0`` independent ones. With ``gamma(n) = exp(-n / coherence_n)`` long wavelengths
    are shared by both tracks and short ones are not (the roll input grows with n).

    Parameters
    ----------
    phase_left, psi : numpy.ndarray
        Left-track phases and independent phases [rad].
    gamma : numpy.ndarray
        Line correlation in [0, 1] [-].
    """
    c = gamma * np.exp(1j * phase_left) + np.sqrt(np.clip(1.0 - gamma * gamma, 0.0, 1.0)) \
        * np.exp(1j * psi)
    return np.angle(c)


HARMONIC_RTOL = 64.0 * np.finfo(float).eps
"""Relative tolerance of :func:`harmonic_spacing` on ``w_i = (k0 + i) w1`` [-] (a few roundings
of ``2 pi df i``; a looser match would be a phase error ``rtol |w t|`` of the recurrence)."""


def harmonic_spacing(omega: np.ndarray) -> float | None:
    """Spacing ``w1`` of harmonic lines, or None when the lines are not harmonic.

    The lines are harmonic when ``omega_i = (k0 + i) w1``, i = 0..N-1, for an integer
    ``k0 >= 1`` (consecutive integer multiples of ``w1``: the pseudo-random lines ``i df``,
    the ISO lines ``k dn V`` without the lowest ones, either with the top lines dropped above
    the rig limit) to the relative tolerance :data:`HARMONIC_RTOL`. Lines with gaps or
    arbitrary frequencies are not (they take the direct kernel).

    Parameters
    ----------
    omega : numpy.ndarray, shape (N,)
        Line angular frequencies [rad/s].

    Returns
    -------
    float or None
        ``w1 = omega_0 / k0`` [rad/s] (``omega_0`` itself when ``k0 = 1``).
    """
    omega = np.asarray(omega, dtype=float)
    n = omega.size
    if n == 0 or not np.all(np.isfinite(omega)) or omega[0] <= 0.0:
        return None
    if n == 1:
        return float(omega[0])
    d = (omega[-1] - omega[0]) / (n - 1)
    if not d > 0.0:
        return None
    k0 = round(float(omega[0] / d))
    if k0 < 1:
        return None
    w1 = float(omega[0]) if k0 == 1 else float(omega[0] / k0)
    k = k0 + np.arange(n, dtype=float)
    if np.all(np.abs(omega - k * w1) <= HARMONIC_RTOL * omega):
        return w1
    return None


class _Harmonic:
    """Two-track sum of sines evaluated at the front time t and the rear time t - T.

    ``one``/``each`` run a compiled explicit-loop kernel (:mod:`fd_road.core.kernel`, one
    implementation for the node and the batch engine): the rotation recurrence when the lines
    are harmonic (:func:`harmonic_spacing`; one transcendental pair per axle instead of N,
    equal to the direct sum to the bound of :mod:`~fd_road.core.kernel`), the direct sum of
    sines otherwise. ``many`` is the vectorised (BLAS) evaluation for long time vectors, equal
    to them to rounding.

    Attributes
    ----------
    spacing : float or None
        ``w1`` [rad/s] of harmonic lines (the rotation kernel is used), None (direct kernel).
    """

    def __init__(self, omega: np.ndarray, amp: np.ndarray, ph_l: np.ndarray, ph_r: np.ndarray,
                 delay: float, rear_zero: bool) -> None:
        n = omega.size
        m = np.empty((2 * n, 4))
        # z = sum a sin(w t + p) = sin(w t) . a cos p + cos(w t) . a sin p
        # zd = sum a w cos(w t + p) = cos(w t) . a w cos p - sin(w t) . a w sin p
        for col, ph in ((0, ph_l), (1, ph_r)):
            m[:n, col] = amp * np.cos(ph)
            m[n:, col] = amp * np.sin(ph)
            m[:n, col + 2] = -amp * omega * np.sin(ph)
            m[n:, col + 2] = amp * omega * np.cos(ph)
        self.omega = np.ascontiguousarray(omega, dtype=float)
        self.matrix = m
        self.n = n
        self.delay = float(delay)
        self.rear_zero = bool(rear_zero)
        self.spacing = harmonic_spacing(self.omega)

    def one(self, t: float) -> Sample:
        z = np.empty(4)
        zd = np.empty(4)
        if self.spacing is not None:
            kernel.rotation_one(t, float(self.omega[0]), self.spacing, self.matrix, self.delay,
                                self.rear_zero, z, zd)
        else:
            kernel.harmonic_one(t, self.omega, self.matrix, self.delay, self.rear_zero, z, zd)
        return z, zd

    def each(self, t: np.ndarray) -> Sample:
        z = np.empty((t.size, 4))
        zd = np.empty((t.size, 4))
        if self.spacing is not None:
            kernel.rotation_each(t, float(self.omega[0]), self.spacing, self.matrix, self.delay,
                                 self.rear_zero, z, zd)
        else:
            kernel.harmonic_each(t, self.omega, self.matrix, self.delay, self.rear_zero, z, zd)
        return z, zd

    def _track(self, tau: np.ndarray) -> np.ndarray:
        out = np.empty((tau.size, 4))
        step = max(1, _CHUNK // max(self.n, 1))
        for i in range(0, tau.size, step):
            th = np.multiply.outer(tau[i:i + step], self.omega)
            out[i:i + step] = np.concatenate((np.sin(th), np.cos(th)), axis=1) @ self.matrix
        return out

    def many(self, t: np.ndarray) -> Sample:
        f = self._track(t)
        r = self._track(t - self.delay)
        if self.rear_zero:
            r[t < self.delay] = 0.0
        z = np.stack((f[:, 0], f[:, 1], r[:, 0], r[:, 1]), axis=1)
        zd = np.stack((f[:, 2], f[:, 3], r[:, 2], r[:, 3]), axis=1)
        return z, zd


def _ramp(t: np.ndarray, tr: float) -> tuple[np.ndarray, np.ndarray]:
    """Cosine fade-in w(t) and its derivative [1/s]; w = 0 for t <= 0, 1 for t >= tr."""
    x = np.clip(t / tr, 0.0, 1.0)
    w = 0.5 * (1.0 - np.cos(math.pi * x))
    inside = (t > 0.0) & (t < tr)
    wd = np.where(inside, 0.5 * math.pi / tr * np.sin(math.pi * x), 0.0)
    return w, wd


class RoadModel:
    """Road heights and rates at the four corners as a function of time.

    Parameters
    ----------
    params : RoadParams
        Validated on construction (:meth:`RoadParams.check`).

    Attributes
    ----------
    params : RoadParams
    warnings : list of str
        Warnings recorded so far, each issued once (limits, dropped lines).
    rear_delay : float
        Front-rear delay T = wheelbase / V [s] (0 when the mode has no delay).
    lines : HarmonicLines or None
        The lines of pseudo_random / iso8608 roads, None in other modes.

    Raises
    ------
    fd_common.schema.ParameterError
        A parameter is out of range or inconsistent.
    RoadError
        The CSV profile is missing or malformed.
    """

    def __init__(self, params: RoadParams) -> None:
        params.check()
        self.params = params
        self.warnings: list[str] = []
        self._warned: set[str] = set()
        self._taken = 0
        self.lines: HarmonicLines | None = None
        p = params
        self.rear_delay = 0.0
        self._lim = float(p.limit_displacement)
        self._one: Callable[[float], Sample]
        self._many: Callable[[np.ndarray], Sample]
        self._each: Callable[[np.ndarray], Sample] | None = None
        builder = getattr(self, f'_build_{p.mode}')
        builder()
        f = p.sinusoid_max_frequency()
        if f is not None and f > p.limit_frequency:  # only reachable without enforce_limits
            self._warn('freq', f'road: sinusoid frequency {f:g} Hz is above the rig limit '
                               f'{p.limit_frequency:g} Hz')

    # ---------------------------------------------------------------- public API
    def sample(self, t: float) -> Sample:
        """Road state at one time.

        Parameters
        ----------
        t : float
            Time [s].

        Returns
        -------
        z0 : numpy.ndarray, shape (4,)
            Road displacement at FL, FR, RL, RR [m].
        z0_dot : numpy.ndarray, shape (4,)
            Its time derivative [m/s].
        """
        z, zd = self._one(float(t))
        if np.abs(z).max() > self._lim:
            z, zd = self._limit(z, zd)
        return z, zd

    def sample_many(self, t: np.ndarray) -> Sample:
        """Road state at many times (vectorised :meth:`sample`).

        Parameters
        ----------
        t : array_like, shape (N,)
            Times [s].

        Returns
        -------
        z0, z0_dot : numpy.ndarray, shape (N, 4)
            Displacements [m] and rates [m/s] at FL, FR, RL, RR.
        """
        t = np.atleast_1d(np.asarray(t, dtype=float)).ravel()
        z, zd = self._many(t)
        if z.size and np.abs(z).max() > self._lim:
            z, zd = self._limit(z, zd)
        return z, zd

    def sample_each(self, t: np.ndarray) -> Sample:
        """:meth:`sample` at each of many times, bit for bit (row ``k`` is ``sample(t[k])``).

        Compiled in one call for the pseudo_random and iso8608 modes (the batch engine takes
        its road from here), a loop over :meth:`sample` otherwise. :meth:`sample_many` is the
        faster vectorised evaluation, equal to rounding only.

        Parameters
        ----------
        t : array_like, shape (N,)
            Times [s].

        Returns
        -------
        z0, z0_dot : numpy.ndarray, shape (N, 4)
            Displacements [m] and rates [m/s] at FL, FR, RL, RR.
        """
        t = np.ascontiguousarray(np.atleast_1d(np.asarray(t, dtype=float)).ravel())
        if self._each is not None:
            z, zd = self._each(t)
        else:
            z = np.empty((t.size, 4))
            zd = np.empty((t.size, 4))
            for k in range(t.size):
                z[k], zd[k] = self._one(float(t[k]))
        if z.size and np.abs(z).max() > self._lim:
            z, zd = self._limit(z, zd)   # elementwise: the same as limiting row by row
        return z, zd

    def take_new_warnings(self) -> list[str]:
        """Warnings recorded since the previous call (for a node to log once)."""
        new = self.warnings[self._taken:]
        self._taken = len(self.warnings)
        return new

    # ---------------------------------------------------------------- helpers
    def _warn(self, key: str, text: str) -> None:
        if key not in self._warned:
            self._warned.add(key)
            self.warnings.append(text)

    def _limit(self, z: np.ndarray, zd: np.ndarray) -> Sample:
        lim = self._lim
        over = np.abs(z) > lim
        bad = sorted({CORNERS[j] for j in np.nonzero(over)[-1]})
        peak = float(np.abs(z).max())
        if not self.params.enforce_limits:
            self._warn('disp', f'road: displacement {peak:.4g} m at {",".join(bad)} exceeds the '
                               f'rig limit {lim:g} m (not clipped: enforce_limits false)')
            return z, zd
        self._warn('disp', f'road: displacement {peak:.4g} m at {",".join(bad)} clipped to '
                           f'the rig limit +-{lim:g} m')
        return np.clip(z, -lim, lim), np.where(over, 0.0, zd)

    def _delay(self) -> float:
        p = self.params
        return p.wheelbase / p.speed

    # ---------------------------------------------------------------- modes
    def _build_zero(self) -> None:
        self._one = lambda t: (np.zeros(4), np.zeros(4))
        self._many = lambda t: (np.zeros((t.size, 4)), np.zeros((t.size, 4)))

    def _sine_common(self, theta: Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]) -> None:
        """Pattern x amplitude x ramp x sin(theta(t)); theta returns (theta, theta_dot)."""
        p = self.params
        signs = np.array(pattern_signs(p.pattern, p.single_corner))
        amp = float(p.amplitude)
        tr = float(p.ramp_time)

        def many(t: np.ndarray) -> Sample:
            th, thd = theta(t)
            s = amp * np.sin(th)
            sd = amp * thd * np.cos(th)
            if tr > 0.0:
                w, wd = _ramp(t, tr)
                sd = w * sd + wd * s
                s = w * s
            return s[:, None] * signs, sd[:, None] * signs

        self._many = many
        self._one = lambda t: tuple(a[0] for a in many(np.array((t,))))  # type: ignore

    def _build_four_poster(self) -> None:
        p = self.params
        om = TWO_PI * p.frequency
        ph = float(p.phase)
        self._sine_common(lambda t: (om * t + ph, np.full_like(t, om)))
        signs = np.array(pattern_signs(p.pattern, p.single_corner))
        amp = float(p.amplitude)
        if p.ramp_time == 0.0:  # fast scalar path
            def one(t: float) -> Sample:
                th = om * t + ph
                return signs * (amp * math.sin(th)), signs * (amp * om * math.cos(th))
            self._one = one

    def _build_sine_sweep(self) -> None:
        p = self.params
        ph = float(p.phase)
        if p.sweep_kind == 'stepped':
            fk = np.asarray(p.sweep_steps, dtype=float)
            dwell = float(p.sweep_dwell)
            start = np.concatenate(([0.0], np.cumsum(TWO_PI * fk[:-1] * dwell)))

            def theta(t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
                k = np.clip(np.floor(t / dwell), 0, fk.size - 1).astype(int)
                om = TWO_PI * fk[k]
                return start[k] + om * (t - k * dwell) + ph, om
        else:
            f0, f1, dur = float(p.sweep_f0), float(p.sweep_f1), float(p.sweep_duration)
            if p.sweep_kind == 'linear' or f0 == f1:
                rate = (f1 - f0) / dur

                def phase_in(tc: np.ndarray) -> np.ndarray:
                    return TWO_PI * (f0 * tc + 0.5 * rate * tc * tc)

                def freq_in(tc: np.ndarray) -> np.ndarray:
                    return f0 + rate * tc
            else:
                beta = math.log(f1 / f0) / dur

                def phase_in(tc: np.ndarray) -> np.ndarray:
                    return TWO_PI * f0 * np.expm1(beta * tc) / beta

                def freq_in(tc: np.ndarray) -> np.ndarray:
                    return f0 * np.exp(beta * tc)
            th_end = float(phase_in(np.array(dur)))

            def theta(t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
                tc = np.clip(t, 0.0, dur)
                th = np.where(t < 0.0, TWO_PI * f0 * t,
                              np.where(t > dur, th_end + TWO_PI * f1 * (t - dur), phase_in(tc)))
                fr = np.where(t < 0.0, f0, np.where(t > dur, f1, freq_in(tc)))
                return th + ph, TWO_PI * fr
        self._sine_common(theta)

    def _build_road_sine(self) -> None:
        p = self.params
        T = self.rear_delay = self._delay()
        om = TWO_PI * p.frequency
        ph = float(p.phase)
        amp = float(p.amplitude)
        rear_zero = p.rear_before_arrival == 'zero'

        def one(t: float) -> Sample:
            zf, zdf = amp * math.sin(om * t + ph), amp * om * math.cos(om * t + ph)
            if rear_zero and t < T:
                zr = zdr = 0.0
            else:
                tr = t - T
                zr, zdr = amp * math.sin(om * tr + ph), amp * om * math.cos(om * tr + ph)
            return np.array((zf, zf, zr, zr)), np.array((zdf, zdf, zdr, zdr))

        def many(t: np.ndarray) -> Sample:
            tt = np.stack((t, t, t - T, t - T), axis=1)
            z = amp * np.sin(om * tt + ph)
            zd = amp * om * np.cos(om * tt + ph)
            if rear_zero:
                early = t < T
                z[early, 2:] = 0.0
                zd[early, 2:] = 0.0
            return z, zd

        self._one, self._many = one, many

    def _drop_above_limit(self, f: np.ndarray, what: str) -> np.ndarray:
        """Mask of lines to keep given the rig frequency limit (warns once)."""
        p = self.params
        above = f > p.limit_frequency * (1.0 + 1e-12)
        if np.any(above):
            if p.enforce_limits:
                self._warn('lines', f'road: {int(above.sum())} {what} lines above the rig limit '
                                    f'{p.limit_frequency:g} Hz dropped')
                return ~above
            self._warn('lines', f'road: {int(above.sum())} {what} lines above the rig limit '
                                f'{p.limit_frequency:g} Hz kept (enforce_limits false)')
        return np.ones(f.shape, dtype=bool)

    def _set_harmonic(self, f: np.ndarray, a: np.ndarray, ph_l: np.ndarray,
                      ph_r: np.ndarray) -> None:
        self.lines = HarmonicLines(frequency=f, amplitude=a, phase_left=ph_l, phase_right=ph_r)
        h = _Harmonic(TWO_PI * f, a, ph_l, ph_r, self.rear_delay,
                      self.params.rear_before_arrival == 'zero')
        self._one, self._many, self._each = h.one, h.many, h.each
        h.one(0.0)    # load the compiled kernel now, not at a node's first sample

    def _build_pseudo_random(self) -> None:
        p = self.params
        self.rear_delay = self._delay()
        f, a = pseudo_random_amplitudes(p.speed, p.roughness_c, p.roughness_n, p.harmonic_df,
                                        p.harmonics)
        rng = Generator(PCG64(p.seed))
        ph = rng.uniform(-math.pi, math.pi, f.size)
        keep = self._drop_above_limit(f, 'pseudo-random')
        self._set_harmonic(f[keep], a[keep], ph[keep], ph[keep])

    def _build_iso8608(self) -> None:
        p = self.params
        self.rear_delay = self._delay()
        n, a = iso8608_lines(p.iso_class, p.iso_waviness, p.iso_n_min, p.iso_n_max,
                             p.iso_harmonics)
        rng = Generator(PCG64(p.seed))
        ph_l = rng.uniform(-math.pi, math.pi, n.size)
        psi = rng.uniform(-math.pi, math.pi, n.size)
        if p.coherence == 'identical':
            ph_r = ph_l
        elif p.coherence == 'independent':
            ph_r = psi
        else:
            ph_r = right_track_phases(ph_l, psi, np.exp(-n / p.coherence_n))
        f = n * p.speed
        keep = self._drop_above_limit(f, 'ISO 8608')
        self._set_harmonic(f[keep], a[keep], ph_l[keep], ph_r[keep])

    def _build_bump(self) -> None:
        p = self.params
        corners = parse_corners(p.bump_corners)
        tb = p.bump_duration
        h = float(p.bump_height)
        T = p.wheelbase / p.speed
        hits = [(j, float(p.bump_start)) for j in corners]
        if p.bump_follow:
            self.rear_delay = T
            for j in corners:
                if j < 2 and (j + 2) not in corners:
                    hits.append((j + 2, p.bump_start + T))
        self.bump_duration = tb
        if 0.5 / tb > p.limit_frequency:
            self._warn('bump', f'road: bump half-sine frequency {0.5 / tb:.3g} Hz is above the '
                               f'rig limit {p.limit_frequency:g} Hz')
        k = math.pi / tb

        def one(t: float) -> Sample:
            z = np.zeros(4)
            zd = np.zeros(4)
            for j, t0 in hits:
                tau = t - t0
                if 0.0 <= tau <= tb:
                    z[j] = h * math.sin(k * tau)
                    zd[j] = h * k * math.cos(k * tau)
            return z, zd

        def many(t: np.ndarray) -> Sample:
            z = np.zeros((t.size, 4))
            zd = np.zeros((t.size, 4))
            for j, t0 in hits:
                tau = t - t0
                on = (tau >= 0.0) & (tau <= tb)
                z[on, j] = h * np.sin(k * tau[on])
                zd[on, j] = h * k * np.cos(k * tau[on])
            return z, zd

        self._one, self._many = one, many

    def _build_csv(self) -> None:
        p = self.params
        if p.csv_kind == 'time':
            prof = load_profile(p.csv_path, allowed_columns=(2, 5))
        else:
            prof = load_profile(p.csv_path, allowed_columns=(2, 3, 5))
        self.profile = prof
        cols = prof.columns
        if p.csv_kind == 'time':
            if cols == 1:
                signs = np.array(pattern_signs(p.pattern, p.single_corner))

                def one(t: float) -> Sample:
                    z, s = prof.at(t)
                    return signs * z[0], signs * s[0]

                def many(t: np.ndarray) -> Sample:
                    z, s = prof.many(t)
                    return z * signs, s * signs
            else:
                one = prof.at  # type: ignore[assignment]
                many = prof.many  # type: ignore[assignment]
            self._one, self._many = one, many
            return
        v = float(p.speed)
        if cols == 4:
            def one(t: float) -> Sample:
                z, s = prof.at(v * t)
                return z, s * v

            def many(t: np.ndarray) -> Sample:
                z, s = prof.many(v * t)
                return z, s * v
            self._one, self._many = one, many
            return
        T = self.rear_delay = self._delay()
        lw = p.wheelbase
        rear_zero = p.rear_before_arrival == 'zero'
        li, ri = (0, 0) if cols == 1 else (0, 1)

        def one(t: float) -> Sample:
            zf, sf = prof.at(v * t)
            zr, sr = prof.at(v * t - lw)
            if rear_zero and t < T:
                zr = sr = np.zeros(cols)
            return (np.array((zf[li], zf[ri], zr[li], zr[ri])),
                    v * np.array((sf[li], sf[ri], sr[li], sr[ri])))

        def many(t: np.ndarray) -> Sample:
            zf, sf = prof.many(v * t)
            zr, sr = prof.many(v * t - lw)
            if rear_zero:
                early = t < T
                zr[early] = 0.0
                sr[early] = 0.0
            z = np.stack((zf[:, li], zf[:, ri], zr[:, li], zr[:, ri]), axis=1)
            zd = v * np.stack((sf[:, li], sf[:, ri], sr[:, li], sr[:, ri]), axis=1)
            return z, zd

        self._one, self._many = one, many


def describe(params: RoadParams) -> str:
    """One-line human description of a road configuration (no file access).

    Parameters
    ----------
    params : RoadParams

    Returns
    -------
    str
        E.g. ``"pseudo_random road: 100 lines x 0.25 Hz, C=3.89e-06, n=2, V=13.89 m/s
        (50 km/h), T=0.3045 s, seed 0, RMS 18.80 mm"``.
    """
    p = params
    kmh = p.speed * 3.6
    spd = f'V={p.speed:.4g} m/s ({kmh:.4g} km/h)'
    T = f'T={p.rear_delay:.4g} s' if p.speed > 0 else 'T=inf'
    m = p.mode
    if m == 'zero':
        return 'zero road: rig at rest'
    if m in ('four_poster', 'sine_sweep'):
        pat = f'{p.pattern}' + (f' at {p.single_corner}' if p.pattern == 'single' else '')
        ramp = f', ramp {p.ramp_time:g} s' if p.ramp_time > 0 else ''
        if m == 'four_poster':
            return (f'four_poster {pat}: {p.amplitude * 1e3:.4g} mm at {p.frequency:g} Hz, '
                    f'phase {p.phase:g} rad{ramp}')
        if p.sweep_kind == 'stepped':
            steps = ','.join(f'{f:g}' for f in p.sweep_steps)
            return (f'sine_sweep {pat}: {p.amplitude * 1e3:.4g} mm stepped [{steps}] Hz, '
                    f'{p.sweep_dwell:g} s each{ramp}')
        return (f'sine_sweep {pat}: {p.amplitude * 1e3:.4g} mm {p.sweep_kind} chirp '
                f'{p.sweep_f0:g}-{p.sweep_f1:g} Hz over {p.sweep_duration:g} s{ramp}')
    if m == 'road_sine':
        return (f'road_sine: {p.amplitude * 1e3:.4g} mm at {p.frequency:g} Hz, {spd}, '
                f'wheelbase {p.wheelbase:g} m, {T}, rear {p.rear_before_arrival}')
    if m == 'pseudo_random':
        f, a = pseudo_random_amplitudes(p.speed if p.speed > 0 else 1.0, p.roughness_c,
                                        p.roughness_n, p.harmonic_df, p.harmonics)
        cut = ''
        if p.enforce_limits and f[-1] > p.limit_frequency * (1.0 + 1e-12):
            a = a[f <= p.limit_frequency * (1.0 + 1e-12)]
            cut = f', lines above {p.limit_frequency:g} Hz dropped'
        rms = math.sqrt(0.5 * float(np.dot(a, a))) if p.speed > 0 else 0.0
        return (f'pseudo_random road: {p.harmonics} lines x {p.harmonic_df:g} Hz, '
                f'C={p.roughness_c:.3g}, n={p.roughness_n:g}, {spd}, {T}, seed {p.seed}, '
                f'RMS {rms * 1e3:.2f} mm{cut}')
    if m == 'iso8608':
        rms = iso8608_rms(p.iso_class, p.iso_n_min, p.iso_n_max, p.iso_waviness) \
            if p.iso_n_min < p.iso_n_max else 0.0
        return (f'iso8608 class {p.iso_class} road: Gd(n0)={iso8608_psd(p.iso_class):.3g} m^3, '
                f'w={p.iso_waviness:g}, {p.iso_n_min:g}-{p.iso_n_max:g} cycles/m, '
                f'{p.iso_harmonics} lines, tracks {p.coherence}, {spd}, {T}, seed {p.seed}, '
                f'band RMS {rms * 1e3:.2f} mm'
                + (f', lines above {p.limit_frequency:g} Hz dropped'
                   if p.enforce_limits and p.iso_n_max * p.speed > p.limit_frequency else ''))
    if m == 'bump':
        tb = p.bump_duration
        fol = f', rear follows after {T}' if p.bump_follow else ''
        return (f'bump: {p.bump_height * 1e3:.4g} mm x {p.bump_length:g} m half-sine at '
                f'{spd}, Tb={tb:.4g} s ({p.bump_reading}), start {p.bump_start:g} s on '
                f'{p.bump_corners}{fol}')
    if m == 'csv':
        extra = f', {spd}' if p.csv_kind == 'distance' else ''
        return f'csv {p.csv_kind}-based profile {p.csv_path!r}{extra}'
    return f'{m} road'
