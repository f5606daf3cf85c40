"""ROS node ``lockstep_master``: the one clock of a lockstep run.

It waits until the graph is ready: every topic in ``ready_topics`` has its publishers and
subscribers in the ROS graph, every node of ``ready_nodes`` and every fd node the graph shows
on those topics has reported its DDS matching on ``/lockstep/matching``
(``fd_common.node.FdNode.report_matching``, :meth:`LockstepMaster.reporting_nodes`), and
every reported endpoint on a listed topic is matched by DDS with all of that topic's
expected peers (``fd_common.lockstep.matching_missing``; the graph's counts run ahead of DDS
matching, and a run started on them alone lost up to 0.9 s on its first steps, waiting for
the reliable protocol to repair what unmatched writers had sent). Then it publishes
``/clock`` = t_0, and advances the clock to t_k only when the plant has published its
working spaces stamped k (``plant/working_space``, every step: the barrier; every input of
the steps before k has then been consumed) and, with ``wait_recorder``, the recorder is at
most ``recorder_lag`` steps behind.
After ``duration`` it publishes the final tick and ``lockstep/done``.

``/clock`` ticks at ``clock_rate`` (the bring-up sets the controller rate): the tick t_k is
published once the plant has published step k, so sim time never runs ahead of the slowest
input. Message stamps stay exact per exchange step (they come from the step index); only
the ROS clocks of the nodes (``use_sim_time``) move in ``1/clock_rate`` increments, which
saves one ``/clock`` delivery per node per exchange step.

The barrier is keyed by the integer step index carried in every fd message, so the run is
the same at any machine load and in either process model.
"""

from __future__ import annotations

import time
from typing import Any

from diagnostic_msgs.msg import DiagnosticStatus
from fd_common.lockstep import decimation, decode_matching, matching_missing
from fd_common.main import run_node
from fd_common.node import FdNode
from fd_common.params import node_schema
from fd_common.qos import (
    MATCHING_TOPIC,
    QOS_CLOCK,
    QOS_LATCHED,
    QOS_MATCHING_SUB,
    endpoint_matching,
    stream_qos,
)
from fd_common.schema import ParameterError, ParamSpec
from fd_common.startup import write_progress, write_result
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from std_msgs.msg import UInt64

from fd_msgs.msg import WorkingSpace

MASTER_SPECS = [
    ParamSpec('duration', 'float', 10.0, 'simulated time to run', unit='s', lo=0.0, hi=1e6,
              read_only=True),
    ParamSpec('clock_rate', 'float', 100.0, 'rate of the /clock ticks in sim time; must divide '
              'the exchange rate (the bring-up sets the controller rate)', unit='Hz', lo=1.0,
              hi=10000.0, read_only=True),
    ParamSpec('ready_topics', 'str', '', 'comma list of topic:publishers:subscribers that must '
              'be matched before t_0 (empty: start at once)', read_only=True),
    ParamSpec('ready_nodes', 'str', '', 'comma list of the nodes (fully qualified) whose DDS '
              'matching reports must be in before t_0, besides the fd nodes the graph shows on '
              'the ready_topics (the bring-up lists all of its nodes)', read_only=True),
    ParamSpec('ready_timeout', 'float', 60.0, 'give up waiting for the graph when what it '
              'waits for has not changed for this long (wall clock; the wait goes on as long '
              'as start-up makes progress)', unit='s', lo=0.1, hi=3600.0, read_only=True),
    ParamSpec('stall_timeout', 'float', 30.0, 'end the run with an error naming the step when '
              'neither the plant nor the recorder has made progress for this long (wall '
              'clock; a node hung or an input lost)', unit='s', lo=1.0, hi=3600.0,
              read_only=True),
    ParamSpec('wait_recorder', 'bool', False, 'also wait for the recorder acknowledgements '
              '(lossless recording at any load)', read_only=True),
    ParamSpec('recorder_lag', 'int', 40, 'steps the recorder may lag behind the clock',
              lo=1, hi=10000, read_only=True),
]


def master_specs() -> list[ParamSpec]:
    """Every parameter of the master: the common ones and :data:`MASTER_SPECS`."""
    return node_schema(500.0, MASTER_SPECS)


def parse_ready(text: str) -> list[tuple[str, int, int]]:
    """``topic:publishers:subscribers,...`` as ``(topic, p, s)``, the topic fully qualified
    (the master lives in the root namespace)."""
    out = []
    for item in [t.strip() for t in text.split(',') if t.strip()]:
        parts = item.split(':')
        if len(parts) != 3:
            raise ParameterError(f'ready_topics: {item!r} is not topic:publishers:subscribers')
        try:
            out.append(('/' + parts[0].lstrip('/'), int(parts[1]), int(parts[2])))
        except ValueError:
            raise ParameterError(f'ready_topics: {item!r} has non-integer counts') from None
    return out


class LockstepMaster(FdNode):
    """See the module docstring."""

    REPORTS_MATCHING = False   # it waits for the reports and looks at its own endpoints

    def __init__(self, **kwargs: Any) -> None:
        super().__init__('lockstep_master', MASTER_SPECS, default_rate=500.0, **kwargs)
        self.qos = stream_qos(self.lockstep)
        self.ready_list = parse_ready(self.values['ready_topics'])
        self.ready_nodes = [n.strip() for n in self.values['ready_nodes'].split(',')
                            if n.strip()]
        self.matching: dict[str, list[tuple[str, str, int]]] = {}
        Node.create_subscription(self, DiagnosticStatus, MATCHING_TOPIC, self._on_matching,
                                 QOS_MATCHING_SUB)
        self.n_steps = int(round(self.values['duration'] * self.values['exchange_rate']))
        self.clock_decim = decimation(self.values['exchange_rate'], self.values['clock_rate'],
                                      'clock_rate')
        self.clock_pub = self.fd_publisher(Clock, '/clock', QOS_CLOCK)
        self.done_pub = self.fd_publisher(UInt64, 'lockstep/done', QOS_LATCHED)
        self.fd_subscription(WorkingSpace, 'plant/working_space', self._on_plant, self.qos)
        self.fd_subscription(UInt64, 'recorder/ack', self._on_ack, self.qos)
        self.step = -1          # last published clock step
        self.plant_step = -1    # last plant output step seen
        self.ack = -1
        self.started = False
        self.done = False
        self.finished = False
        self.exit_code = 0
        self._ready_missing: list[str] = []
        self._ready_since = self._ready_logged = time.monotonic()
        self._poll = self.fd_timer(0.05, self._check_ready)

    def _on_matching(self, msg: DiagnosticStatus) -> None:
        self.matching[msg.name] = decode_matching((kv.key, kv.value) for kv in msg.values)

    def reporting_nodes(self) -> list[str]:
        """The nodes whose matching reports the start waits for: ``ready_nodes``, and every
        node the ROS graph shows with an endpoint on a listed topic and a publisher on
        ``/lockstep/matching`` (an fd node; a node creates that publisher before its data
        endpoints, so the graph never shows the latter without the former). So a graph
        brought up by hand (``ros2 run`` per node) is waited for as well; observers that do
        not report (a probe, ``ros2 topic echo``) are covered by their publishers' counts."""
        def fqn(info: Any) -> str:
            return info.node_namespace.rstrip('/') + '/' + info.node_name
        reporters = {fqn(i) for i in self.get_publishers_info_by_topic(MATCHING_TOPIC)}
        seen: set[str] = set()
        for topic, _p, _s in self.ready_list:
            seen.update(fqn(i) for i in self.get_publishers_info_by_topic(topic))
            seen.update(fqn(i) for i in self.get_subscriptions_info_by_topic(topic))
        auto = (seen & reporters) - {self.get_fully_qualified_name()}
        return sorted(set(self.ready_nodes) | auto)

    def matching_missing(self) -> list[str]:
        """What DDS has not matched yet (:func:`fd_common.lockstep.matching_missing`)."""
        reports = dict(self.matching)
        reports[self.get_fully_qualified_name()] = endpoint_matching(self)
        return matching_missing(self.ready_list, reports, self.reporting_nodes())

    def waiting_for(self) -> list[str]:
        """Everything the start still waits for, one item a line: ROS graph counts short of
        the readiness list, the recorder's acknowledgement publisher, missing matching
        reports and unmatched endpoints (empty: the graph may start)."""
        missing = [f'{t} ({self.count_publishers(t)}/{p} pub, {self.count_subscribers(t)}/'
                   f'{s} sub)' for t, p, s in self.ready_list
                   if self.count_publishers(t) < p or self.count_subscribers(t) < s]
        if self.values['wait_recorder'] and self.count_publishers('recorder/ack') < 1:
            missing.append('recorder/ack (no publisher)')
        return missing + ['DDS matching: ' + m for m in self.matching_missing()]

    def _check_ready(self) -> None:
        """The start waits as long as start-up makes progress: it gives up only when what
        it waits for has not changed for ``ready_timeout`` (a node that never comes up, an
        endpoint DDS never matches), however long a slow machine took to get that far, and
        then names everything still missing. What it waits for is logged every 5 s."""
        if self.started:
            return
        missing = self.waiting_for()
        if not missing:
            self.started = True
            self._poll.cancel()
            self.get_logger().info(
                f'graph ready (DDS matching of {len(self.reporting_nodes())} nodes): running '
                f'{self.n_steps} steps')
            self._t_start = time.monotonic()
            self._cpu_start = time.process_time()
            self._progress = (self.plant_step, self.ack, self._t_start)
            self.fd_timer(1.0, self._check_stall)
            self._tick(0)
            return
        now = time.monotonic()
        if missing != self._ready_missing:
            self._ready_missing, self._ready_since = missing, now
        if now - self._ready_logged >= 5.0:
            self._ready_logged = now
            self.get_logger().info(f'waiting for {len(missing)} item(s): '
                                   + '; '.join(missing[:6]))
        if now - self._ready_since > self.values['ready_timeout']:
            why = (f'no start-up progress for {self.values["ready_timeout"]:g} s, still '
                   'waiting for: ' + ', '.join(missing))
            self.get_logger().error('graph not ready: ' + why)
            print(f'error: lockstep_master: graph not ready: {why}', flush=True)
            self.finish(3)

    def _check_stall(self) -> None:
        """A lockstep run waits for every input however long it takes: no new plant step and
        no new recorder acknowledgement for ``stall_timeout`` is a hung node or a lost input.
        End the run with an error that names where it stopped (instead of waiting for the
        bring-up's wall-clock limit)."""
        if self.done or self.finished:
            return
        now = time.monotonic()
        write_progress(self.step * self.exchange_dt_ns * 1e-9, self.values['duration'])
        plant, ack, since = self._progress
        if (self.plant_step, self.ack) != (plant, ack):
            self._progress = (self.plant_step, self.ack, now)
            return
        if now - since < self.values['stall_timeout']:
            return
        waits = [f'the plant has published step {self.plant_step}, the clock is at '
                 f'step {self.step}']
        if self.values['wait_recorder']:
            waits.append(f'the recorder has acknowledged step {self.ack}')
        why = (f'no progress for {now - since:.0f} s ({"; ".join(waits)}): a node of the '
               'graph is hung or has lost an input')
        self.get_logger().error('lockstep run stalled: ' + why)
        print(f'error: lockstep_master: lockstep run stalled: {why}', flush=True)
        self.finish(4)

    def _tick(self, step: int) -> None:
        self.step = step
        ns = step * self.exchange_dt_ns
        msg = Clock()
        msg.clock.sec = ns // 1_000_000_000
        msg.clock.nanosec = ns % 1_000_000_000
        self.clock_pub.publish(msg)
        self._maybe_done()

    def _maybe_done(self) -> None:
        if self.done or self.step < self.n_steps:
            return
        if self.values['wait_recorder'] and self.ack < self.n_steps:
            return
        self.done = True
        self.done_pub.publish(UInt64(data=self.step))
        wall = time.monotonic() - self._t_start
        cpu = time.process_time() - self._cpu_start
        sim = self.step * self.exchange_dt_ns * 1e-9
        self.get_logger().info(f'lockstep run done at step {self.step}: sim={sim:.6f} s '
                               f'wall={wall:.6f} s rtf={sim / wall if wall > 0 else 0:.3f} '
                               f'(this process: cpu={cpu:.3f} s)')
        write_result({'step': self.step, 'sim_time': sim, 'wall_time': wall, 'cpu_time': cpu})
        self.finish(0)

    def _advance(self) -> None:
        if not self.started or self.done:
            return
        nxt = min(self.step + self.clock_decim, self.n_steps)
        if nxt <= self.step or self.plant_step < nxt:
            return
        if self.values['wait_recorder'] and nxt - self.ack > self.values['recorder_lag']:
            return
        self._tick(nxt)

    def _on_plant(self, msg: WorkingSpace) -> None:
        self.plant_step = max(self.plant_step, int(msg.step))
        self._advance()

    def _on_ack(self, msg: UInt64) -> None:
        self.ack = max(self.ack, int(msg.data))
        self._advance()
        self._maybe_done()


def main(args: list[str] | None = None) -> int:
    return run_node(LockstepMaster, args, name='lockstep_master')


if __name__ == '__main__':
    raise SystemExit(main())
