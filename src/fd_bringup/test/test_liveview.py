"""The Foxglove live view without ROS: binds, advertises, decimates, serves the car.

A WebSocket client (``websockets``) connects as the Foxglove app does, reads the channel
advertisements, subscribes and decodes what it receives with the advertised ``ros2msg``
schema alone (a fresh rosbags typestore built from it).
"""

from __future__ import annotations

import asyncio
import json
import struct
import time
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip('foxglove')
websockets = pytest.importorskip('websockets')

from fd_bringup.bag import bagio  # noqa: E402
from fd_bringup.live.liveview import (  # noqa: E402
    STATE_TOPIC,
    STATE_TYPE,
    VIZ_TOPIC,
    LiveView,
    LiveViewError,
    RateLimiter,
    check_bind,
)

#: the subprotocol the app speaks; foxglove-sdk 0.30 servers accept only foxglove.sdk.v1
SUBPROTOCOLS = ['foxglove.websocket.v1', 'foxglove.sdk.v1']
CAP = 120.0     # overall bound of every wait; each loop ends as soon as its message is there


@pytest.mark.parametrize('host', ['127.0.0.1', '127.0.0.2', '::1', 'localhost', '[::1]'])
def test_loopback_binds_are_allowed(host):
    assert check_bind(host) == host


@pytest.mark.parametrize('host', ['0.0.0.0', '::', '192.168.1.10', 'example.org', ''])
def test_non_local_binds_are_refused_unless_asked(host):
    with pytest.raises(LiveViewError, match='loopback|empty'):
        check_bind(host)
    with pytest.raises(LiveViewError):
        LiveView(host, 0)
    if host:
        assert check_bind(host, allow_remote=True) == host


def test_rate_limiter_keeps_the_display_rate():
    lim = RateLimiter(50.0)
    passed = sum(lim.due(k / 500.0) for k in range(5000))      # 10 s of a 500 Hz topic
    assert 495 <= passed <= 501
    assert sum(RateLimiter(0.0).due(k * 1e-6) for k in range(100)) == 100
    with pytest.raises(LiveViewError):
        RateLimiter(float('nan'))


def _schema_store(schema_name: str, schema: str):
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore
    ts = get_typestore(Stores.EMPTY)
    ts.register(get_types_from_msg(schema, schema_name))
    return ts


def _state_cdr(step: int, stamp_ns: int) -> bytes:
    ts = bagio.typestore()
    T = ts.types
    sec, nsec = divmod(stamp_ns, 1_000_000_000)
    hdr = T['std_msgs/msg/Header'](stamp=T['builtin_interfaces/msg/Time'](sec=sec, nanosec=nsec),
                                   frame_id='')
    z4, b4 = np.zeros(4), np.zeros(4, bool)
    msg = T[STATE_TYPE](
        header=hdr, step=step, model='full_car', q=np.zeros(7), q_dot=np.zeros(7),
        q_ddot=np.zeros(7), working_space=z4, working_space_rate=z4, corner_acc=z4,
        unsprung_disp=np.array([0.01, 0, 0, 0]), corner_vel=z4, unsprung_vel=z4,
        tyre_force=z4, friction_force=np.array([500.0, 0, 0, -500.0]), road=z4,
        cg_disp=0.02, cg_acc=0.0, pitch=0.0, roll=0.0, pitch_acc=0.0, roll_acc=0.0,
        friction_stale=b4)
    return bytes(ts.serialize_cdr(msg, STATE_TYPE))


async def _client(view: LiveView, topic: str, feed) -> tuple[dict, bytes, int]:
    """Connect, wait for ``topic``'s advertisement, subscribe, call ``feed()`` until a
    message arrives; returns (channel, payload, log time)."""
    t0 = time.monotonic()
    async with websockets.connect(view.url, subprotocols=SUBPROTOCOLS) as ws:
        assert ws.subprotocol in SUBPROTOCOLS
        chans: dict[str, dict] = {}
        while topic not in chans:
            assert time.monotonic() - t0 < CAP, f'no advertisement of {topic}: {sorted(chans)}'
            m = json.loads(await asyncio.wait_for(ws.recv(), CAP))
            if m.get('op') == 'advertise':
                chans.update({c['topic']: c for c in m['channels']})
        ch = chans[topic]
        await ws.send(json.dumps({'op': 'subscribe',
                                  'subscriptions': [{'id': 5, 'channelId': ch['id']}]}))
        while True:
            assert time.monotonic() - t0 < CAP, f'no message on {topic}'
            feed()
            try:
                m = await asyncio.wait_for(ws.recv(), 0.2)
            except asyncio.TimeoutError:
                continue          # not subscribed yet: feed again
            if isinstance(m, bytes) and m[0] == 0x01:
                sub, log_time = struct.unpack_from('<IQ', m, 1)
                assert sub == 5
                return ch, m[13:], log_time


def test_a_client_decodes_a_served_message_with_the_advertised_schema():
    view = LiveView('127.0.0.1', 0, max_rate=50.0)
    try:
        assert view.advertise('/rr/friction_force', 'fd_msgs/msg/FrictionForce')
        assert not view.advertise('/rr/friction_force', 'fd_msgs/msg/FrictionForce')
        assert not view.advertise('/x', 'no_pkg/msg/Nothing')
        ts = bagio.typestore()
        T = ts.types
        msg = T['fd_msgs/msg/FrictionForce'](
            header=T['std_msgs/msg/Header'](
                stamp=T['builtin_interfaces/msg/Time'](sec=12, nanosec=500), frame_id=''),
            step=77, friction_force=-123.5, normal_force=400.0)
        data = bytes(ts.serialize_cdr(msg, 'fd_msgs/msg/FrictionForce'))
        assert not view.offer('/rr/friction_force', data)          # nobody watches yet
        ch, payload, log_time = asyncio.run(_client(
            view, '/rr/friction_force', lambda: view.offer('/rr/friction_force', data)))
        assert (ch['encoding'], ch['schemaEncoding'], ch['schemaName']) == \
            ('cdr', 'ros2msg', 'fd_msgs/msg/FrictionForce')
        got = _schema_store(ch['schemaName'], ch['schema']).deserialize_cdr(
            payload, ch['schemaName'])
        assert (got.step, got.friction_force, got.normal_force) == (77, -123.5, 400.0)
        assert log_time == 12 * 1_000_000_000 + 500           # the header stamp
    finally:
        view.close()


def test_the_car_is_served_as_a_marker_array_from_the_plant_state():
    view = LiveView('127.0.0.1', 0, marker_rate=30.0)
    try:
        assert view.advertise(STATE_TOPIC, STATE_TYPE)
        data = _state_cdr(3, 2_000_000_000)

        def feed() -> None:
            view.offer(STATE_TOPIC, data)
            view.tick()

        assert view.tick() is None                           # no state yet
        ch, payload, log_time = asyncio.run(_client(view, VIZ_TOPIC, feed))
        assert ch['schemaName'] == 'visualization_msgs/msg/MarkerArray'
        arr = _schema_store(ch['schemaName'], ch['schema']).deserialize_cdr(
            payload, ch['schemaName'])
        ns = sorted({m.ns for m in arr.markers})
        assert ns == ['axle', 'body', 'pad', 'strut', 'wheel']
        assert len(arr.markers) == 14
        assert all(m.header.frame_id == 'map' for m in arr.markers)
        assert log_time == 2_000_000_000
        strut = {m.id: m for m in arr.markers if m.ns == 'strut'}
        assert strut[0].color.r > strut[0].color.b and strut[3].color.b > strut[3].color.r
    finally:
        view.close()


def test_a_port_in_use_is_a_clear_error():
    view = LiveView('127.0.0.1', 0)
    try:
        with pytest.raises(LiveViewError, match='cannot start'):
            LiveView('127.0.0.1', view.port)
    finally:
        view.close()


LAYOUT = Path(__file__).resolve().parents[1] / 'foxglove' / 'fd_layout.json'


def _layout_paths() -> list[str]:
    doc = json.loads(LAYOUT.read_text())
    out = []
    for cfg in doc['configById'].values():
        out += [p['value'] for p in cfg.get('paths', [])]
    return out


def test_the_layout_names_real_topics_and_fields():
    """Every plotted path of the shipped layout is a graph topic and a field of its type."""
    from fd_bringup.bag.recorder import known_type
    doc = json.loads(LAYOUT.read_text())
    panels = set(doc['configById'])
    assert {p.split('!')[0] for p in panels} >= {'3D', 'Plot', 'StateTransitions'}
    three_d = next(c for k, c in doc['configById'].items() if k.startswith('3D!'))
    assert VIZ_TOPIC in three_d['topics']

    def leaves(node):
        if isinstance(node, str):
            return {node}
        return leaves(node['first']) | leaves(node['second'])
    assert leaves(doc['layout']) == panels          # every panel is placed, none is missing

    ts = bagio.typestore()
    paths = _layout_paths()
    topics = set()
    for path in paths:
        topic, _, rest = path.partition('.')
        msgtype = known_type(topic)
        assert msgtype is not None, f'{path}: {topic} is not a graph topic'
        topics.add(topic)
        field, _, index = rest.partition('[')
        defs = dict(ts.fielddefs[msgtype][1])
        assert field in defs, f'{path}: {msgtype} has no field {field!r}'
        if index:
            kind, (_elem, length) = defs[field]
            assert int(index.rstrip(']')) < length, f'{path}: index out of range'
    # working spaces, friction forces, currents, body acceleration, switching state
    assert {'/plant/working_space', '/plant/state', '/controller/status'} <= topics
    assert {f'/{c}/friction_force' for c in ('fl', 'fr', 'rl', 'rr')} <= topics
    assert {f'/{c}/valve_current' for c in ('fl', 'fr', 'rl', 'rr')} <= topics


def _parse(*argv: str):
    import argparse

    from fd_bringup.live.liveview import add_options
    ap = argparse.ArgumentParser()
    add_options(ap)
    return ap.parse_args(list(argv))


def test_options_are_validated_before_anything_starts():
    from fd_bringup.live.liveview import options_from_args
    assert options_from_args(_parse()) is None
    assert options_from_args(_parse('--foxglove', '--foxglove-port', '0')).host == '127.0.0.1'
    with pytest.raises(LiveViewError, match='loopback'):
        options_from_args(_parse('--foxglove', '--foxglove-host', '0.0.0.0'))
    opts = options_from_args(_parse('--foxglove', '--foxglove-host', '0.0.0.0',
                                    '--foxglove-allow-remote', '--foxglove-port', '0'))
    assert opts.allow_remote and opts.host == '0.0.0.0'
    with pytest.raises(LiveViewError, match='TCP port'):
        options_from_args(_parse('--foxglove', '--foxglove-port', '70000'))
    with pytest.raises(LiveViewError, match='rate'):
        options_from_args(_parse('--foxglove', '--foxglove-port', '0', '--foxglove-rate', '-1'))
    view = LiveView('127.0.0.1', 0)
    try:
        with pytest.raises(LiveViewError, match='cannot be bound'):
            options_from_args(_parse('--foxglove', '--foxglove-port', str(view.port)))
    finally:
        view.close()


def test_bridge_arguments_carry_the_options_and_the_plant_geometry():
    from fd_bringup.live.liveview import LiveViewOptions, bridge_ros_args
    args = bridge_ros_args(LiveViewOptions(port=9001, max_rate=20.0),
                           {'model': 'quarter_car', 'full_car.a': 1.3})
    pairs = dict(a.split(':=') for a in args[1::2])
    assert args[0::2] == ['-p'] * len(pairs)
    assert pairs['port'] == '9001' and pairs['host'] == '127.0.0.1'
    assert pairs['allow_remote'] == 'false' and pairs['rear_axle'] == 'false'
    assert float(pairs['max_rate']) == 20.0 and float(pairs['a']) == 1.3


def test_frames_follow_the_state():
    from fd_bringup.live.viz_geometry import CarState
    view = LiveView('127.0.0.1', 0)
    try:
        g = view.geometry
        st = CarState(heave=0.02, pitch=0.01, roll=-0.005,
                      unsprung=np.array([0.001, 0.002, 0.003, 0.004]))
        msg = bagio.typestore().deserialize_cdr(view.tf_cdr(st, 5), 'tf2_msgs/msg/TFMessage')
        by = {t.child_frame_id: t for t in msg.transforms}
        assert set(by) == {'base_link', 'wheel_fl', 'wheel_fr', 'wheel_rl', 'wheel_rr'}
        assert all(t.header.frame_id == 'map' and t.header.stamp.nanosec == 5
                   for t in msg.transforms)
        z0 = g.pad_height + g.wheel_radius
        assert np.isclose(by['base_link'].transform.translation.z, z0 + g.strut_length + 0.02)
        assert np.isclose(by['wheel_rr'].transform.translation.z, z0 + 0.004)
        assert np.isclose(by['wheel_fl'].transform.translation.x, g.a)
        q = by['base_link'].transform.rotation
        assert q.y > 0 and q.x < 0      # REP 103: nose down (+pitch), right side up (-roll)
    finally:
        view.close()
