"""Intra-process delivery between nodes of one process (fd_common.intra).

The nodes live in a private rclpy Context of the test process (their own registry); an
observer in a second Context stands for a subscriber outside the process.
"""

from __future__ import annotations

import rclpy
from builtin_interfaces.msg import Time
from fd_bringup.probe import Probe
from fd_common.main import make_executor
from fd_common.node import FdNode
from fd_common.qos import QOS_CLOCK, stream_qos
from fd_common.schema import ParamSpec
from rclpy.parameter import Parameter
from rclpy.serialization import deserialize_message
from rosgraph_msgs.msg import Clock
from std_msgs.msg import UInt64

from fd_common import intra
from fd_msgs.msg import FrictionForce


class _Node(FdNode):
    def __init__(self, name: str, **kw) -> None:
        super().__init__(name, [ParamSpec('dummy', 'int', 0, 'unused')], default_rate=500.0,
                         **kw)


def _overrides(intra_on: bool = True, sim_time: bool = False) -> list[Parameter]:
    out = [Parameter('time_mode', value='lockstep'), Parameter('intra_process', value=intra_on)]
    if sim_time:
        out.append(Parameter('use_sim_time', value=True))
    return out


class _Graph:
    def __init__(self, domain: int) -> None:
        self.ctx = rclpy.Context()
        rclpy.init(context=self.ctx, domain_id=domain)
        self.nodes: list[FdNode] = []
        self.ex = make_executor('events', context=self.ctx)

    def node(self, name: str, **kw) -> FdNode:
        n = _Node(name, context=self.ctx, parameter_overrides=_overrides(**kw))
        self.nodes.append(n)
        self.ex.add_node(n)
        return n

    def spin(self, seconds: float) -> None:
        import time
        t_end = time.monotonic() + seconds
        while time.monotonic() < t_end:
            self.ex.spin_once(timeout_sec=0.05)

    def close(self) -> None:
        for n in reversed(self.nodes):
            n.destroy_node()
        self.ex.shutdown()
        rclpy.try_shutdown(context=self.ctx)


def test_local_delivery_without_dds_then_dds_for_an_outside_subscriber(domain):
    g = _Graph(domain)
    try:
        a, b = g.node('a'), g.node('b')
        got: list[int] = []
        b.fd_subscription(UInt64, 'chain', lambda m: got.append(m.data), stream_qos(True))
        pub = a.fd_publisher(UInt64, 'chain', stream_qos(True))
        assert isinstance(pub, intra.IntraPublisher)
        reg = intra.registry(g.ctx)
        for k in range(100):
            pub.publish(UInt64(data=k))
        assert got == list(range(100))            # synchronous, ordered, no DDS
        assert reg.delivered >= 100
        dds0 = reg.via_dds
        # a subscriber outside this Context: from now on the topic goes through DDS only,
        # and the local subscriber gets the DDS copy (each message once)
        probe = Probe(domain, name='outside')
        try:
            box = probe.subscribe(UInt64, '/chain', stream_qos(True))
            assert probe.spin_until(lambda: pub.get_subscription_count() >= 2, 20.0)
            for k in range(100, 300):
                pub.publish(UInt64(data=k))
                if k % 20 == 0:        # keep both readers within their history depth
                    probe.spin_for(0.05)
                    g.spin(0.05)
            probe.spin_until(lambda: box and box[-1][1].data == 299, 20.0)
            assert len(box) >= 200 - intra.IntraPublisher.REFRESH
            assert [m.data for _, m in box] == list(range(300 - len(box), 300))
            g.spin(0.5)
            assert reg.via_dds > dds0
            # every message reached the local subscriber exactly once, in order
            assert got == list(range(300))
        finally:
            probe.close()
    finally:
        g.close()


def test_cascade_is_a_flat_fifo_not_a_recursion(domain):
    g = _Graph(domain)
    try:
        a, b = g.node('a'), g.node('b')
        n_total = 20000                       # far beyond the recursion limit
        pa = a.fd_publisher(UInt64, 'ping', stream_qos(True))
        pb = b.fd_publisher(UInt64, 'pong', stream_qos(True))
        seen: list[int] = []
        b.fd_subscription(UInt64, 'ping', lambda m: pb.publish(UInt64(data=m.data + 1)),
                              stream_qos(True))

        def on_pong(m: UInt64) -> None:
            seen.append(m.data)
            if m.data < n_total:
                pa.publish(UInt64(data=m.data + 1))
        a.fd_subscription(UInt64, 'pong', on_pong, stream_qos(True))
        pa.publish(UInt64(data=0))
        g.spin(2.0)                           # a drain that used its budget resumes later
        assert seen == list(range(1, n_total + 2, 2))
    finally:
        g.close()


def test_raw_subscriber_gets_the_cdr_bytes(domain):
    g = _Graph(domain)
    try:
        a, b = g.node('a'), g.node('b')
        raw: list[bytes] = []
        b.fd_subscription(FrictionForce, 'ff', raw.append, stream_qos(True), raw=True)
        pub = a.fd_publisher(FrictionForce, 'ff', stream_qos(True))
        m = FrictionForce(step=7, friction_force=-12.5, normal_force=40.0)
        m.header.stamp = Time(sec=1, nanosec=2)
        pub.publish(m)
        assert len(raw) == 1 and isinstance(raw[0], bytes)
        back = deserialize_message(raw[0], FrictionForce)
        assert (back.step, back.friction_force, back.normal_force) == (7, -12.5, 40.0)
        assert back.header.stamp.nanosec == 2
    finally:
        g.close()


def test_clock_hub_sets_every_local_clock(domain):
    g = _Graph(domain)
    try:
        master = g.node('master')
        users = [g.node(f'user{i}', sim_time=True) for i in range(3)]
        reg = intra.registry(g.ctx)
        clock_entries = reg.subs['/clock']
        assert len(clock_entries) == 3
        assert sum(e.callback is not None for e in clock_entries) == 1   # one hub
        pub = master.fd_publisher(Clock, '/clock', QOS_CLOCK)
        pub.publish(Clock(clock=Time(sec=3, nanosec=500)))
        for u in users:
            assert u.get_clock().now().nanoseconds == 3 * 10**9 + 500
        # the hub leaves: another node's TimeSource takes over
        hub = next(e.node for e in clock_entries if e.callback is not None)
        g.nodes.remove(hub)
        g.ex.remove_node(hub)
        hub.destroy_node()
        pub.publish(Clock(clock=Time(sec=4, nanosec=0)))
        for u in users:
            if u is not hub:
                assert u.get_clock().now().nanoseconds == 4 * 10**9
    finally:
        g.close()


def test_off_without_the_parameter_and_in_realtime(domain):
    g = _Graph(domain)
    try:
        plain = g.node('plain', intra_on=False)
        assert not isinstance(plain.fd_publisher(UInt64, 'x', 10), intra.IntraPublisher)
        rt = _Node('rt', context=g.ctx, parameter_overrides=[
            Parameter('time_mode', value='realtime'), Parameter('intra_process', value=True)])
        g.nodes.append(rt)
        # realtime (wall-clock timers, watched streams, optional DDS deadline): never intra
        assert not isinstance(rt.fd_publisher(UInt64, 'y', 10), intra.IntraPublisher)
    finally:
        g.close()


def test_fd_node_leaves_rclpy_node_methods_as_they_are():
    """In-process delivery comes through FdNode's own factories (fd_publisher, ...), not by
    overriding rclpy's Node API, so an rclpy release that changes those signatures cannot
    break it silently."""
    from rclpy.node import Node
    for name in ('create_publisher', 'create_subscription', 'create_timer',
                 'destroy_publisher', 'destroy_subscription'):
        assert getattr(FdNode, name) is getattr(Node, name), name
