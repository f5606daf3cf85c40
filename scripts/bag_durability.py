#!/usr/bin/env python3
"""Bag durability trials: how many messages a recorder loses when it is stopped by a signal.

Each trial starts ``ros2 run fd_bringup recorder`` as its own process (private ROS domain),
publishes numbered ``/plant/working_space`` messages at ``--rate`` Hz from this process,
sends SIGINT, SIGTERM or SIGKILL at a random time, keeps publishing a little longer, then
reads the bag back. A message counts as lost when it was published before the signal (and
after the first recorded one) but is not in the bag.

Expected: SIGINT and SIGTERM lose 0; SIGKILL loses at most the open segment, i.e. the
messages of the last ``segment_duration`` + one rotation (``--slack``) before the kill.

Usage (environment from ``eval "$(ros2_ws/fdsim env)"``)::

    python scripts/bag_durability.py --trials 10 [--rate 1000] [--segment 1.0] [--json]
"""

from __future__ import annotations

import argparse
import json
import random
import signal
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from fd_bringup.bag import bagio
from fd_bringup.probe import Probe
from fd_common.qos import QOS_STREAM

from fd_bringup import procs
from fd_msgs.msg import WorkingSpace

SIGNALS = {'SIGINT': signal.SIGINT, 'SIGTERM': signal.SIGTERM, 'SIGKILL': signal.SIGKILL}


def trial(sig: str, out_dir: Path, *, rate: float = 1000.0,
          pre: tuple[float, float] = (0.5, 3.0), post: float = 0.3, segment: float = 1.0,
          slack: float = 0.5, storage: str = 'mcap',
          rng: random.Random | None = None, domain: int | None = None) -> dict[str, Any]:
    """One trial; returns published / recorded / lost counts and whether the bound held."""
    rng = rng or random.Random()
    own = domain is None
    if own:
        domain = procs.allocate_domain()
    bag = Path(out_dir) / 'bag'
    rec = procs.NodeProcess('recorder', 'fd_bringup', 'recorder', [
        '-p', f'output:={bag}', '-p', 'topics:=/plant/working_space',
        '-p', f'segment_duration:={segment}', '-p', 'time_mode:=realtime',
        '-p', f'storage:={storage}'], env=procs.ros_env(domain), log_dir=Path(out_dir) / 'logs')
    probe = Probe(domain, name='fd_durability')
    t_pub: list[float] = []
    try:
        pub = probe.node.create_publisher(WorkingSpace, '/plant/working_space', QOS_STREAM)
        rec.start()
        deadline = time.monotonic() + 30.0
        while pub.get_subscription_count() < 1:
            if time.monotonic() > deadline or not rec.alive():
                raise RuntimeError(f'recorder did not subscribe: {rec.last_error()}')
            time.sleep(0.02)
        # the writer has matched the recorder's reader; the reader matches the writer on its
        # own discovery, which on a loaded machine can lag by a few hundred ms
        time.sleep(0.5)
        dt = 1.0 / rate
        t_sig_at = rng.uniform(*pre)
        t0 = time.monotonic()
        t_sig = None
        k = 0
        while True:
            now = time.monotonic()
            if t_sig is None and now - t0 >= t_sig_at:
                rec.signal(SIGNALS[sig])
                t_sig = time.monotonic()
            if t_sig is not None and now - t_sig >= post:
                break
            m = WorkingSpace()
            m.step = k
            m.header.stamp.sec, m.header.stamp.nanosec = divmod(k * 1_000_000, 1_000_000_000)
            m.x = [float(k), 0.0, 0.0, 0.0]
            t_pub.append(time.monotonic())
            pub.publish(m)
            k += 1
            nxt = t0 + k * dt
            d = nxt - time.monotonic()
            if d > 0:
                time.sleep(d)
        try:
            rec.proc.wait(20.0)
        except Exception:
            pass
        code = rec.stop(timeout=5.0)
    finally:
        probe.close()
        if rec.alive():
            rec.stop(timeout=2.0)
        if own:
            procs.release_domain(domain)
    assert t_sig is not None
    before = [i for i, t in enumerate(t_pub) if t <= t_sig]
    try:
        got = {bagio.header_step(r.data) for r in bagio.iterate(bag, ['/plant/working_space'],
                                                                 require=False)}
        err = ''
    except bagio.BagError as e:
        got, err = set(), str(e)
    first = min(got) if got else 0
    lost = [i for i in before if i >= first and i not in got]
    window = (t_sig - t_pub[min(lost)]) if lost else 0.0
    bound = segment + slack
    ok = (not lost) if sig != 'SIGKILL' else (window <= bound)
    return {'signal': sig, 'published': len(t_pub), 'before_signal': len(before),
            'recorded': len(got), 'first_recorded': first, 'lost': len(lost),
            'lost_window_s': round(window, 4), 'bound_s': bound if sig == 'SIGKILL' else 0.0,
            'ok': ok, 'exit_code': code, 'error': err}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('--trials', type=int, default=10, help='trials per signal')
    ap.add_argument('--signals', nargs='+', default=list(SIGNALS), choices=list(SIGNALS))
    ap.add_argument('--rate', type=float, default=1000.0, help='publish rate [Hz]')
    ap.add_argument('--segment', type=float, default=1.0, help='segment_duration [s]')
    ap.add_argument('--slack', type=float, default=0.5, help='rotation slack in the bound [s]')
    ap.add_argument('--storage', default='mcap', choices=('mcap', 'sqlite3'))
    ap.add_argument('--seed', type=int, default=1)
    ap.add_argument('--json', action='store_true', help='one JSON object at the end')
    args = ap.parse_args(argv)
    rng = random.Random(args.seed)
    results = []
    with tempfile.TemporaryDirectory(prefix='fd_durability_') as tmp:
        for sig in args.signals:
            for i in range(args.trials):
                r = trial(sig, Path(tmp) / f'{sig}_{i}', rate=args.rate, segment=args.segment,
                          slack=args.slack, storage=args.storage, rng=rng)
                results.append(r)
                print(f'{sig:8s} trial {i + 1:2d}: published {r["published"]:5d}, before '
                      f'signal {r["before_signal"]:5d}, recorded {r["recorded"]:5d}, lost '
                      f'{r["lost"]:4d} (window {r["lost_window_s"]:.3f} s) '
                      f'{"ok" if r["ok"] else "FAIL"}', flush=True)
    bad = [r for r in results if not r['ok']]
    for sig in args.signals:
        rs = [r for r in results if r['signal'] == sig]
        print(f'{sig}: lost per trial {[r["lost"] for r in rs]}, max window '
              f'{max(r["lost_window_s"] for r in rs):.3f} s')
    if args.json:
        print(json.dumps({'results': results, 'failures': len(bad)}))
    return 1 if bad else 0


if __name__ == '__main__':
    sys.exit(main())
