"""Bag writing / reading without ROS: roundtrip, independent MCAP decoding, segments, the
SIGKILL layout, run arrays and the one-line errors for bad bags."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest
from fd_bringup.analysis.run_arrays import load_run_arrays, plant_loads_and_damping
from fd_bringup.bag import bagio
from fd_bringup.bag.bagio import BagError
from fd_common.corners import CORNERS

TS = bagio.typestore()
Header = TS.types['std_msgs/msg/Header']
Time = TS.types['builtin_interfaces/msg/Time']
WS_T = 'fd_msgs/msg/WorkingSpace'
VS_T = 'fd_msgs/msg/VehicleState'
FF_T = 'fd_msgs/msg/FrictionForce'
VC_T = 'fd_msgs/msg/ValveCommand'
DS_T = 'fd_msgs/msg/DriveState'
DT_NS = 2_000_000          # 500 Hz exchange period


def header(step: int, frame: str = '') -> object:
    ns = step * DT_NS
    return Header(stamp=Time(sec=ns // 10**9, nanosec=ns % 10**9), frame_id=frame)


def ws_msg(k: int, frame: str = '') -> object:
    return TS.types[WS_T](header=header(k, frame), step=k,
                          x=np.array([1e-3 * k, -2e-3 * k, 0.5, np.pi * k]),
                          valid=np.array([True, k % 2 == 0, True, False]))


class FakeClock:
    """Monotonic clock advancing by ``dt`` per call (segment rotation without waiting)."""

    def __init__(self, dt: float) -> None:
        self.t, self.dt = 0.0, dt

    def __call__(self) -> float:
        self.t += self.dt
        return self.t


def ws_records(n: int, frame: str = 'body'):
    return [('/plant/working_space', WS_T, k * DT_NS, ws_msg(k, frame)) for k in range(n)]


# ------------------------------------------------------------------------------- roundtrip
@pytest.mark.parametrize('storage', ['mcap', 'sqlite3'])
def test_roundtrip_counts_stamps_payloads(tmp_path: Path, storage: str) -> None:
    recs = ws_records(250)
    raw = [TS.serialize_cdr(m, WS_T) for _, _, _, m in recs]
    bag = bagio.write_bag(tmp_path / 'b', recs, storage=storage, segment_duration=0.5,
                          clock=FakeClock(0.01), metadata={'seed': 7})
    got = [r for r in bagio.iterate(bag, ['/plant/working_space'])]
    assert len(got) == len(recs)
    assert [r.timestamp for r in got] == [t for _, _, t, _ in recs]
    assert [r.data for r in got] == raw
    for r, (_, _, _, m) in zip(got, recs):
        d = bagio.decode(r)
        assert d.step == m.step and np.array_equal(d.x, m.x) and np.array_equal(d.valid, m.valid)
        assert d.header.stamp.sec == m.header.stamp.sec
        assert d.header.stamp.nanosec == m.header.stamp.nanosec
    lay = bagio.resolve(bag)
    assert lay.kind == 'run' and len(lay.parts) > 1          # rotated into segments
    counts = bagio.topic_counts(bag)
    assert counts['/plant/working_space'] == (WS_T, 250)
    assert counts[bagio.METADATA_TOPIC][1] == 1
    assert bagio.read_run_metadata(bag)['seed'] == 7


def test_run_bag_reads_as_one_and_every_segment_alone(tmp_path: Path) -> None:
    from rosbags.rosbag2 import Reader
    bag = bagio.write_bag(tmp_path / 'b', ws_records(300), segment_duration=0.5,
                          clock=FakeClock(0.01))
    r = Reader(bag)          # the top-level metadata.yaml: one rosbag2 bag over all files
    r.open()
    try:
        assert r.message_count == 300
        assert sum(1 for _ in r.messages()) == 300
    finally:
        r.close()
    import yaml
    info = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    parts = bagio.resolve(bag).parts
    assert len(info['relative_file_paths']) == len(parts) > 1
    assert all((bag / f).is_file() for f in info['relative_file_paths'])
    total = 0
    for seg in parts:
        rs = Reader(seg)     # each segment is a complete bag by itself
        rs.open()
        total += sum(1 for _ in rs.messages())
        rs.close()
    assert total == 300


def test_independent_mcap_reader_decodes(tmp_path: Path) -> None:
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    recs = ws_records(120)
    bag = bagio.write_bag(tmp_path / 'b', recs, segment_duration=0.5, clock=FakeClock(0.01),
                          metadata={'scenario': 'x'})
    seen = []
    for f in sorted(bag.glob('seg_*.mcap')):
        with open(f, 'rb') as fh:
            reader = make_reader(fh, decoder_factories=[DecoderFactory()])
            for schema, channel, message, dec in reader.iter_decoded_messages():
                if channel.topic == '/plant/working_space':
                    assert schema.name == WS_T
                    seen.append((message.log_time, dec.step, list(dec.x), list(dec.valid),
                                 dec.header.frame_id))
                else:
                    assert json.loads(dec.data) == {'scenario': 'x'}
    assert len(seen) == 120
    for (t, step, x, valid, frame), (_, _, ts, m) in zip(seen, recs):
        assert t == ts and step == m.step and frame == 'body'
        assert x == list(m.x) and valid == list(m.valid)


@pytest.mark.parametrize('frame', ['', 'a', 'abc', 'abcd', 'fl', 'body_frame'])
def test_raw_header_helpers_match_the_serialiser(frame: str) -> None:
    for k in (0, 1, 499, 10**6 + 3):
        data = TS.serialize_cdr(ws_msg(k, frame), WS_T)
        assert bagio.header_step(data) == k
        assert bagio.header_stamp_ns(data) == k * DT_NS


def test_fd_types_hash_as_ros_does() -> None:
    share = [d for d in bagio.msg_dirs() if 'share' in d.parts]
    if not share:
        pytest.skip('fd_msgs not installed')
    for js in sorted(share[0].glob('*.json')):
        name = f'fd_msgs/msg/{js.stem}'
        hashes = {h['type_name']: h['hash_string'] for h in json.loads(js.read_text())[
            'type_hashes']}
        assert TS.hash_rihs01(name) == hashes[name]


# ---------------------------------------------------------------------- killed recorder
def test_killed_writer_keeps_closed_segments(tmp_path: Path) -> None:
    clk = FakeClock(0.01)
    w = bagio.SegmentedWriter(tmp_path / 'b', segment_duration=0.5, clock=clk)
    h = w.add_topic('/plant/working_space', WS_T)
    for k in range(230):
        w.write(h, k * DT_NS, TS.serialize_cdr(ws_msg(k), WS_T))
        w.maybe_rotate()
    # no close(): as after SIGKILL; the open segment has no metadata.yaml
    closed = sum(s['message_count'] for s in w.segments)
    assert 0 < closed < 230
    assert 230 - closed <= 51      # at most one segment: 0.5 s / 0.01 s per message + 1
    lay = bagio.resolve(tmp_path / 'b')
    assert len(lay.incomplete) == 1
    assert sum(1 for _ in bagio.iterate(tmp_path / 'b')) == closed


def test_killed_before_first_rotation_is_a_clear_error(tmp_path: Path) -> None:
    w = bagio.SegmentedWriter(tmp_path / 'b', segment_duration=10.0)
    h = w.add_topic('/plant/working_space', WS_T)
    w.write(h, 0, TS.serialize_cdr(ws_msg(0), WS_T))
    with pytest.raises(BagError, match='no complete segment'):
        bagio.resolve(tmp_path / 'b')


# ---------------------------------------------------------------------------- run arrays
def synthetic_run(path: Path, n: int = 200, decim: int = 5, drop: int | None = None) -> Path:
    ts = TS.types
    recs = []
    for k in range(n):
        st = ts[VS_T](
            header=header(k), step=k, model='full_car', q=np.zeros(7), q_dot=np.zeros(7),
            q_ddot=np.zeros(7), working_space=np.full(4, 1e-3 * k),
            working_space_rate=np.arange(4.0), corner_acc=np.zeros(4),
            unsprung_disp=np.zeros(4), corner_vel=np.zeros(4), unsprung_vel=np.zeros(4),
            tyre_force=np.array([k, 2 * k, 3 * k, 4 * k], float), friction_force=np.zeros(4),
            road=np.zeros(4), cg_disp=0.0, cg_acc=np.sin(0.1 * k), pitch=1e-4 * k,
            roll=-1e-4 * k, pitch_acc=0.0, roll_acc=0.0, friction_stale=np.zeros(4, bool))
        recs.append(('/plant/state', VS_T, k * DT_NS, st))
        for i, c in enumerate(CORNERS):
            if k != drop:
                recs.append((f'/{c}/friction_force', FF_T, k * DT_NS, ts[FF_T](
                    header=header(k, c), step=k, friction_force=-(i + 1.0) * k,
                    normal_force=10.0 * i + k)))
            recs.append((f'/{c}/drive_state', DS_T, k * DT_NS, ts[DS_T](
                header=header(k, c), step=k, supply_pressure=1e7, actuator_pressure=1e5 * i,
                spool_position=0.0, current=0.0, flow_supply=0.0, flow_tank=0.0,
                flow_relief=0.0, hydraulic_power=100.0 + i, safe_state=False)))
            if k % decim == 0:
                recs.append((f'/{c}/valve_current', VC_T, k * DT_NS, ts[VC_T](
                    header=header(k, c), step=k, current=0.01 * k + i,
                    normal_force_demand=float(k))))
    meta = {'scenario': {'name': 'synthetic', 'seed': 11, 'variant': 'default'},
            'mode': 'lockstep', 'git_rev': 'abc1234',
            'nodes': {'/plant': {'params': {'model': 'full_car', 'full_car.k1': 22000.0,
                                            'full_car.k2': 19000.0, 'exchange_rate': 500.0}},
                      '/controller': {'params': {'law': 'passive'}}}}
    return bagio.write_bag(path, recs, metadata=meta)


def test_load_run_arrays_aligns_on_step(tmp_path: Path) -> None:
    run = load_run_arrays(synthetic_run(tmp_path / 'r', drop=50))
    n = 200
    k = np.arange(n)
    assert np.array_equal(run['step'], k)
    assert np.allclose(run['t'], k * 2e-3, rtol=0, atol=1e-12)
    assert run['working_space'].shape == (n, 4)
    assert np.allclose(run['cg_acc'], np.sin(0.1 * k))
    assert np.allclose(run['tyre_force'][:, 3], 4 * k)
    assert np.allclose(run['pitch'], 1e-4 * k)
    ff = run['friction_force']
    assert np.allclose(ff[k != 50, 1], -2.0 * k[k != 50])
    assert ff[50, 1] == ff[49, 1]                   # dropped row held from the step before
    assert run['meta']['filled']['friction_force'] == 1
    assert np.allclose(run['normal_force'][k != 50, 2], 20.0 + k[k != 50])
    assert np.allclose(run['hydraulic_power'], 100.0 + np.arange(4))
    assert np.allclose(run['actuator_pressure'][:, 1], 1e5)
    # 100 Hz commands held over the 5 exchange steps of their sample
    assert np.allclose(run['current'][:, 0], 0.01 * (k // 5 * 5))
    assert np.allclose(run['fn_demand'][:, 2], k // 5 * 5)
    meta = run['meta']
    assert meta['scenario'] == 'synthetic' and meta['seed'] == 11 and meta['git_rev'] == 'abc1234'
    assert meta['ks'] == [22000.0, 22000.0, 19000.0, 19000.0]
    assert meta['law'] == 'passive'


def test_report_from_bag(tmp_path: Path) -> None:
    from fd_bringup.commands import report as report_cmd
    bag = synthetic_run(tmp_path / 'run' / 'bag')
    assert report_cmd.main([str(tmp_path / 'run')]) == 0
    out = tmp_path / 'run' / 'report'
    assert (out / 'report.md').is_file() and (out / 'metrics.json').is_file()
    assert list(out.glob('*.png'))
    doc = json.loads((out / 'metrics.json').read_text())
    assert doc['runs']['synthetic']['meta']['seed'] == 11
    assert bag.is_dir()


# ------------------------------------------------------------------------------ bad bags
def _cli(argv: list[str], capsys) -> tuple[int, str]:
    from fd_bringup.cli import main
    code = main(argv)
    err = capsys.readouterr().err.strip()
    return code, err


def test_bad_bags_give_one_line_errors(tmp_path: Path, capsys) -> None:
    good = synthetic_run(tmp_path / 'good', n=60)
    cases: dict[str, Path] = {}
    cases['missing'] = tmp_path / 'nope'
    (tmp_path / 'notabag').mkdir()
    cases['not a bag'] = tmp_path / 'notabag'
    (tmp_path / 'empty.mcap').write_bytes(b'')
    cases['empty file'] = tmp_path / 'empty.mcap'
    emptybag = bagio.SegmentedWriter(tmp_path / 'emptybag')
    emptybag.add_topic('/plant/state', VS_T)
    emptybag.close()
    cases['empty bag'] = tmp_path / 'emptybag'
    trunc = tmp_path / 'trunc'
    shutil.copytree(good, trunc)
    seg = next(trunc.glob('seg_*/seg_*.mcap'))
    data = seg.read_bytes()
    seg.write_bytes(data[:len(data) // 2])
    cases['truncated'] = trunc
    corrupt = tmp_path / 'corrupt'
    shutil.copytree(good, corrupt)
    seg = next(corrupt.glob('seg_*/seg_*.mcap'))
    data = bytearray(seg.read_bytes())
    data[200:len(data) - 200] = bytes(len(data) - 400)
    seg.write_bytes(bytes(data))
    cases['corrupt'] = corrupt
    nostate = bagio.write_bag(tmp_path / 'nostate', ws_records(10))
    cases['no plant/state'] = nostate
    for what, p in cases.items():
        with pytest.raises(BagError) as ei:
            load_run_arrays(p)
        assert '\n' not in str(ei.value), what
        code, err = _cli(['report', str(p), '--out', str(tmp_path / 'rep')], capsys)
        assert code == 2, what
        assert err.startswith('error: fdsim report: ') and '\n' not in err, (what, err)
        assert 'Traceback' not in err
    code, err = _cli(['regress', str(cases['corrupt'])], capsys)
    assert code == 2 and '\n' not in err
    code, err = _cli(['replay', str(cases['empty bag'])], capsys)
    assert code == 2 and 'empty' in err


def test_unknown_type_and_missing_topic(tmp_path: Path) -> None:
    with pytest.raises(BagError, match='unknown message type'):
        bagio.ensure_type('nopkg/msg/Nothing', '/x')
    w = bagio.SegmentedWriter(tmp_path / 'b')
    w.add_topic('/plant/working_space', WS_T)
    h = w.add_topic('/plant/state', VS_T)
    w.write(h, 0, TS.serialize_cdr(synthetic_state(0), VS_T))
    w.close()
    with pytest.raises(BagError, match='has no messages'):
        list(bagio.iterate(tmp_path / 'b', ['/plant/working_space']))
    with pytest.raises(BagError, match='not in the bag'):
        list(bagio.iterate(tmp_path / 'b', ['/nothing']))
    with pytest.raises(BagError, match='too short'):
        load_run_arrays(tmp_path / 'b')
    # a bag naming a type nobody knows: reading its raw data works, decoding is an error
    rec = bagio.Record('/x', 'nopkg/msg/Nothing', 0, b'\x00\x01\x00\x00')
    with pytest.raises(BagError, match='unknown message type'):
        bagio.decode(rec)


def synthetic_state(k: int):
    z4 = np.zeros(4)
    return TS.types[VS_T](
        header=header(k), step=k, model='full_car', q=np.zeros(7), q_dot=np.zeros(7),
        q_ddot=np.zeros(7), working_space=z4, working_space_rate=z4, corner_acc=z4,
        unsprung_disp=z4, corner_vel=z4, unsprung_vel=z4, tyre_force=z4, friction_force=z4,
        road=z4, cg_disp=0.0, cg_acc=0.0, pitch=0.0, roll=0.0, pitch_acc=0.0, roll_acc=0.0,
        friction_stale=np.zeros(4, bool))


def test_writer_refuses_existing_path(tmp_path: Path) -> None:
    (tmp_path / 'b').mkdir()
    with pytest.raises(BagError, match='exists already'):
        bagio.SegmentedWriter(tmp_path / 'b')


# ------------------------------------------------------------- one file, v9, stored types
def test_merged_bag_is_one_v9_file_that_reads_like_the_segments(tmp_path: Path) -> None:
    import yaml
    from mcap.reader import make_reader
    recs = ws_records(300)
    seg = bagio.write_bag(tmp_path / 'seg', recs, segment_duration=0.5, clock=FakeClock(0.01),
                          metadata={'seed': 3})
    one = bagio.write_bag(tmp_path / 'one', recs, segment_duration=0.5, clock=FakeClock(0.01),
                          metadata={'seed': 3}, merge=True)
    files = sorted(p.name for p in one.iterdir())
    assert files == ['metadata.yaml', 'one_0.mcap', bagio.RUN_METADATA_FILE]
    info = yaml.safe_load((one / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert info['version'] == 9 and info['relative_file_paths'] == ['one_0.mcap']
    assert info['message_count'] == 301
    qos = [t['topic_metadata']['offered_qos_profiles'] for t in info['topics_with_message_count']]
    assert all(isinstance(q, list) for q in qos)          # v9: a list, not a YAML string
    a = [(r.topic, r.timestamp, r.data) for r in bagio.iterate(seg)]
    b = [(r.topic, r.timestamp, r.data) for r in bagio.iterate(one)]
    assert a == b
    assert bagio.read_run_metadata(one)['seed'] == 3
    with open(one / 'one_0.mcap', 'rb') as fh:       # one MCAP file any tool opens
        assert sum(1 for _ in make_reader(fh).iter_messages()) == 301


def test_a_bag_reads_with_the_definitions_it_stores(tmp_path: Path) -> None:
    """A bag written before a message changed: decoded with the definition stored in the
    bag, not today's .msg file."""
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore
    old = get_typestore(Stores.ROS2_JAZZY)
    old.register(get_types_from_msg('std_msgs/Header header\nuint64 step\nfloat64[4] x\n'
                                    'float64 legacy_gain\n', WS_T))
    Old = old.types[WS_T]
    w = Writer(tmp_path / 'old', version=9, storage_plugin=StoragePlugin.MCAP)
    w.open()
    conn = w.add_connection('/plant/working_space', WS_T, typestore=old)
    Header = old.types['std_msgs/msg/Header']
    Time = old.types['builtin_interfaces/msg/Time']
    for k in range(5):
        m = Old(header=Header(stamp=Time(sec=k, nanosec=0), frame_id='body'), step=k,
                x=np.full(4, 0.01 * k), legacy_gain=2.5)
        w.write(conn, k * 1_000_000_000, old.serialize_cdr(m, WS_T))
    w.close()
    got = [bagio.decode(r) for r in bagio.iterate(tmp_path / 'old')]
    assert [m.step for m in got] == list(range(5))
    assert all(m.legacy_gain == 2.5 for m in got)
    assert np.allclose(got[3].x, 0.03)
    assert not hasattr(TS.types[WS_T](header=None, step=0, x=None, valid=None), 'legacy_gain')


def test_recorded_plant_parameters_give_static_loads_that_carry_the_car_and_the_damping():
    from fd_plant.core import FullCarParams
    from fd_plant.core.params import GRAVITY
    from fd_plant.params import plant_specs
    values = {s.name: s.default for s in plant_specs()}
    values['model'] = 'full_car'
    out = plant_loads_and_damping(values)
    p = FullCarParams()
    # the four static tyre loads carry the whole car: body, two front wheels, rear axle
    assert sum(out['static_tyre_load']) == pytest.approx((p.m + 2 * p.m1 + p.m2) * GRAVITY,
                                                         rel=1e-12)
    fl, fr, rl, rr = out['static_tyre_load']
    assert fl == fr and rl == rr
    assert out['c_viscous'] == list(p.c_corner)
    values['model'] = 'quarter_car'
    q = plant_loads_and_damping(values)
    assert [w for w in q['static_tyre_load'] if w is not None] == [pytest.approx(
        (165.0 + 20.0) * GRAVITY)]
    assert plant_loads_and_damping({'model': 'full_car', 'full_car.m': 'x'}) == {}


def test_a_zstd_bag_is_one_mcap_file_with_compressed_chunks_and_the_same_messages(
        tmp_path: Path) -> None:
    from mcap.reader import make_reader
    recs = ws_records(300)
    plain = bagio.write_bag(tmp_path / 'plain', recs, segment_duration=0.5,
                            clock=FakeClock(0.01), merge=True)
    z = bagio.write_bag(tmp_path / 'z', recs, segment_duration=0.5, clock=FakeClock(0.01),
                        merge=True, compression='zstd')
    a = [(r.topic, r.timestamp, r.data) for r in bagio.iterate(plain)]
    b = [(r.topic, r.timestamp, r.data) for r in bagio.iterate(z)]
    assert a == b
    with open(z / 'z_0.mcap', 'rb') as fh:
        reader = make_reader(fh)
        chunks = {c.compression for c in reader.get_summary().chunk_indexes}
        assert chunks == {'zstd'}
        assert sum(1 for _ in reader.iter_messages()) == 300
    assert (z / 'z_0.mcap').stat().st_size < (plain / 'plain_0.mcap').stat().st_size
    with pytest.raises(BagError, match='needs the mcap storage'):
        bagio.SegmentedWriter(tmp_path / 's', storage='sqlite3', compression='zstd')
    with pytest.raises(BagError, match='is not one of'):
        bagio.SegmentedWriter(tmp_path / 'x', compression='lz4')
