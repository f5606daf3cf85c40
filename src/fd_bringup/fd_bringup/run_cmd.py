"""``fdsim run``: bring up the whole graph for one scenario."""

from __future__ import annotations

import json
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

from fd_bringup import procs
from fd_bringup.cli import parser
from fd_bringup.graph import RunResult, run_graph
from fd_bringup.scenario import Scenario, list_scenarios, load_scenario

DEFAULT_SCENARIO = 'full_car_random_50'


def git_revision() -> str:
    try:
        out = subprocess.run(['git', '-C', str(procs.REPO), 'rev-parse', 'HEAD'],
                             capture_output=True, text=True, timeout=10)
        rev = out.stdout.strip()
        if out.returncode == 0 and rev:
            dirty = subprocess.run(['git', '-C', str(procs.REPO), 'status', '--porcelain',
                                    '--untracked-files=no'], capture_output=True, text=True,
                                   timeout=10).stdout.strip()
            return rev + ('-dirty' if dirty else '')
    except (OSError, subprocess.SubprocessError):
        pass
    return 'unknown'


def run_metadata(scn: Scenario, mode: str, process_model: str) -> dict[str, Any]:
    """What a recording stores about its run: the graph (every node's full parameter set),
    the scenario, the seed, the mode and the git revision."""
    from fd_bringup.graph import describe
    graph = describe(scn, mode=mode, record=None)
    return {'scenario': scn.as_dict(), 'seed': scn.seed, 'mode': mode,
            'process_model': process_model, 'git_revision': git_revision(),
            'created_unix': time.time(), 'nodes': graph['nodes']}


def recorder_params(out_dir: Path, meta: dict[str, Any], storage: str = 'mcap') -> dict[str, Any]:
    return {'output': str(out_dir / 'bag'), 'storage': storage,
            'metadata_json': json.dumps(meta, default=list)}


def run_one(scn: Scenario, *, mode: str, process_model: str, out_dir: Path, record: bool = True,
            storage: str = 'mcap', log=print) -> RunResult:
    meta = run_metadata(scn, mode, process_model)
    rec = recorder_params(out_dir, meta, storage) if record else None
    out_dir.mkdir(parents=True, exist_ok=True)
    (out_dir / 'scenario.json').write_text(json.dumps(meta, indent=1, default=list))
    if scn.meta.get('faults'):
        # the scenario schedules faults: inject them and write the fault report
        from fd_bringup.faults import run_with_faults
        res, _report = run_with_faults(scn, mode=mode, process_model=process_model,
                                       out_dir=out_dir, record=rec, log=log)
        return res
    return run_graph(scn, mode=mode, process_model=process_model, out_dir=out_dir, record=rec,
                     log=log)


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
    args = ap.parse_args(argv)
    if args.list:
        for name, desc, variants in list_scenarios():
            print(f'{name:28s} {desc}  [variants: {", ".join(variants)}]')
        return 0
    scn = load_scenario(args.scenario, variant=args.variant, params_file=args.params,
                        seed=args.seed, duration=args.duration, mode=args.mode)
    stamp = time.strftime('%Y%m%d-%H%M%S')
    out = Path(args.out) if args.out else procs.REPO / 'runs' / f'{scn.name}-{scn.variant}-{stamp}'
    print(f'fdsim run: {scn.name} ({scn.variant}), {scn.duration:g} s, {args.mode}, '
          f'{args.process_model} -> {out}', file=sys.stderr)
    res = run_one(scn, mode=args.mode, process_model=args.process_model, out_dir=out,
                  record=not args.no_record, storage=args.storage)
    print(f'fdsim run: done in {res.wall_time:.1f} s wall ({res.rtf:.2f}x real time); '
          f'run directory {out}')
    return 0
