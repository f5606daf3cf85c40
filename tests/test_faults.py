"""Watchdogs, safe states, fault injection, kill/restart, the fault relay and fail-closed
security, with real node processes.

No wall-clock upper bound is asserted here (shared 2-core machines): the tests check what
happens and in which order (never before the deadline, the cause named, the recovery's
commands counted). The timing criteria (deadline + one period, rejoin within 2 s) are
measured over many trials by ``ros2_ws/fdsim reliability`` / ``scripts/watchdog_trials.py``.
"""

from __future__ import annotations

import json
import os
import time
from pathlib import Path

import pytest
import yaml
from fd_bringup.faults.injector import run_with_faults
from fd_bringup.faults.reliability import stale_command_trials
from fd_bringup.faults.schedule import FaultError, parse_faults
from fd_bringup.probe import set_parameters
from fd_bringup.scenario import load_scenario, scenario_dir
from fd_common.qos import QOS_STREAM, watched_qos

from fd_bringup import procs
from fd_msgs.msg import ValveCommand

pytestmark = pytest.mark.graph


def test_stale_commands_give_the_safe_state_then_recover(domain, tmp_path: Path):
    """A drive fed at 100 Hz: when the commands stop it vents (-rated current) no earlier
    than the QoS deadline, names the cause (deadline / liveliness), and after
    ``recover_count`` (5) fresh commands it leaves the safe state; three times."""
    r = stale_command_trials(3, domain=domain, log_dir=tmp_path)
    assert r['trials'] == 3
    for t in r['per_trial']:
        assert 'latency' in t, t
        assert t['safe_current'] < 0, t                       # vent position
        # never before the deadline: the drive's newest command was at least stale_timeout
        # old when it vented (its own age at detection, within the few ms between DDS's
        # reception, which times the QoS deadline, and the node's callback; the time since
        # this process sent its last command is the same unless it reached the drive late)
        age = t.get('age_at_detection')
        assert t['latency'] >= 0.99 * r['stale_timeout'] or (
            age is not None and age == age and age >= 0.95 * r['stale_timeout']), t
        # how soon it vents is a timing figure, measured by `fdsim reliability` and
        # scripts/watchdog_trials.py on a quiet machine, not asserted here
        assert t['detected_by'] in ('QoS deadline missed', 'publisher liveliness lost') or \
            t['detected_by'].startswith('older than'), t
        # the drive names the first and the last command of the fresh run that ended its
        # stale spell: exactly recover_count commands, however late the machine delivered
        # them
        assert t['recovery_commands'] == 5, t


def test_stale_commands_with_the_age_check_only(domain, tmp_path: Path):
    """``qos_watchdog:=false``: the drive watches its commands by their age alone (no QoS
    deadline or liveliness); the bound and the recovery are the same."""
    r = stale_command_trials(2, domain=domain, log_dir=tmp_path, qos_watchdog=False)
    assert r['trials'] == 2
    for t in r['per_trial']:
        assert 'latency' in t, t
        # never before the timeout by the drive's own clock (see the test above)
        age = t.get('age_at_detection')
        assert t['latency'] >= 0.99 * r['stale_timeout'] or (
            age is not None and age == age and age >= 0.95 * r['stale_timeout']), t
        assert t['detected_by'].startswith('older than'), t
        # the drive names the first and the last command of the fresh run that ended its
        # stale spell: exactly recover_count commands, however late the machine delivered
        # them
        assert t['recovery_commands'] == 5, t


def test_qos_watchdog_decides_which_publishers_a_drive_accepts(launch, probe):
    """A realtime drive with ``qos_watchdog:=false`` takes commands of the plain stream QoS
    (its age check is the watchdog); with ``qos_watchdog:=true`` (the default) it requests
    the deadline and liveliness, does not connect to such a publisher and reports the
    incompatible QoS as an ERROR."""
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
    for ns, on in (('qa', 'false'), ('qb', 'true')):
        launch(f'/{ns}/drive', 'fd_drive', 'drive', [
            '-p', 'time_mode:=realtime', '-p', f'qos_watchdog:={on}',
            '-r', f'__ns:=/{ns}', '-r', '__node:=drive'])
    diags = probe.subscribe(DiagnosticArray, '/diagnostics')
    pubs = {ns: probe.node.create_publisher(ValveCommand, f'/{ns}/valve_current', QOS_STREAM)
            for ns in ('qa', 'qb')}

    def incompatible() -> bool:
        return any(st.name.startswith('/qb/drive') and st.level == DiagnosticStatus.ERROR
                   and 'incompatible QoS' in st.message for _, a in diags for st in a.status)
    assert probe.spin_until(lambda: pubs['qa'].get_subscription_count() > 0
                            and incompatible(), 60.0)
    probe.spin_for(1.0)
    assert pubs['qa'].get_subscription_count() == 1
    assert pubs['qb'].get_subscription_count() == 0


def _fault_scenario(tmp_path: Path) -> Path:
    """The shipped random-road scenario plus a fault schedule in its fdsim section."""
    data = yaml.safe_load((scenario_dir() / 'full_car_random_50.yaml').read_text())
    data['fdsim']['parameters'] = str(scenario_dir() / data['fdsim']['parameters'])
    # the first faults come 3 s after the start: on a loaded machine the nodes are still
    # starting up (imports, compiled kernels) at 1 s, and a start-up staleness would be taken
    # for the fault's detection
    data['fdsim']['faults'] = [
        {'at': 3.0, 'node': '/plant', 'set': {'fault.ws_dropout': [0, 1, 0, 0]},
         'duration': 0.5},
        {'at': 3.0, 'topic': '/fl/valve_current', 'drop_rate': 1.0, 'duration': 0.5},
        {'at': 4.5, 'kill': '/rr/drive', 'restart_after': 1.0},
    ]
    p = tmp_path / 'faulty.yaml'
    p.write_text(yaml.safe_dump(data))
    return p


def test_yaml_fault_schedule_kill_restart_dropout_and_drop(domain, tmp_path: Path):
    """Realtime graph with faults from the scenario YAML: a working-space dropout (the
    controller zeroes that corner), all /fl/valve_current messages dropped by the relay (the
    fl drive reports and vents), and /rr/drive SIGKILLed mid-run (the plant reports the stale
    corner and applies 0 N there; the restarted drive rejoins). The run itself completes."""
    # 30 s: the drive killed at 4.5 s restarts at 5.5 s; on a loaded 2-core machine (this
    # graph and its observer use both cores) the start-up of the new process alone took up
    # to 12 s, so the rejoin is asserted from the moment the restarted node is up (its first
    # log record) and the run leaves twice that for it; the strict 2 s rejoin criterion on
    # an unloaded machine is checked by scripts/watchdog_trials.py and `fdsim reliability`
    scn = load_scenario(str(_fault_scenario(tmp_path)), duration=30.0, mode='realtime')
    res, rep = run_with_faults(scn, mode='realtime', out_dir=tmp_path / 'run', domain=domain,
                               log=lambda s: None, print_table=False)
    assert res.wall_time >= 6.0
    assert json.loads((tmp_path / 'run' / 'faults.json').read_text())['faults']
    assert not rep['errors'], rep['errors']
    drop, relay, kill = rep['faults']
    assert drop['result'] == 'applied' and drop['detected_by'] == 'working_space flagged invalid'
    assert drop['safe'] is not None and drop['cleared'] is not None
    assert relay['result'] == 'applied' and relay['detected'] is not None
    assert '/fl/drive: command' in relay['detected_by'] or relay['detected_by'] == \
        'drive_state safe_state'
    assert relay['safe_by'].startswith('drive(s) in the safe state')
    assert kill['result'].startswith('killed')
    # the plant reports the stale corner twice, on /diagnostics and in plant/state: either
    # may reach the observer first
    assert ('/plant: rr_friction' in kill['detected_by']
            or kill['detected_by'] == 'plant/state friction_stale[rr]'), kill
    assert kill['safe_by'] == 'plant applies 0 N at rr'
    # detected after the kill, and the restarted drive rejoined; how soon either happens is
    # a timing figure (`fdsim reliability`: within 2 s on a quiet machine), not asserted here
    assert kill['detection_latency'] > 0, kill
    assert kill['up'] is not None and kill['rejoined'] is not None, kill
    assert kill['rejoin_after_up'] is not None, kill
    print(f'kill: detect {kill["detection_latency"]:.3f} s, safe {kill["safe_latency"]:.3f} s,'
          f' rejoin {kill["rejoin_latency"]:.3f} s (start-up {kill["startup_latency"]:.3f} s)')


BAD_SCHEDULES = [
    ('not a list', {'at': 1}, 'expected a list'),
    ('not a mapping', [3], 'expected a mapping'),
    ('no kind', [{'at': 1.0}], 'exactly one of'),
    ('two kinds', [{'at': 1.0, 'kill': '/rr/drive', 'topic': '/rr/valve_current'}],
     'exactly one of'),
    ('no time', [{'kill': '/rr/drive'}], 'at (time'),
    ('NaN time', [{'at': float('nan'), 'kill': '/rr/drive'}], 'at: nan'),
    ('after the end', [{'at': 99.0, 'kill': '/rr/drive'}], 'after the end'),
    ('unknown node', [{'at': 1.0, 'kill': '/rear/drive'}], 'not a node'),
    ('unknown key', [{'at': 1.0, 'kill': '/rr/drive', 'restart': 1}], 'unknown key'),
    ('unknown parameter', [{'at': 1.0, 'node': '/plant', 'set': {'fault.ws_melt': [1]}}],
     'unknown parameter'),
    ('bad value', [{'at': 1.0, 'node': '/plant', 'set': {'fault.ws_bias': [0, 0, 0, 5]}}],
     'above the maximum'),
    ('read-only (schema)', [{'at': 1.0, 'node': '/plant', 'set': {'model': 'one_dof'}}],
     'read-only'),
    ('read-only (safety)', [{'at': 1.0, 'node': '/rr/drive', 'set': {'rated_current': 2.0}}],
     'read-only'),
    ('read-only (watchdog)', [{'at': 1.0, 'node': '/controller',
                               'set': {'stale_timeout': 10.0}}], 'read-only'),
    ('empty set', [{'at': 1.0, 'node': '/plant', 'set': {}}], 'non-empty'),
    ('unknown topic', [{'at': 1.0, 'topic': '/rr/torque', 'drop_rate': 0.5}], 'relayable'),
    ('drop rate > 1', [{'at': 1.0, 'topic': '/rr/valve_current', 'drop_rate': 2}],
     'drop_rate'),
    ('negative latency', [{'at': 1.0, 'topic': '/rr/valve_current', 'latency': -1}],
     'latency'),
]


def test_a_graph_that_comes_partly_up_is_named_not_waited_out(monkeypatch):
    """The realtime readiness wait gives up once no stream has turned fresh for
    ``STUCK_FACTOR * ready_timeout`` while others are, naming the ones that never came (a
    drive whose command subscription never matched), instead of waiting its whole limit."""
    from fd_bringup.faults.injector import FaultInjector

    class Mon:
        t0 = 0.0
        sim = 0.0

        def level(self, name):
            return 2 if name == '/fr/drive: command' else 0

    class Alive:
        pid = 1

        def poll(self):
            return None

    # the processes keep using CPU: start-up is advancing, only the match never completes
    monkeypatch.setattr(procs, 'cpu_seconds', lambda pid: time.monotonic())
    inj = object.__new__(FaultInjector)
    inj.monitor, inj.mode, inj.ready_timeout, inj.faults = Mon(), 'realtime', 0.05, []
    t0 = time.monotonic()
    with pytest.raises(FaultError, match=r'partly up: /fr/drive: command never fresh'):
        inj._wait_ready({'/fr/drive': Alive()})
    # bounded by the stuck rule, far inside READY_LIMIT_FACTOR * ready_timeout; no timing
    # is asserted beyond that it ended
    assert time.monotonic() - t0 >= FaultInjector.STUCK_FACTOR * inj.ready_timeout


@pytest.mark.parametrize('label,raw,needle', BAD_SCHEDULES, ids=[b[0] for b in BAD_SCHEDULES])
def test_bad_fault_schedules_are_one_line_errors(label, raw, needle):
    scn = load_scenario('full_car_random_50', duration=10.0, mode='realtime')
    with pytest.raises(FaultError) as ei:
        parse_faults(raw, scn, mode='realtime')
    msg = str(ei.value)
    assert needle in msg and '\n' not in msg, msg


def test_lockstep_refuses_kill_and_topic_faults():
    scn = load_scenario('full_car_random_50', duration=10.0)
    for raw in ([{'at': 1.0, 'kill': '/rr/drive'}],
                [{'at': 1.0, 'topic': '/rr/valve_current', 'drop_rate': 0.1}]):
        with pytest.raises(FaultError, match='realtime'):
            parse_faults(raw, scn, mode='lockstep')
    ok = parse_faults([{'at': 1.0, 'node': 'plant', 'set': {'fault': {'ws_freeze':
                                                                       [0, 0, 0, 1]}}}],
                      scn, mode='lockstep')
    assert ok[0].target == '/plant' and ok[0].values == {'fault.ws_freeze': (0., 0., 0., 1.)}


def test_relay_drops_and_delays_and_is_set_at_runtime(launch, probe):
    """The relay forwards everything by default, drops about drop_rate of the messages and
    delays each by at least ``latency``; both change at runtime through parameters."""
    launch('/fault_relay', 'fd_bringup', 'fault_relay', [
        '-p', 'input:=/t/in', '-p', 'output:=/t/out', '-p', 'time_mode:=realtime',
        '-p', 'msg_type:=fd_msgs/msg/ValveCommand', '-r', '__node:=fault_relay'])
    box = probe.subscribe(ValveCommand, '/t/out', watched_qos(0.05, 0.05))
    pub = probe.node.create_publisher(ValveCommand, '/t/in', QOS_STREAM)
    sub = probe.subs['/t/out']
    assert probe.spin_until(lambda: pub.get_subscription_count() > 0
                            and sub.get_publisher_count() > 0, 30.0)
    # the probe matching the relay's writer does not mean the writer has matched the probe
    # (a VOLATILE writer drops what it publishes before): first one message all the way
    warm = 90_000

    def through() -> bool:
        pub.publish(ValveCommand(step=warm, current=0.1))
        probe.spin_for(0.05)
        return any(m.step == warm for _, m in box)
    assert probe.spin_until(through, 30.0)
    probe.spin_for(0.2)
    del box[:]

    def burst(n: int, start: int) -> list[float]:
        sent = []
        for k in range(n):
            pub.publish(ValveCommand(step=start + k, current=0.1))
            sent.append(time.monotonic())
            probe.spin_for(0.002)
        probe.spin_for(0.5)
        return sent

    burst(100, 0)
    # a loaded machine may lag; a late warm-up message is not one of the burst
    probe.spin_until(lambda: len([1 for _, m in box if m.step != warm]) >= 100, 20.0)
    first = [m.step for _, m in box if m.step != warm]
    assert sorted(first) == list(range(100))
    res = set_parameters(probe, '/fault_relay', {'drop_rate': 0.5, 'latency': 0.1})
    assert all(r.successful for r in res)
    n0 = len(box)
    sent = burst(200, 1000)
    probe.spin_for(1.0)                                    # the delayed tail
    got = box[n0:]
    assert 40 <= len(got) <= 160, len(got)                 # ~100 of 200
    steps = [m.step for _, m in got]
    assert steps == sorted(steps)                          # never reordered
    for t_rx, m in got:
        assert t_rx - sent[m.step - 1000] >= 0.095         # delayed by >= latency
    bad = set_parameters(probe, '/fault_relay', {'drop_rate': 1.5})
    assert not bad[0].successful and '\n' not in bad[0].reason


SECURE_ENVS = [
    ('no keystore', {'ROS_SECURITY_ENABLE': 'true'}, 'ROS_SECURITY_KEYSTORE'),
    ('odd spelling', {'ROS_SECURITY_ENABLE': 'TRUE'}, "exact value 'true'"),
    ('permissive', {'ROS_SECURITY_ENABLE': 'true', 'ROS_SECURITY_STRATEGY': 'Permissive',
                    'ROS_SECURITY_KEYSTORE': '@KS'}, 'Enforce'),
    ('keystore, no DDS-Security', {'ROS_SECURITY_ENABLE': 'true',
                                   'ROS_SECURITY_KEYSTORE': '@KS',
                                   'ROS_SECURITY_ENCLAVE_OVERRIDE': '/fd'},
     'cannot provide DDS-Security'),
]


def _keystore(tmp_path: Path) -> Path:
    """A keystore layout with placeholder files (enough for rcl to try to enable security)."""
    ks = tmp_path / 'keystore'
    enc = ks / 'enclaves' / 'fd'
    enc.mkdir(parents=True)
    for f in ('identity_ca.cert.pem', 'cert.pem', 'key.pem', 'permissions_ca.cert.pem',
              'governance.p7s', 'permissions.p7s'):
        (enc / f).write_text('placeholder\n')
    return ks


def _wait(p: procs.NodeProcess, limit: float = 60.0) -> int | None:
    end = time.monotonic() + limit
    while p.alive() and time.monotonic() < end:
        time.sleep(0.05)
    return p.poll()


@pytest.mark.parametrize('label,extra,needle', SECURE_ENVS, ids=[s[0] for s in SECURE_ENVS])
def test_security_requested_fails_closed(label, extra, needle, domain, tmp_path: Path):
    """A node never runs unsecured when security is asked for: it exits 2 with one line."""
    ks = _keystore(tmp_path)
    env = procs.ros_env(domain)
    env.update({k: v.replace('@KS', str(ks)) for k, v in extra.items()})
    p = procs.NodeProcess('road', 'fd_road', 'road', ['-p', 'time_mode:=realtime'], env=env,
                          log_dir=tmp_path / 'logs').start()
    try:
        assert _wait(p) == 2
    finally:
        p.stop(timeout=3.0)
    text = p.log_text()
    assert 'Traceback' not in text
    err = [ln for ln in text.splitlines() if ln.startswith('error:')]
    assert len(err) == 1 and needle in err[0] and 'security' in err[0], text
    assert 'road: 500 Hz' not in text and 'road: zero' not in text   # no node came up


def test_composed_and_bringup_fail_closed(domain, tmp_path: Path, monkeypatch):
    ks = _keystore(tmp_path)
    env = procs.ros_env(domain)
    env.update(ROS_SECURITY_ENABLE='true', ROS_SECURITY_KEYSTORE=str(ks),
               ROS_SECURITY_ENCLAVE_OVERRIDE='/fd')
    (tmp_path / 'g.json').write_text(json.dumps({'nodes': {}}))
    p = procs.NodeProcess('composed', 'fd_bringup', 'composed', env=env,
                          log_dir=tmp_path / 'logs',
                          extra_args=['--graph-json', str(tmp_path / 'g.json')]).start()
    try:
        assert _wait(p) == 2
    finally:
        p.stop(timeout=3.0)
    err = [ln for ln in p.log_text().splitlines() if ln.startswith('error:')]
    assert len(err) == 1 and 'cannot provide DDS-Security' in err[0], p.log_text()
    # the bring-up refuses before any process starts
    from fd_bringup.graph import run_graph
    from fd_common.security import SecurityError

    from fd_common import security
    monkeypatch.setattr(security, '_security_ok', False)
    for k in ('ROS_SECURITY_ENABLE', 'ROS_SECURITY_KEYSTORE', 'ROS_SECURITY_ENCLAVE_OVERRIDE'):
        monkeypatch.setenv(k, env[k])
    monkeypatch.delenv('ROS_SECURITY_STRATEGY', raising=False)
    scn = load_scenario('full_car_random_50', duration=1.0)
    with pytest.raises(SecurityError) as ei:
        run_graph(scn, out_dir=tmp_path / 'run', domain=domain)
    assert 'DDS-Security' in str(ei.value) and '\n' not in str(ei.value)
    assert not (tmp_path / 'run' / 'logs').exists()


@pytest.mark.slow
def test_lockstep_parameter_fault_lands_near_its_sim_time(domain, tmp_path: Path):
    """Lockstep: a parameter fault is applied through the service when /clock has passed
    ``at``; the report gives the sim-time window of the call (approximate by design)."""
    scn = load_scenario('full_car_random_50', duration=3.0)
    faults = [{'at': 1.0, 'node': '/plant', 'set': {'fault.ws_dropout': [1, 0, 0, 0]}}]
    _, rep = run_with_faults(scn, faults, mode='lockstep', out_dir=tmp_path / 'ls',
                             domain=domain, log=lambda s: None, print_table=False)
    f = rep['faults'][0]
    lo, hi = f['injected_sim']
    assert 1.0 <= lo <= hi < 3.0
    assert f['detected'] is not None and f['detected'] >= lo


def test_lockstep_runtime_switch_to_a_law_with_more_inputs(domain, tmp_path: Path):
    """Lockstep, per-node: switching the controller at runtime to a law that needs
    ``plant/state`` (which the plant only publishes while someone subscribes) neither
    deadlocks nor drops a sample: the controller keeps its law until the state flows."""
    from fd_bringup.probe import BackgroundProbe, observer_qos

    from fd_msgs.msg import ControllerStatus
    scn = load_scenario('full_car_random_50', duration=3.0)
    assert scn.nodes['/controller']['law'] == 'multivariable'
    bp = BackgroundProbe(domain, {}, lockstep=True)
    box = bp.probe.subscribe(ControllerStatus, 'controller/status', observer_qos(True))
    faults = [{'at': 1.0, 'node': '/controller', 'set': {'law': 'skyhook_on_off'}}]
    try:
        run_with_faults(scn, faults, mode='lockstep', out_dir=tmp_path / 'sw', domain=domain,
                        log=lambda s: None, print_table=False,
                        ready_extra='controller/status:1:1')
        time.sleep(0.5)
    finally:
        bp.close()
    laws = {int(m.step): m.law for _, m in box if m.step <= 1500}
    steps = sorted(laws)
    assert steps == list(range(0, steps[-1] + 1, 5))          # every sample, none lost
    assert steps[-1] >= 1400
    switched = [k for k in steps if laws[k] == 'skyhook_on_off']
    assert switched and switched[0] >= 500                    # not before the change (1 s)
    assert all(laws[k] == 'multivariable' for k in steps if k < switched[0])
    assert all(laws[k] == 'skyhook_on_off' for k in steps if k >= switched[0])


def _has_cap_sys_nice() -> bool:
    with open('/proc/self/status') as f:
        eff = next(ln.split()[1] for ln in f if ln.startswith('CapEff:'))
    return bool(int(eff, 16) >> 23 & 1)      # CAP_SYS_NICE = 23


def _nice_values(pid: int) -> tuple[str, set[int]]:
    with open(f'/proc/{pid}/autogroup') as f:
        group = f.read().split()[-1]
    threads = set()
    for tid in os.listdir(f'/proc/{pid}/task'):
        try:
            threads.add(os.getpriority(os.PRIO_PROCESS, int(tid)))
        except OSError:
            pass
    return group, threads


@pytest.mark.skipif(not os.path.exists('/proc/self/autogroup'), reason='Linux autogroup')
def test_boosted_restart_returns_to_normal_priority_once_up(domain, tmp_path: Path):
    """A node started with the start-up boost (how the fault injector restarts a killed
    node into a busy graph) runs its start-up at STARTUP_NICE and drops the boost itself once
    it is up: its autogroup back at nice 0, every thread at the launcher's nice value."""
    # FD_REALTIME_NICE=0: the realtime priority a realtime node takes once it is up is left
    # out here (test_sched), so that what is seen is the boost dropped
    p = procs.NodeProcess('/rr/drive', 'fd_drive', 'drive',
                          ['-r', '__ns:=/rr', '-p', 'time_mode:=realtime'],
                          env=dict(procs.ros_env(domain), FD_REALTIME_NICE='0'),
                          log_dir=tmp_path / 'logs')
    p.start(boost=True)
    try:
        if _has_cap_sys_nice():   # the boost is set before the exec returns
            assert _nice_values(p.pid)[0] == str(procs.STARTUP_NICE), _nice_values(p.pid)
        end = time.monotonic() + 60
        while 'drive /rr' not in p.log_text() and time.monotonic() < end and p.alive():
            time.sleep(0.05)
        assert 'drive /rr' in p.log_text(), p.log_text()[-2000:]
        mine = os.getpriority(os.PRIO_PROCESS, 0)
        end = time.monotonic() + 10
        while _nice_values(p.pid) != ('0', {mine}) and time.monotonic() < end:
            time.sleep(0.05)
        assert _nice_values(p.pid) == ('0', {mine}), _nice_values(p.pid)
    finally:
        p.stop(timeout=5.0)
