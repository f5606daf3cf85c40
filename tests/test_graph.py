"""The whole graph as real processes: bring-up, lockstep, realtime, failures."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from fd_bringup.graph import GraphError, run_graph
from fd_bringup.probe import BackgroundProbe
from fd_bringup.scenario import load_scenario
from fd_common.corners import CORNERS

from fd_bringup import procs
from fd_msgs.msg import ValveCommand, VehicleState, WorkingSpace

pytestmark = pytest.mark.graph


def _procs_mentioning(text: str) -> list[int]:
    out = []
    for pid in os.listdir('/proc'):
        if not pid.isdigit():
            continue
        try:
            with open(f'/proc/{pid}/cmdline', 'rb') as f:
                if text.encode() in f.read():
                    out.append(int(pid))
        except OSError:
            continue
    return out


def test_lockstep_per_node_runs_and_leaves_nothing(domain, tmp_path: Path):
    scn = load_scenario('full_car_random_50', duration=5.0)
    bp = BackgroundProbe(domain, {'plant/state': VehicleState,
                                  '/rr/valve_current': ValveCommand}, lockstep=True)
    try:
        res = run_graph(scn, mode='lockstep', process_model='per-node', out_dir=tmp_path / 'r',
                        domain=domain, ready_extra='plant/state:1:1,/rr/valve_current:1:1')
        time.sleep(0.5)
    finally:
        bp.close()
    assert res.sim_time == 5.0
    # every node stopped cleanly, and the master's own summary gave the run's wall time
    assert res.failures == []
    assert res.lockstep_wall is not None and res.lockstep_wall > 0.0
    states = [m for _, m in bp.boxes['plant/state']]
    steps = sorted({int(m.step) for m in states})
    assert steps[-1] >= 2500 and steps[:3] == [0, 1, 2]
    cmds = [m for _, m in bp.boxes['/rr/valve_current']]
    assert {int(m.step) % 5 for m in cmds} == {0}     # 100 Hz controller on a 500 Hz graph
    assert _procs_mentioning(str(tmp_path / 'r')) == []


def test_lockstep_starts_once_dds_has_matched_every_endpoint(domain, tmp_path: Path):
    """The graph's counts run ahead of DDS matching: the master also waits for every node's
    report of its DDS-matched peers (fd_common.lockstep.matching_missing)."""
    from diagnostic_msgs.msg import DiagnosticStatus
    from fd_bringup.master import parse_ready
    from fd_common.lockstep import decode_matching, matching_missing
    from fd_common.qos import MATCHING_TOPIC, QOS_MATCHING_SUB

    scn = load_scenario('full_car_random_50', duration=1.0)
    bp = BackgroundProbe(domain, {}, lockstep=True)
    # the reports are latched: a late observer gets each node's latest one
    box = bp.probe.subscribe(DiagnosticStatus, MATCHING_TOPIC, QOS_MATCHING_SUB)
    try:
        # a recorder that subscribes (a captured run has no recorder subscriptions)
        run_graph(scn, mode='lockstep', process_model='per-node', out_dir=tmp_path / 'r',
                  domain=domain, record={'output': str(tmp_path / 'bag'),
                                         'capture': 'subscribe'})
        time.sleep(0.5)
    finally:
        bp.close()
    graph = json.loads((tmp_path / 'r' / 'graph.json').read_text())
    mp = graph['nodes']['/lockstep_master']['params']
    nodes = mp['ready_nodes'].split(',')
    assert set(nodes) == set(graph['nodes']) - {'/lockstep_master'}
    assert '/recorder' in nodes
    ready = parse_ready(mp['ready_topics'])
    reports = {}
    for _, m in box:     # in order: the last report of a node wins
        reports[m.name] = decode_matching((kv.key, kv.value) for kv in m.values)
    # a node reports until its sim time moves: its last report is the state the master
    # started on (or a later, more complete one), and it met the master's condition
    assert matching_missing(ready, reports, nodes) == []
    assert ('pub', '/rr/damper_motion', 2) in reports['/plant']      # the drive, the recorder
    assert ('sub', '/rr/valve_current', 1) in reports['/rr/drive']


def test_lockstep_master_also_waits_for_the_fd_nodes_the_graph_shows(domain, tmp_path: Path):
    """A graph brought up by hand has no ready_nodes list: the master waits for the matching
    reports of every fd node it sees on the listed topics."""
    scn = load_scenario('full_car_random_50', duration=0.5)
    run_graph(scn, mode='lockstep', process_model='per-node', out_dir=tmp_path / 'a',
              domain=domain, extra_ros_args={'/lockstep_master': ['-p', 'ready_nodes:=/road']})
    log = (tmp_path / 'a' / 'logs' / 'lockstep_master.log').read_text()
    assert 'graph ready (DDS matching of 7 nodes)' in log, log[-2000:]


def test_lockstep_master_names_a_node_that_never_reports(domain, tmp_path: Path):
    scn = load_scenario('full_car_random_50', duration=1.0)
    with pytest.raises(GraphError) as ei:
        run_graph(scn, mode='lockstep', process_model='per-node', out_dir=tmp_path / 'g',
                  domain=domain, extra_ros_args={'/lockstep_master': [
                      '-p', 'ready_nodes:=/road,/ghost', '-p', 'ready_timeout:=4.0']})
    assert '/ghost: no matching report' in str(ei.value)
    time.sleep(0.5)
    assert _procs_mentioning(str(tmp_path / 'g')) == []


def test_a_stalled_lockstep_run_ends_with_an_error_naming_the_step(domain, tmp_path: Path):
    """A hung drive (SIGSTOP) stops the barrier: the master reports the stall after
    stall_timeout instead of the run waiting for the bring-up's wall-clock limit."""
    import signal
    scn = load_scenario('full_car_random_50', duration=600.0)
    bp = BackgroundProbe(domain, {'plant/working_space': WorkingSpace}, lockstep=True)

    def freezer(running):
        def later():
            # freeze the drive once the run is under way (the plant has stepped), however
            # long start-up took; give up only if the graph has ended
            box = bp.boxes['plant/working_space']
            while running['/lockstep_master'].poll() is None:
                if box and box[-1][1].step >= 500:
                    running['/rr/drive'].signal(signal.SIGSTOP)
                    break
                time.sleep(0.05)
            while running['/lockstep_master'].poll() is None:
                time.sleep(0.1)
            running['/rr/drive'].signal(signal.SIGCONT)
        threading.Thread(target=later, daemon=True).start()

    try:
        with pytest.raises(GraphError) as ei:
            run_graph(scn, mode='lockstep', process_model='per-node', out_dir=tmp_path / 's',
                      domain=domain, on_started=freezer,
                      extra_ros_args={'/lockstep_master': ['-p', 'stall_timeout:=3.0']})
    finally:
        bp.close()
    msg = str(ei.value)
    assert '/lockstep_master' in msg and 'stalled' in msg and 'the plant has published step' \
        in msg, msg
    time.sleep(0.5)
    assert _procs_mentioning(str(tmp_path / 's')) == []


def test_killing_a_node_stops_the_rest_and_names_it(domain, tmp_path: Path):
    scn = load_scenario('full_car_random_50', duration=60.0)

    def killer(running):
        def later():
            time.sleep(8.0)
            running['/rr/drive'].signal(9)
        threading.Thread(target=later, daemon=True).start()

    with pytest.raises(GraphError) as ei:
        run_graph(scn, mode='lockstep', process_model='per-node', out_dir=tmp_path / 'k',
                  domain=domain, on_started=killer)
    assert '/rr/drive' in str(ei.value) and 'died' in str(ei.value)
    time.sleep(0.5)
    assert _procs_mentioning(str(tmp_path / 'k')) == []


@pytest.mark.parametrize('process_model', ['per-node', 'composed'])
def test_realtime_rates_within_2_percent(domain, tmp_path: Path, process_model: str):
    """Every node holds its rate in realtime: measured by each node's own period counter
    (reported on /diagnostics once a second with the node's start and monotonic time), so
    an observer that falls behind on a loaded machine (it reads one message a second per
    node) cannot make a node look slow."""
    from diagnostic_msgs.msg import DiagnosticArray
    scn = load_scenario('full_car_random_50', duration=16.0, mode='realtime')
    bp = BackgroundProbe(domain, {'/diagnostics': DiagnosticArray}, lockstep=False)
    try:
        run_graph(scn, mode='realtime', process_model=process_model, out_dir=tmp_path / 'rt',
                  domain=domain)
    finally:
        bp.close()
    reports: dict[str, list[dict[str, float]]] = {}
    for _, arr in bp.boxes['/diagnostics']:
        for st in arr.status:
            if st.name.endswith(': realtime'):
                reports.setdefault(st.name[:-len(': realtime')], []).append(
                    {kv.key: float(kv.value) for kv in st.values})
    assert set(reports) >= set(scn.nodes), sorted(reports)
    for node in scn.nodes:
        want = float(scn.nodes[node]['rate'])
        # from the first report 3 s after the node's start (its start-up, when the first
        # periods wait for the process to finish building, is not the rate it holds) to the
        # last one: the periods served (not skipped)
        pts = [r for r in reports[node] if r['monotonic'] - r['start'] >= 3.0]
        assert len(pts) >= 2, ('too little of the run was observed', node, reports[node])
        a, b = pts[0], pts[-1]
        span = b['monotonic'] - a['monotonic']
        assert span >= 6.0, ('too little of the run was observed', node, span)

        def behind(r, want=want):
            return (r['monotonic'] - r['start']) * want - r['periods']
        served = (b['periods'] - b['skipped']) - (a['periods'] - a['skipped'])
        # periods it caught up on in the window belong to before it: not counted; periods it
        # fell further behind by are the shortfall they are
        rate = (served + min(0.0, behind(b) - behind(a))) / span
        assert abs(rate - want) <= 0.02 * want, (node, rate, want, a, b)


def test_currents_depend_on_working_spaces(domain, tmp_path: Path):
    """Controller, plant, four drives and road: currents on all four corners at 100 Hz that
    follow the multivariable balance logic of the measured working spaces."""
    from fd_msgs.msg import ControllerStatus
    scn = load_scenario('full_car_random_50', duration=3.0)
    topics = {f'/{c}/valve_current': ValveCommand for c in ('fl', 'fr', 'rl', 'rr')}
    topics['plant/working_space'] = WorkingSpace
    topics['controller/status'] = ControllerStatus
    bp = BackgroundProbe(domain, topics, lockstep=True)
    try:
        run_graph(scn, mode='lockstep', process_model='per-node', out_dir=tmp_path / 'c',
                  domain=domain, ready_extra='controller/status:1:1')
        time.sleep(0.3)
    finally:
        bp.close()
    ctrl = scn.nodes['/controller']
    k = np.array(ctrl['k_corner'])
    b_mv = ctrl['b_mv']
    ws = {int(m.step): np.array(m.x) for _, m in bp.boxes['plant/working_space']}
    status = {int(m.step): m for _, m in bp.boxes['controller/status']}
    assert len(status) >= 250 and all(s % 5 == 0 for s in status)
    for i, c in enumerate(('fl', 'fr', 'rl', 'rr')):
        cmds = {int(m.step): m for _, m in bp.boxes[f'/{c}/valve_current']}
        assert len(cmds) >= 250 and all(s % 5 == 0 for s in cmds)      # 100 Hz on 500 Hz
        currents = np.array([m.current for m in cmds.values()])
        assert np.ptp(currents) > 0.1
        n_on = 0
        for step, st in status.items():
            x, xd, fn = st.x[i], st.x_dot[i], st.normal_force_demand[i]
            if step in ws:
                assert x == ws[step][i]             # the controller used this step's sample
            if x * xd < 0:                          # quadrants 2 and 4: structure on
                n_on += 1
                cap = max(st.normal_force_demand)   # demands are capped at the drive's limit
                assert fn == pytest.approx(min(b_mv * k[i] * abs(x), max(cap, fn)), rel=1e-9)
            else:
                assert fn == 0.0
            if step in cmds:
                assert cmds[step].normal_force_demand == fn
        assert n_on > 20, c


def test_ipc_floor_exchanges_every_step(domain):
    """The lockstep floor of the bench (fd_bringup.perf.ipc_floor): a hub and two echo processes
    exchange the graph's motion/friction messages step by step and report what they did
    (a figure, so only that it ran and counted is asserted, never its speed)."""
    out = subprocess.run([sys.executable, '-m', 'fd_bringup.perf.ipc_floor', '--corners', '2',
                          '--steps', '200', '--json'], capture_output=True, text=True,
                         timeout=180, env=procs.ros_env(domain))
    assert out.returncode == 0, out.stderr[-2000:]
    res = json.loads(out.stdout.strip().splitlines()[-1])
    assert res['corners'] == 2 and res['steps'] == 200, res
    assert res['steps_per_s'] > 0 and res['hub_cpu_ms_per_step'] > 0, res
    assert 'TRANSIENT_LOCAL' in res['qos']


def test_ipc_floor_of_the_whole_graph_exchange_sends_the_graphs_pattern(domain):
    """The floor of the whole graph exchange (``ipc_floor --graph``): eight processes in the
    graph's places run the lockstep steps and publish, per exchange step, what the per-node
    lockstep graph publishes at 1 kHz with a 100 Hz controller (the road 1, the plant 4
    motions and a working space every 10th step, each drive 1, the controller 4 currents and
    the master one /clock tick every 10th step). A figure otherwise: its speed is not asserted."""
    out = subprocess.run([sys.executable, '-m', 'fd_bringup.perf.ipc_floor', '--graph',
                          '--steps', '300', '--json'], capture_output=True, text=True,
                         timeout=300, env=procs.ros_env(domain))
    assert out.returncode == 0, out.stderr[-2000:]
    res = json.loads(out.stdout.strip().splitlines()[-1])
    assert res['processes'] == 8 and res['steps'] == 300, res
    assert res['steps_per_s'] > 0 and res['cpu_ms_per_step'] > 0, res
    want = {'master': 0.1, 'road': 1.0, 'plant': 4.1, 'controller': 0.4,
            **{f'drive:{c}': 1.0 for c in CORNERS}}
    sent = res['sent_per_step']
    assert set(sent) == set(want), sent
    for role, n in want.items():
        # the steps run (400: 100 of warm-up) plus the road's look-ahead and the final step
        assert sent[role] == pytest.approx(n, rel=0.08), (role, sent)


def test_ipc_floor_realtime_skeleton_reports_every_role(domain):
    """The realtime skeleton of the bench runs its seven processes, reads their CPU and their
    achieved timer rates (figures: only that they were measured is asserted)."""
    out = subprocess.run([sys.executable, '-m', 'fd_bringup.perf.ipc_floor', '--realtime',
                          '--window', '1.0', '--json'], capture_output=True, text=True,
                         timeout=180, env=procs.ros_env(domain))
    assert out.returncode == 0, out.stderr[-2000:]
    res = json.loads(out.stdout.strip().splitlines()[-1])
    assert set(res['realtime_floor_cpu_per_role']) == {
        'road', 'plant', 'drive:fl', 'drive:fr', 'drive:rl', 'drive:rr', 'controller'}
    assert res['realtime_floor_cpu_cores'] > 0, res
    assert res['realtime_floor_min_rate_ratio'] > 0, res   # every role ticked
