#!/usr/bin/env python3
"""Cross-validation: the lockstep ROS graph against the batch engine, per thesis scenario.

For every shipped scenario (and variant) the batch engine (:func:`fd_bringup.batch.engine.simulate`)
and the lockstep graph (:func:`fd_bringup.graph.run_graph`, composed process model, with the
recorder) run the same resolved scenario; the graph's bag is read back with
:func:`fd_bringup.analysis.run_arrays.load_run_arrays` and both sides are reduced to RMS
values over the exchange steps they have in common (:func:`fd_bringup.batch.engine.rms_summary`:
CG acceleration,
displacement, pitch, roll, and per corner working space, dynamic tyre force and friction
force). The two are expected to be identical (same cores, same step scheme); the pass
criterion is a relative difference within ``--tolerance`` (default 1 %) on every RMS value.
The largest absolute difference of the CG acceleration time series is printed as well
(0 means bit-identical).

Run it with the workspace environment::

    eval "$(ros2_ws/fdsim env)"
    python scripts/cross_validate.py                      # every scenario, default + passive
    python scripts/cross_validate.py --scenarios quarter_car_bump_20 --duration 1.0
    python scripts/cross_validate.py --batch-only         # batch RMS values only

Exit code: 0 all agree; 1 some value disagrees or a run failed; 3 the graph side could not
run (the message says why; ``--batch-only`` makes that a 0).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np
from fd_bringup.analysis.report import _jsonable
from fd_bringup.batch import engine as batch
from fd_bringup.scenario import list_scenarios, load_scenario


def _graph_side_available() -> str | None:
    """None if the graph side can run, else the reason."""
    try:
        from fd_bringup.analysis.run_arrays import load_run_arrays  # noqa: F401, PLC0415 (probe: is the graph side importable)
    except Exception as e:   # ImportError, or a half-written module
        return (f'fd_bringup.analysis.run_arrays.load_run_arrays is not importable yet '
                f'({type(e).__name__}: {e})')
    try:
        import fd_bringup.bag.recorder  # noqa: F401, PLC0415 (probe: is the graph side importable)
        import fd_bringup.graph  # noqa: F401, PLC0415 (probe: is the graph side importable)
        import rclpy  # noqa: F401, PLC0415 (probe: is the graph side importable)
    except Exception as e:
        return f'the ROS graph / recorder cannot be imported ({type(e).__name__}: {e})'
    return None


def _common(run: dict[str, Any], steps: np.ndarray) -> dict[str, Any]:
    """Rows of ``run`` whose exchange step is in ``steps``."""
    rs = np.asarray(run['step'])
    m = np.isin(rs, steps)
    out = {k: (np.asarray(v)[m] if isinstance(v, np.ndarray) and v.shape[:1] == rs.shape
               else v) for k, v in run.items()}
    return out


def _graph_run(scn: Any, out_dir: Path, process_model: str) -> dict[str, Any]:
    from fd_bringup.analysis.run_arrays import load_run_arrays  # noqa: PLC0415 (graph side optional: see _graph_side_available)
    from fd_bringup.graph import run_graph  # noqa: PLC0415 (graph side optional: see _graph_side_available)
    meta = {'scenario': scn.as_dict(), 'seed': scn.seed, 'mode': 'lockstep',
            'process_model': process_model, 'created_unix': time.time(),
            'purpose': 'cross_validate'}
    record = {'output': str(out_dir / 'bag'), 'storage': 'mcap',
              'metadata_json': json.dumps(meta, default=list)}
    res = run_graph(scn, mode='lockstep', process_model=process_model, out_dir=out_dir,
                    record=record, log=lambda s: print(s, file=sys.stderr))
    arrays = load_run_arrays(res.bag if res.bag is not None else out_dir / 'bag')
    arrays.setdefault('meta', {})['wall_time'] = res.wall_time
    return arrays


def _compare(a: dict[str, float], b: dict[str, float]) -> tuple[float, str]:
    worst, key = 0.0, ''
    for k, va in a.items():
        vb = b.get(k)
        if vb is None:
            continue
        scale = max(abs(va), abs(vb))
        rel = 0.0 if scale == 0.0 else abs(va - vb) / scale
        if not math.isfinite(rel) or rel > worst:
            worst, key = (rel if math.isfinite(rel) else math.inf), k
    return worst, key


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog='cross_validate.py', description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('--scenarios', nargs='*', default=None,
                    help='scenario names (default: every shipped scenario)')
    ap.add_argument('--variants', nargs='*', default=['default', 'passive'],
                    help='variants to run where the scenario has them (default: default passive)')
    ap.add_argument('--duration', type=float, default=None,
                    help='simulated time per run [s] (default: the scenario duration)')
    ap.add_argument('--tolerance', type=float, default=0.01,
                    help='largest relative RMS difference accepted (default 0.01)')
    ap.add_argument('--process-model', default='composed', choices=('composed', 'per-node'))
    ap.add_argument('--out', default=None, help='folder for the graph runs (default: temporary)')
    ap.add_argument('--batch-only', action='store_true',
                    help='only compute the batch RMS values (no graph)')
    ap.add_argument('--json', action='store_true', help='print one JSON object on stdout')
    a = ap.parse_args(argv)

    known = {name: variants for name, _, variants in list_scenarios()}
    names = a.scenarios if a.scenarios else sorted(known)
    why = '--batch-only' if a.batch_only else _graph_side_available()
    if why is not None and not a.batch_only:
        print(f'cross_validate: graph side skipped: {why}', file=sys.stderr)
    out_root = Path(a.out) if a.out else Path(tempfile.mkdtemp(prefix='fd_crossval_'))
    report: dict[str, Any] = {}
    failed = False
    log = sys.stderr if a.json else sys.stdout
    for name in names:
        for variant in a.variants:
            if variant not in known.get(name, ['default']):
                continue
            label = f'{name}/{variant}'
            scn = load_scenario(name, variant=variant, duration=a.duration)
            run = batch.simulate(scn)
            entry: dict[str, Any] = {'batch_rtf': run['meta']['rtf']}
            if why is None:
                try:
                    g = _graph_run(scn, out_root / f'{name}-{variant}', a.process_model)
                except Exception as e:  # a failed graph run is a failed check, not a crash
                    entry['error'] = f'{type(e).__name__}: {e}'.splitlines()[0]
                    failed = True
                    report[label] = entry
                    print(f'{label:40s} graph run failed: {entry["error"]}', file=log)
                    continue
                steps = np.intersect1d(np.asarray(run['step']), np.asarray(g['step']))
                rb = batch.rms_summary(_common(run, steps))
                rg = batch.rms_summary(_common(g, steps))
                worst, key = _compare(rb, rg)
                cb = _common(run, steps)['cg_acc']
                cg = _common(g, steps)['cg_acc']
                entry.update(batch=rb, graph=rg, steps=int(steps.size), worst_rel=worst,
                             worst_key=key, max_abs_cg_acc=float(np.max(np.abs(cb - cg))),
                             agree=worst <= a.tolerance)
                failed |= not entry['agree']
                print(f'{label:40s} {steps.size:6d} steps  worst rel. RMS diff '
                      f'{worst:.2e} ({key or "-"})  max|d cg_acc| '
                      f'{entry["max_abs_cg_acc"]:.2e}  {"OK" if entry["agree"] else "FAIL"}',
                      file=log)
            else:
                rb = batch.rms_summary(run)
                entry['batch'] = rb
                print(f'{label:40s} batch: rms cg_acc {rb.get("rms_cg_acc", math.nan):.4f} '
                      f'm/s2, rms ws rr {rb.get("rms_working_space_rr", math.nan):.5f} m, '
                      f'RTF {run["meta"]["rtf"]:.1f}', file=log)
            report[label] = entry
    if a.json:
        print(json.dumps(_jsonable({'graph_checked': why is None, 'reason': why,
                                    'tolerance': a.tolerance, 'runs': report})))
    if failed:
        return 1
    if why is not None and not a.batch_only:
        return 3
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
