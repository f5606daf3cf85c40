"""ROS node ``recorder``: every graph topic into a rosbag2 bag of rolling segments.

Subscribes serialised (``raw=True``: no deserialisation) to the ``topics`` list (default:
every topic of the graph; fnmatch patterns are matched against the live graph) and writes
them with ``rosbags`` through :class:`fd_bringup.bag.writer.SegmentedWriter` (layout in
:mod:`fd_bringup.bag.layout`, SIGKILL bound in :mod:`fd_bringup.bag.writer`). Stored with the
bag: the run metadata (``metadata_json`` / ``metadata_file``: scenario, seed, parameters of
every node) plus the git revision and the recorder's own parameters, as
``run_metadata.json``, in every segment's metadata.yaml ``custom_data`` and as the latched
``/fd/run_metadata`` message.

Lockstep mode, subscribing (``--recording subscribe``): subscriptions use the lockstep
stream QoS (transient-local, depth ``queue_depth``); the recorder publishes
``recorder/ack`` (std_msgs/UInt64, the highest ``plant/state`` step written), which the
lockstep master waits for. It acknowledges when the
master can be waiting for it, not after every state: on each ``/clock`` tick (if it has
written a newer state), on the first state at or past the tick, and on its timer; so the
master never waits longer than for the state itself, and the graph carries one
acknowledgement per tick instead of one per exchange step.

Captured lockstep runs (``capture_dir`` set, as the bring-up does when it records a lockstep
run): the fd nodes keep what they publish on the recorded topics in capture files
(:mod:`fd_common.capture`), so the recorder subscribes to none of them and the graph carries
no recording traffic (no acknowledgements either: the master does not wait for the
recorder). When it stops, the recorder waits for the capture files of ``capture_nodes`` to
be closed (at most ``drain_max``), writes their messages into the bag in stamp order
(:mod:`fd_bringup.bag.capture`) and removes the folder. The bag holds the same messages as
one recorded through subscriptions; the stored QoS of a topic is its publisher's.

Stopping: as its own process (``main``) SIGINT/SIGTERM stop the spin, the recorder keeps
taking what DDS already delivered for ``drain_time`` (at most ``drain_max``), then closes the
open segment: nothing received is lost. In the composed process ``close()`` runs after the
context is shut down (no drain).
"""

from __future__ import annotations

import fnmatch
import json
import os
import shutil
import socket
import sys
import time
from pathlib import Path
from typing import Any

import rclpy
from fd_common.capture import CaptureSet, capture_files
from fd_common.main import check_discoverable, init_rclpy, make_executor, stop_signals
from fd_common.msgtypes import message_class
from fd_common.node import FdNode
from fd_common.qos import QOS_CLOCK, QOS_LATCHED, stream_qos
from fd_common.repo import git_revision
from fd_common.schema import FdError, ParameterError
from fd_common.startup import mark_ready
from rclpy.clock import Clock, ClockType
from rclpy.executors import ExternalShutdownException
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock as ClockMsg
from std_msgs.msg import String, UInt64

from fd_bringup.bag import bagqos
from fd_bringup.bag.capture import merge_captures, run_files, wait_closed
from fd_bringup.bag.layout import (
    CUSTOM_KEY,
    METADATA_TOPIC,
    METADATA_TYPE,
    RUN_METADATA_FILE,
    BagError,
)
from fd_bringup.bag.recorder_params import is_pattern, recorder_specs, topic_list
from fd_bringup.bag.typestore import has_header, header_stamp_ns, header_step, typestore
from fd_bringup.bag.writer import SegmentedWriter

#: last name component(s) of a graph topic -> its type
KNOWN_TYPES = {
    'road/profile': 'fd_msgs/msg/RoadProfile',
    'plant/working_space': 'fd_msgs/msg/WorkingSpace',
    'plant/state': 'fd_msgs/msg/VehicleState',
    'controller/status': 'fd_msgs/msg/ControllerStatus',
    'damper_motion': 'fd_msgs/msg/DamperMotion',
    'valve_current': 'fd_msgs/msg/ValveCommand',
    'friction_force': 'fd_msgs/msg/FrictionForce',
    'drive_state': 'fd_msgs/msg/DriveState',
    'diagnostics': 'diagnostic_msgs/msg/DiagnosticArray',
    'clock': 'rosgraph_msgs/msg/Clock',
    'recorder/ack': 'std_msgs/msg/UInt64',
    'lockstep/done': 'std_msgs/msg/UInt64',
}

#: diagnostic levels (diagnostic_msgs/DiagnosticStatus OK, WARN, ERROR)
OK, WARN, ERROR = b'\x00', b'\x01', b'\x02'

#: never recorded from the graph (the recorder writes the metadata itself)
EXCLUDED = (METADATA_TOPIC,)


def known_type(topic: str) -> str | None:
    """Type of a graph topic from its name (None if not a known graph topic)."""
    parts = topic.strip('/').split('/')
    for n in (2, 1):
        key = '/'.join(parts[-n:])
        if len(parts) >= n and key in KNOWN_TYPES:
            return KNOWN_TYPES[key]
    return None


def build_metadata(values: dict[str, Any], fqn: str) -> dict[str, Any]:
    """The run metadata document stored with the bag (see the module docstring)."""
    doc: dict[str, Any] = {}
    if values['metadata_file']:
        p = Path(values['metadata_file'])
        try:
            doc.update(json.loads(p.read_text()))
        except OSError as e:
            raise ParameterError(f'metadata_file: cannot read {p} ({e.strerror})') from None
        except ValueError as e:
            raise ParameterError(f'metadata_file: {p} is not JSON ({e})') from None
    if values['metadata_json']:
        try:
            extra = json.loads(values['metadata_json'])
        except ValueError as e:
            raise ParameterError(f'metadata_json: not JSON ({e})') from None
        if not isinstance(extra, dict):
            raise ParameterError('metadata_json: expected a JSON object')
        doc.update(extra)
    doc.setdefault('fd_run_metadata', 1)
    scn = doc.get('scenario')
    if 'seed' not in doc and isinstance(scn, dict) and 'seed' in scn:
        doc['seed'] = scn['seed']
    doc.setdefault('mode', values['time_mode'])
    if not doc.get('git_rev'):
        doc["git_rev"] = git_revision()
    own = {k: (list(v) if isinstance(v, tuple) else v) for k, v in values.items()
           if k != 'metadata_json'}
    nodes = doc.setdefault('nodes', {})
    if isinstance(nodes, dict):
        nodes[fqn] = {'kind': 'recorder', 'pkg': 'fd_bringup', 'exe': 'recorder',
                      'params': own}
    doc['recorder'] = {'started_wall': time.strftime('%Y-%m-%dT%H:%M:%S%z'),
                       'host': socket.gethostname(), 'pid': os.getpid()}
    return doc


class RecorderNode(FdNode):
    """See the module docstring."""

    #: a captured run's recorder reads the capture folder; it keeps nothing of its own there
    #: (and takes no /clock: it is idle until the run ends)
    CAPTURES_OWN = False

    def __init__(self, **kwargs: Any) -> None:
        super().__init__('recorder', recorder_specs(), default_rate=500.0, **kwargs)
        v = self.values
        self.closed = False
        self.finished = False
        self.exit_code = 0
        mode = v['log_time']
        self.header_time = mode == 'header' or (mode == 'auto' and self.lockstep)
        out = v['output'] or time.strftime('fd_bag_%Y%m%d_%H%M%S')
        self.path = Path(out).expanduser().resolve()
        self.doc = build_metadata(v, self.get_fully_qualified_name())
        meta_text = json.dumps(self.doc, sort_keys=True, default=str)
        try:
            self.writer = SegmentedWriter(
                self.path, storage=v['storage'], segment_duration=v['segment_duration'],
                custom_data={CUSTOM_KEY: meta_text}, compression=v['compression'])
        except BagError as e:
            raise ParameterError(f'output: {e}') from None
        (self.path / RUN_METADATA_FILE).write_text(json.dumps(self.doc, indent=1,
                                                                   default=str))
        self.meta_text = meta_text
        self.meta_handle = self.writer.add_topic(METADATA_TOPIC, METADATA_TYPE,
                                                 [bagqos.qos(transient_local=True, depth=1)])
        self.meta_written = False
        self.meta_pub = self.fd_publisher(String, METADATA_TOPIC, QOS_LATCHED)
        self.meta_pub.publish(String(data=meta_text))
        self.ack_pub = self.fd_publisher(UInt64, 'recorder/ack', stream_qos(True))
        self.ack = -1             # last step acknowledged
        self.seen = -1            # last plant/state step written
        self.seen_ns = -1         # its stamp [ns]
        self.tick_ns = -1         # last /clock tick (lockstep), sim time [ns]
        self.ack_ns = -1          # stamp of the state last acknowledged [ns]
        if self.lockstep and not v['capture_dir']:    # a captured run has nothing to ack
            self.fd_subscription(ClockMsg, '/clock', self._on_tick, QOS_CLOCK)
        self.state_handle = -1
        self.handles: dict[str, int] = {}
        self.counts: list[int] = []
        self.use_header: list[bool] = []
        self.subs: list[Any] = []
        self.last_rx = time.monotonic()
        self.rx = 0
        self.t_start = time.monotonic()
        self.started_wall = time.time()
        self.cpu_start = time.process_time()
        self.write_errors = 0
        self.patterns: list[str] = []
        self.pending: list[str] = []
        self.capture_dir = Path(v['capture_dir']).expanduser().resolve() \
            if v['capture_dir'] else None
        captured = CaptureSet(v['capture_topics']) if self.capture_dir else None
        self.captured = 0
        for item in topic_list(v['topics']):
            if captured is not None and captured.covers(item):
                continue      # the nodes keep it themselves
            if is_pattern(item):
                self.patterns.append(item)
                continue
            name = self.resolve_topic_name(item)
            mt = known_type(name)
            if mt is None:
                self.pending.append(name)     # type from the graph once it appears
            else:
                self._record(name, mt)
        subscribing = bool(self.handles or self.patterns or self.pending)
        if self.lockstep and (subscribing or not self.capture_dir) and \
                not self.get_parameter('use_sim_time').value:
            # stamps of header-less topics and of our own diagnostics in sim time (a captured
            # run's recorder that subscribes to nothing takes no /clock)
            self.set_parameters([Parameter('use_sim_time', Parameter.Type.BOOL, True)])
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        if self.patterns or self.pending:
            self.fd_timer(v['discovery_period'], self._discover, clock=steady)
        period = v['segment_duration'] / 4 if v['segment_duration'] > 0 else 0.5
        self.fd_timer(min(0.25, max(0.02, period)), self._on_timer, clock=steady)
        self.get_logger().info(
            f'recording {len(self.handles)} topic(s)'
            + (f' + patterns {self.patterns}' if self.patterns else '')
            + (f' + {len(self.pending)} pending' if self.pending else '')
            + (f' + what the nodes capture in {self.capture_dir}' if self.capture_dir else '')
            + f' to {self.path} ({v["storage"]}, segments of {v["segment_duration"]:g} s, '
              f'{"header" if self.header_time else "receive"} time)')

    # subscriptions ----------------------------------------------------------------------
    def _qos_for(self, name: str, msgtype: str) -> QoSProfile:
        depth = self.values['queue_depth']
        if msgtype.startswith('fd_msgs/') or name.endswith(('recorder/ack', 'lockstep/done')):
            base = stream_qos(self.lockstep)
            return bagqos.profile(reliable=base.reliability == ReliabilityPolicy.RELIABLE,
                                  transient_local=(base.durability
                                                   == DurabilityPolicy.TRANSIENT_LOCAL),
                                  depth=depth)
        if name == '/clock':
            return bagqos.profile(reliable=True, transient_local=True, depth=depth)
        # other topics: as reliable / durable as every publisher offers
        infos = self.get_publishers_info_by_topic(name)
        reliable = all(i.qos_profile.reliability == ReliabilityPolicy.RELIABLE for i in infos)
        durable = bool(infos) and all(
            i.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL for i in infos)
        return bagqos.profile(reliable=reliable, transient_local=durable, depth=depth)

    def _record(self, name: str, msgtype: str) -> None:
        if name in self.handles or name in EXCLUDED:
            return
        cls = message_class(msgtype, 'topics')
        q = self._qos_for(name, msgtype)
        try:
            h = self.writer.add_topic(name, msgtype, [bagqos.to_bag(q)])
        except BagError as e:
            self.set_status(f'topic {name}', WARN, f'not recorded: {e}')
            return
        while len(self.counts) <= h:
            self.counts.append(0)
            self.use_header.append(False)
        self.use_header[h] = self.header_time and has_header(msgtype)
        self.handles[name] = h
        if name == self.resolve_topic_name('plant/state'):
            self.state_handle = h
        self.subs.append(self.fd_subscription(
            cls, name, lambda data, h=h: self._on_msg(h, data), q, raw=True))

    def _discover(self) -> None:
        if self.closed:
            return
        for name, types in self.get_topic_names_and_types():
            if name in self.handles or name in EXCLUDED or not types:
                continue
            hit = name in self.pending or any(fnmatch.fnmatchcase(name, p)
                                              for p in self.patterns)
            if hit:
                try:
                    self._record(name, types[0])
                except ParameterError as e:
                    self.set_status(f'topic {name}', WARN, str(e))
                if name in self.pending:
                    self.pending.remove(name)

    # the hot path ------------------------------------------------------------------------
    def _on_msg(self, h: int, data: bytes) -> None:
        if self.closed:
            return
        self.last_rx = time.monotonic()
        self.rx += 1
        if self.use_header[h]:
            ts = header_stamp_ns(data)
        elif self.header_time:
            ts = self.get_clock().now().nanoseconds
        else:
            ts = time.time_ns()
        w = self.writer
        if not self.meta_written:
            self._write_meta(ts)
        try:
            w.write(h, ts, data)
        except Exception as e:  # a write error must not kill the graph: count, report
            self.write_errors += 1
            self.set_status('writer', ERROR, f'write failed: {e}')
            return
        self.counts[h] += 1
        if h == self.state_handle:
            step = header_step(data)
            if step > self.seen:
                self.seen, self.seen_ns = step, ts
                # the first state at or past the master's tick (no acknowledgement covers
                # the tick yet): the master may wait for it
                if ts >= self.tick_ns > self.ack_ns:
                    self._send_ack()
        if w.due(self.last_rx):
            self._rotate()

    def _send_ack(self) -> None:
        """Acknowledge the newest state written (``recorder/ack``), if not yet."""
        if self.seen > self.ack:
            self.ack, self.ack_ns = self.seen, self.seen_ns
            self.ack_pub.publish(UInt64(data=self.seen))

    def _on_tick(self, msg: ClockMsg) -> None:
        self.tick_ns = msg.clock.sec * 1_000_000_000 + msg.clock.nanosec
        if not self.closed:
            self._send_ack()

    def _write_meta(self, ts: int) -> None:
        store = typestore()
        msg = store.types[METADATA_TYPE](data=self.meta_text)
        self.writer.write(self.meta_handle, ts, store.serialize_cdr(msg, METADATA_TYPE))
        self.meta_written = True

    def _rotate(self) -> None:
        try:
            self.writer.maybe_rotate()
        except Exception as e:
            self.write_errors += 1
            self.set_status('writer', ERROR, f'segment rotation failed: {e}')

    def _on_timer(self) -> None:
        if self.closed:
            return
        if self.writer.due():
            self._rotate()
        self._send_ack()     # whatever the clock did (a run without a master, realtime)
        # the periodic status goes straight into the diagnostics table (set_status would log
        # every change of the message count)
        vals = {'messages': self.writer.total, 'segments': self.writer.index + 1,
                'ack': self.ack, 'cpu_s': f'{time.process_time() - self.cpu_start:.2f}',
                'path': self.path}
        self._diag_status['recording'] = (ERROR if self.write_errors else OK,
                                          f'{self.writer.total} messages',
                                          {k: str(x) for k, x in vals.items()})

    # shutdown ----------------------------------------------------------------------------
    def stats(self) -> dict[str, Any]:
        wall = time.monotonic() - self.t_start
        cpu = time.process_time() - self.cpu_start
        return {'messages': self.writer.total, 'segments': len(self.writer.segments),
                'wall_s': wall, 'cpu_s': cpu, 'cpu_fraction': cpu / wall if wall > 0 else 0.0,
                'topics': {n: self.counts[h] for n, h in self.handles.items()},
                'write_errors': self.write_errors, 'path': str(self.path),
                'captured': self.captured}

    def _take_captures(self) -> None:
        """Wait for the nodes' capture files, write them into the bag, remove them."""
        nodes = [n.strip() for n in self.values['capture_nodes'].split(',') if n.strip()]
        # a file last written before this recorder started is an earlier run's
        since = self.started_wall - 1.0
        missing = wait_closed(self.capture_dir, nodes, self.values['drain_max'], since=since)
        files = run_files(self.capture_dir, since)
        stale = [f.name for f in capture_files(self.capture_dir) if f not in files]
        if stale:
            print(f'warning: recorder: {len(stale)} capture file(s) in {self.capture_dir} are '
                  f'older than this run and are not recorded: {", ".join(stale)}',
                  file=sys.stderr, flush=True)
        try:
            counts, contents = merge_captures(
                self.writer, files, before_first=None if self.meta_written else
                self._write_meta)
        except Exception as e:  # the bag is still closed, the capture files are kept
            self.write_errors += 1
            print(f'error: recorder: capture files in {self.capture_dir} not written into '
                  f'the bag ({e}); they are kept', file=sys.stderr, flush=True)
            return
        for h, n in counts.items():
            while len(self.counts) <= h:
                self.counts.append(0)
            self.counts[h] += n
        self.handles.update({t.name: self.writer.add_topic(t.name, t.type)
                             for c in contents for t in c.topics.values()})
        self.captured = sum(counts.values())
        if missing:
            print(f'warning: recorder: capture incomplete after {self.values["drain_max"]:g} '
                  f's (missing or not closed: {", ".join(missing)}); the bag holds what they '
                  'wrote', file=sys.stderr, flush=True)
        elif not stale:
            shutil.rmtree(self.capture_dir, ignore_errors=True)

    def close(self) -> None:
        """Finalise the bag: close the open segment, write the top-level metadata."""
        if self.closed:
            return
        self.closed = True
        if self.capture_dir is not None:
            self._take_captures()
        if not self.meta_written:
            self._write_meta(self.get_clock().now().nanoseconds if self.header_time
                             else time.time_ns())
        self.writer.close(merge=bool(self.values['merge_on_close']))
        s = self.stats()
        into = f', merged into {self.writer.merged.name}' if self.writer.merged else ''
        line = (f'recorder: {s["messages"]} messages in {s["segments"]} segment(s){into} to '
                f'{s["path"]} (cpu {s["cpu_s"]:.2f} s over {s["wall_s"]:.1f} s wall)')
        try:
            self.get_logger().info(line)
        except Exception:  # the logger may be gone at interpreter shutdown
            pass
        print(line, flush=True)


def main(args: list[str] | None = None) -> int:
    """``ros2 run fd_bringup recorder``: SIGINT/SIGTERM drain, then close (nothing lost).

    The signals are only recorded (:func:`~fd_common.main.stop_signals`, deferred from the
    start, so one during the start-up still leaves a complete bag): the first ends the spin
    and starts the drain, a second ends the drain."""
    init_rclpy(args)
    node = None
    code = 0
    with stop_signals() as signals:
        signals.deferred = True
        try:
            node = RecorderNode()
            check_discoverable()
            mark_ready(node.get_fully_qualified_name())
            ex = make_executor(node.values['executor'])
            ex.add_node(node)
            while rclpy.ok() and not signals and not node.finished:
                ex.spin_once(timeout_sec=0.1)
            if signals:
                # the first signal's time: Python ran its handler when the last spin_once
                # returned, just now (or, during the start-up, when the start-up ended)
                t0 = time.monotonic()
                quiet, cap = node.values['drain_time'], node.values['drain_max']
                while rclpy.ok() and len(signals) < 2:
                    before = node.rx
                    ex.spin_once(timeout_sec=0.01)
                    if node.rx != before and time.monotonic() - t0 < cap:
                        continue        # still taking messages: never stop right after one
                    now = time.monotonic()
                    if now - t0 >= cap or now - max(t0, node.last_rx) >= quiet:
                        break
        except (KeyboardInterrupt, ExternalShutdownException):
            pass
        except FdError as e:
            print(f'error: recorder: {e}', file=sys.stderr)
            code = 2
        finally:
            if node is not None:
                try:
                    node.close()
                except Exception as e:  # pragma: no cover
                    print(f'error: recorder: while closing the bag: {e}', file=sys.stderr)
                    code = code or 1
                node.destroy_node()
            rclpy.try_shutdown()
    return code

if __name__ == '__main__':
    raise SystemExit(main())
