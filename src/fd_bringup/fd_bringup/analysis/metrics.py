"""Ride, handling and energy metrics of recorded or simulated runs (numpy/scipy only).

All inputs and outputs are SI: time [s], acceleration [m/s^2], displacement [m], force [N],
angle [rad], power [W], energy [J]. Per-corner arrays have shape (N, 4) in the corner order
FL, FR, RL, RR; a quarter-car signal may be given as shape (N,) or (N, 1).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence

import numpy as np
from fd_common.corners import CORNERS
from scipy import integrate
from scipy import signal as sps

from . import iso2631
from .iso2631 import AnalysisError

__all__ = [
    'CORNERS', 'as_uniform', 'rms', 'from_time', 'peaks', 'crest_factor', 'jerk_rms', 'psd',
    'sine_fit',
    'transmissibility_sine', 'rms_ratio', 'stepped_sine_transmissibility',
    'transmissibility_h1', 'performance_index', 'hydraulic_energy', 'percent_change',
    'compare_runs', 'comfort_metrics',
]

#: Corner suffixes in index order 0..3.


# ----------------------------------------------------------------------------- sampling
def as_uniform(t: np.ndarray, *arrays: np.ndarray,
               rtol: float = 0.01) -> tuple[np.ndarray, float, list[np.ndarray]]:
    """Return the signals on a uniform time grid.

    If the sample intervals of ``t`` all lie within ``rtol`` of their median the data are
    returned unchanged; otherwise (recorded timestamps with jitter or gaps) every array is
    linearly interpolated onto a grid with the median interval.

    Parameters
    ----------
    t : ndarray, shape (N,)
        Strictly increasing sample times [s].
    *arrays : ndarray, shape (N,) or (N, k)
        Signals sampled at ``t``.
    rtol : float
        Relative tolerance on the sample interval [-].

    Returns
    -------
    t_u : ndarray, shape (M,)
        Uniform times [s].
    fs : float
        Sampling rate [Hz].
    arrays_u : list of ndarray
        Signals on ``t_u``.
    """
    t = np.asarray(t, dtype=float)
    if t.ndim != 1 or t.size < 2:
        raise AnalysisError(f'time vector must be 1-D with >= 2 samples, got shape {t.shape}')
    dt = np.diff(t)
    if np.any(dt <= 0.0):
        raise AnalysisError(f'time vector must be strictly increasing (min step {dt.min():.3g} s)')
    for a in arrays:
        if np.shape(a)[0] != t.size:
            raise AnalysisError(f'signal of length {np.shape(a)[0]} does not match {t.size} times')
    h = float(np.median(dt))
    if np.all(np.abs(dt - h) <= rtol * h):
        return t, 1.0 / float(np.mean(dt)), [np.asarray(a, dtype=float) for a in arrays]
    n = int(math.floor((t[-1] - t[0]) / h + 1e-9)) + 1
    tu = t[0] + h * np.arange(n)
    out = []
    for a in arrays:
        a = np.asarray(a, dtype=float)
        if a.ndim == 1:
            out.append(np.interp(tu, t, a))
        else:
            out.append(np.column_stack([np.interp(tu, t, a[:, j]) for j in range(a.shape[1])]))
    return tu, 1.0 / h, out


# ----------------------------------------------------------------------------- basic
def rms(x: np.ndarray, axis: int = 0, *, remove_mean: bool = False) -> np.ndarray | float:
    """Root mean square along ``axis`` (optionally of the deviation from the mean)."""
    x = np.asarray(x, dtype=float)
    if remove_mean:
        x = x - np.mean(x, axis=axis, keepdims=True)
    r = np.sqrt(np.mean(x * x, axis=axis))
    return float(r) if np.ndim(r) == 0 else r


def from_time(t: np.ndarray, t_start: float) -> np.ndarray:
    """Mask of the samples at or after ``t_start`` [s] (to 1 ns: a sample time computed as
    ``k * dt`` counts as ``t_start`` when it rounds just below it)."""
    return np.asarray(t) >= t_start - 1e-9


def peaks(x: np.ndarray, axis: int = 0) -> tuple[np.ndarray | float, np.ndarray | float]:
    """Return ``(max, min)`` of ``x`` along ``axis`` (signed values)."""
    x = np.asarray(x, dtype=float)
    hi, lo = np.max(x, axis=axis), np.min(x, axis=axis)
    if np.ndim(hi) == 0:
        return float(hi), float(lo)
    return hi, lo


def crest_factor(x: np.ndarray) -> float:
    """Crest factor ``max|x| / rms(x)`` [-]; 0 for an identically zero signal."""
    x = np.asarray(x, dtype=float)
    r = float(rms(x))
    return float(np.max(np.abs(x)) / r) if r > 0.0 else 0.0


def jerk_rms(a: np.ndarray, fs: float) -> float:
    """RMS of the jerk ``da/dt`` [m/s^3] (second-order central differences)."""
    a = np.asarray(a, dtype=float)
    if a.size < 2:
        return 0.0
    return float(rms(np.gradient(a, 1.0 / fs)))


def psd(x: np.ndarray, fs: float, *, resolution: float = 0.25,
        detrend: str = 'constant') -> tuple[np.ndarray, np.ndarray]:
    """One-sided Welch power spectral density.

    Parameters
    ----------
    x : ndarray, shape (N,)
        Signal [u].
    fs : float
        Sampling rate [Hz].
    resolution : float
        Target frequency resolution [Hz]; the segment length is ``fs / resolution`` samples
        (Hann window, 50 % overlap), capped at N.

    Returns
    -------
    f : ndarray
        Frequencies [Hz].
    pxx : ndarray
        PSD [u^2/Hz]; its integral over f equals the variance of x.
    """
    x = np.asarray(x, dtype=float)
    nper = max(8, min(x.size, int(round(fs / resolution))))
    return sps.welch(x, fs=fs, nperseg=nper, detrend=detrend)


# ----------------------------------------------------------------------------- transmissibility
def _window(t: np.ndarray, t_start: float | None, t_end: float | None) -> np.ndarray:
    m = np.ones(t.shape, dtype=bool)
    if t_start is not None:
        m &= t >= t_start
    if t_end is not None:
        m &= t <= t_end
    if np.count_nonzero(m) < 3:
        raise AnalysisError(f'window [{t_start}, {t_end}] s holds fewer than 3 samples')
    return m


def sine_fit(t: np.ndarray, y: np.ndarray, f: float) -> tuple[float, float, float]:
    """Least-squares fit ``y = offset + amp * sin(2 pi f t + phase)`` at a known frequency.

    Parameters
    ----------
    t : ndarray, shape (N,)
        Times [s].
    y : ndarray, shape (N,)
        Signal [u].
    f : float
        Known frequency [Hz].

    Returns
    -------
    amp : float
        Amplitude [u] (>= 0).
    phase : float
        Phase [rad] in (-pi, pi].
    offset : float
        Mean level [u].
    """
    t = np.asarray(t, dtype=float)
    w = 2.0 * math.pi * f
    basis = np.column_stack([np.sin(w * t), np.cos(w * t), np.ones_like(t)])
    (cs, cc, c0), *_ = np.linalg.lstsq(basis, np.asarray(y, dtype=float), rcond=None)
    return float(math.hypot(cs, cc)), float(math.atan2(cc, cs)), float(c0)


def transmissibility_sine(t: np.ndarray, u: np.ndarray, y: np.ndarray, f: float, *,
                          t_start: float | None = None,
                          t_end: float | None = None) -> tuple[float, float]:
    """Steady-state transmissibility at a known excitation frequency.

    Both signals are fitted by :func:`sine_fit` over ``[t_start, t_end]`` (choose a window
    after the transient that holds whole periods).

    Returns
    -------
    ratio : float
        Amplitude ratio ``|y| / |u|`` [u_y/u_u]; ``inf`` if the input amplitude is zero.
    phase : float
        Phase of y relative to u [rad] in (-pi, pi]; negative = y lags.
    """
    t = np.asarray(t, dtype=float)
    m = _window(t, t_start, t_end)
    au, pu, _ = sine_fit(t[m], np.asarray(u)[m], f)
    ay, py, _ = sine_fit(t[m], np.asarray(y)[m], f)
    ratio = ay / au if au > 0.0 else math.inf
    dphi = (py - pu + math.pi) % (2.0 * math.pi) - math.pi
    return float(ratio), float(dphi)


def rms_ratio(t: np.ndarray, u: np.ndarray, y: np.ndarray, *, t_start: float | None = None,
              t_end: float | None = None, remove_mean: bool = True) -> float:
    """RMS transmissibility ``rms(y) / rms(u)`` over a window (thesis §5.3 style).

    With ``remove_mean`` the static levels are removed first. Returns ``inf`` if rms(u) = 0.
    """
    t = np.asarray(t, dtype=float)
    m = _window(t, t_start, t_end)
    ru = float(rms(np.asarray(u, dtype=float)[m], remove_mean=remove_mean))
    ry = float(rms(np.asarray(y, dtype=float)[m], remove_mean=remove_mean))
    return ry / ru if ru > 0.0 else math.inf


def stepped_sine_transmissibility(
        segments: Iterable[tuple[float, np.ndarray, np.ndarray, np.ndarray]], *,
        method: str = 'fit', settle: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """Transmissibility curve from a stepped-sine sweep.

    Parameters
    ----------
    segments : iterable of (f, t, u, y)
        One steady-state run per excitation frequency f [Hz]: times t [s], input u, output y.
    method : {'fit', 'rms'}
        Amplitude ratio by :func:`transmissibility_sine` or RMS ratio by :func:`rms_ratio`.
    settle : float
        Time dropped from the start of each segment [s].

    Returns
    -------
    f : ndarray
        Frequencies [Hz], sorted.
    ratio : ndarray
        Transmissibility at each frequency [u_y/u_u].
    """
    fr, tr = [], []
    for f, t, u, y in segments:
        t = np.asarray(t, dtype=float)
        t0 = t[0] + settle
        if method == 'fit':
            r, _ = transmissibility_sine(t, u, y, f, t_start=t0)
        elif method == 'rms':
            r = rms_ratio(t, u, y, t_start=t0)
        else:
            raise AnalysisError(f"unknown transmissibility method {method!r} (use 'fit' or 'rms')")
        fr.append(float(f))
        tr.append(r)
    order = np.argsort(fr)
    return np.asarray(fr)[order], np.asarray(tr)[order]


def transmissibility_h1(u: np.ndarray, y: np.ndarray, fs: float, *, resolution: float = 0.25
                        ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """H1 frequency-response estimate ``S_uy / S_uu`` from a sweep or random excitation.

    Returns
    -------
    f : ndarray
        Frequencies [Hz].
    gain : ndarray
        ``|H1|`` [u_y/u_u].
    phase : ndarray
        Phase of H1 [rad].
    coherence : ndarray
        Magnitude-squared coherence [-].
    """
    u = np.asarray(u, dtype=float)
    y = np.asarray(y, dtype=float)
    nper = max(8, min(u.size, int(round(fs / resolution))))
    f, suu = sps.welch(u, fs=fs, nperseg=nper)
    _, suy = sps.csd(u, y, fs=fs, nperseg=nper)
    _, coh = sps.coherence(u, y, fs=fs, nperseg=nper)
    with np.errstate(divide='ignore', invalid='ignore'):
        h = suy / suu
    return f, np.abs(h), np.angle(h), coh


# ----------------------------------------------------------------------------- indices, energy
def performance_index(t: np.ndarray, x1: np.ndarray, x2: np.ndarray, z0: np.ndarray,
                      x1_ddot: np.ndarray, *, alpha_w: float = 1.0,
                      beta_w: float = 1.0) -> float:
    """Performance index J of th. 5.9 (model-notes §6.2), trapezoidal rule.

    ``J = integral { [alpha_w (x2 - z0)]^2 + [beta_w (x1 - x2)]^4 + x1_ddot^2 } dt``

    Parameters
    ----------
    t : ndarray, shape (N,)
        Times [s].
    x1, x2, z0 : ndarray, shape (N,)
        Body, wheel and road displacements [m].
    x1_ddot : ndarray, shape (N,)
        Body acceleration [m/s^2].
    alpha_w : float
        Tyre-deflection weight [1/s^2] (makes the term (m/s^2)^2).
    beta_w : float
        Working-space weight [m^-1/2 s^-1] (makes the fourth-power term (m/s^2)^2).

    Returns
    -------
    float
        J [m^2/s^3] with the units above.
    """
    x1, x2, z0, acc = (np.asarray(v, dtype=float) for v in (x1, x2, z0, x1_ddot))
    integrand = (alpha_w * (x2 - z0)) ** 2 + (beta_w * (x1 - x2)) ** 4 + acc ** 2
    return float(integrate.trapezoid(integrand, np.asarray(t, dtype=float)))


def hydraulic_energy(t: np.ndarray, power: np.ndarray) -> np.ndarray | float:
    """Hydraulic energy ``integral P dt`` [J] by the trapezoidal rule.

    ``power`` [W] of shape (N,) gives a float; shape (N, k) gives one energy per column.
    """
    e = integrate.trapezoid(np.asarray(power, dtype=float), np.asarray(t, dtype=float), axis=0)
    return float(e) if np.ndim(e) == 0 else e


# ----------------------------------------------------------------------------- comparison
#: Magnitude under which a metric counts as numerically zero (SI units: 1 pm, 1 prad,
#: 1e-12 m/s^2, N or J are zero for every metric here). The roll of a car on a road that is
#: the same under both tracks is round-off (1e-17 rad), and a percentage between two
#: round-offs would be noise.
NUMERICAL_ZERO = 1e-12


def percent_change(base: float, new: float, zero: float = NUMERICAL_ZERO) -> float:
    """``100 (new - base) / |base|`` [%]; NaN if ``|base| <= zero`` (the baseline is
    numerically zero) or either value is not finite."""
    if not (math.isfinite(base) and math.isfinite(new)) or abs(base) <= zero:
        return math.nan
    return 100.0 * (new - base) / abs(base)


def compare_runs(metrics_by_run: Mapping[str, Mapping[str, float]],
                 baseline: str | None = None) -> dict[str, dict[str, float]]:
    """Percentage change of every metric of every run against a baseline run.

    Parameters
    ----------
    metrics_by_run : mapping run name -> {metric: value}
        Insertion order is kept; the first run is the default baseline.
    baseline : str, optional
        Name of the baseline run.

    Returns
    -------
    dict run name -> {metric: % change}
        Only metrics present in both the run and the baseline; the baseline maps to zeros.
    """
    if not metrics_by_run:
        return {}
    names = list(metrics_by_run)
    base_name = names[0] if baseline is None else baseline
    if base_name not in metrics_by_run:
        raise AnalysisError(f'baseline run {base_name!r} not among {names}')
    base = metrics_by_run[base_name]
    out: dict[str, dict[str, float]] = {}
    for name in names:
        m = metrics_by_run[name]
        out[name] = {k: percent_change(float(base[k]), float(m[k]))
                     for k in base if k in m and _is_number(base[k]) and _is_number(m[k])}
    return out


def _is_number(v: object) -> bool:
    return isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, bool)


# ----------------------------------------------------------------------------- comfort table
def _columns(x: np.ndarray, key: str) -> list[tuple[str, np.ndarray]]:
    """Split a (N,), (N,1) or (N,4) array into (suffix, column) pairs."""
    x = np.asarray(x, dtype=float)
    if x.ndim == 1:
        return [('', x)]
    if x.ndim == 2 and x.shape[1] == 1:
        return [('', x[:, 0])]
    if x.ndim == 2 and x.shape[1] == 4:
        return [('_' + c, x[:, j]) for j, c in enumerate(CORNERS)]
    raise AnalysisError(f'{key} must have shape (N,), (N, 1) or (N, 4), got {x.shape}')


def comfort_metrics(t: np.ndarray, signals: Mapping[str, np.ndarray], *,
                    t_start: float | None = None, t_end: float | None = None,
                    weighting: str = 'Wk', settle: float = 0.0,
                    static_tyre_load: Sequence[float | None] | float | None = None
                    ) -> dict[str, float]:
    """Flat dictionary of SI comfort, handling and energy metrics of one run.

    Parameters
    ----------
    t : ndarray, shape (N,)
        Sample times [s]; resampled to a uniform grid if jittered (:func:`as_uniform`).
    signals : mapping
        Any of ``cg_acc`` (N,) [m/s^2] (vertical body acceleration at the centre of gravity),
        ``working_space`` (N,4) [m], ``tyre_force`` (N,4) [N], ``pitch`` (N,) [rad],
        ``roll`` (N,) [rad], ``hydraulic_power`` (N,4) [W]. Missing keys (or None) are skipped;
        per-corner arrays may also be (N,) for a quarter car (keys then have no corner suffix).
    t_start, t_end : float, optional
        Analysis window [s]. The frequency weighting is applied to the whole record first
        and then cut to the window, so the filter transient can be left out with t_start.
    weighting : str
        ISO 2631-1 weighting of cg_acc ('Wk' vertical seated).
    settle : float
        Extra time dropped after t_start for the weighted measures only [s].
    static_tyre_load : float or sequence of 4 (float or None), optional
        Static compressive load of each tyre [N] (the batch run's
        ``meta['static_tyre_load']``; None where there is no tyre). With ``tyre_force`` it
        gives the lift-off counts: the linear tyre of the thesis (model-notes §1) never
        leaves the road, so a dynamic tyre force above the static load is a tensile contact
        force, i.e. the wheel would have lifted.

    Returns
    -------
    dict
        ``duration`` [s], ``fs`` [Hz] and, when the inputs exist:
        cg_acc: ``rms_cg_acc``, ``max_cg_acc``, ``min_cg_acc``, ``crest_cg_acc`` [-],
        ``rms_jerk_cg`` [m/s^3], ``wk_rms_cg_acc``, ``wk_crest_cg_acc`` [-],
        ``vdv_cg_acc`` [m/s^1.75], ``mtvv_cg_acc`` [m/s^2] (1 s running RMS),
        ``mtvv_ratio_cg_acc`` and ``vdv_ratio_cg_acc`` [-] (ISO 2631-1 §6.3.3 ratios;
        above 1.5 and 1.75 the basic method underestimates); ``rms_ws_<c>``,
        ``max_ws_<c>``, ``min_ws_<c>`` [m]; ``rms_tyre_force_<c>`` [N] (RMS of the dynamic
        part, i.e. about the mean), ``max_tyre_force_<c>``, ``min_tyre_force_<c>`` [N];
        ``rms_pitch``, ``max_pitch``, ``min_pitch``, same for ``roll`` [rad];
        with ``static_tyre_load``: ``liftoff_fraction_<c>`` [-] (share of the window with
        the dynamic tyre force above the static load) and ``liftoff_count_<c>`` [-] (number of
        lift-offs: entries into that state, one already lifted at the window start counts);
        ``hydraulic_energy`` [J] (all corners), ``hydraulic_energy_<c>`` [J],
        ``mean_hydraulic_power`` [W] (all corners).
    """
    present = {k: v for k, v in signals.items() if v is not None and k in _KNOWN}
    keys = list(present)
    tu, fs, arrays = as_uniform(t, *[present[k] for k in keys])
    sig = dict(zip(keys, arrays))
    m = _window(tu, t_start, t_end)
    tw = tu[m]
    out: dict[str, float] = {'duration': float(tw[-1] - tw[0]), 'fs': float(fs)}

    if 'cg_acc' in sig:
        cols = _columns(sig['cg_acc'], 'cg_acc')
        if len(cols) != 1:
            raise AnalysisError(f"cg_acc must have shape (N,), got {np.shape(sig['cg_acc'])}")
        a_full = cols[0][1]
        a = a_full[m]
        out['rms_cg_acc'] = float(rms(a))
        out['max_cg_acc'], out['min_cg_acc'] = peaks(a)
        out['crest_cg_acc'] = crest_factor(a)
        out['rms_jerk_cg'] = jerk_rms(a, fs)
        aw = iso2631.weight_signal(a_full, fs, weighting)[m]
        n0 = int(round(settle * fs))
        if n0 >= aw.size:
            raise AnalysisError(f'settle={settle} s leaves no samples in the window')
        aw = aw[n0:]
        awr = float(rms(aw))
        out['wk_rms_cg_acc'] = awr
        out['wk_crest_cg_acc'] = crest_factor(aw)
        out['vdv_cg_acc'] = iso2631.vdv(aw, fs)
        out['mtvv_cg_acc'] = iso2631.mtvv(aw, fs)
        dur = aw.size / fs
        out['mtvv_ratio_cg_acc'] = out['mtvv_cg_acc'] / awr if awr > 0 else 0.0
        out['vdv_ratio_cg_acc'] = (out['vdv_cg_acc'] / (awr * dur ** 0.25)
                                   if awr > 0 else 0.0)

    if 'working_space' in sig:
        for sfx, x in _columns(sig['working_space'], 'working_space'):
            x = x[m]
            out['rms_ws' + sfx] = float(rms(x))
            out['max_ws' + sfx], out['min_ws' + sfx] = peaks(x)

    if 'tyre_force' in sig:
        for sfx, x in _columns(sig['tyre_force'], 'tyre_force'):
            x = x[m]
            out['rms_tyre_force' + sfx] = float(rms(x, remove_mean=True))
            out['max_tyre_force' + sfx], out['min_tyre_force' + sfx] = peaks(x)
        if static_tyre_load is not None:
            cols = _columns(sig['tyre_force'], 'tyre_force')
            loads = ([static_tyre_load] * len(cols) if np.isscalar(static_tyre_load)
                     else list(static_tyre_load))
            if len(cols) == 1 and len(loads) == 4:     # quarter car given as (N,)
                finite = [w for w in loads if w is not None and math.isfinite(w)]
                loads = finite[:1] or [None]
            if len(loads) != len(cols):
                raise AnalysisError(f'static_tyre_load: expected {len(cols)} values, got '
                                    f'{len(loads)}')
            for (sfx, x), w in zip(cols, loads):
                if w is None or not math.isfinite(w):
                    continue
                lifted = x[m] > w
                out['liftoff_fraction' + sfx] = float(np.mean(lifted)) if lifted.size else 0.0
                out['liftoff_count' + sfx] = float(np.count_nonzero(
                    lifted[1:] & ~lifted[:-1]) + (1 if lifted.size and lifted[0] else 0))

    for key in ('pitch', 'roll'):
        if key in sig:
            cols = _columns(sig[key], key)
            if len(cols) != 1:
                raise AnalysisError(f'{key} must have shape (N,), got {np.shape(sig[key])}')
            x = cols[0][1][m]
            out['rms_' + key] = float(rms(x))
            out['max_' + key], out['min_' + key] = peaks(x)

    if 'hydraulic_power' in sig:
        cols = _columns(sig['hydraulic_power'], 'hydraulic_power')
        total = 0.0
        for sfx, p in cols:
            e = float(hydraulic_energy(tw, p[m]))
            if sfx:
                out['hydraulic_energy' + sfx] = e
            total += e
        out['hydraulic_energy'] = total
        out['mean_hydraulic_power'] = total / out['duration'] if out['duration'] > 0 else 0.0
    return out


_KNOWN = ('cg_acc', 'working_space', 'tyre_force', 'pitch', 'roll', 'hydraulic_power')
