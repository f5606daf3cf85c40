"""``ros2_ws/fdsim reliability``: the watchdog, fault, fuzz and bad-input trials
(:mod:`fd_bringup.faults.reliability`), a PASS/FAIL line per trial; exit code 1 when one
fails."""

from __future__ import annotations

import json
import sys
import tempfile
from pathlib import Path
from typing import Any

from fd_bringup import procs
from fd_bringup.commands import parser
from fd_bringup.faults import reliability


def _line(name: str, res: dict[str, Any], extra: str) -> str:
    total = res.get('trials', res.get('cases', 0))
    ok = res.get('passed', res.get('refused', 0))
    verdict = 'PASS' if ok == total and total > 0 and not res.get('failures') else 'FAIL'
    return f'{name:8s} {ok:>5}/{total:<5} {verdict}  {extra}'


def _ms(v: float | None) -> str:
    return '-' if v is None else f'{1000 * v:.1f} ms'


def main(argv: list[str]) -> int:
    ap = parser('reliability', reliability.__doc__ or '')
    ap.add_argument('--trials', type=int, default=None,
                    help='stale-command trials (default 30; kill trials: max(1, N/10))')
    ap.add_argument('--quick', action='store_true', help='few trials of each (about a minute)')
    ap.add_argument('--only', default='stale,kill,fuzz,nan',
                    help='comma list of trials to run (stale, kill, fuzz, nan)')
    ap.add_argument('--json', action='store_true', help='print one JSON object')
    ap.add_argument('--out', default=None, help='work directory (default: a temporary one)')
    args = ap.parse_args(argv)
    n = args.trials if args.trials is not None else (5 if args.quick else 30)
    n_kill = 1 if args.quick else max(1, n // 10)
    only = {s.strip() for s in args.only.split(',') if s.strip()}
    work = Path(args.out or tempfile.mkdtemp(prefix='fd_reliability_'))
    work.mkdir(parents=True, exist_ok=True)
    say = (lambda s: print(s, file=sys.stderr)) if args.json else print
    results: dict[str, Any] = {}
    lines = []
    if 'stale' in only:
        say(f'reliability: {n} stale-command trials (one realtime drive)')
        r = reliability.stale_command_trials(n, log_dir=work / 'stale', log=say)
        results['stale'] = r
        lines.append(_line('stale', r, f'latency min/median/max {_ms(r.get("latency_min"))} / '
                           f'{_ms(r.get("latency_median"))} / {_ms(r.get("latency_max"))}, '
                           f'bound {_ms(r["bound"])} (deadline + one drive period); '
                           f'recovered after {r.get("recovery_commands")} commands'))
    if 'kill' in only:
        say(f'reliability: {n_kill} kill/restart trial(s) of /rr/drive (realtime graph)')
        r = reliability.kill_restart_trials(n_kill, out_dir=work / 'kill', log=say)
        results['kill'] = r
        lines.append(_line('kill', r, f'plant safe (0 N at rr) after max '
                           f'{_ms(r.get("safe_latency_max"))}; rejoin median/max '
                           f'{_ms(r.get("rejoin_median"))} / {_ms(r.get("rejoin_max"))} '
                           f'(bound {r["rejoin_bound"]:g} s; of it the process start-up, '
                           f'median {_ms(r.get("startup_median"))})'))
    if 'fuzz' in only:
        say('reliability: parameter fuzz through the parameter services')
        r = reliability.fuzz_graph_service(work=work / 'fuzz', log=say)
        results['fuzz_service'] = r
        lines.append(_line('param', r, f'{r["nodes"]} nodes, {r["parameters"]} parameters; '
                           f'{r["refused_percent"]:.1f} % refused, values unchanged, nodes '
                           f'{"alive" if r["alive"] else "DEAD"}'))
        say('reliability: parameter fuzz through a parameters YAML')
        r = reliability.fuzz_yaml(work=work / 'fuzz_yaml')
        results['fuzz_yaml'] = r
        lines.append(_line('yaml', r, f'{r["refused_percent"]:.1f} % refused with a one-line '
                           'error naming the parameter'))
    if 'nan' in only:
        say('reliability: NaN/inf in every float field of every input message')
        r = reliability.message_fuzz()
        results['nan'] = r
        lines.append(_line('nan', r, f'finite: {r.get("finite")}; counted {r.get("counted")}'))
    failed = any(ln.split()[2] == 'FAIL' for ln in lines)
    if args.json:
        print(json.dumps(results, indent=1, default=str))
    else:
        print('trial    passed/total  outcome')
        for ln in lines:
            print(ln)
        for key, r in results.items():
            for f in (r.get('failures') or [])[:10]:
                print(f'  {key}: {f}')
            for t in r.get('per_trial', []):
                if not t.get('ok'):
                    print(f'  {key} trial {t["trial"]}: {t.get("why") or t}')
        kill = results.get('kill')
        if kill and kill['passed'] < kill['trials'] and 'leaseAnnouncement' not in \
                procs.DDS_PROFILE.read_text(errors='replace'):
            print('  hint: a restarted node is matched when the running participants next '
                  'announce themselves (Fast DDS default: every 3 s); a <leaseAnnouncement> '
                  f'of 0.5 s in {procs.DDS_PROFILE.name} bounds the rejoin well below 2 s')
        print(f'work directory: {work}')
    return 1 if failed else 0


if __name__ == '__main__':
    raise SystemExit(main(sys.argv[1:]))
