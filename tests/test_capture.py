"""Captured recording (fd_common.capture, fd_bringup.bag.capture): the capture file format,
rows of numbers against the CDR that rclpy serialises, the merge into a bag, and a captured
lockstep run against one recorded through subscriptions.

The CDR references are rclpy's own ``serialize_message`` (padding zeroed, as DDS sends it):
the rows are checked against the serialiser the graph uses, not against themselves.
"""

from __future__ import annotations

import json
import os
import struct
from pathlib import Path

import numpy as np
import pytest
from fd_bringup.bag.capture import (
    RowEncoder,
    canonical_cdr,
    merge_captures,
    row_builder,
    run_files,
    wait_closed,
)
from fd_bringup.bag.writer import SegmentedWriter
from fd_common.capture import (
    MAGIC,
    RECORDED_TOPICS,
    CaptureFile,
    CaptureSet,
    CaptureTopic,
    RowLayout,
    capture_path,
    ends_closed,
    read_capture,
    row_extractor,
    scan_capture,
)

rclpy_ser = pytest.importorskip('rclpy.serialization')
fd_msgs = pytest.importorskip('fd_msgs.msg')


def _cdr(msg, msgtype: str) -> bytes:
    """rclpy's serialisation of ``msg`` with the padding zeroed (what DDS carries)."""
    return canonical_cdr(msgtype)(rclpy_ser.serialize_message(msg))


def _capture(tmp: Path, name: str = 'n') -> CaptureFile:
    return CaptureFile(capture_path(tmp, f'/{name}', pid=1))


# the file ---------------------------------------------------------------------------------
def test_capture_file_round_trip_and_a_killed_node(tmp_path: Path) -> None:
    cap = _capture(tmp_path)
    a = cap.add_topic(CaptureTopic('/a', 'std_msgs/msg/String', depth=7))
    lay = RowLayout((('step', 'u8', 1), ('x', 'f8[]', 2)), (('header.frame_id', 'fl'),))
    b = cap.add_topic(CaptureTopic('/b', 'fd_msgs/msg/WorkingSpace', row=lay))
    assert cap.add_topic(CaptureTopic('/a', 'std_msgs/msg/String', depth=7)) == a
    cap.write(a, 5, b'\x00\x01\x00\x00cdr')
    cap.write(b, 3, struct.pack('<3d', 1, 2.5, -1), b'R')
    cap.close()
    c, msgs = read_capture(cap.path)
    assert c.complete and ends_closed(cap.path)
    assert c.topics[a] == CaptureTopic('/a', 'std_msgs/msg/String', depth=7)
    assert c.topics[b].row == lay
    assert msgs == [(5, '/a', False, b'\x00\x01\x00\x00cdr'),
                    (3, '/b', True, struct.pack('<3d', 1, 2.5, -1))]
    # a node killed mid-record: every whole record before the cut, no end record
    full = cap.path.read_bytes()
    for cut in range(len(MAGIC), len(full) - 1):
        p = tmp_path / f'cut{cut}.fdcap'
        p.write_bytes(full[:cut])
        k = scan_capture(p)
        assert not k.complete and k.count <= 2
        assert k.stamps == [5, 3][:k.count]
    # killed before its buffer was first written out: an empty file holds nothing
    (tmp_path / 'empty.fdcap').write_bytes(b'')
    assert scan_capture(tmp_path / 'empty.fdcap').count == 0
    (tmp_path / 'bad.fdcap').write_bytes(b'not a capture')
    with pytest.raises(ValueError, match='not a capture file'):
        scan_capture(tmp_path / 'bad.fdcap')


def test_capture_set_takes_the_recorders_topic_list() -> None:
    default = CaptureSet('')
    for t in RECORDED_TOPICS:
        assert ('/' + t.lstrip('/')) in default
    assert '/clock' not in default and '/rosout' not in default
    s = CaptureSet('plant/state, /fl/*')
    assert '/plant/state' in s and '/fl/drive_state' in s and '/fr/drive_state' not in s


# rows against rclpy's CDR ------------------------------------------------------------------
def _random_exchange(rng: np.random.Generator):
    m = fd_msgs
    dm = m.DamperMotion(step=int(rng.integers(1 << 40)), x=float(rng.normal()),
                        x_dot=float(rng.normal()))
    dm.header.frame_id = 'rr'
    ff = m.FrictionForce(step=7, friction_force=float(rng.normal()), normal_force=-0.0)
    ff.header.frame_id = 'fl'
    rp = m.RoadProfile(step=3, z0=rng.normal(size=4), z0_dot=rng.normal(size=4))
    ws = m.WorkingSpace(step=11, x=rng.normal(size=4), valid=[True, False, True, True])
    ws.header.frame_id = 'base_link'
    vc = m.ValveCommand(step=0, current=float(rng.normal()), normal_force_demand=1e300)
    for msg in (dm, ff, rp, ws, vc):
        msg.header.stamp.sec = int(rng.integers(1 << 30))
        msg.header.stamp.nanosec = int(rng.integers(1_000_000_000))
    return [(dm, 'fd_msgs/msg/DamperMotion'), (ff, 'fd_msgs/msg/FrictionForce'),
            (rp, 'fd_msgs/msg/RoadProfile'), (ws, 'fd_msgs/msg/WorkingSpace'),
            (vc, 'fd_msgs/msg/ValveCommand')]


def test_exchange_messages_as_rows_give_rclpys_cdr() -> None:
    rng = np.random.default_rng(3)
    for _ in range(5):
        for msg, msgtype in _random_exchange(rng):
            fields, extract = row_extractor(type(msg))
            layout = RowLayout(fields, (('header.frame_id', msg.header.frame_id),))
            ts = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
            row = extract(msg)
            want = _cdr(msg, msgtype)
            assert row_builder(msgtype, layout)(ts, row) == want, msgtype
            enc = RowEncoder(msgtype, layout)
            assert enc.ok, msgtype
            got = enc.encode(np.array([ts, ts]), np.frombuffer(row * 2, '<f8').reshape(2, -1))
            assert got == [want, want], msgtype


def test_types_with_strings_sequences_or_nested_messages_stay_cdr() -> None:
    from diagnostic_msgs.msg import DiagnosticArray
    from std_msgs.msg import String
    for t in (fd_msgs.VehicleState, fd_msgs.ControllerStatus, DiagnosticArray, String):
        assert row_extractor(t) is None, t


def test_analysis_rows_give_the_message_the_node_builds() -> None:
    """The layouts the plant, the drives and the controller write against the message they
    build when somebody subscribes (random values, the vectorised encoder too)."""
    from fd_controller.node import _STATUS_FIELDS
    from fd_drive.node import _STATE_FIELDS
    from fd_plant.node import _state_layout
    rng = np.random.default_rng(5)
    ts = 1_234_567_890_123
    # drive_state
    v = rng.normal(size=9)
    m = fd_msgs.DriveState(step=42, supply_pressure=v[0], actuator_pressure=v[1],
                           spool_position=v[2], current=v[3], flow_supply=v[4],
                           flow_tank=v[5], flow_relief=v[6], hydraulic_power=v[7],
                           safe_state=True)
    m.header.frame_id = 'rl'
    row = np.concatenate(([42], v[:8], [1.0]))
    cases = [(m, 'fd_msgs/msg/DriveState',
              RowLayout(_STATE_FIELDS, (('header.frame_id', 'rl'),)), row)]
    # plant/state (7-DOF: 7 generalised coordinates)
    lay = _state_layout(7, 'full_car')
    m = fd_msgs.VehicleState(step=9, model='full_car')
    m.header.frame_id = 'base_link'
    vals, parts = {}, [[9.0]]
    for name, kind, n in lay.fields[1:]:
        x = rng.normal(size=n) if kind.startswith('f8') else rng.random(n) < 0.5
        vals[name] = x
        parts.append(np.asarray(x, dtype=float))
        setattr(m, name, [bool(b) for b in x] if kind.startswith('bool') else
                (list(map(float, x)) if kind == 'f8[]' else float(x[0])))
    cases.append((m, 'fd_msgs/msg/VehicleState', lay, np.concatenate(parts)))
    # controller/status
    m = fd_msgs.ControllerStatus(step=5, law='multivariable', active=[True, False] * 2,
                                 surface=rng.normal(size=4), inputs_stale=False)
    row = [[5.0], [1, 0, 1, 0], m.surface]
    for name in ('normal_force_demand', 'current', 'x', 'x_dot'):
        x = rng.normal(size=4)
        setattr(m, name, x)
        row.append(x)
    row.append([0.0])
    cases.append((m, 'fd_msgs/msg/ControllerStatus',
                  RowLayout(_STATUS_FIELDS, (('header.frame_id', ''), ('law', 'multivariable'))),
                  np.concatenate(row)))
    for msg, msgtype, layout, row in cases:
        msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(ts, 1_000_000_000)
        want = _cdr(msg, msgtype)
        assert row_builder(msgtype, layout)(ts, row.tobytes()) == want, msgtype
        enc = RowEncoder(msgtype, layout)
        assert enc.ok, msgtype
        assert enc.encode(np.array([ts]), row.reshape(1, -1)) == [want], msgtype


# into the bag ------------------------------------------------------------------------------
def _string_cdr(text: str) -> bytes:
    from std_msgs.msg import String
    return _cdr(String(data=text), 'std_msgs/msg/String')


def test_merge_writes_every_file_in_stamp_order_and_adopts_the_one_segment(tmp_path: Path
                                                                           ) -> None:
    from rosbags.rosbag2 import Reader
    caps = [_capture(tmp_path / 'cap', n) for n in ('a', 'b')]
    tids = [c.add_topic(CaptureTopic('/t', 'std_msgs/msg/String')) for c in caps]
    for k in range(10):       # interleaved stamps, each file in its own order
        caps[k % 2].write(tids[k % 2], 100 * k, _string_cdr(f'm{k}'))
    caps[0].close()           # b is left open: a killed node
    caps[1]._f.flush()
    w = SegmentedWriter(tmp_path / 'bag', storage='mcap', segment_duration=0.0)
    first = []
    counts, contents = merge_captures(w, run_files(tmp_path / 'cap'),
                                      before_first=first.append)
    w.close(merge=True)
    assert first == [0] and sum(counts.values()) == 10
    assert [c.complete for c in contents] == [True, False]
    files = sorted(p.name for p in (tmp_path / 'bag').iterdir())
    assert files == ['bag_0.mcap', 'metadata.yaml']      # the segment, renamed
    with Reader(tmp_path / 'bag') as r:
        got = [(ts, bytes(d)) for _, ts, d in r.messages()]
    assert got == [(100 * k, _string_cdr(f'm{k}')) for k in range(10)]


def test_messages_written_out_of_time_order_are_merged_in_time_order(tmp_path: Path) -> None:
    from rosbags.rosbag2 import Reader
    w = SegmentedWriter(tmp_path / 'bag', storage='mcap', segment_duration=0.0)
    h = w.add_topic('/t', 'std_msgs/msg/String')
    for ts in (5, 3, 9):
        w.write(h, ts, _string_cdr(str(ts)))
    w.close(merge=True)
    with Reader(tmp_path / 'bag') as r:
        assert [ts for _, ts, _ in r.messages()] == [3, 5, 9]


def test_wait_and_stale_files(tmp_path: Path) -> None:
    d = tmp_path / 'cap'
    old = _capture(d, 'plant')
    old.close()
    os.utime(old.path, (1000.0, 1000.0))        # an earlier run's file
    assert run_files(d, since=2000.0) == []
    t = [0.0]
    missing = wait_closed(d, ['/plant', '/fl/drive'], 1.0, since=2000.0,
                          sleep=lambda s: t.__setitem__(0, t[0] + s), clock=lambda: t[0])
    assert missing == ['/plant', '/fl/drive'] and t[0] >= 1.0
    new = CaptureFile(capture_path(d, '/fl/drive', pid=2))
    assert not ends_closed(new.path)
    new.close()
    assert wait_closed(d, ['/fl/drive'], 0.0) == []


# a captured run against a subscribed one -----------------------------------------------------
@pytest.mark.parametrize('process_model', ['per-node', 'composed'])
def test_a_captured_run_records_what_a_subscribing_recorder_records(domain, tmp_path: Path,
                                                                    process_model: str) -> None:
    """The same lockstep run recorded both ways: every topic holds the same messages, byte
    for byte, up to the duration (the lockstep tail past it varies run to run), except
    /diagnostics (wall-clock contents); the capture folder is gone; the graph of a
    captured run has no recorder subscription on a model topic. (Composed, the subscribing
    recorder takes its messages in-process as rclpy serialises them, with whatever its
    buffer held in the padding bytes: those are zeroed before comparing.)"""
    from fd_bringup.graph import run_graph
    from fd_bringup.scenario import load_scenario
    from rosbags.highlevel import AnyReader
    scn = load_scenario('full_car_random_50', duration=0.6)
    bags = {}
    for how in ('capture', 'subscribe'):
        out = tmp_path / how
        run_graph(scn, mode='lockstep', process_model=process_model, out_dir=out,
                  domain=domain, record={'output': str(out / 'bag'), 'capture': how})
        graph = json.loads((out / 'graph.json').read_text())
        rec = graph['nodes']['/recorder']['params']
        assert bool(rec.get('capture_dir')) == (how == 'capture')
        assert not (out / 'bag.capture').exists()
        bags[how] = out / 'bag'
    end = int(scn.duration * 1e9)
    got = {}
    for how, bag in bags.items():
        msgs: dict[str, list] = {}
        with AnyReader([bag]) as r:
            fix = {c.id: canonical_cdr(c.msgtype) for c in r.connections}
            for c, ts, data in r.messages():
                if ts <= end:
                    data = fix[c.id](bytes(data)) if how == 'subscribe' else bytes(data)
                    msgs.setdefault(c.topic, []).append((ts, data))
        got[how] = {t: sorted(v) for t, v in msgs.items()}
    a, b = got['capture'], got['subscribe']
    assert set(a) == set(b)
    for t in a:
        if t in ('/diagnostics', '/fd/run_metadata'):
            continue
        assert len(a[t]) == len(b[t]) > 0, t
        assert a[t] == b[t], f'{t}: the captured messages differ'
    assert len(a['/plant/state']) == 301       # steps 0..300, none missing


def test_capture_is_refused_in_realtime_and_a_node_closes_its_file(ctx, tmp_path: Path) -> None:
    from fd_common.schema import ParameterError
    from fd_drive.node import DriveNode
    from rclpy.parameter import Parameter
    over = [Parameter('capture_dir', value=str(tmp_path / 'cap'))]
    with pytest.raises(ParameterError, match='lockstep only'):
        DriveNode(context=ctx, namespace='/fl', parameter_overrides=over + [
            Parameter('time_mode', value='realtime')])
    node = DriveNode(context=ctx, namespace='/fl', parameter_overrides=over + [
        Parameter('time_mode', value='lockstep'), Parameter('use_sim_time', value=True)])
    try:
        for _ in range(3):
            node._exchange(0.0)
    finally:
        node.destroy_node()
    (f,) = list((tmp_path / 'cap').iterdir())
    c, recs = read_capture(f)
    assert c.complete and f.name.startswith('fl_drive-')
    topics = [(t, r) for _, t, r, _ in recs]
    # the friction force as a row of its numbers, drive_state as a row (nobody subscribed)
    assert topics == [('/fl/friction_force', True), ('/fl/drive_state', True)] * 3
    assert [ts for ts, *_ in recs] == [0, 0, 2_000_000, 2_000_000, 4_000_000, 4_000_000]


def test_the_capture_of_a_killed_recorder_can_be_written_into_a_bag_by_hand(tmp_path: Path,
                                                                           capsys) -> None:
    from fd_bringup.bag import capture as bagcap
    from rosbags.rosbag2 import Reader
    cap = _capture(tmp_path / 'cap', 'road')
    t = cap.add_topic(CaptureTopic('/t', 'std_msgs/msg/String'))
    for k in range(3):
        cap.write(t, k, _string_cdr(str(k)))
    cap.close()
    assert bagcap.main([str(tmp_path / 'cap'), str(tmp_path / 'bag')]) == 0
    assert '3 messages from 1 capture file(s)' in capsys.readouterr().out
    with Reader(tmp_path / 'bag') as r:
        assert [bytes(d) for _, _, d in r.messages()] == [_string_cdr(str(k)) for k in range(3)]
    assert bagcap.main([str(tmp_path / 'none'), str(tmp_path / 'bag2')]) == 2
    assert 'no *.fdcap files' in capsys.readouterr().err


def test_which_runs_are_captured(tmp_path: Path) -> None:
    from fd_bringup.graph import GraphError, capture_folder
    bag = str(tmp_path / 'bag')
    assert capture_folder({'output': bag}, 'lockstep') == bag + '.capture'
    assert capture_folder({'output': bag, 'capture': 'capture'}, 'lockstep') == bag + '.capture'
    assert capture_folder({'output': bag}, 'realtime') is None           # auto: subscribe
    assert capture_folder({'output': bag, 'capture': 'subscribe'}, 'lockstep') is None
    assert capture_folder({}, 'lockstep') is None                       # no named bag
    with pytest.raises(GraphError, match='needs lockstep mode'):
        capture_folder({'output': bag, 'capture': 'capture'}, 'realtime')
    with pytest.raises(GraphError, match='is not one of'):
        capture_folder({'output': bag, 'capture': 'always'}, 'lockstep')
