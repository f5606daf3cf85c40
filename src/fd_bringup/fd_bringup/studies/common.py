"""The shared machinery of the studies: the options of one study invocation (:class:`Ctx`)
and the helpers every study uses (CSV and table writers, number format, the parallel batch
run with the study-wide ``--set`` overrides, sine timing, the corner indices).

No rclpy here; SI units in every JSON value and CSV column.
"""

from __future__ import annotations

import csv
import dataclasses
import math
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, TextIO

import numpy as np

from fd_bringup.analysis.metrics import rms
from fd_bringup.analysis.plots import figure
from fd_bringup.batch.sweep import Job, run_jobs

RR = 3   # rear-right corner index (the quarter car and the 1-DOF rig sit there)
RL = 2


@dataclass
class Ctx:
    """Options of one study invocation."""

    out: str
    jobs: int | None
    quick: bool
    progress: bool
    text: TextIO
    #: ``{section: {param: value}}`` added to every job's overrides (``--set``); a job's
    #: own value of the same parameter wins
    overrides: Mapping[str, Mapping[str, Any]] | None = None
    #: address of an existing Dask scheduler (``--scheduler tcp://HOST:8786``); None: a
    #: local cluster of ``jobs`` processes (see :mod:`fd_bringup.batch.sweep`)
    scheduler: str | None = None
    #: study-specific settings (``monte-carlo``: ``n``, ``seed``, ``duration``)
    options: Mapping[str, Any] = dataclasses.field(default_factory=dict)


# ============================================================================ helpers
def stats(x: np.ndarray, suffix: str) -> dict[str, float]:
    x = np.asarray(x, dtype=float)
    return {f'rms_{suffix}': rms(x), f'max_{suffix}': float(x.max()),
            f'min_{suffix}': float(x.min())}


def sine_timing(f: float, settle: float, periods: int, min_window: float) -> tuple[float, float]:
    """(duration, t_start) [s] of a sine run at ``f`` [Hz]: ``settle`` s, then a window of a
    whole number of periods (at least ``periods`` and ``min_window`` s)."""
    n = max(periods, int(math.ceil(min_window * f - 1e-9)))
    win = n / f
    return settle + win, settle


def write_csv(path: str, header: Sequence[str], rows: Sequence[Sequence[Any]]) -> str:
    os.makedirs(os.path.dirname(path) or '.', exist_ok=True)
    with open(path, 'w', newline='') as fh:
        w = csv.writer(fh)
        w.writerow(header)
        for r in rows:
            w.writerow([f'{v:.9g}' if isinstance(v, float) else v for v in r])
    return path


def curves_png(path: str, title: str, panels: Sequence[tuple[str, str]],
               freq: Sequence[float], curves: Mapping[str, Mapping[str, Sequence[float]]]
               ) -> str:
    """One PNG with one panel per (key, ylabel); ``curves[label][key]`` over ``freq``."""
    n = len(panels)
    ncols = 2 if n > 1 else 1
    nrows = int(math.ceil(n / ncols))
    fig, axes = figure(nrows, ncols, (5.0 * ncols, 3.4 * nrows))
    for ax, (key, ylabel) in zip(axes, panels):
        for label, c in curves.items():
            ax.plot(freq, c[key], marker='o', ms=3, lw=1.0, label=label)
        ax.set_xlabel('frequency [Hz]')
        ax.set_ylabel(ylabel)
        ax.grid(True, alpha=0.3)
    for ax in axes[n:]:
        ax.set_visible(False)
    axes[0].legend(fontsize='small')
    fig.suptitle(title)
    fig.savefig(path, dpi=110)
    return path


def table(title: str, header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    widths = [max(len(str(r[i])) for r in [header, *rows]) for i in range(len(header))]
    line = '  '.join('-' * w for w in widths)
    out = [title, line, '  '.join(str(h).ljust(w) if i == 0 else str(h).rjust(w)
                                  for i, (h, w) in enumerate(zip(header, widths))), line]
    for r in rows:
        out.append('  '.join(str(c).ljust(w) if i == 0 else str(c).rjust(w)
                             for i, (c, w) in enumerate(zip(r, widths))))
    out.append(line)
    return '\n'.join(out) + '\n'


def fmt(v: float, nd: int = 3) -> str:
    return 'n/a' if v is None or not math.isfinite(v) else f'{v:.{nd}f}'


def merged(base: Mapping[str, Mapping[str, Any]] | None,
           own: Mapping[str, Mapping[str, Any]] | None) -> dict[str, dict[str, Any]] | None:
    if not base:
        return None if own is None else {k: dict(v) for k, v in own.items()}
    out = {k: dict(v) for k, v in base.items()}
    for k, v in (own or {}).items():
        out.setdefault(k, {}).update(v)
    return out


def run_batch(ctx: Ctx, jobs: Sequence[Job], label: str) -> list[Any]:
    if ctx.overrides:
        jobs = [dataclasses.replace(j, overrides=merged(ctx.overrides, j.overrides))
                for j in jobs]
    return run_jobs(jobs, ctx.jobs, progress=ctx.progress, label=label,
                    scheduler=ctx.scheduler)
