"""fd_road's node as a real process (as `ros2 run fd_road road` starts it) and in-process."""

from __future__ import annotations

import math
import time

import pytest
from builtin_interfaces.msg import Time
from fd_bringup.probe import get_parameters, set_parameters
from fd_common.qos import QOS_CLOCK, stream_qos
from rosgraph_msgs.msg import Clock

from fd_bringup import procs
from fd_msgs.msg import RoadProfile


def test_executable_is_the_ament_python_layout():
    exe = procs.executable('fd_road', 'road')
    assert exe == procs.install_prefix() / 'fd_road' / 'lib' / 'fd_road' / 'road'
    from ament_index_python.packages import get_packages_with_prefixes
    pk = get_packages_with_prefixes()
    for name in ('fd_road', 'fd_msgs', 'fd_plant', 'fd_drive', 'fd_controller', 'fd_bringup'):
        assert name in pk, name
    assert (procs.install_prefix() / 'fd_road' / 'share' / 'ament_index' / 'resource_index'
            / 'packages' / 'fd_road').exists()


def test_realtime_rate_within_2_percent(launch, probe):
    launch('road', 'fd_road', 'road', ['-p', 'time_mode:=realtime', '-p', 'mode:=four_poster',
                                       '-p', 'pattern:=bounce', '-p', 'amplitude:=0.01'])
    box = probe.subscribe(RoadProfile, 'road/profile')
    assert probe.spin_until(lambda: len(box) > 10, 30.0), 'no road/profile'
    probe.spin_for(1.0)  # settle (late-joiner backlog drained)
    # the publisher's own sample counter over 5 s: the rate it achieved, independent of how
    # many samples this observer took on a loaded machine
    s0, t0 = box[-1][1].step, time.monotonic()
    probe.spin_for(5.0)
    rate = (box[-1][1].step - s0) / (time.monotonic() - t0)
    assert abs(rate - 500.0) <= 0.02 * 500.0, rate
    msg = box[-1][1]
    assert msg.header.stamp.sec > 0 and len(msg.z0) == 4


def _lockstep_profiles(launch, probe, n_steps: int, name: str) -> list[tuple]:
    launch(name, 'fd_road', 'road', ['-p', 'time_mode:=lockstep', '-p', 'mode:=pseudo_random',
                                     '-p', 'seed:=7', '-r', f'__node:={name}',
                                     '-r', f'road/profile:=/{name}/profile'])
    box = probe.subscribe(RoadProfile, f'/{name}/profile', stream_qos(True))
    pub = probe.node.create_publisher(Clock, '/clock', QOS_CLOCK)
    sub = probe.subs[f'/{name}/profile']
    assert probe.spin_until(lambda: pub.get_subscription_count() > 0
                            and sub.get_publisher_count() > 0, 30.0)
    for k in range(0, n_steps, 10):
        ns = k * 2_000_000
        pub.publish(Clock(clock=Time(sec=ns // 10**9, nanosec=ns % 10**9)))
        # the road runs `lookahead` (20) steps ahead of the clock; take them before the next
        assert probe.spin_until(lambda k=k: len(box) >= min(k + 21, n_steps), 30.0), (
            k, sorted(set(range(k + 21)) - {m.step for _, m in box}), len(box))
    assert probe.spin_until(lambda: len(box) >= n_steps, 30.0), len(box)
    probe.node.destroy_publisher(pub)  # its latched history must not reach the next road
    return [(m.step, tuple(m.z0), tuple(m.z0_dot)) for _, m in box[:n_steps]]


def test_same_seed_same_profile(launch, probe):
    a = _lockstep_profiles(launch, probe, 200, 'road_a')
    b = _lockstep_profiles(launch, probe, 200, 'road_b')
    assert [s for s, _, _ in a] == list(range(200))
    assert a == b
    assert any(abs(z[3]) > 1e-4 for _, z, _ in a)


def test_bad_start_parameter_is_one_line_error(launch):
    p = launch('road_bad', 'fd_road', 'road', ['-p', 'speed:=-1.0', '-p', 'mode:=bump'])
    deadline = time.monotonic() + 60
    while p.alive() and time.monotonic() < deadline:
        time.sleep(0.1)
    assert p.poll() == 2
    text = p.log_text()
    assert 'Traceback' not in text
    assert 'speed' in p.last_error()


def test_runtime_bad_values_refused_node_keeps_running(launch, probe):
    launch('road', 'fd_road', 'road', ['-p', 'time_mode:=realtime'])
    box = probe.subscribe(RoadProfile, 'road/profile')
    assert probe.spin_until(lambda: len(box) > 0, 30.0)
    before = get_parameters(probe, '/road', ['amplitude', 'speed', 'mode', 'frequency'])
    cases = {'amplitude': math.nan, 'speed': -3.0, 'mode': 'warp_drive', 'frequency': math.inf}
    for name, bad in cases.items():
        res = set_parameters(probe, '/road', {name: bad})
        assert not res[0].successful, name
        assert res[0].reason and '\n' not in res[0].reason, res[0].reason
    res = set_parameters(probe, '/road', {'mode': 'csv', 'csv_path': '/nonexistent/road.csv'},
                         atomic=True)
    assert not res[0].successful and 'road.csv' in res[0].reason
    assert get_parameters(probe, '/road', ['amplitude', 'speed', 'mode', 'frequency']) == before
    defaults = get_parameters(probe, '/road', ['mode', 'amplitude', 'speed'])
    assert defaults[0] == 'zero' and math.isfinite(defaults[1]) and defaults[2] > 0
    n = len(box)
    probe.spin_for(0.5)
    assert len(box) > n, 'node stopped publishing after refused parameters'
    ok = set_parameters(probe, '/road', {'mode': 'four_poster', 'amplitude': 0.02}, atomic=True)
    assert all(r.successful for r in ok)
    probe.spin_for(0.3)
    assert max(max(abs(v) for v in m.z0) for _, m in box[-50:]) > 0.0


@pytest.mark.parametrize('kind', ['in_process'])
def test_in_process_road_and_probe(kind, domain):
    """Several nodes in one executor and a private Context (fast variant of the harness)."""
    import rclpy
    from fd_road.node import RoadNode
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.parameter import Parameter

    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=domain)
    try:
        node = RoadNode(context=ctx, parameter_overrides=[
            Parameter('time_mode', value='realtime'), Parameter('mode', value='four_poster'),
            Parameter('amplitude', value=0.01), Parameter('frequency', value=2.0)])
        sink = rclpy.create_node('sink', context=ctx)
        got: list[RoadProfile] = []
        sink.create_subscription(RoadProfile, 'road/profile', got.append, 10)
        ex = SingleThreadedExecutor(context=ctx)
        ex.add_node(node)
        ex.add_node(sink)
        deadline = time.monotonic() + 20
        while len(got) < 50 and time.monotonic() < deadline:
            ex.spin_once(timeout_sec=0.05)
        assert len(got) >= 50
        res = node.set_parameters([Parameter('amplitude', value=float('nan'))])
        assert not res[0].successful and 'amplitude' in res[0].reason
        assert node.values['amplitude'] == 0.01
        ex.shutdown()
        node.destroy_node()
        sink.destroy_node()
    finally:
        rclpy.try_shutdown(context=ctx)
