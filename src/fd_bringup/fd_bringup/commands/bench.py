"""``ros2_ws/fdsim bench [--json]``: measured figures of the graph and the batch engine.

What each figure is: :mod:`fd_bringup.perf.bench` (printed below). ``bench.json`` in
``--out`` (default ``runs/bench-<date>``) holds them all, the rounds of each beside its median;
a figure that could not be measured is ``null``.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

from fd_bringup import procs
from fd_bringup.commands import parser
from fd_bringup.perf import bench


def main(argv: list[str]) -> int:
    ap = parser('bench', __doc__ + '\n' + (bench.__doc__ or ''))
    ap.add_argument('--json', action='store_true', help='print one JSON object on stdout')
    ap.add_argument('--quick', action='store_true', help='short runs (noisier figures)')
    ap.add_argument('--repeat', type=int, default=None,
                    help='rounds of the lockstep figures, median reported (default 3; '
                    '--quick: 1)')
    ap.add_argument('--smoke', action='store_true',
                    help='a check of the command, not a benchmark: one 1 s composed lockstep '
                    'run, one realtime run too short for its measuring window (its figures '
                    'come out unmeasured) and a short batch run')
    ap.add_argument('--out', default=None)
    args = ap.parse_args(argv)
    if args.repeat is not None and args.repeat < 1:
        ap.error('--repeat must be at least 1')
    out = Path(args.out) if args.out else procs.REPO / 'runs' / time.strftime('bench-%Y%m%d-%H%M%S')
    if out.exists() and (not out.is_dir() or any(out.iterdir())):
        # refused before the first run, not at the first recorded one (bags are never
        # overwritten, so a directory of an earlier bench would end this one half-way)
        ap.error(f'--out {out}: exists and is not an empty directory (an earlier bench\'s '
                 'runs and bags are never overwritten); name a new directory')

    def log(s: str) -> None:
        print(s, file=sys.stderr)

    fig = bench.run_bench(out, quick=args.quick, repeat=args.repeat, smoke=args.smoke, log=log)
    path = bench.write_figures(fig, out)
    log(f'bench: figures written to {path}')
    if args.json:
        print(json.dumps(fig, indent=1, default=float))
    else:
        for k, v in fig.items():
            print(f'{k:40s} {v}')
    return 0


if __name__ == '__main__':
    raise SystemExit(main(sys.argv[1:]))
