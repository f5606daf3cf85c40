"""The benchmarks of the graph and the batch engine (:func:`run_bench`; the command line is
``ros2_ws/fdsim bench``, :mod:`fd_bringup.commands.bench`). The figures:

* lockstep real-time factor, composed and per-node, at 500 Hz and 1 kHz exchange (sim time
  over the wall time between the first and the last ``/clock`` tick, start-up excluded):
  the median of ``--repeat`` rounds (default 3), each round running every configuration
  once, the rounds kept as ``<key>_rounds``;
* realtime mode, per-node and composed: achieved rate of every node (its own sample counter
  over a window; the per-node graphs in ``--repeat`` rounds, the record is the round with the
  median CPU), p50/p99/max period error of the working-space stream as received,
  end-to-end latency working space → valve current → drive (header stamps), CPU per node
  (``/proc``; composed: the one process). The ``realtime_*`` keys are the per-node graph
  (``fdsim run``'s default), ``realtime_*_composed`` the same figures of the composed one,
  ``realtime_*_age_watchdog`` the per-node graph with ``qos_watchdog:=false`` (the streams
  watched by their age alone, no QoS deadline or liveliness), ``realtime_*_foxglove`` the
  per-node graph with the Foxglove live view (``foxglove_bridge``, its CPU counted in the
  graph's) watched by a client that shows the shipped layout (``foxglove_rx_per_s_foxglove``:
  the messages it received per second);
* the batch engine's real-time factor (full car with four drives, quarter car) and its
  speed-up over the same engine with the Python controller, the same run in the same round
  (``batch_speedup_full_car``, ``batch_speedup_quarter_car``, rounds kept);
* the floor of the per-node lockstep exchange (``fd_bringup.perf.ipc_floor``: processes that only
  exchange the graph's motion and friction messages in its pattern, no model work), measured
  just before each per-node 1 kHz run: ``lockstep_floor_per_node_1khz`` is the highest
  real-time factor at 1 kHz that rclpy processes reach here, the ceiling of
  ``lockstep_rtf_per_node_1khz``, and ``lockstep_per_node_1khz_of_floor`` the median share of
  it the graph reaches (a figure that varies less with the machine's speed); the floor of
  the graph's whole lockstep exchange (``ipc_floor --graph``: eight empty processes in the
  places of road, plant, drives, controller and master, sending everything the graph sends
  per step), ``lockstep_floor_graph_exchange_1khz``, and the graph's share of it,
  ``lockstep_per_node_1khz_of_graph_exchange_floor``: what is left between the two is the
  nodes' own work; the per-node
  500 Hz graph with the recorder (the main job's configuration: the nodes capture what they
  publish), right after the same graph without it in each round
  (``lockstep_rtf_per_node_500hz_recorded``, and
  ``lockstep_per_node_500hz_recorded_of_unrecorded`` the median ratio of the two;
  ``..._recorded_stop_s`` the wall time from the last step to the bag closed), then with a
  recorder that subscribes to every topic (``..._recorded_subscribed`` and
  ``lockstep_per_node_500hz_recorded_subscribed_of_unrecorded``); and the
  realtime skeleton (``ipc_floor --realtime``: seven timer-driven processes publishing the
  realtime graph's messages with its QoS and doing nothing else),
  ``realtime_floor_cpu_cores``, the least CPU of a per-node realtime graph of rclpy
  processes here, to read ``realtime_cpu_cores`` against.

Figures, not assertions: the tests never time anything.
"""

from __future__ import annotations

import asyncio
import json
import os
import socket
import subprocess
import sys
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import websockets
from diagnostic_msgs.msg import DiagnosticArray
from fd_common.corners import CORNERS

from fd_bringup import procs
from fd_bringup.commands.run import recorder_params, run_metadata
from fd_bringup.graph import run_graph
from fd_bringup.live.liveview import LiveViewOptions, start_bridge
from fd_bringup.probe import BackgroundProbe, seconds
from fd_bringup.scenario import load_scenario
from fd_msgs.msg import DriveState, ValveCommand, WorkingSpace


def lockstep_rtf(process_model: str, rate: float, duration: float, out: Path, *,
                 record: bool = False, recording: str = 'auto',
                 stats: dict[str, float] | None = None) -> float:
    """Sim time over the master's wall time from t_0 to the last step (start-up excluded);
    ``record``: with the recorder, as the main job (``fdsim run``, the demo) runs it
    (``recording``: how, :data:`fd_bringup.graph.CAPTURE_CHOICES`). ``stats`` gets
    ``stop_s``, the wall time from the last step to the bag closed."""
    scn = load_scenario('full_car_random_50', duration=duration, exchange_rate=rate)
    tag = ('-recorded' + ('' if recording == 'auto' else f'-{recording}')) if record else ''
    run_dir = out / f'lockstep-{process_model}-{int(rate)}{tag}'
    rec = (recorder_params(run_dir, run_metadata(scn, 'lockstep', process_model),
                           recording=recording) if record else None)
    res = run_graph(scn, mode='lockstep', process_model=process_model, out_dir=run_dir,
                    record=rec)
    if stats is not None and res.stop_wall is not None:
        stats['stop_s'] = res.stop_wall
    return res.rtf


def ipc_floor(realtime: bool = False, steps: int = 3000, graph: bool = False) -> dict[str, Any]:
    """:mod:`fd_bringup.perf.ipc_floor` (the lockstep motion/force exchange, with ``graph`` the
    graph's whole lockstep exchange, or the ``realtime`` skeleton) in its own processes and DDS
    domain."""
    d = procs.allocate_domain()
    args = ['--realtime'] if realtime else ['--steps', str(steps)] + (['--graph'] if graph
                                                                       else [])
    try:
        out = subprocess.run([sys.executable, '-m', 'fd_bringup.perf.ipc_floor', '--json', *args],
                             env=procs.ros_env(d), capture_output=True, text=True, timeout=300)
        res = json.loads(out.stdout.strip().splitlines()[-1])
    except (subprocess.SubprocessError, ValueError, IndexError) as e:
        key = ('realtime_floor_error' if realtime else
               'lockstep_floor_graph_exchange_error' if graph else 'lockstep_floor_error')
        return {key: str(e).splitlines()[0] if str(e) else repr(e)}
    finally:
        procs.release_domain(d)
    if realtime:
        return {k: res[k] for k in ('realtime_floor_cpu_cores', 'realtime_floor_cpu_per_role',
                                    'realtime_floor_min_rate_ratio')}
    if graph:
        return {'lockstep_floor_graph_exchange_1khz': res['steps_per_s'] / 1000.0,
                'lockstep_floor_graph_exchange_cpu_ms_per_step': res['cpu_ms_per_step']}
    return {'lockstep_floor_per_node_1khz': res['steps_per_s'] / 1000.0,
            'lockstep_floor_cpu_ms_per_step': res['hub_cpu_ms_per_step']
            + res['echo_cpu_ms_per_step']}


def _rt_counters(box: list) -> dict[str, list[tuple[float, int]]]:
    """(node monotonic time [s], periods served) per node from its /diagnostics reports."""
    out: dict[str, list[tuple[float, int]]] = {}
    for _, arr in box:
        for st in arr.status:
            if not st.name.endswith(': realtime'):
                continue
            vals = {kv.key: kv.value for kv in st.values}
            try:
                out.setdefault(st.name[:-len(': realtime')], []).append(
                    (float(vals['monotonic']), int(vals['periods'])))
            except (KeyError, ValueError):
                continue
    return out


#: what the shipped Foxglove layout shows (src/fd_bringup/foxglove/fd_layout.json)
FOXGLOVE_TOPICS = ['/viz/car', '/plant/working_space', '/plant/state', '/controller/status'] + [
    f'/{c}/{t}' for c in CORNERS for t in ('friction_force', 'valve_current')]


def foxglove_client(port: int, topics: list[str], stop: threading.Event,
                    res: dict[str, Any]) -> None:
    """A Foxglove WebSocket client (as the app with the shipped layout): subscribes to
    ``topics`` and counts the messages in ``res['foxglove_rx']`` until ``stop``."""
    async def run() -> None:
        while not stop.is_set():
            try:
                ws = await websockets.connect(f'ws://127.0.0.1:{port}', open_timeout=60,
                                              subprotocols=['foxglove.websocket.v1',
                                                            'foxglove.sdk.v1'])
                break
            except OSError:
                await asyncio.sleep(0.25)
        else:
            return
        subscribed: set[int] = set()
        async with ws:
            while not stop.is_set():
                try:
                    m = await asyncio.wait_for(ws.recv(), 0.5)
                except asyncio.TimeoutError:
                    continue
                except websockets.ConnectionClosed:    # the run ended: its server stopped
                    return
                if isinstance(m, bytes):
                    res['foxglove_rx'] = res.get('foxglove_rx', 0) + 1
                    continue
                m = json.loads(m)
                if m.get('op') != 'advertise':
                    continue
                subs = [{'id': c['id'], 'channelId': c['id']} for c in m['channels']
                        if c['topic'] in topics and c['id'] not in subscribed]
                subscribed.update(s['id'] for s in subs)
                if subs:
                    await ws.send(json.dumps({'op': 'subscribe', 'subscriptions': subs}))
    asyncio.run(run())


def realtime_figures(duration: float, out: Path, window: float = 8.0,
                     data_window: float = 3.0, process_model: str = 'per-node',
                     qos_watchdog: bool = True, foxglove: bool = False) -> dict[str, Any]:
    """Realtime figures, in two windows so that the instrument does not load what it
    measures:

    1. rates and CPU: the achieved rate of each node comes from its own period counter
       (reported on /diagnostics once a second), so the observer subscribes only to
       /diagnostics while the CPU of every node is read from ``/proc``;
    2. period error and latency: then an observer subscribes to the working spaces, the FL
       valve current and the FL drive state (a subscriber there also makes the FL drive
       build its state messages) for ``data_window`` seconds.

    With ``foxglove`` the ``foxglove_bridge`` runs beside the graph (its CPU is counted in
    the graph's) with a client subscribed to what the shipped layout shows
    (:data:`FOXGLOVE_TOPICS`); ``foxglove_rx_per_s`` is what that client received.
    """
    scn = load_scenario('full_car_random_50', duration=duration, mode='realtime')
    for values in scn.nodes.values():
        values['qos_watchdog'] = qos_watchdog
    d = procs.allocate_domain()
    topics = {'plant/working_space': WorkingSpace, '/fl/valve_current': ValveCommand,
              '/fl/drive_state': DriveState}
    w = BackgroundProbe(d, {'/diagnostics': DiagnosticArray}, lockstep=False)
    probes: list[BackgroundProbe] = []
    res: dict[str, Any] = {}
    n_nodes = len(scn.nodes)
    stop = threading.Event()       # the run has ended: the measuring thread gives up
    threads: list[threading.Thread] = []

    def measure(running):
        if foxglove:
            with socket.socket() as sk:
                sk.bind(('127.0.0.1', 0))
                port = sk.getsockname()[1]
            running['/foxglove_bridge'] = start_bridge(
                LiveViewOptions(port=port), scn.nodes['/plant'], env=procs.ros_env(d),
                log_dir=out / f'realtime-{process_model}' / 'logs')
            cl = threading.Thread(target=foxglove_client, args=(port, FOXGLOVE_TOPICS, stop, res),
                                  daemon=True)
            threads.append(cl)
            cl.start()

        def later():
            # every wait ends with the run: a window that cannot be completed is reported
            # as unmeasured, never as a figure
            while len(_rt_counters(w.boxes['/diagnostics'])) < n_nodes:
                if stop.wait(0.1):
                    res['unmeasured'] = ('the run ended before every node had reported its '
                                         'period counter')
                    return
            if stop.wait(1.0):
                res['unmeasured'] = 'the run ended before the measuring window opened'
                return
            pids = {n: p.pid for n, p in running.items() if n != '/recorder'}
            c0 = {n: procs.cpu_seconds(pid) for n, pid in pids.items()}
            a = len(w.boxes['/diagnostics'])
            rx0 = res.get('foxglove_rx', 0)
            t0 = time.monotonic()
            if stop.wait(window):
                res['unmeasured'] = f'the run ended within the {window:g} s CPU window'
                return
            dt = time.monotonic() - t0
            if foxglove:
                res['foxglove_rx_per_s'] = (res.get('foxglove_rx', 0) - rx0) / dt
            res['cpu'] = {n: (procs.cpu_seconds(pid) - c0[n]) / dt for n, pid in pids.items()}
            res['diag_window'] = (a, len(w.boxes['/diagnostics']))
            probe = BackgroundProbe(d, topics, lockstep=False, name='fd_bench_streams')
            probes.append(probe)
            while not all(len(b) > 5 for b in probe.boxes.values()):
                if stop.wait(0.1):
                    res['streams_unmeasured'] = 'the run ended before the streams flowed'
                    return
            n0 = {t: len(b) for t, b in probe.boxes.items()}
            if stop.wait(data_window):
                res['streams_unmeasured'] = (f'the run ended within the {data_window:g} s '
                                             'stream window')
                return
            res['window'] = (n0, {t: len(b) for t, b in probe.boxes.items()})
        th = threading.Thread(target=later, daemon=True)
        threads.append(th)
        th.start()

    try:
        run_graph(scn, mode='realtime', process_model=process_model, domain=d,
                  out_dir=out / f'realtime-{process_model}', on_started=measure)
    finally:
        # shut down in order: the measuring thread first (it may hold a probe), then the
        # probes' executors and contexts, then the domain
        stop.set()
        for th in threads:
            th.join()
        w.close()
        for p in probes:
            p.close()
        procs.release_domain(d)
    return realtime_summary(res, w.boxes['/diagnostics'],
                            probes[0].boxes if probes else {t: [] for t in topics},
                            {f: float(v['rate']) for f, v in scn.nodes.items()})


def realtime_summary(res: dict[str, Any], diagnostics: list, boxes: dict[str, list],
                     targets: dict[str, float]) -> dict[str, Any]:
    """The realtime figures from what :func:`realtime_figures` collected: ``res`` (its
    windows and CPU), the ``/diagnostics`` reports, the stream samples and every node's
    target rate. A figure whose window could not be measured is ``None``, and
    ``realtime_unmeasured`` says why."""
    why = [res[k] for k in ('unmeasured', 'streams_unmeasured') if k in res]
    rates: dict[str, float] = {}
    if 'diag_window' in res:
        a, b = res['diag_window']
        for node, pts in _rt_counters(diagnostics[a:b]).items():
            if len(pts) >= 2 and pts[-1][0] > pts[0][0]:
                rates[node] = (pts[-1][1] - pts[0][1]) / (pts[-1][0] - pts[0][0])
    ratios = {n: rates[n] / targets[n] for n in rates if n in targets}
    silent = sorted(set(targets) - set(ratios))
    if 'diag_window' in res and silent:   # a node that reported nothing has no figure
        why.append('no period counter in the window from ' + ', '.join(silent))
    # period error of the working-space stream as received
    n0, n1 = res.get('window', ({}, {}))
    ws = boxes['plant/working_space']
    a, b = n0.get('plant/working_space', 0), n1.get('plant/working_space', 0)
    arr = np.array([ws[i][0] for i in range(a, b)])
    err = np.abs(np.diff(arr) - 1.0 / 500.0) if arr.size > 2 else None
    # latency, over the data window: working space (plant stamp) -> valve current (controller
    # stamp) -> the first FL drive state that applies that current (drive stamp); the drive
    # latency is taken at the commands that change the current, so a sample is not matched
    # with an older one of the same value
    def windowed(topic: str) -> list:
        return boxes[topic][n0.get(topic, 0):n1.get(topic, 0)]

    wsd = {int(m.step): seconds(m.header.stamp) for _, m in ws}
    lat_ctrl = []
    changes = []
    prev = None
    for _, m in windowed('/fl/valve_current'):
        t_ws = wsd.get(int(m.step))
        if t_ws is not None:
            lat_ctrl.append(seconds(m.header.stamp) - t_ws)
        if prev is not None and abs(float(m.current) - prev) > 1e-9:
            changes.append((seconds(m.header.stamp), float(m.current)))
        prev = float(m.current)
    lat_drive = []
    ds = [(seconds(m.header.stamp), float(m.current)) for _, m in windowed('/fl/drive_state')]
    j = 0
    for t_c, cur in changes:
        while j < len(ds) and ds[j][0] < t_c:
            j += 1
        for k in range(j, min(j + 20, len(ds))):
            if abs(ds[k][1] - cur) < 1e-9:
                lat_drive.append(ds[k][0] - t_c)
                break
    cpu = res.get('cpu')
    out: dict[str, Any] = {'foxglove_rx_per_s': res['foxglove_rx_per_s']} \
        if 'foxglove_rx_per_s' in res else {}
    out.update({
        'realtime_rates_hz': rates,
        'realtime_min_rate_ratio': min(ratios.values()) if ratios and not silent else None,
        'realtime_period_error_ms': None if err is None else {
            'p50': float(np.percentile(err, 50) * 1e3),
            'p99': float(np.percentile(err, 99) * 1e3), 'max': float(np.max(err) * 1e3)},
        'realtime_latency_ws_to_current_ms': float(np.median(lat_ctrl) * 1e3) if lat_ctrl
        else None,
        'realtime_latency_current_to_drive_ms': float(np.median(lat_drive) * 1e3) if lat_drive
        else None,
        'realtime_cpu_per_node': cpu,
        'realtime_cpu_cores': None if cpu is None else
        float(sum(v for v in cpu.values() if v == v)),
    })
    if why:
        out['realtime_unmeasured'] = '; '.join(why)
    return out


def run_bench(out: Path, *, quick: bool = False, repeat: int | None = None,
              smoke: bool = False, log: Callable[[str], None] = print) -> dict[str, Any]:
    """Every figure of this module's docstring, measured into ``out`` (one folder per
    round); ``quick``: short runs, one round unless ``repeat``; ``smoke``: a check of the
    command, not a benchmark (one 1 s composed lockstep run, a realtime run too short for
    its window, a short batch run). Figures that could not be measured are ``None``."""
    dur = 2.0 if quick else 6.0
    if repeat is None:
        repeat = 1 if quick else 3
    if repeat < 1:
        raise ValueError(f'repeat must be at least 1, got {repeat}')
    fig: dict[str, Any] = {'machine': {'cores': os.cpu_count(), 'load_avg': os.getloadavg()}}
    if smoke:
        fig['smoke'] = True
        fig['lockstep_rtf_composed_500hz'] = lockstep_rtf('composed', 500.0, 1.0, out)
        fig.update(realtime_figures(2.0, out, window=8.0))
        from fd_bringup.batch.engine import bench_batch  # noqa: PLC0415 (batch engine: numba+scipy, +0.9 s on fdsim bench --help)
        fig.update(bench_batch(seconds=0.2, repeats=1))
        return fig
    # the lockstep figures: ``repeat`` rounds, each running every configuration once (so a
    # slow spell of the machine spreads over all of them), the floor just before each
    # per-node 1 kHz run; the median of the rounds is the figure, the rounds are kept
    runs: dict[str, list[float]] = {}
    of_floor: list[float] = []
    of_gfloor: list[float] = []    # the same run against the floor of the whole graph exchange

    def keep(fl: dict[str, Any]) -> dict[str, Any]:
        """A floor's figures into the rounds (numbers) or the record (an error)."""
        for k, v in fl.items():
            if isinstance(v, float):
                runs.setdefault(k, []).append(v)
            else:
                fig[k] = v
        return fl
    of_unrec: list[float] = []     # recorded / unrecorded per-node 500 Hz, same round
    of_sub: list[float] = []       # the same with the subscribing recorder
    for r in range(repeat):
        for pm in ('composed', 'per-node'):
            for rate in (500.0, 1000.0):
                key = (f'lockstep_rtf_{pm.replace("-", "_")}_'
                       f'{"1khz" if rate == 1000 else "500hz"}')
                floor = gfloor = None
                if pm == 'per-node' and rate == 1000.0:
                    log(f'bench: [{r + 1}/{repeat}] lockstep floor (empty rclpy '
                        'processes, the per-node exchange) ...')
                    floor = keep(ipc_floor()).get('lockstep_floor_per_node_1khz')
                    log(f'bench: lockstep_floor_per_node_1khz = {floor}')
                    log(f'bench: [{r + 1}/{repeat}] lockstep floor of the whole graph '
                        'exchange (eight empty rclpy processes) ...')
                    gfloor = keep(ipc_floor(graph=True)).get(
                        'lockstep_floor_graph_exchange_1khz')
                    log(f'bench: lockstep_floor_graph_exchange_1khz = {gfloor}')
                log(f'bench: [{r + 1}/{repeat}] {key} ...')
                v = lockstep_rtf(pm, rate, dur, out / f'round{r + 1}')
                runs.setdefault(key, []).append(v)
                if floor:
                    of_floor.append(v / floor)
                if gfloor:
                    of_gfloor.append(v / gfloor)
                log(f'bench: {key} = {v:.2f}')
                if pm == 'per-node' and rate == 500.0:
                    # the main job's configuration, right after the same graph unrecorded
                    rkey = key + '_recorded'
                    log(f'bench: [{r + 1}/{repeat}] {rkey} ...')
                    st: dict[str, float] = {}
                    vr = lockstep_rtf(pm, rate, dur, out / f'round{r + 1}', record=True,
                                      stats=st)
                    runs.setdefault(rkey, []).append(vr)
                    if 'stop_s' in st:
                        runs.setdefault(rkey + '_stop_s', []).append(st['stop_s'])
                    of_unrec.append(vr / v if v else float('nan'))
                    log(f'bench: {rkey} = {vr:.2f}')
                    # the same recording through a recorder that subscribes (ros2 bag record's
                    # way; the default before the nodes captured)
                    skey = key + '_recorded_subscribed'
                    log(f'bench: [{r + 1}/{repeat}] {skey} ...')
                    vs = lockstep_rtf(pm, rate, dur, out / f'round{r + 1}', record=True,
                                      recording='subscribe')
                    runs.setdefault(skey, []).append(vs)
                    of_sub.append(vs / v if v else float('nan'))
                    log(f'bench: {skey} = {vs:.2f}')
    for k, vals in runs.items():
        fig[k] = float(np.median(vals))
        fig[f'{k}_rounds'] = vals
    if of_unrec:   # what the recorder costs the per-node graph, same round
        fig['lockstep_per_node_500hz_recorded_of_unrecorded'] = float(np.median(of_unrec))
        fig['lockstep_per_node_500hz_recorded_of_unrecorded_rounds'] = of_unrec
    if of_sub:
        fig['lockstep_per_node_500hz_recorded_subscribed_of_unrecorded'] = float(
            np.median(of_sub))
        fig['lockstep_per_node_500hz_recorded_subscribed_of_unrecorded_rounds'] = of_sub
    if of_floor:   # the per-node figure as a share of the floor measured just before it
        fig['lockstep_per_node_1khz_of_floor'] = float(np.median(of_floor))
        fig['lockstep_per_node_1khz_of_floor_rounds'] = of_floor
    if of_gfloor:
        fig['lockstep_per_node_1khz_of_graph_exchange_floor'] = float(np.median(of_gfloor))
        fig['lockstep_per_node_1khz_of_graph_exchange_floor_rounds'] = of_gfloor
    log('bench: realtime skeleton (seven empty timer-driven rclpy processes) ...')
    fig.update(ipc_floor(realtime=True))
    log(f'bench: realtime_floor_cpu_cores = '
        f'{fig.get("realtime_floor_cpu_cores", float("nan")):.2f}')
    # the realtime graphs: ``repeat`` rounds of the two per-node graphs (with and without the
    # QoS watchdog, interleaved, so that a slow spell of the machine loads both), the composed
    # one once; a figure's record is the round with the median CPU, the CPU of every round is
    # kept as ``<key>_rounds``
    rounds: dict[str, list[dict[str, Any]]] = {}
    configs = [('per-node', True, ''), ('per-node', False, '_age_watchdog')]
    for r in range(repeat):
        # once: the composed graph, and the per-node graph with the Foxglove live view
        # watched by a client showing the shipped layout (``_foxglove``)
        for pm, qw, suffix in configs + ([('composed', True, '_composed'),
                                          ('per-node', True, '_foxglove')] if r == 0 else []):
            foxglove = suffix == '_foxglove'
            log(f'bench: [{r + 1}/{repeat}] realtime, {pm}'
                f'{"" if qw else ", qos_watchdog:=false"}'
                f'{", Foxglove live view watched" if foxglove else ""} ...')
            rounds.setdefault(suffix, []).append(realtime_figures(
                dur + 16.0, out / f'round{r + 1}' / (f'qos_watchdog-{str(qw).lower()}'
                                                     + ('-foxglove' if foxglove else '')),
                process_model=pm, qos_watchdog=qw, foxglove=foxglove))
    for suffix, rts in rounds.items():
        cpus = [rt['realtime_cpu_cores'] for rt in rts]
        measured = [i for i, c in enumerate(cpus) if c is not None]
        pick = sorted(measured, key=lambda i: cpus[i])[len(measured) // 2] if measured else 0
        rt = dict(rts[pick])
        if suffix == '_composed':   # one process: its CPU is the graph's, not split per node
            rt.pop('realtime_cpu_per_node', None)
        fig.update({f'{k}{suffix}': v for k, v in rt.items()})
        fig[f'realtime_cpu_cores{suffix}_rounds'] = cpus
    log('bench: batch engine ...')
    try:
        from fd_bringup.batch.engine import bench_batch  # noqa: PLC0415 (batch engine: numba+scipy, +0.9 s on fdsim bench --help)
        fig.update(bench_batch())
    except ImportError as e:  # pragma: no cover
        log(f'bench: batch engine not available ({e})')
    return fig


def write_figures(fig: dict[str, Any], out: Path) -> Path:
    """Write ``out/bench.json`` (the machine's load at the end and the date added)."""
    fig['machine']['load_avg_end'] = os.getloadavg()
    fig['machine']['date'] = time.strftime('%Y-%m-%d %H:%M')
    out.mkdir(parents=True, exist_ok=True)
    path = out / 'bench.json'
    path.write_text(json.dumps(fig, indent=1, default=float))
    return path
