#!/usr/bin/env python3
"""Watchdog trials: stale valve commands -> drive safe state, and drive kill -> restart.

Stale-command trials start one ``fd_drive drive`` process in realtime (private ROS domain),
feed it valve commands from this process at ``--command-rate`` with the watched-stream QoS
(deadline and MANUAL_BY_TOPIC liveliness of ``--stale-timeout``), stop, and measure the time
from the last command sent to the first ``drive_state`` in the safe state (its header stamp,
same system clock). Criterion: within the deadline plus one drive period (2 ms at 500 Hz).
Each trial also checks that the drive leaves the safe state after ``recover_count`` (5)
fresh commands and records what detected the staleness (QoS deadline, liveliness, age).

Kill trials (``--kill N``) run the whole graph in realtime, SIGKILL ``/rr/drive`` mid-run,
restart it after 1 s and measure the plant's detection, its zero-force reaction at that
corner and the rejoin time (criterion 2 s).

Usage (environment from ``eval "$(ros2_ws/fdsim env)"``)::

    python scripts/watchdog_trials.py --trials 100 [--stale-timeout 0.05] [--kill 5] [--json]

``ros2_ws/fdsim reliability`` runs these together with the parameter and message fuzz.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
from pathlib import Path

from fd_bringup.faults.reliability import kill_restart_trials, stale_command_trials

from fd_bringup import procs


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('--trials', type=int, default=50, help='stale-command trials')
    ap.add_argument('--stale-timeout', type=float, default=0.05, help='QoS deadline [s]')
    ap.add_argument('--command-rate', type=float, default=100.0, help='command rate [Hz]')
    ap.add_argument('--kill', type=int, default=0, help='drive kill/restart trials')
    ap.add_argument('--json', action='store_true', help='print one JSON object')
    ap.add_argument('--out', default=None, help='work directory (logs, run directories)')
    ap.add_argument('--dds-profile', default=None, help='Fast DDS XML profile for every process '
                    '(experiments, e.g. a shorter leaseAnnouncement; default: the repository '
                    'localhost profile)')
    args = ap.parse_args(argv)
    # the profile is read when this process first starts ROS (rclpy.init), not on import
    if args.dds_profile:
        procs.DDS_PROFILE = Path(args.dds_profile).resolve()
        os.environ['FASTRTPS_DEFAULT_PROFILES_FILE'] = str(procs.DDS_PROFILE)
        os.environ['FASTDDS_DEFAULT_PROFILES_FILE'] = str(procs.DDS_PROFILE)

    work = Path(args.out or tempfile.mkdtemp(prefix='fd_watchdog_'))
    out = {}
    if args.trials > 0:
        out['stale'] = stale_command_trials(args.trials, log_dir=work / 'stale',
                                            stale_timeout=args.stale_timeout,
                                            command_rate=args.command_rate)
    if args.kill > 0:
        out['kill'] = kill_restart_trials(args.kill, out_dir=work / 'kill')
    if args.json:
        print(json.dumps(out, indent=1, default=str))
        return 0 if all(r['passed'] == r['trials'] for r in out.values()) else 1
    ok = True
    if 'stale' in out:
        r = out['stale']
        print(f'{"trial":>5} {"latency":>9} {"bound":>7} {"age":>8} {"recov":>5}  detected by')
        for t in r['per_trial']:
            if 'latency' not in t:
                print(f'{t["trial"]:>5} FAILED: {t["why"]}')
                continue
            print(f'{t["trial"]:>5} {1000 * t["latency"]:7.2f}ms {1000 * t["bound"]:5.1f}ms '
                  f'{1000 * (t["age_at_detection"] or 0):6.2f}ms {str(t["recovery_commands"]):>5}  '
                  f'{t["detected_by"]}{"" if t["ok"] else "  <- over the bound"}')
        print(f'stale commands: {r["passed"]}/{r["trials"]} within the deadline + one period '
              f'({1000 * r["bound"]:.1f} ms); latency min/median/max '
              f'{1000 * r.get("latency_min", 0):.2f} / {1000 * r.get("latency_median", 0):.2f}'
              f' / {1000 * r.get("latency_max", 0):.2f} ms; recovered after '
              f'{r.get("recovery_commands")} fresh commands')
        ok &= r['passed'] == r['trials']
    if 'kill' in out:
        r = out['kill']
        for t in r['per_trial']:
            print(f'kill trial {t["trial"]}: ' + (
                f'detected {t["detection_latency"]:.3f} s, 0 N at rr {t["safe_latency"]:.3f} s,'
                f' rejoined {t["rejoin_latency"]:.3f} s after the restart'
                if t.get('rejoin_latency') is not None else f'FAILED {t}'))
        print(f'kill/restart: {r["passed"]}/{r["trials"]} rejoined within '
              f'{r["rejoin_bound"]:g} s (max {r["rejoin_max"]})')
        ok &= r['passed'] == r['trials']
    print(f'work directory: {work}')
    return 0 if ok else 1


if __name__ == '__main__':
    sys.exit(main())
