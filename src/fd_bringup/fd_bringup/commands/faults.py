"""``ros2_ws/fdsim faults --scenario S [--faults F.yaml]``: run one scenario with a fault
schedule and write its fault report (``faults.json`` and a table).

The schedule is the scenario's own ``fdsim.faults`` list unless ``--faults`` names a YAML
file with one (``fdsim run`` of a scenario with faults does the same in your domain). What a
schedule may hold, and what the report says, follows.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

from fd_bringup import procs
from fd_bringup.commands import parser
from fd_bringup.faults import report, schedule
from fd_bringup.faults.injector import run_with_faults
from fd_bringup.scenario import load_scenario


def main(argv: list[str] | None = None) -> int:
    ap = parser('faults', '\n'.join((__doc__, schedule.__doc__ or '', report.__doc__ or '')))
    ap.add_argument('--scenario', required=True, help='scenario name or YAML file')
    ap.add_argument('--variant', default=None, help='scenario variant')
    ap.add_argument('--faults', default=None, help='YAML with a fault list (default: the '
                    "scenario's fdsim.faults)")
    ap.add_argument('--mode', choices=('realtime', 'lockstep'), default='realtime')
    ap.add_argument('--duration', type=float, default=None, help='run length [s]')
    ap.add_argument('--out', default=None,
                    help='output folder (default runs/<scenario>-faults-<date>)')
    args = ap.parse_args(argv)
    scn = load_scenario(args.scenario, variant=args.variant, duration=args.duration,
                        mode=args.mode)
    raw = schedule.load_fault_file(args.faults) if args.faults else scn.meta.get('faults')
    faults = schedule.parse_faults(raw, scn, mode=args.mode, where=args.faults or scn.name)
    out = Path(args.out) if args.out else procs.REPO / 'runs' / \
        f'{scn.name}-faults-{time.strftime("%Y%m%d-%H%M%S")}'
    run_with_faults(scn, faults, mode=args.mode, out_dir=out)
    print(f'faults: results in {out}', file=sys.stderr)
    return 0


if __name__ == '__main__':
    raise SystemExit(main(sys.argv[1:]))
