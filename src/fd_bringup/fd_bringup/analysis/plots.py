"""PNG plots of runs (matplotlib, Agg canvas; no pyplot global state, safe off-screen).

Every function writes one PNG and returns its path as a string. Per-corner arrays of shape
(N, 4) are drawn in a 2x2 grid in the corner order FL, FR / RL, RR.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from .iso2631 import AnalysisError
from .metrics import CORNERS

__all__ = ['figure', 'plot_time_traces', 'plot_psd_comparison', 'plot_phase_plane',
           'plot_spring_normal_force', 'plot_transmissibility', 'plot_psd_loglog',
           'plot_corner_gains', 'plot_force_velocity']

_CORNER_NAMES = tuple(c.upper() for c in CORNERS)
_DPI = 110


def figure(nrows: int, ncols: int, size: tuple[float, float]) -> tuple[Figure, np.ndarray]:
    """A constrained-layout figure of ``nrows x ncols`` axes (flattened, row by row), off
    screen (no pyplot state)."""
    fig = Figure(figsize=size, layout='constrained')
    return fig, np.atleast_1d(fig.subplots(nrows, ncols)).ravel()


def _save(fig: Figure, path: str | os.PathLike) -> str:
    path = os.fspath(path)
    parent = os.path.dirname(path)
    if parent:
        os.makedirs(parent, exist_ok=True)
    FigureCanvasAgg(fig)
    fig.savefig(path, dpi=_DPI)
    return path


def _corner_columns(x: np.ndarray, name: str) -> list[np.ndarray]:
    x = np.asarray(x, dtype=float)
    if x.ndim == 1:
        return [x]
    if x.ndim == 2 and x.shape[1] in (1, 4):
        return [x[:, j] for j in range(x.shape[1])]
    raise AnalysisError(f'{name} must have shape (N,), (N, 1) or (N, 4), got {x.shape}')


def _grid(n: int, title: str, size: tuple[float, float] = (10.0, 7.0)):
    fig = Figure(figsize=size if n > 1 else (8.0, 4.5), layout='constrained')
    axes = fig.subplots(2, 2).ravel() if n > 1 else [fig.subplots()]
    if title:
        fig.suptitle(title)
    return fig, axes


def plot_time_traces(path: str | os.PathLike, t: np.ndarray | None,
                     traces: Mapping[str, np.ndarray | tuple[np.ndarray, np.ndarray]], *,
                     ylabel: str, title: str = '', xlabel: str = 'time [s]') -> str:
    """Overlay time histories.

    Parameters
    ----------
    path : path-like
        PNG file to write.
    t : ndarray, shape (N,), or None
        Common time base [s] for traces given as plain arrays.
    traces : mapping label -> y or (t_i, y_i)
        Signals; y of shape (N,) or (N, 4) (then a 2x2 corner grid is drawn).
    ylabel : str
        Y-axis label with unit, e.g. ``'acceleration [m/s$^2$]'``.
    """
    items = []
    for label, v in traces.items():
        tt, y = (v if isinstance(v, tuple) else (t, v))
        if tt is None:
            raise AnalysisError(f'trace {label!r} has no time base')
        items.append((label, np.asarray(tt, dtype=float), _corner_columns(y, label)))
    ncol = max((len(c) for _, _, c in items), default=1)
    fig, axes = _grid(ncol, title)
    for label, tt, cols in items:
        for j, y in enumerate(cols):
            axes[j].plot(tt, y, lw=0.9, label=label)
    for j, ax in enumerate(axes[:ncol]):
        ax.set_xlabel(xlabel)
        ax.set_ylabel(ylabel)
        ax.grid(True, alpha=0.3)
        if ncol > 1:
            ax.set_title(_CORNER_NAMES[j])
    if items:
        axes[0].legend(fontsize='small')
    return _save(fig, path)


def plot_psd_comparison(path: str | os.PathLike,
                        spectra: Mapping[str, tuple[np.ndarray, np.ndarray]], *,
                        ylabel: str = 'PSD [(m/s$^2$)$^2$/Hz]', title: str = '',
                        fmax: float | None = None) -> str:
    """Overlay power spectral densities on a logarithmic axis.

    ``spectra`` maps a label to ``(f [Hz], pxx [u^2/Hz])``, e.g. from :func:`metrics.psd`.
    """
    fig = Figure(figsize=(8.0, 4.5), layout='constrained')
    ax = fig.subplots()
    for label, (f, p) in spectra.items():
        f = np.asarray(f, dtype=float)
        p = np.asarray(p, dtype=float)
        keep = f > 0.0
        if fmax is not None:
            keep &= f <= fmax
        ax.semilogy(f[keep], np.maximum(p[keep], 1e-300), lw=0.9, label=label)
    ax.set_xlabel('frequency [Hz]')
    ax.set_ylabel(ylabel)
    ax.grid(True, which='both', alpha=0.3)
    if title:
        ax.set_title(title)
    if spectra:
        ax.legend(fontsize='small')
    return _save(fig, path)


def plot_phase_plane(path: str | os.PathLike, x: np.ndarray, x_dot: np.ndarray, *,
                     title: str = '', label: str | None = None) -> str:
    """Working-space phase plane ``x`` against ``x_dot`` with the switching regions shaded.

    Quadrants 2 and 4, where ``x * x_dot < 0`` (the body moves back towards equilibrium),
    are shaded as "structure on": the balance logic (N53) presses the pads there.

    Parameters
    ----------
    x : ndarray, shape (N,) or (N, 4)
        Working space [m].
    x_dot : ndarray, same shape
        Working-space rate [m/s].
    """
    xs = _corner_columns(x, 'x')
    vs = _corner_columns(x_dot, 'x_dot')
    if len(xs) != len(vs):
        raise AnalysisError(f'x has {len(xs)} columns but x_dot has {len(vs)}')
    fig, axes = _grid(len(xs), title, size=(9.0, 8.0))
    for j, (xj, vj) in enumerate(zip(xs, vs)):
        ax = axes[j]
        xm = 1.1 * max(float(np.max(np.abs(xj))), 1e-9)
        vm = 1.1 * max(float(np.max(np.abs(vj))), 1e-9)
        ax.fill_between([-xm, 0.0], 0.0, vm, color='tab:orange', alpha=0.15, lw=0,
                        label='structure on (x·ẋ < 0)')
        ax.fill_between([0.0, xm], -vm, 0.0, color='tab:orange', alpha=0.15, lw=0)
        ax.plot(xj, vj, lw=0.8, color='tab:blue', label=label)
        ax.axhline(0.0, color='k', lw=0.5)
        ax.axvline(0.0, color='k', lw=0.5)
        ax.set_xlim(-xm, xm)
        ax.set_ylim(-vm, vm)
        ax.set_xlabel('working space x [m]')
        ax.set_ylabel('rate ẋ [m/s]')
        if len(xs) > 1:
            ax.set_title(_CORNER_NAMES[j])
    axes[0].legend(fontsize='small', loc='upper right')
    return _save(fig, path)


def plot_spring_normal_force(path: str | os.PathLike, t: np.ndarray, x: np.ndarray,
                             normal_force: np.ndarray, ks: float | Sequence[float], *,
                             title: str = '') -> str:
    """Spring force magnitude ``ks |x|`` and pad normal force Fn against time (th. fig. 5.7-5.10).

    Parameters
    ----------
    t : ndarray, shape (N,)
        Times [s].
    x : ndarray, shape (N,) or (N, 4)
        Working space [m].
    normal_force : ndarray, same shape
        Pad normal force Fn [N].
    ks : float or sequence of 4 floats
        Suspension spring rate per corner [N/m].
    """
    xs = _corner_columns(x, 'x')
    fns = _corner_columns(normal_force, 'normal_force')
    if len(xs) != len(fns):
        raise AnalysisError(f'x has {len(xs)} columns but normal_force has {len(fns)}')
    k = np.broadcast_to(np.asarray(ks, dtype=float), (len(xs),))
    fig, axes = _grid(len(xs), title)
    t = np.asarray(t, dtype=float)
    for j, (xj, fj) in enumerate(zip(xs, fns)):
        ax = axes[j]
        ax.plot(t, k[j] * np.abs(xj), lw=0.9, label='spring force k$_s$|x|')
        ax.plot(t, fj, lw=0.9, label='normal force F$_n$')
        ax.set_xlabel('time [s]')
        ax.set_ylabel('force [N]')
        ax.grid(True, alpha=0.3)
        if len(xs) > 1:
            ax.set_title(_CORNER_NAMES[j])
    axes[0].legend(fontsize='small')
    return _save(fig, path)


def plot_transmissibility(path: str | os.PathLike,
                          curves: Mapping[str, tuple[np.ndarray, np.ndarray]], *,
                          ylabel: str = 'transmissibility [-]', title: str = '',
                          logy: bool = False) -> str:
    """Transmissibility curves; ``curves`` maps a label to ``(f [Hz], ratio)``."""
    fig = Figure(figsize=(8.0, 4.5), layout='constrained')
    ax = fig.subplots()
    for label, (f, r) in curves.items():
        ax.plot(np.asarray(f, dtype=float), np.asarray(r, dtype=float), marker='o', ms=3,
                lw=1.0, label=label)
    if logy:
        ax.set_yscale('log')
    ax.set_xlabel('frequency [Hz]')
    ax.set_ylabel(ylabel)
    ax.grid(True, which='both', alpha=0.3)
    if title:
        ax.set_title(title)
    if curves:
        ax.legend(fontsize='small')
    return _save(fig, path)


def plot_psd_loglog(path: str | os.PathLike,
                    panels: Mapping[str, Mapping[str, tuple[np.ndarray, np.ndarray]]], *,
                    ylabel: str = 'PSD [(m/s$^2$)$^2$/Hz]', title: str = '',
                    fmin: float = 0.5, fmax: float = 30.0) -> str:
    """Power spectral densities on log-log axes over ``fmin``-``fmax`` [Hz], one panel per
    entry of ``panels`` (panel title -> {label: (f [Hz], pxx [u^2/Hz])}), e.g. the raw and
    the Wk-weighted body acceleration side by side."""
    if not 0.0 < fmin < fmax:
        raise AnalysisError(f'PSD band {fmin:g}-{fmax:g} Hz is not 0 < fmin < fmax')
    n = max(len(panels), 1)
    fig = Figure(figsize=(5.0 * n, 4.5), layout='constrained')
    axes = np.atleast_1d(fig.subplots(1, n))
    for ax, (name, spectra) in zip(axes, panels.items()):
        for label, (f, p) in spectra.items():
            f = np.asarray(f, dtype=float)
            p = np.asarray(p, dtype=float)
            keep = (f >= fmin) & (f <= fmax) & (p > 0.0)
            if keep.any():
                ax.loglog(f[keep], p[keep], lw=0.9, label=label)
        ax.set_xlim(fmin, fmax)
        ax.set_xlabel('frequency [Hz]')
        ax.set_ylabel(ylabel)
        ax.set_title(name)
        ax.grid(True, which='both', alpha=0.3)
        if spectra:
            ax.legend(fontsize='small')
    if title:
        fig.suptitle(title)
    return _save(fig, path)


def plot_corner_gains(path: str | os.PathLike,
                      curves: Mapping[str, Sequence[tuple[np.ndarray, np.ndarray]]], *,
                      ylabel: str, title: str = '', fmin: float = 0.5,
                      fmax: float = 30.0) -> str:
    """Frequency-response gains per corner on log-log axes: ``curves`` maps a run label to
    one ``(f [Hz], |H|)`` per corner (1 or 4), drawn in the FL, FR / RL, RR grid."""
    ncol = max((len(c) for c in curves.values()), default=1)
    fig, axes = _grid(ncol, title)
    for label, per_corner in curves.items():
        for j, (f, g) in enumerate(per_corner):
            f = np.asarray(f, dtype=float)
            g = np.asarray(g, dtype=float)
            keep = (f >= fmin) & (f <= fmax) & np.isfinite(g) & (g > 0.0)
            if keep.any():
                axes[j].loglog(f[keep], g[keep], lw=0.9, label=label)
    for j, ax in enumerate(axes[:ncol]):
        ax.set_xlim(fmin, fmax)
        ax.set_xlabel('frequency [Hz]')
        ax.set_ylabel(ylabel)
        ax.grid(True, which='both', alpha=0.3)
        if ncol > 1:
            ax.set_title(_CORNER_NAMES[j])
    if curves:
        axes[0].legend(fontsize='small')
    return _save(fig, path)


def plot_force_velocity(path: str | os.PathLike, v: np.ndarray,
                        forces: Mapping[str, np.ndarray], *, title: str = '') -> str:
    """Force-velocity loops per corner: each force of ``forces`` (label -> (N,) or (N, 4)
    [N], e.g. the friction force and the viscous force) against the working-space rate
    ``v`` [m/s]."""
    vcols = _corner_columns(v, 'working_space_rate')
    fig, axes = _grid(len(vcols), title)
    for label, fcol in forces.items():
        cols = _corner_columns(fcol, label)
        if len(cols) != len(vcols):
            raise AnalysisError(f'{label}: {len(cols)} corners against {len(vcols)} rates')
        for j, (vj, fj) in enumerate(zip(vcols, cols)):
            axes[j].plot(vj, fj, lw=0.5, alpha=0.8, label=label)
    for j, ax in enumerate(axes[:len(vcols)]):
        ax.axhline(0.0, color='0.5', lw=0.5)
        ax.axvline(0.0, color='0.5', lw=0.5)
        ax.set_xlabel('working-space rate [m/s]')
        ax.set_ylabel('force on the body [N]')
        ax.grid(True, alpha=0.3)
        if len(vcols) > 1:
            ax.set_title(_CORNER_NAMES[j])
    if forces:
        axes[0].legend(fontsize='small')
    return _save(fig, path)
