"""FdNode, the base of every fd node (the thin ROS edge; cores never import this module, nodes
do): parameters declared from the schema and guarded at runtime, endpoints and timers
(intra-process when composed), lockstep matching reports and stamps, realtime pacing, watched
streams with their watchdogs, and diagnostics.

Its parts live beside it: the QoS in :mod:`fd_common.qos`, the parameter descriptors in
:mod:`fd_common.descriptors`, the pure :class:`~fd_common.watchdog.InputWatch` in
:mod:`fd_common.watchdog`, the fail-closed security check in :mod:`fd_common.security` and
the process main in :mod:`fd_common.main`.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable, Iterable, Sequence
from typing import Any

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rcl_interfaces.msg import SetParametersResult
from rclpy.clock import Clock, ClockType
from rclpy.event_handler import (
    PublisherEventCallbacks,
    QoSLivelinessChangedInfo,
    QoSRequestedDeadlineMissedInfo,
    SubscriptionEventCallbacks,
)
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, ReliabilityPolicy, qos_policy_name_from_kind
from rclpy.serialization import serialize_message

from fd_common import intra
from fd_common.capture import (
    CaptureFile,
    CaptureSet,
    CaptureTopic,
    RowLayout,
    capture_path,
    row_extractor,
)
from fd_common.descriptors import descriptor, param_value
from fd_common.lockstep import encode_matching
from fd_common.params import node_schema
from fd_common.qos import (
    MATCHING_PERIOD,
    MATCHING_TOPIC,
    QOS_MATCHING_PUB,
    endpoint_matching,
    stream_qos,
    watched_qos,
)
from fd_common.schema import FdError, ParameterError, ParamSpec
from fd_common.security import ensure_security_capable
from fd_common.watchdog import InputWatch


class FdNode(Node):
    """Base of the fd nodes: declares parameters from schema entries and guards them.

    Subclasses pass their specs, implement :meth:`check_values` (build the core parameters
    from the candidate values, raising :class:`ParameterError` when inconsistent) and
    :meth:`apply_values` (swap the new values into the core).
    """

    #: parameters of every node that are read-only at runtime although the schema lets a
    #: YAML file set them: the watchdog configuration (the QoS deadline and liveliness lease
    #: are fixed when the subscriptions are created; a runtime change could disable a watchdog)
    RUNTIME_READ_ONLY: frozenset[str] = frozenset({'stale_timeout', 'recover_count',
                                                   'qos_watchdog'})

    def __init__(self, name: str, specs: Sequence[ParamSpec], *, default_rate: float,
                 runtime_read_only: Iterable[str] = (), **kwargs: Any) -> None:
        ensure_security_capable()   # fail closed before any participant exists
        super().__init__(name, **kwargs)
        self.specs: dict[str, ParamSpec] = {}
        ro = set(self.RUNTIME_READ_ONLY) | set(runtime_read_only)
        for s in node_schema(default_rate, specs):
            if s.name in ro and not s.read_only:
                s = dataclasses.replace(s, read_only=True)
            self.specs[s.name] = s
        self.values: dict[str, Any] = {}
        bad: list[str] = []
        for s in self.specs.values():
            try:
                p = self.declare_parameter(s.name, param_value(s, s.default), descriptor(s))
                raw = p.value
                if s.kind == 'float_array' and raw is not None:
                    raw = list(raw)
                if s.kind == 'float' and isinstance(raw, int) and not isinstance(raw, bool):
                    raw = float(raw)
                self.values[s.name] = s.validate(raw)
            except ParameterError as e:
                bad.append(str(e))
            except Exception as e:  # rclpy refuses an override (wrong type, out of range)
                bad.append(f'{s.name}: {e}'.splitlines()[0])
        if bad:
            raise ParameterError('invalid parameters: ' + '; '.join(bad))
        self.check_values(dict(self.values))
        self.add_on_set_parameters_callback(self._on_set)
        self.add_post_set_parameters_callback(self._post_set)
        self.refused: list[str] = []
        self.bad_inputs = 0        # malformed input messages refused (refuse_input)
        self.mode: str = self.values['time_mode']
        self.lockstep = self.mode == 'lockstep'
        self.rate: float = self.values['rate']
        self.exchange_dt_ns = int(round(1e9 / self.values['exchange_rate']))
        self._capture: CaptureFile | None = None
        if self.values['capture_dir'] and self.CAPTURES_OWN:
            self._open_capture(self.values['capture_dir'], self.values['capture_topics'])
        self._diag_pub = self.fd_publisher(DiagnosticArray, '/diagnostics', 10)
        if self.lockstep and self.values['intra_process']:
            self._enable_intra_process()
        self._diag_status: dict[str, tuple[bytes, str, dict[str, str]]] = {}
        if self.values['diagnostics_period'] > 0:
            self.fd_timer(self.values['diagnostics_period'], self.publish_diagnostics)
        if self.lockstep and self.REPORTS_MATCHING:
            self._start_matching_report()

    # lockstep readiness by DDS matching (fd_common.lockstep.matching_missing) -------------
    #: whether this node reports its DDS matching in lockstep mode (the master, which waits
    #: for the reports, looks at its own endpoints directly)
    REPORTS_MATCHING = True

    def _start_matching_report(self) -> None:
        # plain rclpy endpoints (never intra-process): the master gets the latest report from
        # DDS's durable history, whenever it joins
        self._match_pub = Node.create_publisher(self, DiagnosticStatus, MATCHING_TOPIC,
                                                QOS_MATCHING_PUB)
        self._match_sent: list[tuple[str, str]] | None = None
        self._match_timer = Node.create_timer(self, MATCHING_PERIOD, self.report_matching,
                                              clock=Clock(clock_type=ClockType.STEADY_TIME))

    def report_matching(self) -> None:
        """Publish this node's DDS matching (:func:`endpoint_matching`) on
        ``/lockstep/matching`` when it has changed, every :data:`MATCHING_PERIOD` of the
        steady clock until the node's sim time moves (the run is under way; a node without
        sim time reports all run long)."""
        clock = self.get_clock()
        if getattr(clock, 'ros_time_is_active', False) and clock.now().nanoseconds > 0:
            self._match_timer.cancel()
            return
        pairs = encode_matching(endpoint_matching(self))
        if pairs == self._match_sent:
            return
        self._match_sent = pairs
        self._match_pub.publish(DiagnosticStatus(
            level=DiagnosticStatus.OK, name=self.get_fully_qualified_name(),
            message='DDS matching of the endpoints (peers matched)',
            values=[KeyValue(key=k, value=v) for k, v in pairs]))

    # capture: the node keeps what it publishes for the bag (fd_common.capture) ----------
    #: whether ``capture_dir`` makes this node keep what it publishes (the recorder reads the
    #: folder instead)
    CAPTURES_OWN = True

    def _open_capture(self, folder: str, topics: str) -> None:
        if not self.lockstep:
            raise ParameterError('capture_dir: lockstep only (a realtime bag stores receive '
                                 'times: record it with the recorder\'s subscriptions)')
        path = capture_path(folder, self.get_fully_qualified_name())
        try:
            self._capture = CaptureFile(path)
        except OSError as e:
            raise ParameterError(f'capture_dir: cannot create {path} ({e.strerror})') from None
        self._capture_set = CaptureSet(topics)

    def close_capture(self) -> None:
        """Close this node's capture file (idempotent; the end record tells the recorder
        that nothing more comes)."""
        cap, self._capture = getattr(self, '_capture', None), None
        if cap is not None:
            cap.close()

    # intra-process delivery (composed lockstep graphs; fd_common.intra) -------------------
    def _enable_intra_process(self) -> None:
        self._intra = intra.registry(self.context)
        ts = getattr(self, '_time_source', None)
        if getattr(ts, '_clock_sub', None) is not None:   # use_sim_time: /clock
            self._intra.add_clock(self, ts)

    # The fd_* factories below wrap rclpy's create_* (which FdNode leaves as they are): with
    # intra-process delivery on they hand back a delivering wrapper, otherwise rclpy's own
    # object. Node code creates its endpoints and timers through them.
    def fd_publisher(self, msg_type: Any, topic: str, qos_profile: Any, **kwargs: Any):
        """``create_publisher``, delivering in-process when the node is composed."""
        pub = self.create_publisher(msg_type, topic, qos_profile, **kwargs)
        reg = getattr(self, '_intra', None)
        out = pub if reg is None else intra.IntraPublisher(pub, reg)
        cap = getattr(self, '_capture', None)
        if cap is not None and pub.topic_name in self._capture_set:
            q = pub.qos_profile
            mod = msg_type.__module__.split('.')
            out = CapturePublisher(out, pub, cap, CaptureTopic(
                pub.topic_name, f'{mod[0]}/{mod[1]}/{msg_type.__name__}',
                reliable=q.reliability == ReliabilityPolicy.RELIABLE,
                transient_local=q.durability == DurabilityPolicy.TRANSIENT_LOCAL,
                depth=int(q.depth)), self.get_clock(), msg_type)
        return out

    def fd_subscription(self, msg_type: Any, topic: str, callback: Callable[[Any], None],
                        qos_profile: Any, **kwargs: Any):
        """``create_subscription``, also fed in-process when the node is composed."""
        reg = getattr(self, '_intra', None)
        if reg is None:
            return self.create_subscription(msg_type, topic, callback, qos_profile, **kwargs)
        sub = self.create_subscription(msg_type, topic, reg.guard(callback), qos_profile,
                                       **kwargs)
        reg.add(sub.topic_name, self, sub, callback, raw=bool(kwargs.get('raw', False)))
        return sub

    def fd_timer(self, timer_period_sec: float, callback: Any, *args: Any, **kwargs: Any):
        """``create_timer`` whose callback lets in-process deliveries finish first."""
        reg = getattr(self, '_intra', None)
        if reg is not None and callback is not None:
            callback = reg.guard(callback)
        return self.create_timer(timer_period_sec, callback, *args, **kwargs)

    def wanted(self, pub: Any) -> bool:
        """Whether a message for ``pub`` is worth building now (analysis-only topics):
        someone is subscribed. A lockstep participant that needs such a topic is in the
        bring-up's readiness list, so DDS has matched it before t_0; one that subscribes at
        runtime waits until the topic flows (the controller's deferred law switch)."""
        if isinstance(pub, CapturePublisher):
            return True      # the bag wants every message
        if isinstance(pub, intra.IntraPublisher):
            return pub.wanted()
        return pub.get_subscription_count() > 0

    @staticmethod
    def row_capture(pub: Any) -> CapturePublisher | None:
        """``pub`` when this step's message of an analysis topic can be kept as a row
        (:meth:`CapturePublisher.capture_row`: captured and nobody takes the message), else
        None (build and publish the message)."""
        if isinstance(pub, CapturePublisher) and pub.rows_only():
            return pub
        return None

    def fd_destroy_subscription(self, subscription: Any) -> bool:
        """``destroy_subscription`` of one made by :meth:`fd_subscription`."""
        reg = getattr(self, '_intra', None)
        if reg is not None:
            reg.remove_sub(subscription)
        return self.destroy_subscription(subscription)

    def fd_destroy_publisher(self, publisher: Any) -> bool:
        """``destroy_publisher`` of one made by :meth:`fd_publisher`."""
        return self.destroy_publisher(getattr(publisher, 'publisher', publisher))

    def destroy_node(self) -> None:
        self.close_capture()
        reg = getattr(self, '_intra', None)
        if reg is not None:
            reg.remove_node(self)
            self._intra = None
        super().destroy_node()

    # hooks ------------------------------------------------------------------------------
    def check_values(self, values: dict[str, Any]) -> None:  # pragma: no cover - overridden
        """Raise ParameterError if the full candidate value set is inconsistent."""

    def apply_values(self, values: dict[str, Any], changed: set[str]) -> None:  # pragma: no cover
        """Swap new values into the core (called after a successful runtime set)."""

    # callbacks --------------------------------------------------------------------------
    def _on_set(self, params: list[Parameter]) -> SetParametersResult:
        cand = dict(self.values)
        try:
            for p in params:
                if p.name == 'use_sim_time':
                    continue
                spec = self.specs.get(p.name)
                if spec is None:
                    raise ParameterError(f'{p.name}: unknown parameter')
                if spec.read_only:
                    raise ParameterError(f'{p.name}: read-only at runtime (set it at start-up)')
                v = p.value
                if spec.kind == 'float_array' and v is not None and not isinstance(v, str):
                    v = list(v)
                if spec.kind == 'float' and isinstance(v, int) and not isinstance(v, bool):
                    v = float(v)
                cand[p.name] = spec.validate(v)
            self.check_values(cand)
        except FdError as e:
            reason = str(e)
            self.refused.append(reason)
            self.get_logger().warning(f'parameter change refused: {reason}')
            return SetParametersResult(successful=False, reason=reason)
        except Exception as e:  # never let a user value kill the node
            reason = f'{type(e).__name__}: {e}'.splitlines()[0]
            self.refused.append(reason)
            return SetParametersResult(successful=False, reason=reason)
        self._candidate = cand
        return SetParametersResult(successful=True)

    def _post_set(self, params: list[Parameter]) -> None:
        cand = getattr(self, '_candidate', None)
        if cand is None:
            return
        changed = {p.name for p in params if p.name in self.specs}
        self.values = cand
        self._candidate = None
        self.apply_values(dict(cand), changed)

    def finish(self, code: int = 0) -> None:
        """End the spin loop of this node's process (``fd_common.main.run_node`` / ``spin``)
        with ``code``."""
        self.finished = True
        self.exit_code = code
        stop = getattr(self, '_fd_stop', None)
        if stop is not None and not stop.done():
            stop.set_result(True)

    # realtime pacing ------------------------------------------------------------------
    def start_realtime(self, callback, max_burst: int = 250) -> None:
        """Call ``callback()`` at ``rate`` on the wall clock, catching up missed periods.

        rcl timers skip periods a loaded machine misses; here every period is served (up to
        ``max_burst`` at once), so the achieved rate equals the set rate on average and sim
        time keeps pace with wall time.
        """
        self._rt_cb = callback
        self._rt_burst = max_burst
        self._rt_t0 = time.monotonic()
        self._rt_done = 0
        self.skipped_periods = 0
        self.fd_timer(1.0 / self.rate, self._rt_tick)

    def _rt_tick(self) -> None:
        now = time.monotonic()
        # how late this node serves its first pending period: about 0 when it keeps pace,
        # the length of the stall when its process was not running (see report_watch)
        self.rt_lateness = max(0.0, now - (self._rt_t0 + self._rt_done / self.rate))
        due = int((now - self._rt_t0) * self.rate) + 1 - self._rt_done
        if due > self._rt_burst:
            self.skipped_periods += due - self._rt_burst
            self._rt_done += due - self._rt_burst
            due = self._rt_burst
        for _ in range(due):
            if not self.context.ok():      # shutting down (SIGINT/SIGTERM): stop quietly
                return
            self._rt_done += 1
            try:
                self._rt_cb()
            except Exception:
                if self.context.ok():
                    raise
                return                     # publish raced the context shutdown

    # watched streams (realtime watchdogs) -------------------------------------------------
    def now_s(self) -> float:
        """Node-clock time [s]."""
        return self.get_clock().now().nanoseconds * 1e-9

    def watched_publisher(self, msg_type: Any, topic: str) -> Any:
        """Publisher of a watched stream: :func:`stream_qos` in lockstep (the barrier is the
        watchdog there); in realtime the same with ``qos_watchdog`` off (the subscriber's age
        check watches it), :func:`watched_qos` with this node's ``stale_timeout`` with it
        on."""
        if self.lockstep:
            return self.fd_publisher(msg_type, topic, stream_qos(True))
        cbs = PublisherEventCallbacks(
            incompatible_qos=lambda e, topic=topic: self._incompatible(topic, e))
        t = self.values['stale_timeout']
        q = watched_qos(t, t) if self.values['qos_watchdog'] else stream_qos(False)
        return self.fd_publisher(msg_type, topic, q, event_callbacks=cbs)

    def watched_subscription(self, msg_type: Any, topic: str, callback: Callable[[Any], None],
                             watch: InputWatch) -> Any:
        """Subscription of a watched stream. In realtime ``watch`` is checked by the node's
        timer every period (:meth:`report_watch`); with ``qos_watchdog`` the QoS deadline and
        liveliness events also put it into the stale state at once."""
        if self.lockstep:
            return self.fd_subscription(msg_type, topic, callback, stream_qos(True))
        cbs = SubscriptionEventCallbacks(
            incompatible_qos=lambda e, topic=topic: self._incompatible(topic, e))
        if not self.values['qos_watchdog']:
            return self.fd_subscription(msg_type, topic, callback, stream_qos(False),
                                            event_callbacks=cbs)

        def deadline(e: QoSRequestedDeadlineMissedInfo) -> None:
            watch.deadline_missed = int(e.total_count)
            watch.force_stale(self.now_s(), 'QoS deadline missed')

        def liveliness(e: QoSLivelinessChangedInfo) -> None:
            if e.not_alive_count_change > 0 and e.alive_count == 0:
                watch.liveliness_lost += 1
                watch.force_stale(self.now_s(), 'publisher liveliness lost')

        cbs.deadline, cbs.liveliness = deadline, liveliness
        t = self.values['stale_timeout']
        return self.fd_subscription(msg_type, topic, callback, watched_qos(t, t),
                                        event_callbacks=cbs)

    def _incompatible(self, topic: str, e: Any) -> None:
        try:
            policy = qos_policy_name_from_kind(e.last_policy_kind)
        except Exception:  # pragma: no cover
            policy = str(e.last_policy_kind)
        self.set_status(f'qos {topic}', DiagnosticStatus.ERROR,
                        f'{topic}: incompatible QoS ({policy}); with qos_watchdog a '
                        'subscriber\'s stale_timeout must be >= its publisher\'s and its '
                        'publishers need qos_watchdog too: the stream is not connected (safe '
                        'state)',
                        policy=policy, count=e.total_count)

    def report_watch(self, watch: InputWatch, key: str, now: float, stale_text: str,
                     fresh_text: str) -> bool:
        """Age check of ``watch`` and its /diagnostics report on every change; returns the
        stale flag.

        The age is taken at the time the node's pending period was due, ``now`` minus its
        lateness (:meth:`start_realtime`): when this node's own process did not run for a
        while (a loaded machine), the periods it missed are served in a burst before the
        inputs that arrived meanwhile are taken, and its inputs would otherwise look stale
        although their publishers never stopped (measured: all four friction inputs of the
        plant at once, several times a second on a loaded machine). A publisher that stops
        while the node keeps pace is detected after ``stale_timeout`` as before."""
        stale = watch.check(now - getattr(self, 'rt_lateness', 0.0))
        change = watch.take_change()
        if change is True:
            age = (now - watch.last_time) if watch.last_time is not None else float('nan')
            self.set_status(key, DiagnosticStatus.WARN,
                            f'{watch.name} stale ({watch.reason}): {stale_text}',
                            reason=watch.reason, age=f'{age:.6f}', timeout=watch.timeout,
                            deadline_missed=watch.deadline_missed,
                            liveliness_lost=watch.liveliness_lost, rejected=watch.rejected,
                            stale_count=watch.stale_count)
        elif change is False:
            self.set_status(key, DiagnosticStatus.OK, f'{watch.name} fresh: {fresh_text}',
                            recovered_after=watch.recover_count,
                            recovered_at_step=watch.recovered_step,
                            recovered_from_step=watch.recovered_from_step,
                            stale_count=watch.stale_count, rejected=watch.rejected)
        return stale

    # time and stamps --------------------------------------------------------------------
    def stamp_for_step(self, step: int):
        """Stamp of exchange step ``step`` in lockstep (exact integer nanoseconds), else now."""
        if self.lockstep:
            ns = step * self.exchange_dt_ns
            return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)
        return self.get_clock().now().to_msg()

    # malformed inputs -----------------------------------------------------------------
    def refuse_input(self, what: str) -> None:
        """Count a refused (malformed) input message and report it on /diagnostics."""
        self.bad_inputs += 1
        self.set_status('inputs', DiagnosticStatus.WARN,
                        f'refused {self.bad_inputs} malformed input(s), last: {what}',
                        refused=self.bad_inputs)

    # diagnostics ------------------------------------------------------------------------
    def set_status(self, key: str, level: int | bytes, message: str, **values: Any) -> None:
        """Record a diagnostic status (``level``: DiagnosticStatus.OK/WARN/ERROR/STALE)."""
        if isinstance(level, int):
            level = bytes([level])
        prev = self._diag_status.get(key)
        self._diag_status[key] = (level, message, {k: str(v) for k, v in values.items()})
        if prev is None or prev[0] != level:
            if level == DiagnosticStatus.OK:
                if prev is not None:
                    self.get_logger().info(f'{key}: {message}')
            else:
                self.get_logger().warning(f'{key}: {message}')
            self.publish_diagnostics()

    def publish_diagnostics(self) -> None:
        arr = DiagnosticArray()
        arr.header.stamp = self.get_clock().now().to_msg()
        if hasattr(self, '_rt_done'):
            # the node's own period counter (realtime): an observer gets the achieved rate
            # from two reports without subscribing to the data streams
            arr.status.append(DiagnosticStatus(
                level=DiagnosticStatus.OK, name=f'{self.get_fully_qualified_name()}: realtime',
                message=f'{self.rate:g} Hz', hardware_id=self.get_name(), values=[
                    KeyValue(key='periods', value=str(self._rt_done)),
                    KeyValue(key='skipped', value=str(self.skipped_periods)),
                    KeyValue(key='start', value=repr(self._rt_t0)),
                    KeyValue(key='monotonic', value=repr(time.monotonic()))]))
        for key, (level, msg, vals) in sorted(self._diag_status.items()):
            st = DiagnosticStatus(level=level, name=f'{self.get_fully_qualified_name()}:'
                                  f' {key}', message=msg, hardware_id=self.get_name())
            st.values = [KeyValue(key=k, value=v) for k, v in vals.items()]
            arr.status.append(st)
        if arr.status:
            self._diag_pub.publish(arr)


class CapturePublisher:
    """A publisher of a captured topic (:meth:`FdNode.fd_publisher` with ``capture_dir``):
    ``publish`` publishes the message as the plain publisher would, then keeps it in the
    node's capture file with its header stamp (the node's clock for a type without a
    header): a message of fixed-size numbers as a row (:func:`fd_common.capture.
    row_extractor`), any other as its CDR bytes. The analysis topics, while nobody
    subscribes to them, write their rows directly (:meth:`capture_row`) and publish
    nothing, as an unrecorded graph builds none of them (:meth:`FdNode.wanted`)."""

    __slots__ = ('inner', 'publisher', 'capture', 'topic_id', 'clock', 'raw', 'topic',
                 '_row_ids', 'extract', '_frames')

    def __init__(self, inner: Any, publisher: Any, capture: CaptureFile, topic: CaptureTopic,
                 clock: Any, msg_type: Any = None) -> None:
        self.inner = inner            # the rclpy publisher, or its intra-process wrapper
        self.publisher = publisher    # the rclpy publisher
        self.capture = capture
        self.topic = topic
        self.topic_id = capture.add_topic(topic)
        self.clock = clock
        self.raw = inner is publisher      # not intra-process
        self._row_ids: dict[RowLayout, int] = {}
        # a type of fixed-size numbers is kept as rows (row_extractor), every other as CDR
        self.extract = row_extractor(msg_type) if msg_type is not None else None
        self._frames: dict[str, RowLayout] = {}

    def rows_only(self) -> bool:
        """True while nobody takes this topic's messages (neither DDS nor, composed, a
        node in the process): :meth:`capture_row` then keeps the step's numbers instead of a
        message."""
        if not self.raw:
            return not self.inner.wanted()
        return self.publisher.get_subscription_count() == 0

    def capture_row(self, stamp_ns: int, layout: RowLayout, values: bytes) -> None:
        """Keep one message as a row (``values``: the float64 bytes of ``layout``'s
        fields); the recorder builds the message from it when the run ends."""
        tid = self._row_ids.get(layout)
        if tid is None:
            tid = self._row_ids[layout] = self.capture.add_topic(
                dataclasses.replace(self.topic, row=layout))
        self.capture.write(tid, stamp_ns, values, b'R')

    def publish(self, msg: Any) -> None:
        self.inner.publish(msg)
        h = getattr(msg, 'header', None)
        if h is None:
            self.capture.write(self.topic_id, self.clock.now().nanoseconds,
                               serialize_message(msg))
            return
        ts = h.stamp.sec * 1_000_000_000 + h.stamp.nanosec
        if self.extract is None:
            self.capture.write(self.topic_id, ts, serialize_message(msg))
            return
        frame = h.frame_id
        layout = self._frames.get(frame)
        if layout is None:
            layout = self._frames[frame] = RowLayout(self.extract[0],
                                                     (('header.frame_id', frame),))
        self.capture_row(ts, layout, self.extract[1](msg))

    def __getattr__(self, name: str) -> Any:
        return getattr(self.inner, name)
