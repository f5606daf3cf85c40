"""``fdsim run``: bring up the whole graph for one scenario."""

from __future__ import annotations

import json
import os
import sys
import time
from pathlib import Path
from typing import Any

from fd_common.repo import git_revision

from fd_bringup import procs
from fd_bringup.commands import parser
from fd_bringup.emit import emit_graph
from fd_bringup.faults.injector import run_with_faults
from fd_bringup.graph import CAPTURE_CHOICES, RunResult, describe, run_graph
from fd_bringup.live import liveview
from fd_bringup.scenario import Scenario, list_scenarios, load_scenario

DEFAULT_SCENARIO = 'full_car_random_50'


def run_metadata(scn: Scenario, mode: str, process_model: str) -> dict[str, Any]:
    """What a recording stores about its run: the graph (every node's full parameter set),
    the scenario, the seed, the mode and the git revision."""
    graph = describe(scn, mode=mode, record=None)
    return {'scenario': scn.as_dict(), 'seed': scn.seed, 'mode': mode,
            'process_model': process_model, 'git_revision': git_revision(),
            'created_unix': time.time(), 'nodes': graph['nodes']}


def recorder_params(out_dir: Path, meta: dict[str, Any], storage: str = 'mcap',
                    recording: str = 'auto') -> dict[str, Any]:
    """The recorder of a run into ``out_dir/bag``; ``recording``: how the bag gets the
    messages (:data:`fd_bringup.graph.CAPTURE_CHOICES`: ``auto`` captures in the nodes in
    lockstep and subscribes in realtime)."""
    return {'output': str(out_dir / 'bag'), 'storage': storage,
            'metadata_json': json.dumps(meta, default=list), 'capture': recording}


def run_one(scn: Scenario, *, mode: str, process_model: str, out_dir: Path, record: bool = True,
            storage: str = 'mcap', log=print, domain: int | None = None,
            progress=None, recording: str = 'auto') -> RunResult:
    """Run ``scn`` (recorded unless ``record`` is false) in ``domain`` (None: a private one).
    A scenario with faults is recorded through subscriptions
    (:func:`~fd_bringup.faults.injector.run_with_faults`)."""
    meta = run_metadata(scn, mode, process_model)
    rec = recorder_params(out_dir, meta, storage, recording) if record else None
    out_dir.mkdir(parents=True, exist_ok=True)
    (out_dir / 'scenario.json').write_text(json.dumps(meta, indent=1, default=list))
    if scn.meta.get('faults'):
        # the scenario schedules faults: inject them and write the fault report
        res, _report = run_with_faults(scn, mode=mode, process_model=process_model,
                                       out_dir=out_dir, record=rec, log=log, domain=domain)
        return res
    return run_graph(scn, mode=mode, process_model=process_model, out_dir=out_dir, record=rec,
                     log=log, domain=domain, progress=progress)


def user_domain(requested: int | None) -> int:
    """The domain a user's run goes to: ``requested``, else the exported ``ROS_DOMAIN_ID``
    (what ``fdsim env`` sets, so that the user's ROS tools see the run), else 0."""
    if requested is None:
        text = os.environ.get('ROS_DOMAIN_ID', '') or '0'
        try:
            requested = int(text)
        except ValueError:
            raise procs.LaunchError(f'ROS_DOMAIN_ID={text!r} is not a whole number') from None
    if not 0 <= requested <= 232:
        raise procs.LaunchError(f'domain {requested} is not a ROS domain (0-232)')
    return requested


def add_domain_options(ap) -> None:
    """``--domain N`` / ``--private-domain`` of the commands that run a graph."""
    dom = ap.add_mutually_exclusive_group()
    dom.add_argument('--domain', type=int, default=None, metavar='N',
                     help='ROS_DOMAIN_ID of the run (default: the exported one, which '
                     '`eval "$(ros2_ws/fdsim env)"` sets, so ROS tools in such a shell see '
                     'the run)')
    dom.add_argument('--private-domain', action='store_true',
                     help='run in a free private domain (1-101) that no other tool joins')


def domain_from_args(args, who: str) -> int | None:
    """The domain :func:`add_domain_options` asked for, held for this process (None: a
    private one per run); says on stderr where the run is and how to attach to it."""
    if args.private_domain:
        print(f'{who}: in a private ROS domain', file=sys.stderr)
        return None
    domain = user_domain(args.domain)
    procs.claim_domain(domain)
    print(f'{who}: ROS_DOMAIN_ID={domain}; attach from another shell with: '
          f'export ROS_DOMAIN_ID={domain}; eval "$(ros2_ws/fdsim env)"; ros2 topic list',
          file=sys.stderr)
    return domain


def tty_progress(stream=sys.stderr):
    """A one-line progress display (simulated time, real-time factor) on a terminal; None
    (no display) when ``stream`` is not one."""
    if not stream.isatty():
        return None

    def show(done: float, duration: float, wall: float) -> None:
        rtf = done / wall if wall > 0 else 0.0
        stream.write(f'\r  sim {done:7.2f} / {duration:g} s  ({rtf:5.2f}x real time)  ')
        stream.flush()
    return show


def main(argv: list[str]) -> int:
    ap = parser('run', 'Start road, plant, four drives, controller, recorder (and in lockstep '
                'the master) for one scenario; run it; stop every node cleanly.')
    ap.add_argument('--scenario', default=DEFAULT_SCENARIO,
                    help=f'scenario name or YAML path (default {DEFAULT_SCENARIO})')
    ap.add_argument('--variant', default=None, help='scenario variant (e.g. passive)')
    ap.add_argument('--list', action='store_true', help='list the shipped scenarios')
    ap.add_argument('--duration', type=float, default=None, help='simulated time [s]')
    ap.add_argument('--mode', choices=('lockstep', 'realtime'), default='lockstep')
    ap.add_argument('--process-model', choices=('per-node', 'composed'), default='per-node')
    ap.add_argument('--params', default=None, help='extra parameters YAML (node sections)')
    ap.add_argument('--out', default=None, help='run directory (default runs/<scenario>-<time>)')
    ap.add_argument('--seed', type=int, default=None)
    ap.add_argument('--no-record', action='store_true', help='do not start the recorder')
    ap.add_argument('--storage', choices=('mcap', 'sqlite3'), default='mcap')
    ap.add_argument('--recording', choices=CAPTURE_CHOICES, default='auto',
                    help='how the bag gets the messages: capture (each node keeps what it '
                    'publishes and the recorder writes it into the bag when the run ends; '
                    'lockstep only, no recording traffic on the graph), subscribe (the '
                    'recorder subscribes to every recorded topic, as ros2 bag record), auto '
                    '(default: capture in lockstep without faults, else subscribe)')
    add_domain_options(ap)
    ap.add_argument('--emit', metavar='DIR', default=None,
                    help='write the resolved parameter file of every node and a script of '
                    '`ros2 run` lines that starts the same graph to DIR, then exit')
    liveview.add_options(ap)
    args = ap.parse_args(argv)
    if args.list:
        for name, desc, variants in list_scenarios():
            print(f'{name:28s} {desc}  [variants: {", ".join(variants)}]')
        return 0
    fox = liveview.options_from_args(args)      # a refused address: one line, before anything
    scn = load_scenario(args.scenario, variant=args.variant, params_file=args.params,
                        seed=args.seed, duration=args.duration, mode=args.mode)
    if args.emit:
        script = emit_graph(scn, Path(args.emit), mode=args.mode,
                            record=None if args.no_record else {'capture': args.recording})
        print(f'fdsim run: wrote the parameter files and {script} (run it with bash)')
        return 0
    stamp = time.strftime('%Y%m%d-%H%M%S')
    out = Path(args.out) if args.out else procs.REPO / 'runs' / f'{scn.name}-{scn.variant}-{stamp}'
    domain = domain_from_args(args, 'fdsim run')
    print(f'fdsim run: {scn.name} ({scn.variant}), {scn.duration:g} s, {args.mode}, '
          f'{args.process_model} -> {out}', file=sys.stderr)
    show = tty_progress()
    try:
        with liveview.serving(fox, scn.nodes.get('/plant'), domain, out / 'logs') as run_domain:
            res = run_one(scn, mode=args.mode, process_model=args.process_model, out_dir=out,
                          record=not args.no_record, storage=args.storage, domain=run_domain,
                          progress=show, recording=args.recording)
    finally:
        if show is not None:
            sys.stderr.write('\n')
        if domain is not None:
            procs.release_domain(domain)
    print(f'fdsim run: done in {res.wall_time:.1f} s wall ({res.rtf:.2f}x real time); '
          f'run directory {out}')
    return stop_status(res, 'fdsim run')


def stop_status(res: RunResult, who: str) -> int:
    """0 when every node stopped cleanly, else 1 after naming each one that did not."""
    for f in res.failures:
        print(f'error: {who}: node did not stop cleanly: {f}', file=sys.stderr)
    return 1 if res.failures else 0
