"""``fdsim bench [--json]``: measured figures of the graph and the batch engine.

* lockstep real-time factor, composed and per-node, at 500 Hz and 1 kHz exchange (sim time
  over the wall time between the first and the last ``/clock`` tick, start-up excluded);
* realtime mode: achieved rate of every node (its own sample counter over a window),
  p50/p99/max period error of the working-space stream as received, end-to-end latency
  working space → valve current → drive (header stamps), CPU per node (``/proc``);
* the batch engine's real-time factor (full car with four drives, quarter car).

Figures, not assertions: the tests never time anything.
"""

from __future__ import annotations

import json
import os
import sys
import threading
import time
from pathlib import Path
from typing import Any

import numpy as np

from fd_bringup import procs
from fd_bringup.cli import parser
from fd_bringup.graph import run_graph
from fd_bringup.probe import BackgroundProbe
from fd_bringup.scenario import load_scenario

CLK_TCK = os.sysconf('SC_CLK_TCK')


def _cpu_seconds(pid: int) -> float:
    try:
        with open(f'/proc/{pid}/stat') as f:
            parts = f.read().rsplit(')', 1)[1].split()
        return (int(parts[11]) + int(parts[12])) / CLK_TCK
    except (OSError, IndexError, ValueError):
        return float('nan')


def lockstep_rtf(process_model: str, rate: float, duration: float, out: Path) -> float:
    """Sim time over the master's wall time from t_0 to the last step (start-up excluded)."""
    scn = load_scenario('full_car_random_50', duration=duration, exchange_rate=rate)
    res = run_graph(scn, mode='lockstep', process_model=process_model,
                    out_dir=out / f'lockstep-{process_model}-{int(rate)}')
    return res.rtf


def realtime_figures(duration: float, out: Path, window: float = 5.0) -> dict[str, Any]:
    from fd_msgs.msg import DriveState, RoadProfile, ValveCommand, WorkingSpace
    scn = load_scenario('full_car_random_50', duration=duration, mode='realtime')
    d = procs.allocate_domain()
    topics = {'road/profile': RoadProfile, 'plant/working_space': WorkingSpace,
              '/fl/valve_current': ValveCommand}
    for c in ('fl', 'fr', 'rl', 'rr'):
        topics[f'/{c}/drive_state'] = DriveState
    w = BackgroundProbe(d, topics, lockstep=False)
    res: dict[str, Any] = {}

    def measure(running):
        def later():
            t_end = time.monotonic() + 60
            while not all(len(b) > 50 for b in w.boxes.values()) and time.monotonic() < t_end:
                time.sleep(0.1)
            time.sleep(1.0)
            pids = {n: p.pid for n, p in running.items() if n != '/recorder'}
            c0 = {n: _cpu_seconds(pid) for n, pid in pids.items()}
            s0 = {t: b[-1][1].step for t, b in w.boxes.items()}
            n0 = {t: len(b) for t, b in w.boxes.items()}
            t0 = time.monotonic()
            time.sleep(window)
            dt = time.monotonic() - t0
            res['cpu'] = {n: (_cpu_seconds(pid) - c0[n]) / dt for n, pid in pids.items()}
            res['steps'] = {t: (b[-1][1].step - s0[t]) / dt for t, b in w.boxes.items()}
            res['received'] = {t: (len(b) - n0[t]) / dt for t, b in w.boxes.items()}
            res['window'] = (n0, {t: len(b) for t, b in w.boxes.items()})
        threading.Thread(target=later, daemon=True).start()

    try:
        run_graph(scn, mode='realtime', process_model='per-node', domain=d,
                  out_dir=out / 'realtime', on_started=measure)
    finally:
        w.close()
        procs.release_domain(d)
    expected = {'road/profile': 500.0, 'plant/working_space': 500.0}
    rates = {}
    for t, r in res.get('steps', {}).items():
        if t in expected:
            rates[t] = r
        elif t.endswith('drive_state'):
            rates[t] = r
    # the controller's rate is its message count (its stamps carry the plant step)
    rates['/fl/valve_current (controller)'] = res.get('received', {}).get('/fl/valve_current',
                                                                          float('nan'))
    targets = {t: (100.0 if 'controller' in t else 500.0) for t in rates}
    ratios = {t: rates[t] / targets[t] for t in rates}
    # period error of the working-space stream as received
    n0, n1 = res.get('window', ({}, {}))
    ws = w.boxes['plant/working_space']
    a, b = n0.get('plant/working_space', 0), n1.get('plant/working_space', 0)
    arr = np.array([ws[i][0] for i in range(a, b)])
    err = np.abs(np.diff(arr) - 1.0 / 500.0) if arr.size > 2 else np.array([np.nan])
    # latency: working space (plant stamp) -> valve current (controller stamp) -> drive state
    wsd = {int(m.step): m.header.stamp.sec + m.header.stamp.nanosec * 1e-9 for _, m in ws}
    lat_ctrl = []
    cmd_times = []
    for _, m in w.boxes['/fl/valve_current']:
        t_ws = wsd.get(int(m.step))
        t_c = m.header.stamp.sec + m.header.stamp.nanosec * 1e-9
        if t_ws is not None:
            lat_ctrl.append(t_c - t_ws)
        cmd_times.append((t_c, float(m.current)))
    lat_drive = []
    ds = [(m.header.stamp.sec + m.header.stamp.nanosec * 1e-9, float(m.current))
          for _, m in w.boxes['/fl/drive_state']]
    j = 0
    for t_c, cur in cmd_times[-200:]:
        while j < len(ds) and ds[j][0] < t_c:
            j += 1
        for k in range(j, min(j + 20, len(ds))):
            if abs(ds[k][1] - cur) < 1e-12:
                lat_drive.append(ds[k][0] - t_c)
                break
    cpu = res.get('cpu', {})
    return {
        'realtime_rates_hz': rates,
        'realtime_min_rate_ratio': min(ratios.values()) if ratios else float('nan'),
        'realtime_period_error_ms': {'p50': float(np.percentile(err, 50) * 1e3),
                                     'p99': float(np.percentile(err, 99) * 1e3),
                                     'max': float(np.max(err) * 1e3)},
        'realtime_latency_ws_to_current_ms': float(np.median(lat_ctrl) * 1e3) if lat_ctrl
        else float('nan'),
        'realtime_latency_current_to_drive_ms': float(np.median(lat_drive) * 1e3) if lat_drive
        else float('nan'),
        'realtime_cpu_per_node': cpu,
        'realtime_cpu_cores': float(sum(v for v in cpu.values() if v == v)),
    }


def main(argv: list[str]) -> int:
    ap = parser('bench', __doc__)
    ap.add_argument('--json', action='store_true', help='print one JSON object on stdout')
    ap.add_argument('--quick', action='store_true', help='short runs (noisier figures)')
    ap.add_argument('--out', default=None)
    args = ap.parse_args(argv)
    out = Path(args.out) if args.out else procs.REPO / 'runs' / time.strftime('bench-%Y%m%d-%H%M%S')
    dur = 2.0 if args.quick else 6.0

    def log(s: str) -> None:
        print(s, file=sys.stderr)

    fig: dict[str, Any] = {'machine': {'cores': os.cpu_count(), 'load_avg': os.getloadavg()}}
    for pm in ('composed', 'per-node'):
        for rate in (500.0, 1000.0):
            key = f'lockstep_rtf_{pm.replace("-", "_")}_{"1khz" if rate == 1000 else "500hz"}'
            log(f'bench: {key} ...')
            fig[key] = lockstep_rtf(pm, rate, dur, out)
            log(f'bench: {key} = {fig[key]:.2f}')
    log('bench: realtime ...')
    fig.update(realtime_figures(dur + 8.0, out))
    log('bench: batch engine ...')
    try:
        from fd_bringup.batch import bench_batch
        fig.update(bench_batch())
    except ImportError as e:  # pragma: no cover
        log(f'bench: batch engine not available ({e})')
    fig['machine']['load_avg_end'] = os.getloadavg()
    if args.json:
        print(json.dumps(fig, indent=1, default=float))
    else:
        for k, v in fig.items():
            print(f'{k:40s} {v}')
    return 0
