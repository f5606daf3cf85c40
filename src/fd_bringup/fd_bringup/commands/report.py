"""``ros2_ws/fdsim report RUN_DIR|BAG [...]``: comfort metrics, plots and ``report.md``.

Every argument is a bag or a run directory (its bags are found below it: ``bag/``, or one
bag per variant sub-folder); all runs found go into one comparison report, the first being
the baseline. Writes ``report.md``, ``metrics.json`` and PNG plots to ``--out`` (default:
``report/`` inside the first run directory, or beside the bag).
"""

from __future__ import annotations

import os
import sys
from pathlib import Path
from typing import Any

from fd_bringup.analysis.run_arrays import load_run_arrays
from fd_bringup.bag import bagio
from fd_bringup.commands import parser


def _args(argv: list[str]):
    ap = parser('report', __doc__)
    ap.add_argument('paths', nargs='+', metavar='RUN_DIR|BAG', help='run directories or bags')
    ap.add_argument('--out', default=None, help='output folder')
    ap.add_argument('--baseline', default=None, help='run name used as the baseline')
    ap.add_argument('--t-start', type=float, default=None,
                    help='analysis window start [s] (default: each run\'s start + --settle)')
    ap.add_argument('--settle', type=float, default=1.0,
                    help='start transient left out of the statistics when --t-start is not '
                    'given [s] (default 1; 0 keeps the whole record)')
    ap.add_argument('--t-end', type=float, default=None, help='analysis window end [s]')
    ap.add_argument('--title', default=None,
                    help='report heading (default: from the runs\' scenarios)')
    return ap.parse_args(argv)


def _name(bag: Path, base: Path, meta: dict[str, Any], taken: set[str]) -> str:
    rel = os.path.relpath(bag, base)
    if rel in ('.', 'bag'):
        scn = meta.get('scenario') or bag.parent.name or bag.name
        var = meta.get('variant')
        rel = f'{scn}/{var}' if var and var != 'default' else str(scn)
    elif rel.endswith('/bag'):
        rel = rel[:-4]
    name = rel
    if name in taken:
        name = f'{rel} ({bag.parent.name if bag.name == "bag" else bag.name})'
    i = 2
    while name in taken:
        name = f'{rel}#{i}'
        i += 1
    taken.add(name)
    return name


def collect_runs(paths: list[str]) -> dict[str, dict[str, Any]]:
    """Run name -> run arrays (:func:`load_run_arrays`) of every bag under ``paths``."""
    runs: dict[str, dict[str, Any]] = {}
    taken: set[str] = set()
    for p in paths:
        base = Path(p)
        for bag in bagio.find_bags(base):
            run = load_run_arrays(bag)
            anchor = base if base != bag else bag
            runs[_name(bag, anchor, run['meta'], taken)] = run
    return runs


def default_title(runs: dict[str, dict[str, Any]]) -> str:
    """``<scenario>: <run> against <run> ...`` from the runs' recorded scenarios."""
    scenarios = []
    for run in runs.values():
        name = str((run.get('meta') or {}).get('scenario') or '')
        if name and name not in scenarios:
            scenarios.append(name)
    what = ', '.join(scenarios) or 'fd runs'
    return f'{what}: ' + ' against '.join(runs) if len(runs) > 1 else (
        f'{what}: {next(iter(runs))}' if runs else what)


def default_out(first: str) -> Path:
    p = Path(first)
    lay = None
    try:
        lay = bagio.resolve(p)
    except bagio.BagError:
        pass
    if lay is not None and lay.root == p.resolve() or (lay is not None and lay.root == p):
        # a bag: beside it (inside its run directory when it is RUN_DIR/bag)
        return p.parent / 'report' if p.name == 'bag' else p.parent / f'{p.name}_report'
    return p / 'report'


def main(argv: list[str] | None = None) -> int:
    args = _args(list(sys.argv[1:] if argv is None else argv))
    from fd_bringup.analysis.report import write_report  # noqa: PLC0415 (matplotlib: +0.4 s on fdsim report --help)
    runs = collect_runs(args.paths)
    out = Path(args.out) if args.out else default_out(args.paths[0])
    res = write_report(out, runs, baseline=args.baseline, t_start=args.t_start,
                       t_end=args.t_end, title=args.title or default_title(runs),
                       settle=args.settle)
    for note in res['notes']:
        print(f'note: {note}')
    print(f'report: {res["report_md"]} ({len(runs)} run(s), {len(res["plots"])} plots, '
          f'metrics in {res["metrics_json"]})', flush=True)
    return 0


if __name__ == '__main__':
    from fd_bringup.cli import main as cli_main
    raise SystemExit(cli_main(['report'] + sys.argv[1:]))
