"""ROS node ``foxglove_bridge``: the graph's topics and the car in 3D, live in Foxglove.

Serves every topic of the ROS graph (found by discovery every ``discovery_period``) on a
Foxglove WebSocket server (:class:`fd_bringup.live.liveview.LiveView`: ``ros2msg`` schemas, CDR
payloads, at most ``max_rate`` messages per second and topic). A topic is subscribed to,
serialised (``raw=True``, as the recorder does) and best-effort (no acknowledgements, no
back-pressure on the graph's writers), only while a Foxglove client subscribes to it, so an
unwatched live view costs the graph nothing and the analysis topics (``plant/state``,
``<c>/drive_state``, ``controller/status``) stay unbuilt until someone looks at them.

From ``/plant/state`` it draws the car on its four-poster at ``marker_rate``:
``visualization_msgs/MarkerArray`` on ``/viz/car``, to Foxglove and (while a ROS subscriber
is there, e.g. RViz) on the ROS topic; the frames ``map`` -> ``base_link`` / ``wheel_<c>``
go to Foxglove on ``/tf`` (``tf2_msgs`` is not among the ROS wheels here, so not on ROS).

It is not an fd graph node: the lockstep master neither waits for it nor counts it.
``fdsim run --foxglove`` starts it; by hand::

    ros2 run fd_bringup foxglove_bridge --ros-args -p port:=8765

Parameters (read-only): ``host`` (127.0.0.1; a non-loopback address needs
``allow_remote``), ``port``, ``max_rate`` [Hz], ``marker_rate`` [Hz], ``discovery_period``
[s], ``exclude`` (topic names not served), the car's ``a``, ``b``, ``track_front``,
``track_rear`` [m], ``rear_axle``, ``exaggeration`` and ``friction_full_scale`` [N].
"""

from __future__ import annotations

from typing import Any

from fd_common.main import run_nodes
from fd_common.msgtypes import message_class
from fd_common.schema import ParameterError
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from fd_bringup.bag import bagio
from fd_bringup.live.liveview import (
    STATE_TOPIC,
    VIZ_TOPIC,
    VIZ_TYPE,
    LiveView,
    check_bind,
)
from fd_bringup.live.viz_geometry import CarGeometry

#: display subscriptions: never slow a writer down, never hold a history
QOS_VIEW = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                      reliability=ReliabilityPolicy.BEST_EFFORT,
                      durability=DurabilityPolicy.VOLATILE)
#: latched topics (the run metadata): the one sample there is
QOS_LATCHED_VIEW = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                              reliability=ReliabilityPolicy.RELIABLE,
                              durability=DurabilityPolicy.TRANSIENT_LOCAL)
QOS_VIZ = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                     reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.VOLATILE)

_GEOM = CarGeometry()
#: name -> (default, description, unit, range)
PARAMS: dict[str, tuple[Any, str, str, tuple[float, float] | None]] = {
    'host': ('127.0.0.1', 'address the WebSocket server binds', '', None),
    'port': (8765, 'TCP port of the WebSocket server (0: a free one)', '', (0, 65535)),
    'allow_remote': (False, 'allow a non-loopback host (no authentication!)', '', None),
    'max_rate': (50.0, 'most messages per second and topic sent to Foxglove (0: all)', 'Hz',
                 (0.0, 100000.0)),
    'marker_rate': (30.0, 'rate of the car markers and frames (0: none)', 'Hz', (0.0, 1000.0)),
    'discovery_period': (1.0, 'period of the topic discovery', 's', (0.05, 60.0)),
    'exclude': (['/clock'], 'topics not served', '', None),
    'a': (_GEOM.a, 'centre of gravity to the front suspension line', 'm', (0.0, 100.0)),
    'b': (_GEOM.b, 'centre of gravity to the rear suspension line', 'm', (0.0, 100.0)),
    'track_front': (_GEOM.track_front, 'front track', 'm', (0.0, 100.0)),
    'track_rear': (_GEOM.track_rear, 'rear track', 'm', (0.0, 100.0)),
    'rear_axle': (True, 'draw the rigid rear axle (the 7-DOF car)', '', None),
    'exaggeration': (1.0, 'display factor on displacements and angles', '', (0.0, 1000.0)),
    'friction_full_scale': (1000.0, 'friction force at which a strut colour saturates', 'N',
                            (1e-6, 1e9)),
}


def _descriptor(name: str) -> ParameterDescriptor:
    default, text, unit, rng = PARAMS[name]
    d = ParameterDescriptor(name=name, read_only=True,
                            description=text + (f' [{unit}]' if unit else ''))
    if rng is not None and isinstance(default, float):
        d.floating_point_range = [FloatingPointRange(from_value=float(rng[0]),
                                                     to_value=float(rng[1]))]
    elif rng is not None and isinstance(default, int) and not isinstance(default, bool):
        d.integer_range = [IntegerRange(from_value=int(rng[0]), to_value=int(rng[1]), step=1)]
    return d


class FoxgloveBridge(Node):
    """See the module docstring."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__('foxglove_bridge', **kwargs)
        v: dict[str, Any] = {}
        for name, (default, *_rest) in PARAMS.items():
            v[name] = self.declare_parameter(name, default, _descriptor(name)).value
        self.values = v
        check_bind(v['host'], v['allow_remote'])
        geom = CarGeometry(a=v['a'], b=v['b'], track_front=v['track_front'],
                           track_rear=v['track_rear'], exaggeration=v['exaggeration'])
        self.view = LiveView(v['host'], int(v['port']), allow_remote=v['allow_remote'],
                             max_rate=v['max_rate'], marker_rate=v['marker_rate'],
                             geometry=geom, friction_full_scale=v['friction_full_scale'],
                             rear_axle=v['rear_axle'], name='fd')
        self.exclude = set(v['exclude'])
        self.types: dict[str, str] = {}
        self.subs: dict[str, Any] = {}
        self.rx = 0
        self.viz_pub = self.create_publisher(message_class(VIZ_TYPE, 'viz'), VIZ_TOPIC,
                                             QOS_VIZ)
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(v['discovery_period'], self._discover, clock=steady)
        self.create_timer(0.1, self._sync, clock=steady)
        if v['marker_rate'] > 0:
            self.create_timer(1.0 / v['marker_rate'], self._markers, clock=steady)
        self._discover()
        line = (f'foxglove: serving on {self.view.url} (open it in the Foxglove app or '
                'https://app.foxglove.dev: Open connection > Foxglove WebSocket)')
        self.get_logger().info(line)
        print(line, flush=True)

    # topics --------------------------------------------------------------------------------
    def _discover(self) -> None:
        for name, types in self.get_topic_names_and_types():
            if name in self.types or name in self.exclude or not types:
                continue
            msgtype = types[0]
            try:
                message_class(msgtype, name)
            except ParameterError:
                self.types[name] = ''           # not importable here: never served
                continue
            self.types[name] = msgtype if self.view.advertise(name, msgtype) else ''

    def _sync(self) -> None:
        """Hold a ROS subscription exactly for the topics a client watches."""
        for name, msgtype in self.types.items():
            if not msgtype:
                continue
            want = self.view.watched(name) or (
                name == STATE_TOPIC and self.viz_pub.get_subscription_count() > 0)
            sub = self.subs.get(name)
            if want and sub is None:
                qos = QOS_LATCHED_VIEW if name == bagio.METADATA_TOPIC else QOS_VIEW
                self.subs[name] = self.create_subscription(
                    message_class(msgtype, name), name,
                    lambda data, n=name: self._on_msg(n, data), qos, raw=True)
            elif not want and sub is not None:
                self.destroy_subscription(sub)
                del self.subs[name]

    def _on_msg(self, name: str, data: bytes) -> None:
        self.rx += 1
        self.view.offer(name, data)

    def _markers(self) -> None:
        ros = self.viz_pub.get_subscription_count() > 0
        cdr = self.view.tick(ros=ros)
        if cdr is not None and ros:
            self.viz_pub.publish(cdr)

    def close(self) -> None:
        self.view.close()
        sent = sum(self.view.stats().values())
        line = f'foxglove: {self.rx} messages received, {sent} sent to Foxglove'
        print(line, flush=True)


def main(args: list[str] | None = None) -> int:
    """``ros2 run fd_bringup foxglove_bridge``; SIGINT/SIGTERM stop it."""
    # the EventsExecutor, many events per call (fd_common.main.spin): spin_once serves one
    # callback per wait and, at the graph's thousands of messages a second, would cost more
    # than the messages themselves
    return run_nodes(lambda out: out.append(FoxgloveBridge()), args, 'foxglove_bridge',
                     executor='events')


if __name__ == '__main__':
    raise SystemExit(main())
