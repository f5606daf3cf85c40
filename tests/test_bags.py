"""Recorder, replay and regression as real processes (multi-process ROS 2 tests).

* roundtrip: what the test publishes is what the bag holds (counts, stamps, payloads), also
  decoded by an independent MCAP reader (``mcap`` + ``mcap_ros2``);
* durability: SIGINT / SIGTERM lose nothing, SIGKILL at most the open segment
  (``scripts/bag_durability.py``; the 10-trial version is marked slow);
* a lockstep graph recording: complete, with its metadata, and the replay-driven regression
  reproduces its currents bit for bit (and fails when a gain differs);
* replay at rate 1 keeps the recorded median inter-message interval within 5 %.
"""

from __future__ import annotations

import importlib.util
import json
import random
import shutil
import time
from pathlib import Path

import numpy as np
import pytest
from fd_bringup.analysis.run_arrays import load_run_arrays
from fd_bringup.bag import bagio

from fd_bringup import procs

pytestmark = pytest.mark.graph

DURABILITY = procs.REPO / 'scripts' / 'bag_durability.py'


def _durability():
    spec = importlib.util.spec_from_file_location('bag_durability', DURABILITY)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _wait(pred, timeout: float, what: str, probe=None) -> None:
    deadline = time.monotonic() + timeout
    while not pred():
        if time.monotonic() > deadline:
            raise AssertionError(f'timeout waiting for {what}')
        if probe is not None:
            probe.spin_for(0.02)
        else:
            time.sleep(0.02)


# ----------------------------------------------------------------------------- roundtrip
def test_recorder_roundtrip_counts_stamps_payloads(launch, probe, tmp_path: Path) -> None:
    from fd_common.qos import QOS_LATCHED, stream_qos
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    from rclpy.serialization import serialize_message
    from std_msgs.msg import String, UInt64

    from fd_msgs.msg import FrictionForce, VehicleState, WorkingSpace

    bag = tmp_path / 'bag'
    meta = {'scenario': {'name': 'roundtrip', 'seed': 5}, 'nodes': {'/plant': {'params': {
        'model': 'full_car'}}}}
    import yaml
    pf = tmp_path / 'recorder.yaml'      # as the bring-up passes it: a parameters file
    pf.write_text(yaml.safe_dump({'/recorder': {'ros__parameters': {
        'output': str(bag), 'time_mode': 'lockstep', 'segment_duration': 0.3,
        'topics': 'plant/state,plant/working_space,/fl/friction_force,/custom/*',
        'metadata_json': json.dumps(meta)}}}))
    rec = launch('recorder', 'fd_bringup', 'recorder', ['--params-file', str(pf)])
    q = stream_qos(True)
    node = probe.node
    pubs = {'/plant/state': node.create_publisher(VehicleState, '/plant/state', q),
            '/plant/working_space': node.create_publisher(WorkingSpace, '/plant/working_space',
                                                          q),
            '/fl/friction_force': node.create_publisher(FrictionForce, '/fl/friction_force', q),
            '/custom/chatter': node.create_publisher(String, '/custom/chatter', QOS_LATCHED)}
    acks = probe.subscribe(UInt64, '/recorder/ack', q)
    metas = probe.subscribe(String, bagio.METADATA_TOPIC, QOS_LATCHED)
    _wait(lambda: all(p.get_subscription_count() >= 1 for p in pubs.values())
          or not rec.alive(), 30.0, 'the recorder subscriptions (incl. /custom/*)', probe)
    assert rec.alive(), rec.log_text()[-2000:]
    sent: dict[str, list[tuple[int, bytes]]] = {t: [] for t in pubs}
    rng = np.random.default_rng(3)
    n = 300
    for k in range(n):
        ns = k * 2_000_000
        st = VehicleState()
        st.step = k
        st.header.stamp.sec, st.header.stamp.nanosec = divmod(ns, 10**9)
        st.model = 'full_car'
        st.q = list(rng.normal(size=7))
        st.cg_acc = float(rng.normal())
        ws = WorkingSpace()
        ws.header = st.header
        ws.header.frame_id = 'x' * (k % 5)          # varying alignment before `step`
        ws.step = k
        ws.x = list(rng.normal(size=4))
        ff = FrictionForce()
        ff.header.stamp = st.header.stamp
        ff.header.frame_id = 'fl'
        ff.step = k
        ff.friction_force = float(rng.normal())
        ff.normal_force = float(abs(rng.normal()))
        for topic, m in (('/plant/state', st), ('/plant/working_space', ws),
                         ('/fl/friction_force', ff)):
            pubs[topic].publish(m)
            sent[topic].append((ns, serialize_message(m)))
        if k % 50 == 0:
            s = String(data=f'chatter {k}')
            pubs['/custom/chatter'].publish(s)
            sent['/custom/chatter'].append((-1, serialize_message(s)))
        if k % 20 == 0:
            probe.spin_for(0.002)
        time.sleep(0.001)
    _wait(lambda: bool(acks) and acks[-1][1].data == n - 1, 20.0, 'the last ack', probe)
    assert metas and json.loads(metas[0][1].data)['scenario']['name'] == 'roundtrip'
    rc = rec.stop(timeout=10.0)
    assert rc in (0, -2, 130), rec.log_text()[-2000:]

    from rclpy.serialization import deserialize_message
    classes = {'/plant/state': VehicleState, '/plant/working_space': WorkingSpace,
               '/fl/friction_force': FrictionForce, '/custom/chatter': String}
    got: dict[str, list[bagio.Record]] = {}
    for r in bagio.iterate(bag):
        got.setdefault(r.topic, []).append(r)
    for topic, items in sent.items():
        assert len(got[topic]) == len(items), topic
        if topic != '/custom/chatter':      # header stamps are the bag time in lockstep
            assert [r.timestamp for r in got[topic]] == [t for t, _ in items], topic
        # payloads: the wire CDR may differ from rmw_serialize in trailing padding only, so
        # compare what they decode to (rclpy message equality, every field)
        cls = type(deserialize_message(items[0][1], classes[topic]))
        want = sorted((deserialize_message(d, cls) for _, d in items), key=repr)
        have = sorted((deserialize_message(r.data, cls) for r in got[topic]), key=repr)
        assert have == want, topic
    # rotated into segments while it ran (0.3 s), merged into one file when it stopped
    assert bagio.resolve(bag).kind == 'bag' and len(list(bag.glob('*.mcap'))) == 1
    doc = bagio.read_run_metadata(bag)
    assert doc['seed'] == 5 and doc['git_rev'] and doc['mode'] == 'lockstep'
    assert doc['nodes']['/recorder']['params']['segment_duration'] == 0.3
    assert json.loads((bag / bagio.RUN_METADATA_FILE).read_text())['seed'] == 5
    assert json.loads(bagio.decode(got[bagio.METADATA_TOPIC][0]).data)['seed'] == 5

    # the same bag through an independent MCAP reader
    decoded: dict[str, list] = {}
    for f in sorted(bag.glob('*.mcap')):
        with open(f, 'rb') as fh:
            for _s, ch, msg, dec in make_reader(
                    fh, decoder_factories=[DecoderFactory()]).iter_decoded_messages():
                decoded.setdefault(ch.topic, []).append((msg.log_time, dec))
    ws_dec = decoded['/plant/working_space']
    assert len(ws_dec) == n
    for (t, dec), (ns, data) in zip(ws_dec, sent['/plant/working_space']):
        orig = deserialize_message(data, WorkingSpace)
        assert t == ns and dec.step == orig.step and list(dec.x) == list(orig.x)
        assert dec.header.frame_id == orig.header.frame_id
    assert sorted(d.data for _, d in decoded['/custom/chatter']) == sorted(
        f'chatter {k}' for k in range(0, n, 50))


# ---------------------------------------------------------------------------- durability
def _trials(signals: dict[str, int], domain: int, tmp: Path, segment: float,
            pre: tuple[float, float]) -> list[dict]:
    mod = _durability()
    rng = random.Random(7)
    out = []
    for sig, n in signals.items():
        for i in range(n):
            r = mod.trial(sig, tmp / f'{sig}_{i}', rate=1000.0, segment=segment, rng=rng,
                          domain=domain, pre=pre, post=0.2)
            out.append(r)
    return out


def _check(results: list[dict], segment: float) -> None:
    for r in results:
        assert r['recorded'] > 0 or r['signal'] == 'SIGKILL', r
        if r['signal'] in ('SIGINT', 'SIGTERM'):
            assert r['lost'] == 0, r
            assert r['first_recorded'] <= 5, r
        else:
            # the bound: only the open segment (segment_duration + one rotation) is lost
            assert r['lost_window_s'] <= segment + 0.5, r
            assert r['lost'] <= 1000.0 * (segment + 0.5), r


def test_signals_lose_nothing_and_sigkill_is_bounded(domain, tmp_path: Path) -> None:
    res = _trials({'SIGINT': 2, 'SIGTERM': 2, 'SIGKILL': 2}, domain, tmp_path, 0.5, (0.3, 1.2))
    _check(res, 0.5)


@pytest.mark.slow
def test_signal_trials_many(domain, tmp_path: Path) -> None:
    res = _trials({'SIGINT': 10, 'SIGTERM': 10, 'SIGKILL': 10}, domain, tmp_path, 1.0,
                  (0.5, 3.0))
    _check(res, 1.0)


# -------------------------------------------------------- lockstep graph run + regression
@pytest.fixture(scope='module')
def lockstep_bag(tmp_path_factory) -> Path:
    from fd_bringup.graph import describe, run_graph
    from fd_bringup.scenario import load_scenario
    out = tmp_path_factory.mktemp('lockstep_run')
    scn = load_scenario('full_car_random_50', duration=1.0)
    meta = describe(scn, mode='lockstep', record=None)
    rec = {'output': str(out / 'bag'), 'metadata_json': json.dumps(meta)}
    run_graph(scn, mode='lockstep', process_model='composed', out_dir=out, record=rec)
    return out / 'bag'


def test_lockstep_recording_is_complete(lockstep_bag: Path) -> None:
    counts = bagio.topic_counts(lockstep_bag)
    n_state = counts['/plant/state'][1]
    assert n_state >= 501
    for c in ('fl', 'fr', 'rl', 'rr'):
        for t in ('damper_motion', 'friction_force', 'drive_state'):
            assert counts[f'/{c}/{t}'][1] >= 500, (c, t)
        assert counts[f'/{c}/valve_current'][1] >= 100
    run = load_run_arrays(lockstep_bag)
    assert np.array_equal(run['step'], np.arange(run['step'].size))   # no step missing
    assert np.allclose(run['t'], run['step'] * 2e-3, rtol=0, atol=1e-12)
    assert not np.isnan(run['friction_force']).any()
    meta = run['meta']
    assert meta['scenario'] == 'full_car_random_50' and meta['seed'] == 1
    assert meta['mode'] == 'lockstep' and meta['git_rev']
    from fd_bringup.registry import MODEL_NODES
    assert set(MODEL_NODES) <= set(meta['params'])
    assert meta['params']['/controller']['law']


def test_regression_reproduces_a_lockstep_recording(lockstep_bag: Path, capsys) -> None:
    from fd_bringup.commands import regress
    assert regress.main([str(lockstep_bag)]) == 0
    assert 'PASS' in capsys.readouterr().out


def test_regression_fails_when_the_controller_differs(lockstep_bag: Path, tmp_path: Path,
                                                      capsys) -> None:
    from fd_bringup.commands import regress
    bag = tmp_path / 'bag'
    shutil.copytree(lockstep_bag, bag)
    f = bag / bagio.RUN_METADATA_FILE
    doc = json.loads(f.read_text())
    p = doc['nodes']['/controller']['params']
    p['law'] = 'passive' if p['law'] != 'passive' else 'balance_logic'
    f.write_text(json.dumps(doc))
    assert regress.main([str(bag)]) == 1
    assert 'FAIL' in capsys.readouterr().out


# -------------------------------------------------------------------------------- replay
def _synthetic_bag(path: Path) -> tuple[Path, dict[str, list[int]]]:
    ts = bagio.typestore()
    WS, VC = ts.types['fd_msgs/msg/WorkingSpace'], ts.types['fd_msgs/msg/ValveCommand']
    H, T = ts.types['std_msgs/msg/Header'], ts.types['builtin_interfaces/msg/Time']
    recs = []
    t0 = 1_700_000_000 * 10**9
    stamps: dict[str, list[int]] = {'/plant/working_space': [], '/fl/valve_current': []}
    rng = random.Random(1)
    for k in range(200):                      # 200 Hz for 1 s, with a little jitter
        t = t0 + k * 5_000_000 + rng.randint(-200_000, 200_000)
        h = H(stamp=T(sec=t // 10**9, nanosec=t % 10**9), frame_id='')
        recs.append(('/plant/working_space', 'fd_msgs/msg/WorkingSpace', t,
                     WS(header=h, step=k, x=np.full(4, k * 1e-3), valid=np.ones(4, bool))))
        stamps['/plant/working_space'].append(t)
        if k % 4 == 0:                        # 50 Hz
            recs.append(('/fl/valve_current', 'fd_msgs/msg/ValveCommand', t,
                         VC(header=h, step=k, current=0.1 * k, normal_force_demand=1.0)))
            stamps['/fl/valve_current'].append(t)
    return bagio.write_bag(path, recs), stamps


def test_replay_keeps_recorded_timing(launch, probe, tmp_path: Path) -> None:
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
    from rosgraph_msgs.msg import Clock

    from fd_msgs.msg import ValveCommand, WorkingSpace
    bag, stamps = _synthetic_bag(tmp_path / 'bag')
    q = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000,
                   reliability=ReliabilityPolicy.RELIABLE)
    # the replay's own schedule: DDS's source timestamps (when the replay wrote each
    # sample), not this process's receive times, which its own lateness bunches up
    ws = probe.subscribe(WorkingSpace, '/plant/working_space', q, raw=True, source_times=True)
    vc = probe.subscribe(ValveCommand, '/fl/valve_current', q, raw=True, source_times=True)
    launch('replay', 'fd_bringup', 'replay',
           extra_args=[str(bag), '--rate', '1', '--wait-subscribers', '2', '--delay', '0.3'])
    # waits end on the condition (the caps only bound a hang)
    assert probe.spin_until(lambda: len(ws) == 200 and len(vc) == 50, 120.0), (len(ws), len(vc))
    assert [d for _, d in vc] == [r.data for r in bagio.iterate(bag, ['/fl/valve_current'])]
    for topic in ('/plant/working_space', '/fl/valve_current'):
        rec_dt = np.median(np.diff(np.array(stamps[topic]) * 1e-9))
        got_dt = np.median(np.diff(probe.source_times[topic]))
        assert abs(got_dt / rec_dt - 1.0) <= 0.05, (topic, rec_dt, got_dt)
    # as fast as possible while driving /clock: every message, clock = bag time, monotonic
    ws.clear()
    clock = probe.subscribe(Clock, '/clock', q)
    launch('replay', 'fd_bringup', 'replay',
           extra_args=[str(bag), '--rate', '0', '--clock', '--topics', '/plant/working_space',
                       '--wait-subscribers', '1', '--delay', '0.3'])
    assert probe.spin_until(lambda: len(ws) == 200, 120.0), len(ws)
    assert probe.spin_until(lambda: len(clock) >= len(stamps['/plant/working_space']), 120.0)
    ticks = [m.clock.sec * 10**9 + m.clock.nanosec for _, m in clock]
    assert ticks == sorted(stamps['/plant/working_space'])
