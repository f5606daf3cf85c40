"""ROS node ``road``: the four-poster / road emulator.

Publishes ``road/profile`` (fd_msgs/RoadProfile) at ``rate`` (default 500 Hz).
Realtime mode: a wall-clock timer. Lockstep mode: one profile per ``/clock`` tick of the
lockstep master, for the steps this node's rate falls on. Every field of
``fd_road.core.RoadParams`` is a parameter; invalid values are refused with a reason and the
node keeps publishing with its last good values.
"""

from __future__ import annotations

from typing import Any

from fd_common.lockstep import decimation
from fd_common.main import run_node
from fd_common.node import FdNode
from fd_common.qos import QOS_CLOCK, stream_qos
from fd_common.schema import ParameterError
from rosgraph_msgs.msg import Clock

from fd_msgs.msg import RoadProfile
from fd_road.core import RoadModel
from fd_road.params import build_road, road_node_specs


class RoadNode(FdNode):
    """Road / four-poster node (see module docstring).

    In lockstep the profile depends on time only, so the node publishes ``lookahead`` steps
    ahead of the clock: the plant never waits for the road, and the road stays a bounded
    number of steps ahead of the master's barrier.
    """

    def __init__(self, **kwargs: Any) -> None:
        super().__init__('road', road_node_specs(), default_rate=500.0, **kwargs)
        self.qos = stream_qos(self.lockstep)
        self.decim = decimation(self.values['exchange_rate'], self.rate)
        self.model = self._make_model(self.values)
        self.pub = self.fd_publisher(RoadProfile, 'road/profile', self.qos)
        self.step = 0
        self.published = -1
        if self.lockstep:
            self.fd_subscription(Clock, '/clock', self._on_clock, QOS_CLOCK)
        else:
            self.start_realtime(self._on_timer)
        self.get_logger().info(f'road: {self.values["mode"]}, {self.rate:g} Hz, {self.mode}')

    @staticmethod
    def _make_model(values: dict[str, Any]) -> RoadModel:
        return build_road(values)

    def check_values(self, values: dict[str, Any]) -> None:
        self._make_model(values)  # raises FdError with a one-line reason

    def apply_values(self, values: dict[str, Any], changed: set[str]) -> None:
        self.model = self._make_model(values)
        self.get_logger().info(f'road parameters changed: {", ".join(sorted(changed))}')

    def _publish(self, step: int, t: float) -> None:
        z0, z0_dot = self.model.sample(t)
        msg = RoadProfile()
        msg.header.stamp = self.stamp_for_step(step)
        msg.header.frame_id = 'road'
        msg.step = step
        msg.z0 = [float(v) for v in z0]
        msg.z0_dot = [float(v) for v in z0_dot]
        self.pub.publish(msg)
        for w in self.model.take_new_warnings():
            self.get_logger().warning(w)
            self.set_status('limits', 1, w)

    def _on_clock(self, msg: Clock) -> None:
        ns = msg.clock.sec * 1_000_000_000 + msg.clock.nanosec
        step = int(round(ns / self.exchange_dt_ns))
        last = step + self.values['lookahead'] * self.decim
        k = self.published + 1
        while k <= last:
            if k % self.decim == 0:
                self._publish(k, k * self.exchange_dt_ns * 1e-9)
            k += 1
        self.published = max(self.published, last)

    def _on_timer(self) -> None:
        self._publish(self.step, self.step / self.rate)   # evenly spaced samples
        self.step += 1


def main(args: list[str] | None = None) -> int:
    return run_node(RoadNode, args, name='road')


if __name__ == '__main__':
    raise SystemExit(main())


__all__ = ['RoadNode', 'main', 'ParameterError']
