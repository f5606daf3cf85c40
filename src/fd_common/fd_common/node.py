"""The thin ROS edge shared by every fd node: parameters from the schema, QoS, executors,
lockstep stamps, watchdogs, diagnostics and the Jazzy ``main()``.

Cores never import this module; nodes do.
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
import os
import re
import signal
import sys
import time
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass, field
from typing import Any

import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rcl_interfaces.msg import (
    FloatingPointRange,
    IntegerRange,
    ParameterDescriptor,
    ParameterType,
    SetParametersResult,
)
from rclpy.clock import Clock, ClockType
from rclpy.duration import Duration
from rclpy.event_handler import (
    PublisherEventCallbacks,
    QoSLivelinessChangedInfo,
    QoSRequestedDeadlineMissedInfo,
    SubscriptionEventCallbacks,
)
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import (
    DurabilityPolicy,
    HistoryPolicy,
    LivelinessPolicy,
    QoSProfile,
    ReliabilityPolicy,
)

from fd_common import intra, sched
from fd_common.lockstep import encode_matching
from fd_common.params import node_schema
from fd_common.schema import FdError, ParameterError, ParamSpec
from fd_common.startup import mark_ready

BIG = 1.0e300
BIG_INT = 2**62

# --------------------------------------------------------------------------------------------
# QoS (stated once, used by every publisher and subscription of the graph)
# --------------------------------------------------------------------------------------------

def _reliable(depth: int, durability: DurabilityPolicy) -> QoSProfile:
    """RELIABLE, KEEP_LAST(``depth``) with ``durability``: every profile of the graph."""
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth,
                      reliability=ReliabilityPolicy.RELIABLE, durability=durability)


#: Data streams of the graph (road profile, motions, forces, currents, states): RELIABLE so the
#: lockstep barrier never waits for a lost sample, KEEP_LAST(100) so a slow reader can lag
#: 100 samples (0.2 s at 500 Hz) without loss, VOLATILE (no late-joiner replay).
QOS_STREAM = _reliable(100, DurabilityPolicy.VOLATILE)

#: Lockstep data streams: as QOS_STREAM but TRANSIENT_LOCAL, so a sample published before a
#: writer has matched a reader is delivered when it does: the barrier never waits for a lost
#: sample. The start waits for DDS matching (fd_common.lockstep), but it can only count a
#: writer's matches, not name them: an observer outside the graph matched first can stand in
#: the count for a graph reader not matched yet. VOLATILE streams were about 12 % faster
#: (per-node, 1 kHz) and deadlocked a test run that way, so the graph keeps the durable ones.
QOS_STREAM_LOCKSTEP = _reliable(100, DurabilityPolicy.TRANSIENT_LOCAL)


def stream_qos(lockstep: bool) -> QoSProfile:
    """QoS of the graph's data streams in the given time mode."""
    return QOS_STREAM_LOCKSTEP if lockstep else QOS_STREAM


#: Run metadata (parameters of every node, scenario, seed): latched for late joiners.
QOS_LATCHED = _reliable(10, DurabilityPolicy.TRANSIENT_LOCAL)

#: /clock from the lockstep master (transient-local for the same reason as the streams).
QOS_CLOCK = _reliable(100, DurabilityPolicy.TRANSIENT_LOCAL)


#: Lockstep matching reports (:meth:`FdNode.report_matching`): the writer keeps its latest
#: report for a late-joining master; the reader queues many (the replays of every node's
#: latest report may arrive in one burst), so no node's latest report is dropped.
MATCHING_TOPIC = '/lockstep/matching'
QOS_MATCHING_PUB = _reliable(1, DurabilityPolicy.TRANSIENT_LOCAL)
QOS_MATCHING_SUB = _reliable(200, DurabilityPolicy.TRANSIENT_LOCAL)
#: s (steady clock) between two looks at a node's DDS matching before a lockstep run
MATCHING_PERIOD = 0.02
#: topics of the ROS infrastructure, not of the graph: never waited for
_INFRA_TOPICS = frozenset({'/rosout', '/parameter_events', '/diagnostics', MATCHING_TOPIC})


def endpoint_matching(node: Node) -> list[tuple[str, str, int]]:
    """``(kind, topic, matched)`` of every publisher and subscription of ``node`` (the
    infrastructure topics aside): the number of peers DDS has matched with it, which can lag
    the ROS graph's counts (:mod:`fd_common.lockstep`, readiness by DDS matching)."""
    out = [('pub', p.topic_name, int(p.get_subscription_count())) for p in node.publishers
           if p.topic_name not in _INFRA_TOPICS]
    out += [('sub', s.topic_name, int(s.get_publisher_count())) for s in node.subscriptions
            if s.topic_name not in _INFRA_TOPICS]
    return out


def watched_qos(deadline_s: float | None, liveliness_s: float | None = None) -> QoSProfile:
    """:data:`QOS_STREAM` with a deadline (and MANUAL_BY_TOPIC liveliness) for watchdogs.

    The watched streams of a realtime graph (valve commands, working spaces, friction forces)
    are always watched by the subscriber's own age check, every period of its timer
    (:class:`InputWatch`: stale after ``stale_timeout``, so detected within ``stale_timeout``
    plus one period). With the parameter ``qos_watchdog`` (the default) they are watched by
    DDS as well: ``watched_qos(stale_timeout, stale_timeout)`` on both sides; a deadline
    event or a lost liveliness makes the input stale at once. ``qos_watchdog:=false`` on
    every node leaves the age check alone: the deadline and liveliness timers of every
    sample cost DDS event-thread wake-ups (measured on the per-node realtime graph: about
    0.2 core of its 1.3-1.6; the detection bound is the same).
    DDS matches a reader only with writers that offer at least what it requests (offered
    deadline and lease <= requested), so with ``qos_watchdog`` a subscriber's
    ``stale_timeout`` must be >= its publisher's, and its publishers must have
    ``qos_watchdog`` too; when not, the stream does not connect, the subscriber stays in its
    safe state and reports ``incompatible QoS`` as an ERROR on /diagnostics (fail safe). A
    publisher offering this profile connects to every subscriber of the graph (a test, a
    relay). MANUAL_BY_TOPIC: every publish asserts liveliness, so a hung publisher (process
    alive, executor blocked) loses it; AUTOMATIC liveliness would be asserted by the DDS
    threads and miss it.
    """
    q = _reliable(100, DurabilityPolicy.VOLATILE)   # QOS_STREAM, a new object to modify
    if deadline_s:
        q.deadline = Duration(seconds=deadline_s)
    if liveliness_s:
        q.liveliness = LivelinessPolicy.MANUAL_BY_TOPIC
        q.liveliness_lease_duration = Duration(seconds=liveliness_s)
    return q


# --------------------------------------------------------------------------------------------
# Parameters
# --------------------------------------------------------------------------------------------

_PTYPE = {'float': ParameterType.PARAMETER_DOUBLE, 'int': ParameterType.PARAMETER_INTEGER,
          'bool': ParameterType.PARAMETER_BOOL, 'str': ParameterType.PARAMETER_STRING,
          'float_array': ParameterType.PARAMETER_DOUBLE_ARRAY}


def descriptor(spec: ParamSpec) -> ParameterDescriptor:
    """ROS descriptor of a schema entry: type, description with unit, range, read-only."""
    d = ParameterDescriptor(name=spec.name, type=_PTYPE[spec.kind],
                            description=spec.full_description(), read_only=spec.read_only)
    if spec.kind == 'float' and (spec.lo is not None or spec.hi is not None):
        d.floating_point_range = [FloatingPointRange(
            from_value=-BIG if spec.lo is None else float(spec.lo),
            to_value=BIG if spec.hi is None else float(spec.hi), step=0.0)]
    elif spec.kind == 'int' and (spec.lo is not None or spec.hi is not None):
        d.integer_range = [IntegerRange(
            from_value=-BIG_INT if spec.lo is None else int(spec.lo),
            to_value=BIG_INT if spec.hi is None else int(spec.hi), step=1)]
    if spec.choices:
        d.additional_constraints = 'one of: ' + ', '.join(spec.choices)
    return d


def _param_value(spec: ParamSpec, value: Any) -> Any:
    if spec.kind == 'float_array':
        return [float(v) for v in value]
    return value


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
                p = self.declare_parameter(s.name, _param_value(s, s.default), descriptor(s))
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
        return pub if reg is None else intra.IntraPublisher(pub, reg)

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
        if isinstance(pub, intra.IntraPublisher):
            return pub.wanted()
        return pub.get_subscription_count() > 0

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
        """End the spin loop of this node's process (``run_node`` / ``spin``) with ``code``."""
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
        from rclpy.qos import qos_policy_name_from_kind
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
                            stale_count=watch.stale_count, rejected=watch.rejected)
        return stale

    # time and stamps --------------------------------------------------------------------
    def stamp_for_step(self, step: int):
        """Stamp of exchange step ``step`` in lockstep (exact integer nanoseconds), else now."""
        from builtin_interfaces.msg import Time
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


# --------------------------------------------------------------------------------------------
# Watchdog of one input
# --------------------------------------------------------------------------------------------

@dataclass
class InputWatch:
    """Age / sequence check of one input with hysteresis.

    Stale when no fresh message arrived for ``timeout`` seconds (or when the node's QoS
    deadline / liveliness events say so, :meth:`force_stale`); leaves the stale state only
    after ``recover_count`` consecutive fresh messages. Times are node-clock seconds.

    Sequence: a sample whose step is below the last one is refused (out of order or replayed)
    while the input is fresh; while it is stale a lower step is taken as a restarted publisher
    (its counter starts again at 0) and begins a new sequence. ``recovered_step`` is the step
    of the sample that ended the last stale spell (reported on /diagnostics, so an observer
    can count the fresh samples the recovery took without timing them).
    """

    name: str
    timeout: float
    recover_count: int
    last_time: float | None = None
    last_step: int = -1
    stale: bool = True
    fresh_run: int = 0
    rejected: int = 0
    reason: str = 'no message yet'
    deadline_missed: int = 0
    liveliness_lost: int = 0
    stale_count: int = 0
    recovered_step: int = -1
    events: list[tuple[float, str]] = field(default_factory=list)
    _reported: bool | None = None

    def fresh(self, now: float, step: int | None = None) -> bool:
        """Count one sample; returns False when it is refused by the sequence check."""
        if step is not None and step < self.last_step:
            if not self.stale:
                self.rejected += 1  # out-of-order or replayed sample
                return False
            self.events.append((now, 'new sequence'))
        if step is not None:
            self.last_step = step
        self.last_time = now
        if self.stale:
            self.fresh_run += 1
            if self.fresh_run >= self.recover_count:
                self.stale = False
                self.fresh_run = 0
                self.reason = ''
                self.recovered_step = self.last_step
                self.events.append((now, 'recovered'))
        return True

    def _go_stale(self, now: float, reason: str) -> None:
        self.stale = True
        self.fresh_run = 0
        self.reason = reason
        self.stale_count += 1
        self.events.append((now, 'stale: ' + reason))

    def check(self, now: float) -> bool:
        """Return True when stale (and record the transition)."""
        if not self.stale and (self.last_time is None or now - self.last_time > self.timeout):
            self._go_stale(now, f'older than {self.timeout:g} s')
        return self.stale

    def force_stale(self, now: float, reason: str) -> None:
        """Stale at once (QoS deadline missed, liveliness lost); recovery as usual."""
        if not self.stale:
            self._go_stale(now, reason)
        else:
            self.fresh_run = 0

    def take_change(self) -> bool | None:
        """The stale flag if it changed since the last call (first call: the flag), else
        None."""
        if self._reported is None or self._reported != self.stale:
            self._reported = self.stale
            return self.stale
        return None


def finite(values: Iterable[float]) -> bool:
    return all(math.isfinite(v) for v in values)


# --------------------------------------------------------------------------------------------
# Security: fail closed
# --------------------------------------------------------------------------------------------

class SecurityError(FdError):
    """DDS-Security was requested but cannot be provided: refuse to run (never insecure)."""


_FALSE = ('', '0', 'false', 'no', 'off')


def security_requested(env: dict[str, str] | None = None) -> bool:
    """True when ``ROS_SECURITY_ENABLE`` asks for security in any spelling (rcl itself only
    honours the exact string ``true``; anything else truthy would silently run insecure)."""
    env = os.environ if env is None else env
    return env.get('ROS_SECURITY_ENABLE', '').strip().lower() not in _FALSE


def check_security_env(env: dict[str, str] | None = None) -> None:
    """Refuse a security request that rcl would not honour or would honour only permissively.

    Raises :class:`SecurityError` (one line) when ``ROS_SECURITY_ENABLE`` is truthy but not
    exactly ``true``, when ``ROS_SECURITY_KEYSTORE`` is unset or not a directory, or when
    ``ROS_SECURITY_STRATEGY`` is set to anything but ``Enforce``. With security requested and
    no strategy set, ``Enforce`` is set here (rcl's default, Permissive, runs unsecured when an
    enclave is missing).
    """
    real = os.environ if env is None else env
    if not security_requested(real):
        return
    val = real.get('ROS_SECURITY_ENABLE', '')
    if val != 'true':
        raise SecurityError(f'security: ROS_SECURITY_ENABLE={val!r}: rcl enables DDS-Security '
                            "only for the exact value 'true'; refusing to run unsecured")
    ks = real.get('ROS_SECURITY_KEYSTORE', '')
    if not ks or not os.path.isdir(ks):
        raise SecurityError(f'security: ROS_SECURITY_ENABLE=true but ROS_SECURITY_KEYSTORE='
                            f'{ks!r} is not a keystore directory (see SECURITY.md); refusing to '
                            'run unsecured')
    strategy = real.get('ROS_SECURITY_STRATEGY', '')
    if strategy and strategy != 'Enforce':
        raise SecurityError(f'security: ROS_SECURITY_STRATEGY={strategy!r}: fd runs secured only '
                            "with 'Enforce' (Permissive falls back to no security)")
    real['ROS_SECURITY_STRATEGY'] = 'Enforce'


def security_failure(exc: BaseException) -> SecurityError:
    """One-line :class:`SecurityError` for an rcl failure while security was requested."""
    first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
    rest = ' '.join(str(exc).split()) if 'security libraries' in str(exc) else first
    why = re.sub(r',? at /\S+:\d+', '', rest)
    return SecurityError(f'security: ROS_SECURITY_ENABLE=true but the middleware cannot provide '
                         f'DDS-Security ({why}); the PyPI Fast DDS wheel is built without it: '
                         'use a system ROS 2 install (SECURITY.md) or unset ROS_SECURITY_ENABLE')


_security_ok: bool = False


def ensure_security_capable(context=None) -> None:
    """Fail closed: when security is requested, prove that a secured participant can be
    created (a throw-away node in a private Context) before any fd node exists.

    Cost: nothing when ``ROS_SECURITY_ENABLE`` is unset; one extra participant otherwise.
    """
    global _security_ok
    if _security_ok or not security_requested():
        return
    check_security_env()
    ctx = rclpy.Context()
    try:
        rclpy.init(context=ctx)
        n = rclpy.create_node('fd_security_preflight', context=ctx,
                              enable_rosout=False, start_parameter_services=False)
        n.destroy_node()
    except FdError:
        raise
    except Exception as e:
        raise security_failure(e) from None
    finally:
        rclpy.try_shutdown(context=ctx)
    _security_ok = True


def one_line(exc: BaseException) -> str:
    """First line of an rcl/rclpy error without the C source locations."""
    text = str(exc).strip()
    first = text.splitlines()[0] if text else type(exc).__name__
    return re.sub(r',? at /\S+:\d+', '', first)


# --------------------------------------------------------------------------------------------
# Executors and main()
# --------------------------------------------------------------------------------------------

def make_executor(kind: str, context=None):
    """``events`` → rclpy.experimental.EventsExecutor (2-4x cheaper here); ``single`` →
    SingleThreadedExecutor. The multi-threaded executor is deliberately not offered (it loses
    messages and adds ~18 ms latency on these machines)."""
    if kind == 'events':
        from rclpy.experimental import EventsExecutor
        return EventsExecutor(context=context)
    return SingleThreadedExecutor(context=context)


def init_rclpy(args: list[str] | None = None, **kw: Any) -> None:
    """``rclpy.init`` without rclpy's own SIGINT/SIGTERM handlers: the process handles them
    itself (:func:`stop_signals`) and ends its spin loop, then closes in order.

    rclpy's handler shuts the context down under a spinning EventsExecutor; on these wheels
    that left a node busy at a full core and deaf to further SIGINTs after some lockstep
    runs, so a process that must stop cleanly never lets it run."""
    from rclpy.signals import SignalHandlerOptions
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO, **kw)


class Signals(list):
    """The SIGINT/SIGTERM numbers a process received (:func:`stop_signals`); once
    ``deferred`` (set by :func:`spin` when the node spins) they only end the spin loop,
    before that they interrupt (a start-up stops at once) as Python's default does."""
    deferred: bool = False


@contextlib.contextmanager
def stop_signals() -> Iterator[Signals]:
    """While the block runs SIGINT and SIGTERM are recorded in the yielded :class:`Signals`
    (raising KeyboardInterrupt until it is deferred); the handlers before it are restored
    after. A signal during the close that follows the spin is recorded, not raised: the
    close (a bag's flush, a drive's last state) completes."""
    got = Signals()

    def on_signal(signum: int, frame: Any) -> None:  # noqa: ARG001
        got.append(signum)
        if not got.deferred:
            raise KeyboardInterrupt

    old = {s: signal.signal(s, on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield got
    finally:
        for s, h in old.items():
            signal.signal(s, h)


def spin(executor, *nodes: Node, context=None, signals: Sequence[int] = ()) -> None:
    """Spin until shutdown, until a node calls :meth:`FdNode.finish` or until ``signals``
    (the list of :func:`stop_signals`) is not empty.

    ``executor.spin()`` of the EventsExecutor busy-waits a core and ignores SIGINT on these
    wheels (measured: 100 % CPU, no exit); ``spin_until_future_complete`` with a timeout does
    neither and, unlike ``spin_once``, serves many events per call. The timeout (0.2 s)
    bounds the time from a signal to the end of the loop: Python runs the handler when the
    call returns.
    """
    from rclpy.task import Future
    stop = Future()
    for n in nodes:
        n._fd_stop = stop
        if getattr(n, 'finished', False):
            stop.set_result(True)
    if isinstance(signals, Signals):
        signals.deferred = True
    while rclpy.ok(context=context) and not stop.done() and not signals:
        executor.spin_until_future_complete(stop, timeout_sec=0.2)


def check_discoverable() -> None:
    """Raise :class:`FdError` when this process's DDS participant holds no discovery port
    that peers on this machine reach (:mod:`fd_common.ddsports`): a node that nobody can
    discover would otherwise wait silently. Fast DDS only (other RMWs use other ports)."""
    if not os.environ.get('RMW_IMPLEMENTATION', 'rmw_fastrtps_cpp').startswith('rmw_fastrtps'):
        return
    from fd_common.ddsports import check_own_participant
    why = check_own_participant()
    if why:
        raise FdError(why)


def close_nodes(nodes: Sequence[Node]) -> None:
    """``close()`` (flush, finalise) then destroy every node, last created first; a failing
    close is reported in one line and does not stop the others."""
    for n in reversed(list(nodes)):
        closer = getattr(n, 'close', None)
        if closer is not None:
            try:
                closer()
            except Exception as e:  # pragma: no cover
                print(f'error while closing {n.get_name()}: {e}', file=sys.stderr)
        n.destroy_node()


def run_nodes(build: Callable[[list[Node]], None], args: list[str] | None = None,
              name: str = 'node', *, executor: str | None = None,
              ready_name: str | None = None) -> int:
    """The process main of every node process (one node, or a composed graph): init rclpy
    without its signal handlers, ``build(nodes)`` (it appends each node as it is made, so a
    start-up that fails half-way still closes what it made), spin until a signal, a node's
    :meth:`FdNode.finish` or shutdown, then close in order; returns the exit code.

    Start-up failures (a malformed ``--params-file``, security requested but unavailable, an
    invalid parameter) print ``error: <node>: <reason>`` and return 2 without a traceback.
    The executor is ``executor`` or the first node's ``executor`` parameter; the readiness
    file is written under ``ready_name`` or the first node's name; a graph with a realtime
    node runs at the realtime priority (:mod:`fd_common.sched`). The code is the highest
    ``exit_code`` of the nodes.
    """
    nodes: list[Node] = []
    code = 0

    def label() -> str:
        return nodes[0].get_name() if len(nodes) == 1 else name

    with stop_signals() as signals:
        try:
            try:
                check_security_env()
                ensure_security_capable()   # fail closed before any participant exists
                init_rclpy(args)
            except FdError:
                raise
            except Exception as e:
                if security_requested():
                    raise security_failure(e) from None
                raise FdError(f'cannot start: {one_line(e)}') from None
            build(nodes)
            check_discoverable()
            mark_ready(ready_name or nodes[0].get_fully_qualified_name())
            first = getattr(nodes[0], 'values', {}) if nodes else {}
            ex = make_executor(executor or first.get('executor', 'events'))
            for n in nodes:
                ex.add_node(n)
            sched.end_startup_boost()   # the nodes are up (kernels loaded, entities created)
            if any(not getattr(n, 'lockstep', True) for n in nodes):
                sched.realtime_priority()   # realtime: hold the rates against other work
            sched.freeze_startup_heap()
            spin(ex, *nodes, signals=signals)
        except (KeyboardInterrupt, ExternalShutdownException):
            pass
        except FdError as e:
            print(f'error: {label()}: {e}', file=sys.stderr)
            code = 2
        except Exception as e:
            if not security_requested() or nodes:
                raise
            print(f'error: {name}: {security_failure(e)}', file=sys.stderr)
            code = 2
        else:
            code = max([int(getattr(n, 'exit_code', 0) or 0) for n in nodes] + [0])
        finally:
            close_nodes(nodes)
            rclpy.try_shutdown()
    return code


def run_node(factory: Callable[..., Node], args: list[str] | None = None,
             name: str = 'node') -> int:
    """The Jazzy ``main()`` of one node: :func:`run_nodes` with ``factory()``."""
    return run_nodes(lambda out: out.append(factory()), args, name)
