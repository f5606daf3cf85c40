"""ROS node ``fault_relay``: a message-drop and latency proxy for one topic.

The fault injector (:mod:`fd_bringup.faults.injector`) remaps the subscriber of a topic to
the relay's output and starts one relay per faulted topic::

    publisher --/rr/valve_current--> fault_relay --/fault/rr/valve_current--> /rr/drive
                                                  (drive: -r /rr/valve_current:=/fault/rr/...)

The relay forwards the serialized messages unchanged (no deserialisation, no reordering),
dropping each with probability ``drop_rate`` and delaying each by ``latency`` seconds; both
can be changed at runtime (``ros2 param set /fault_relay_rr_valve_current drop_rate 0.2``).
It subscribes with the plain stream QoS (matches any publisher of the graph) and publishes
with the watched-stream QoS of the subscriber (``stale_timeout``; it offers the deadline and
liveliness, so it connects whether the subscriber has ``qos_watchdog`` or not), so the
subscriber's watchdog sees exactly the faulted stream. Counts are reported on
/diagnostics (``received``, ``forwarded``, ``dropped``).
"""

from __future__ import annotations

import random
import time
from collections import deque
from typing import Any

from diagnostic_msgs.msg import DiagnosticStatus
from fd_common.main import run_node
from fd_common.msgtypes import message_class
from fd_common.node import FdNode
from fd_common.qos import QOS_STREAM, stream_qos, watched_qos
from fd_common.schema import ParameterError, ParamSpec

RELAY_SPECS = [
    ParamSpec('input', 'str', '', 'topic to read (fully qualified)', read_only=True),
    ParamSpec('output', 'str', '', 'topic to write (fully qualified; the subscriber is '
              'remapped to it)', read_only=True),
    ParamSpec('msg_type', 'str', '', 'message type, package/msg/Name (e.g. '
              'fd_msgs/msg/ValveCommand)', read_only=True),
    ParamSpec('drop_rate', 'float', 0.0, 'probability that a message is dropped', unit='1',
              lo=0.0, hi=1.0),
    ParamSpec('latency', 'float', 0.0, 'delay added to every forwarded message', unit='s',
              lo=0.0, hi=10.0),
    ParamSpec('seed', 'int', 1, 'seed of the drop decisions', lo=0, hi=2**31 - 1,
              read_only=True),
]


class FaultRelay(FdNode):
    """See the module docstring."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__('fault_relay', RELAY_SPECS, default_rate=1000.0, **kwargs)
        for k in ('input', 'output'):
            if not self.values[k].startswith('/'):
                raise ParameterError(f'{k}: {self.values[k]!r} must be a fully qualified topic')
        if self.values['input'] == self.values['output']:
            raise ParameterError('output: must differ from input')
        cls = message_class(self.values['msg_type'])
        self.rng = random.Random(self.values['seed'])
        self.received = 0
        self.forwarded = 0
        self.dropped = 0
        self.queue: deque[tuple[float, bytes]] = deque()
        t = self.values['stale_timeout']
        out_qos = stream_qos(True) if self.lockstep else watched_qos(t, t)
        in_qos = stream_qos(True) if self.lockstep else QOS_STREAM
        self.pub = self.fd_publisher(cls, self.values['output'], out_qos)
        self.fd_subscription(cls, self.values['input'], self._on_msg, in_qos, raw=True)
        self._timer = self.fd_timer(0.001, self._release)
        self._timer.cancel()
        self._report()
        self.get_logger().info(f'relay {self.values["input"]} -> {self.values["output"]}: '
                               f'drop {self.values["drop_rate"]:g}, latency '
                               f'{self.values["latency"]:g} s')

    def apply_values(self, values: dict[str, Any], changed: set[str]) -> None:
        self.get_logger().warning(f'relay {values["input"]}: drop_rate {values["drop_rate"]:g},'
                                  f' latency {values["latency"]:g} s')
        self._report()

    def _report(self) -> None:
        v = self.values
        level = DiagnosticStatus.OK if v['drop_rate'] == 0 and v['latency'] == 0 else \
            DiagnosticStatus.WARN
        self.set_status('relay', level, f'{v["input"]}: drop_rate {v["drop_rate"]:g}, latency '
                        f'{v["latency"]:g} s', received=self.received,
                        forwarded=self.forwarded, dropped=self.dropped,
                        drop_rate=v['drop_rate'], latency=v['latency'])

    def _on_msg(self, data: bytes) -> None:
        self.received += 1
        if self.values['drop_rate'] > 0 and self.rng.random() < self.values['drop_rate']:
            self.dropped += 1
            return
        lat = self.values['latency']
        if lat <= 0 and not self.queue:
            self.pub.publish(data)
            self.forwarded += 1
            return
        self.queue.append((time.monotonic() + lat, data))
        if self._timer.is_canceled():
            self._timer.reset()

    def _release(self) -> None:
        now = time.monotonic()
        while self.queue and self.queue[0][0] <= now:
            self.pub.publish(self.queue.popleft()[1])
            self.forwarded += 1
        if not self.queue:
            self._timer.cancel()

    def publish_diagnostics(self) -> None:
        if 'relay' in self._diag_status:
            level, msg, vals = self._diag_status['relay']
            vals.update(received=str(self.received), forwarded=str(self.forwarded),
                        dropped=str(self.dropped))
        super().publish_diagnostics()


def main(args: list[str] | None = None) -> int:
    return run_node(FaultRelay, args, name='fault_relay')


if __name__ == '__main__':
    raise SystemExit(main())
