"""``fdsim demo``: the main job.

Runs the default scenario (7-DOF car, pseudo-random road at 50 km/h, multivariable balance
logic) and its passive twin through the ROS graph in lockstep, records both as rosbag2 bags,
prints a side-by-side comfort table and writes a report with plots.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

from fd_bringup import procs
from fd_bringup.commands import parser
from fd_bringup.commands.run import (
    DEFAULT_SCENARIO,
    add_domain_options,
    domain_from_args,
    run_one,
    tty_progress,
)
from fd_bringup.graph import CAPTURE_CHOICES
from fd_bringup.scenario import load_scenario


def main(argv: list[str]) -> int:
    ap = parser('demo', __doc__)
    ap.add_argument('--scenario', default=DEFAULT_SCENARIO)
    ap.add_argument('--duration', type=float, default=None, help='simulated time per run [s]')
    ap.add_argument('--process-model', choices=('per-node', 'composed'), default='per-node')
    ap.add_argument('--out', default=None, help='demo directory (default runs/demo-<time>)')
    ap.add_argument('--recording', choices=CAPTURE_CHOICES, default='auto',
                    help='how the bags get the messages (as fdsim run --recording; default: '
                    'the nodes capture what they publish)')
    add_domain_options(ap)
    args = ap.parse_args(argv)

    from fd_bringup.analysis.report import (  # noqa: PLC0415 (analysis: scipy+matplotlib, +1.1 s on fdsim demo --help)
        comparison_table,
        write_report,
    )
    from fd_bringup.analysis.run_arrays import load_run_arrays  # noqa: PLC0415 (analysis: scipy+matplotlib, +1.1 s on fdsim demo --help)

    out = Path(args.out) if args.out else procs.REPO / 'runs' / time.strftime('demo-%Y%m%d-%H%M%S')
    domain = domain_from_args(args, 'fdsim demo')
    show = tty_progress()
    runs = {}
    labels = {'default': 'semi_active', 'passive': 'passive'}
    for variant in ('passive', 'default'):
        scn = load_scenario(args.scenario, variant=variant, duration=args.duration)
        print(f'fdsim demo: {scn.name} ({labels[variant]}): {scn.description}; '
              f'{scn.duration:g} s simulated, lockstep, {args.process_model}', file=sys.stderr)
        res = run_one(scn, mode='lockstep', process_model=args.process_model,
                      out_dir=out / labels[variant], domain=domain, progress=show,
                      recording=args.recording)
        if show is not None:
            sys.stderr.write('\n')
        print(f'fdsim demo:   {res.wall_time:.1f} s wall ({res.rtf:.2f}x real time), '
              f'bag {res.bag}', file=sys.stderr)
        runs[labels[variant]] = load_run_arrays(res.bag)
    rep = write_report(out / 'report', runs, baseline='passive',
                       title=f'{scn.name}: {scn.description}, against its passive twin')
    keys = ('rms_cg_acc', 'max_cg_acc', 'min_cg_acc', 'wk_rms_cg_acc', 'vdv_cg_acc',
            'rms_ws_fl', 'rms_ws_rr', 'max_ws_rr', 'min_ws_rr', 'rms_tyre_force_fl',
            'rms_tyre_force_rr', 'rms_pitch', 'rms_roll', 'hydraulic_energy')
    table = {name: {k: v for k, v in m.items() if k in keys} for name, m in rep['metrics'].items()}
    print()
    print(comparison_table(table, baseline='passive'))
    print()
    print(f'fdsim demo: report {rep["report_md"]}')
    print(f'fdsim demo: metrics {rep["metrics_json"]}; {len(rep["plots"])} plots; bags under {out}')
    return 0
