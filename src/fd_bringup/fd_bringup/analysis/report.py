"""Comparison report of several runs: ``report.md``, ``metrics.json`` and PNG plots.

A run is a dict of numpy arrays plus metadata; every key is optional::

    {'t': (N,) [s], 'cg_acc': (N,) [m/s^2], 'working_space': (N,4) [m],
     'working_space_rate': (N,4) [m/s], 'tyre_force': (N,4) [N], 'normal_force': (N,4) [N],
     'friction_force': (N,4) [N], 'pitch': (N,) [rad], 'roll': (N,) [rad],
     'hydraulic_power': (N,4) [W], 'meta': {...}}

Without ``t`` a run gets no metrics and no plots (it is listed in the report as such).
The first run is the baseline for the percentage changes.
"""

from __future__ import annotations

import json
import math
import os
import re
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from . import metrics as mt
from . import plots
from .iso2631 import AnalysisError, weight_signal

__all__ = ['write_report', 'comparison_table', 'metric_unit']

_UNITS_EXACT = {
    'duration': 's', 'fs': 'Hz', 'rms_jerk_cg': 'm/s^3', 'vdv_cg_acc': 'm/s^1.75',
    'mean_hydraulic_power': 'W',
}


def metric_unit(key: str) -> str:
    """SI unit of a metric key produced by :func:`metrics.comfort_metrics` ('' if unknown)."""
    if key in _UNITS_EXACT:
        return _UNITS_EXACT[key]
    if 'crest' in key or 'ratio' in key:
        return '-'
    if key.endswith('cg_acc'):
        return 'm/s^2'
    if '_ws' in key:
        return 'm'
    if 'tyre_force' in key:
        return 'N'
    if key.endswith(('pitch', 'roll')):
        return 'rad'
    if key.startswith('hydraulic_energy'):
        return 'J'
    return ''


def _fmt(v: Any) -> str:
    if isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, bool):
        v = float(v)
        if math.isnan(v):
            return 'n/a'
        return f'{v:.4g}'
    return '–' if v is None else str(v)


def _fmt_pct(v: float | None) -> str:
    if v is None or not math.isfinite(v):
        return 'n/a'
    return f'{v:+.1f} %'


#: metrics shown in the run list, not as table rows (no change between runs means anything)
_NOT_ROWS = ('duration', 'fs')
#: below this an angle is numerical noise [rad] (a symmetric run's roll is ~1e-17)
ANGLE_NOISE = 1e-9


def table_metrics(metrics_by_run: Mapping[str, Mapping[str, float]]
                  ) -> tuple[dict[str, dict[str, float]], list[str]]:
    """The rows an engineer reads, and the names of those left out.

    The window length and sample rate go to the run list; every ``max_X``/``min_X`` pair
    becomes one ``peak_abs_X = max(|max_X|, |min_X|)`` (a percentage then reads the same way
    as for an RMS: negative is smaller); pitch and roll rows whose values stay below
    :data:`ANGLE_NOISE` in every run (a symmetric road: numerical zero) are left out.
    ``metrics.json`` keeps every metric as computed.
    """
    out: dict[str, dict[str, float]] = {}
    for name, m in metrics_by_run.items():
        row: dict[str, float] = {}
        for k, v in m.items():
            if k in _NOT_ROWS:
                continue
            if k.startswith('min_') and 'max_' + k[4:] in m:
                continue
            if k.startswith('max_') and 'min_' + k[4:] in m:
                row['peak_abs_' + k[4:]] = max(abs(float(v)), abs(float(m['min_' + k[4:]])))
                continue
            row[k] = v
        out[name] = row
    keys = {k for row in out.values() for k in row}
    dropped = sorted(k for k in keys if k.endswith(('pitch', 'roll')) and all(
        abs(float(row.get(k, 0.0))) < ANGLE_NOISE for row in out.values()))
    for row in out.values():
        for k in dropped:
            row.pop(k, None)
    return out, dropped


def _table_rows(metrics_by_run: Mapping[str, Mapping[str, float]], baseline: str | None
                ) -> tuple[list[str], list[list[str]]]:
    metrics_by_run, _ = table_metrics(metrics_by_run)
    names = list(metrics_by_run)
    pct = mt.compare_runs(metrics_by_run, baseline) if names else {}
    base = names[0] if baseline is None and names else baseline
    keys: list[str] = []
    for n in names:
        for k in metrics_by_run[n]:
            if k not in keys:
                keys.append(k)
    header = ['metric', 'unit'] + names + [f'Δ {n} vs {base}' for n in names if n != base]
    rows = []
    for k in keys:
        row = [k, metric_unit(k)] + [_fmt(metrics_by_run[n].get(k)) for n in names]
        row += [_fmt_pct(pct.get(n, {}).get(k)) for n in names if n != base]
        rows.append(row)
    return header, rows


def comparison_table(metrics_by_run: Mapping[str, Mapping[str, float]], *,
                     baseline: str | None = None) -> str:
    """Plain-text table of metrics side by side, with the % change against the baseline.

    Parameters
    ----------
    metrics_by_run : mapping run name -> {metric: value}
        E.g. the output of :func:`metrics.comfort_metrics` per run.
    baseline : str, optional
        Reference run; the first run by default.

    Returns
    -------
    str
        Aligned columns, one metric per line, ending with a newline.
    """
    header, rows = _table_rows(metrics_by_run, baseline)
    widths = [max(len(r[i]) for r in [header] + rows) for i in range(len(header))]
    lines = ['  '.join(h.ljust(w) if i < 2 else h.rjust(w)
                       for i, (h, w) in enumerate(zip(header, widths)))]
    lines.append('  '.join('-' * w for w in widths))
    for r in rows:
        lines.append('  '.join(c.ljust(w) if i < 2 else c.rjust(w)
                               for i, (c, w) in enumerate(zip(r, widths))))
    return '\n'.join(lines) + '\n'


def _markdown_table(metrics_by_run: Mapping[str, Mapping[str, float]],
                    baseline: str | None) -> str:
    header, rows = _table_rows(metrics_by_run, baseline)
    out = ['| ' + ' | '.join(header) + ' |',
           '|' + '|'.join(['---', '---'] + ['---:'] * (len(header) - 2)) + '|']
    out += ['| ' + ' | '.join(r) + ' |' for r in rows]
    return '\n'.join(out) + '\n'


def _jsonable(v: Any) -> Any:
    if isinstance(v, Mapping):
        return {str(k): _jsonable(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_jsonable(x) for x in v]
    if isinstance(v, np.ndarray):
        return _jsonable(v.tolist())
    if isinstance(v, (bool, np.bool_)):
        return bool(v)
    if isinstance(v, (int, np.integer)):
        return int(v)
    if isinstance(v, (float, np.floating)):
        v = float(v)
        return v if math.isfinite(v) else None
    if v is None or isinstance(v, str):
        return v
    return str(v)


def _slug(name: str) -> str:
    return re.sub(r'[^A-Za-z0-9_.-]+', '_', name).strip('_') or 'run'


def _ks_of(run: Mapping[str, Any], ks: float | Sequence[float] | None):
    if ks is not None:
        return ks
    meta = run.get('meta') or {}
    return meta.get('ks')


#: start transient left out of the statistics by default [s]
DEFAULT_SETTLE = 1.0


def write_report(out_dir: str | os.PathLike, runs: Mapping[str, Mapping[str, Any]], *,
                 baseline: str | None = None, ks: float | Sequence[float] | None = None,
                 t_start: float | None = None, t_end: float | None = None,
                 title: str = 'fd run comparison',
                 settle: float = DEFAULT_SETTLE) -> dict[str, Any]:
    """Write ``report.md``, ``metrics.json`` and PNG plots comparing runs.

    Parameters
    ----------
    out_dir : path-like
        Output folder (created if needed).
    runs : mapping run name -> run dict
        See the module docstring; insertion order is the column order.
    baseline : str, optional
        Reference run for the % changes (default: the first run).
    ks : float or 4 floats, optional
        Spring rates [N/m] for the spring/normal-force plot; otherwise ``meta['ks']`` of each
        run is used, and the plot is skipped if neither exists.
    t_start, t_end : float, optional
        Analysis window for the metrics [s] (plots show the whole record). Without
        ``t_start`` the window starts ``settle`` seconds after each run's first sample.
    settle : float
        Start transient left out when ``t_start`` is not given [s] (default 1 s; 0 keeps
        the whole record). A run shorter than twice this is analysed whole, with a note.
    title : str
        Report heading.

    Returns
    -------
    dict
        ``{'report_md': path, 'metrics_json': path, 'plots': {name: path},
        'metrics': {run: {metric: value}}, 'percent_change': {run: {metric: %}},
        'notes': [str]}``.
    """
    out_dir = os.fspath(out_dir)
    os.makedirs(out_dir, exist_ok=True)
    names = list(runs)
    if baseline is not None and baseline not in runs:
        raise AnalysisError(f'baseline run {baseline!r} not among {names}')
    if not (math.isfinite(settle) and settle >= 0.0):
        raise AnalysisError(f'settle: {settle!r} must be a finite number >= 0 s')
    notes: list[str] = []
    windows: dict[str, tuple[float, float]] = {}
    metrics_by_run: dict[str, dict[str, float]] = {}
    for name in names:
        run = runs[name]
        if run.get('t') is None:
            notes.append(f'run {name!r} has no time vector: no metrics')
            metrics_by_run[name] = {}
            continue
        try:
            meta = run.get('meta') if isinstance(run.get('meta'), dict) else {}
            t = np.asarray(run['t'], dtype=float)
            t0 = t_start
            if t0 is None and t.size:
                t0 = float(t[0])
                if settle > 0.0 and float(t[-1] - t[0]) > 2.0 * settle:
                    t0 += settle
                elif settle > 0.0:
                    notes.append(f'run {name!r} is shorter than {2 * settle:g} s: analysed '
                                 'from its first sample (no settle window)')
            metrics_by_run[name] = mt.comfort_metrics(
                run['t'], run, t_start=t0, t_end=t_end,
                static_tyre_load=meta.get('static_tyre_load'))
            windows[name] = (float(t0 if t0 is not None else 0.0),
                             float(t_end if t_end is not None else t[-1]))
        except AnalysisError as e:
            notes.append(f'run {name!r}: {e}')
            metrics_by_run[name] = {}
    with_metrics = {n: m for n, m in metrics_by_run.items() if m}
    base = baseline if baseline is not None else (next(iter(with_metrics), None))
    pct = mt.compare_runs(with_metrics, base) if base in with_metrics else {}

    plot_paths = _write_plots(out_dir, runs, ks, notes)

    json_path = os.path.join(out_dir, 'metrics.json')
    doc = {'baseline': base, 'windows': windows,
           'runs': {n: {'metrics': metrics_by_run[n],
                                          'meta': runs[n].get('meta') or {}} for n in names},
           'percent_change': pct, 'plots': plot_paths, 'notes': notes}
    with open(json_path, 'w', encoding='utf-8') as fh:
        json.dump(_jsonable(doc), fh, indent=2, allow_nan=False)

    md_path = os.path.join(out_dir, 'report.md')
    with open(md_path, 'w', encoding='utf-8') as fh:
        fh.write(_markdown(title, runs, with_metrics, base, plot_paths, out_dir, notes,
                           windows))
    return {'report_md': md_path, 'metrics_json': json_path, 'plots': plot_paths,
            'metrics': metrics_by_run, 'percent_change': pct, 'notes': notes}


def _write_plots(out_dir: str, runs: Mapping[str, Mapping[str, Any]],
                 ks: float | Sequence[float] | None, notes: list[str]) -> dict[str, str]:
    paths: dict[str, str] = {}
    timed = {n: r for n, r in runs.items() if r.get('t') is not None}

    def overlay(key: str, ylabel: str, title: str) -> None:
        traces = {n: (np.asarray(r['t']), np.asarray(r[key])) for n, r in timed.items()
                  if r.get(key) is not None}
        if traces:
            paths[key] = plots.plot_time_traces(os.path.join(out_dir, f'{key}.png'), None,
                                                traces, ylabel=ylabel, title=title)

    overlay('cg_acc', 'acceleration [m/s$^2$]', 'Body acceleration at the CG')
    overlay('working_space', 'working space [m]', 'Working space')
    overlay('tyre_force', 'tyre force [N]', 'Tyre force')
    # damper force on the body: the friction force, and the viscous force -c*x_dot (the
    # passive damper itself in a passive run; the residual damping beside a friction damper)
    forces = {}
    for n, r in timed.items():
        t = np.asarray(r['t'])
        if r.get('friction_force') is not None:
            forces[f'{n}: friction'] = (t, np.asarray(r['friction_force']))
        visc = _viscous_force(r)
        if visc is not None:
            forces[f'{n}: viscous -c·ẋ'] = (t, visc)
    if forces:
        paths['damper_force'] = plots.plot_time_traces(
            os.path.join(out_dir, 'damper_force.png'), None, forces,
            ylabel='force on the body [N]', title='Damper force: friction and viscous (c·ẋ)')
    for key, label in (('pitch', 'Pitch'), ('roll', 'Roll')):
        # an angle that stays numerically zero in every run (a symmetric road) is not drawn
        peak = max((float(np.max(np.abs(np.asarray(r[key])))) for r in timed.values()
                    if r.get(key) is not None and np.size(r[key])), default=0.0)
        if peak >= ANGLE_NOISE:
            overlay(key, f'{key} [rad]', label)
        elif any(r.get(key) is not None for r in timed.values()):
            notes.append(f'{key} stays below {ANGLE_NOISE:g} rad in every run: not plotted')

    raw, weighted = {}, {}
    for n, r in timed.items():
        if r.get('cg_acc') is None:
            continue
        try:
            _, fs, (a,) = mt.as_uniform(r['t'], r['cg_acc'])
            raw[n] = mt.psd(a, fs, resolution=PSD_RESOLUTION)
            weighted[n] = mt.psd(weight_signal(a, fs, 'Wk'), fs, resolution=PSD_RESOLUTION)
        except AnalysisError as e:
            notes.append(f'run {n!r}: no PSD ({e})')
    if raw:
        paths['psd_cg_acc'] = plots.plot_psd_loglog(
            os.path.join(out_dir, 'psd_cg_acc.png'),
            {'unweighted': raw, 'ISO 2631-1 Wk weighted': weighted},
            title=f'PSD of the body acceleration at the CG, {PSD_BAND[0]:g}-{PSD_BAND[1]:g} Hz',
            fmin=PSD_BAND[0], fmax=PSD_BAND[1])

    for key, out_key, label, ylabel in (
            ('corner_acc', 'transmissibility_body', 'road → body acceleration above the corner',
             '|H| [(m/s$^2$)/m]'),
            ('tyre_force', 'transmissibility_tyre_force', 'road → tyre force', '|H| [N/m]')):
        curves = {}
        for n, r in timed.items():
            try:
                curves[n] = road_gains(r, key)
            except AnalysisError as e:
                notes.append(f'run {n!r}: no {label} transmissibility ({e})')
        curves = {n: c for n, c in curves.items() if c}
        if curves:
            paths[out_key] = plots.plot_corner_gains(
                os.path.join(out_dir, f'{out_key}.png'), curves, ylabel=ylabel,
                title=f'Transmissibility {label} (H1 estimate)', fmin=PSD_BAND[0],
                fmax=PSD_BAND[1])

    for n, r in timed.items():
        slug = _slug(n)
        x = r.get('working_space')
        if x is not None and r.get('working_space_rate') is not None:
            try:
                paths[f'phase_plane_{n}'] = plots.plot_phase_plane(
                    os.path.join(out_dir, f'phase_plane_{slug}.png'), x,
                    r['working_space_rate'], title=f'Phase plane: {n}')
            except AnalysisError as e:
                notes.append(f'run {n!r}: no phase plane ({e})')
        v = r.get('working_space_rate')
        if v is not None and (r.get('friction_force') is not None
                              or _viscous_force(r) is not None):
            loop = {}
            if r.get('friction_force') is not None:
                loop['friction'] = np.asarray(r['friction_force'])
            visc = _viscous_force(r)
            if visc is not None:
                loop['viscous -c·ẋ'] = visc
            try:
                paths[f'force_velocity_{n}'] = plots.plot_force_velocity(
                    os.path.join(out_dir, f'force_velocity_{slug}.png'), v, loop,
                    title=f'Force-velocity loops: {n}')
            except AnalysisError as e:
                notes.append(f'run {n!r}: no force-velocity loop ({e})')
        k = _ks_of(r, ks)
        if x is not None and r.get('normal_force') is not None:
            if k is None:
                notes.append(f"run {n!r}: no spring/normal force plot (no ks given or in meta)")
                continue
            try:
                paths[f'spring_normal_force_{n}'] = plots.plot_spring_normal_force(
                    os.path.join(out_dir, f'spring_normal_force_{slug}.png'), r['t'], x,
                    r['normal_force'], k, title=f'Spring and normal force: {n}')
            except (AnalysisError, ValueError) as e:
                notes.append(f'run {n!r}: no spring/normal force plot ({e})')
    return paths


#: band of the spectra and transmissibility plots [Hz] (ISO 2631-1 Wk is defined 0.5-80 Hz;
#: a car's body and wheel-hop modes lie within 1-15 Hz)
PSD_BAND = (0.5, 30.0)
#: Welch resolution of those plots [Hz] (4 s segments)
PSD_RESOLUTION = 0.25
#: a transmissibility is drawn only where the road's PSD is above this share of its peak
INPUT_POWER_FLOOR = 1e-6


def _viscous_force(run: Mapping[str, Any]) -> np.ndarray | None:
    """Viscous force on the body ``-c*x_dot`` [N] per corner from ``meta['c_viscous']`` and
    the working-space rate; None without either."""
    meta = run.get('meta') or {}
    c = meta.get('c_viscous')
    v = run.get('working_space_rate')
    if c is None or v is None:
        return None
    v = np.asarray(v, dtype=float)
    c_arr = np.asarray(c, dtype=float)
    if v.ndim == 2 and c_arr.ndim == 0:
        # a quarter car recorded in the 4-arrays: its damping at every corner it moves
        c_arr = np.full(v.shape[1], float(c_arr))
    if v.ndim == 2 and c_arr.shape != (v.shape[1],):
        return None
    return -c_arr * v


def road_gains(run: Mapping[str, Any], key: str) -> list[tuple[np.ndarray, np.ndarray]]:
    """H1 gain ``(f, |H|)`` from each corner's road input to ``run[key]`` at that corner:
    one entry per corner (NaN gains where the road does not move there), a single entry when
    only one corner moves (a quarter car, a single-wheel test), ``[]`` when none does."""
    road, y = run.get('road'), run.get(key)
    if road is None or y is None or run.get('t') is None:
        return []
    _, fs, (u, yy) = mt.as_uniform(run['t'], road, y)
    u = u.reshape(u.shape[0], -1)
    yy = yy.reshape(yy.shape[0], -1)
    if u.shape[1] != yy.shape[1]:
        raise AnalysisError(f'road has {u.shape[1]} corners, {key} {yy.shape[1]}')
    out: list[tuple[np.ndarray, np.ndarray] | None] = []
    for j in range(u.shape[1]):
        if np.ptp(u[:, j]) <= 0.0 or not np.all(np.isfinite(u[:, j])):
            out.append(None)
            continue
        f, g, _, _ = mt.transmissibility_h1(u[:, j], yy[:, j], fs, resolution=PSD_RESOLUTION)
        # where the road carries no power (above a band-limited input's last line) the
        # ratio is noise over nothing: left out
        _, suu = mt.psd(u[:, j], fs, resolution=PSD_RESOLUTION)
        g = np.where(suu > INPUT_POWER_FLOOR * float(np.max(suu)), g, np.nan)
        out.append((f, g))
    if all(c is None for c in out):
        return []
    if len(out) == 1 or sum(c is not None for c in out) == 1:
        return [next(c for c in out if c is not None)]     # one moving corner: one panel
    f0 = next(c for c in out if c is not None)[0]
    return [c if c is not None else (f0, np.full_like(f0, np.nan)) for c in out]


def verdict(metrics: Mapping[str, float], static_load: Sequence[float | None] | None = None
            ) -> dict[str, float]:
    """The few figures an engineer reads first, from one run's metrics: comfort (ISO 2631-1
    Wk-weighted RMS and VDV of the body acceleration), road holding (the largest corner's
    dynamic tyre force RMS, and over its static load where that is known; the largest
    lift-off share) and working space (the largest corner's RMS and peak |x|)."""
    out: dict[str, float] = {}
    for k in ('wk_rms_cg_acc', 'vdv_cg_acc'):
        if k in metrics:
            out[k] = float(metrics[k])
    corners = [c for c in mt.CORNERS if f'rms_ws_{c}' in metrics] or \
        [k[len('rms_ws_'):] for k in metrics if k.startswith('rms_ws_')]
    tyre = {c: metrics[f'rms_tyre_force_{c}'] for c in corners
            if f'rms_tyre_force_{c}' in metrics}
    if tyre:
        out['max_rms_dynamic_tyre_force'] = float(max(tyre.values()))
        loads = list(static_load) if isinstance(static_load, (list, tuple)) else None
        if loads and len(loads) == 4:
            ratios = [tyre[c] / loads[i] for i, c in enumerate(mt.CORNERS)
                      if c in tyre and loads[i]]
            if ratios:
                out['max_dynamic_to_static_tyre_load'] = float(max(ratios))
    lift = [metrics[f'liftoff_fraction_{c}'] for c in corners
            if f'liftoff_fraction_{c}' in metrics]
    if lift:
        out['max_liftoff_fraction'] = float(max(lift))
    ws = [metrics[f'rms_ws_{c}'] for c in corners]
    if ws:
        out['max_rms_ws'] = float(max(ws))
    peaks = [max(abs(metrics.get(f'max_ws_{c}', 0.0)), abs(metrics.get(f'min_ws_{c}', 0.0)))
             for c in corners if f'max_ws_{c}' in metrics or f'min_ws_{c}' in metrics]
    if peaks:
        out['max_abs_ws'] = float(max(peaks))
    return out


_VERDICT_ROWS = (('comfort', 'wk_rms_cg_acc', 'Wk-weighted RMS body acceleration', 'm/s^2'),
                 ('comfort', 'vdv_cg_acc', 'vibration dose value (Wk)', 'm/s^1.75'),
                 ('road holding', 'max_rms_dynamic_tyre_force',
                  'largest dynamic tyre force RMS', 'N'),
                 ('road holding', 'max_dynamic_to_static_tyre_load',
                  'largest dynamic / static tyre load', '1'),
                 ('road holding', 'max_liftoff_fraction', 'largest lift-off share', '1'),
                 ('working space', 'max_rms_ws', 'largest RMS working space', 'm'),
                 ('working space', 'max_abs_ws', 'largest peak working-space magnitude', 'm'))


def _verdict_lines(runs: Mapping[str, Mapping[str, Any]],
                   metrics_by_run: Mapping[str, Mapping[str, float]], base: str | None
                   ) -> list[str]:
    """The verdict table (lower is better in every row) and one sentence per run on the
    trade-off against the baseline."""
    v = {n: verdict(m, (runs[n].get('meta') or {}).get('static_tyre_load'))
         for n, m in metrics_by_run.items()}
    names = list(v)
    rows = [r for r in _VERDICT_ROWS if any(r[1] in v[n] for n in names)]
    if not rows:
        return []
    lines = ['## Verdict', '', 'Lower is better in every row; the changes are against '
             f'**{base}**.', '', '| | figure | unit | ' + ' | '.join(names) + ' |',
             '|---|---|---|' + '---|' * len(names)]
    for group, key, label, unit in rows:
        cells = []
        for n in names:
            x = v[n].get(key)
            cell = '–' if x is None else _fmt(x)
            b = v.get(base, {}).get(key) if base else None
            if x is not None and b and n != base:
                cell += f' ({_fmt_pct(100.0 * (x - b) / abs(b))})'
            cells.append(cell)
        lines.append(f'| {group} | {label} | {unit} | ' + ' | '.join(cells) + ' |')
    lines.append('')
    for n in names:
        if n == base or base not in v:
            continue
        parts = []
        for group, key in (('comfort', 'wk_rms_cg_acc'),
                           ('road holding', 'max_rms_dynamic_tyre_force'),
                           ('working space', 'max_rms_ws')):
            x, b = v[n].get(key), v[base].get(key)
            if x is not None and b:
                d = 100.0 * (x - b) / abs(b)
                parts.append(f'{group} {"better" if d < 0 else "worse"} by {abs(d):.1f} %')
        if parts:
            lines.append(f'**{n}** against {base}: ' + ', '.join(parts) + '.')
            lines.append('')
    return lines


def _markdown(title: str, runs: Mapping[str, Mapping[str, Any]],
              metrics_by_run: Mapping[str, Mapping[str, float]], base: str | None,
              plot_paths: Mapping[str, str], out_dir: str, notes: Sequence[str],
              windows: Mapping[str, tuple[float, float]] | None = None) -> str:
    lines = [f'# {title}', '']
    lines.append('## Runs')
    lines.append('')
    for n, r in runs.items():
        meta = r.get('meta') or {}
        scalars = ', '.join(f'{k}={_fmt(v)}' for k, v in meta.items()
                            if isinstance(v, (str, int, float, bool, np.number)))
        flag = ' (baseline)' if n == base else ''
        m = metrics_by_run.get(n) or {}
        win = (windows or {}).get(n)
        if win is not None and m:
            scalars = (f'statistics over {win[0]:g}-{win[1]:g} s at {_fmt(m.get("fs"))} Hz'
                       + (f'; {scalars}' if scalars else ''))
        lines.append(f'- **{n}**{flag}' + (f': {scalars}' if scalars else ''))
    lines.append('')
    lines += _verdict_lines(runs, metrics_by_run, base)
    lines.append('## Comfort and handling metrics')
    lines.append('')
    if metrics_by_run:
        lines.append(f'SI units; percentage changes are relative to **{base}**. Weighted '
                     'measures use ISO 2631-1 Wk; `rms_tyre_force_*` is the RMS about the mean '
                     '(dynamic tyre force); `peak_abs_*` is the largest magnitude.')
        _, dropped = table_metrics(metrics_by_run)
        if dropped:
            lines.append('')
            lines.append(f'Left out as numerically zero in every run (< {ANGLE_NOISE:g} rad): '
                         + ', '.join(f'`{k}`' for k in dropped) + '.')
        lines.append('')
        lines.append(_markdown_table(metrics_by_run, base))
    else:
        lines.append('No run had data to analyse.')
        lines.append('')
    if plot_paths:
        lines.append('## Plots')
        lines.append('')
        for key, p in plot_paths.items():
            rel = os.path.relpath(p, out_dir)
            lines.append(f'### {key}')
            lines.append('')
            lines.append(f'![{key}]({rel})')
            lines.append('')
    if notes:
        lines.append('## Notes')
        lines.append('')
        lines += [f'- {s}' for s in notes]
        lines.append('')
    return '\n'.join(lines)
