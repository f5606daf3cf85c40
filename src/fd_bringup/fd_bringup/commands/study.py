"""``ros2_ws/fdsim study NAME``: reproduce a thesis study with the batch engine.

Each study builds on the shipped scenarios (with parameter overrides), runs its jobs in
parallel, prints its table(s) laid out like the thesis tables, writes CSV and PNG files into
``--out`` (default ``runs/study-<name>``) and with ``--json`` prints one JSON object on stdout
(everything else goes to stderr). ``--quick`` runs a short variant (for tests). ``--list``
lists the studies. Which of the thesis ambiguities each study depends on is in
``src/fd_bringup/STUDIES.md``.
"""

from __future__ import annotations

import json
import sys

from fd_bringup.commands import parser
from fd_bringup.studies.catalog import STUDIES, parse_set, run_study, study_dir


def main(argv: list[str]) -> int:
    ap = parser('study', __doc__ + '\nstudies:\n'
                + '\n'.join(f'  {k:24s} {d}' for k, (_, d) in STUDIES.items()))
    ap.add_argument('name', nargs='?', help='study name (see --list)')
    ap.add_argument('--list', action='store_true', help='list the studies and exit')
    ap.add_argument('--json', action='store_true',
                    help='print one JSON object on stdout (tables go to stderr)')
    ap.add_argument('--out', default=None, help='output folder (default runs/study-NAME)')
    ap.add_argument('--jobs', type=int, default=None,
                    help='worker processes (default: all CPUs)')
    ap.add_argument('--scheduler', default=None, metavar='tcp://HOST:8786',
                    help='run the sweeps on an existing Dask cluster (default: a local '
                         'cluster of --jobs processes)')
    ap.add_argument('--quick', action='store_true', help='short variant (for tests)')
    ap.add_argument('--n', type=int, default=None,
                    help='monte-carlo: number of random cases')
    ap.add_argument('--seed', type=int, default=None,
                    help='monte-carlo: seed of the case generator')
    ap.add_argument('--duration', type=float, default=None,
                    help='monte-carlo: simulated time of each run [s]')
    ap.add_argument('--no-progress', action='store_true', help='no progress bar')
    ap.add_argument('--set', action='append', default=[], metavar='SECTION.PARAM=VALUE',
                    help='parameter override for every run of the study (repeatable), e.g. '
                         'drive.friction_memory=velocity_sign or controller.signal_chain=thesis')
    a = ap.parse_args(argv)
    if a.list or not a.name:
        for k, (_, d) in STUDIES.items():
            print(f'{k:24s} {d}')
        return 0 if a.list else 2
    text = sys.stderr if a.json else sys.stdout
    opts = {k: v for k, v in (('n', a.n), ('seed', a.seed), ('duration', a.duration))
            if v is not None}
    res = run_study(a.name, out=a.out, jobs=a.jobs, quick=a.quick,
                    progress=not a.no_progress, text=text, overrides=parse_set(a.set),
                    scheduler=a.scheduler, options=opts)
    print(f'study {a.name}: results in {study_dir(a.name, a.out)}', file=sys.stderr)
    if a.json:
        print(json.dumps(res, allow_nan=False))
    return 0


if __name__ == '__main__':
    raise SystemExit(main(sys.argv[1:]))
