"""QoS of the fd graph, stated once and used by every publisher and subscription: the data
streams (volatile in realtime, durable in lockstep), the latched run metadata, /clock, the
lockstep matching reports and the watched (deadline, liveliness) streams of the watchdogs.
"""

from __future__ import annotations

from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.qos import (
    DurabilityPolicy,
    HistoryPolicy,
    LivelinessPolicy,
    QoSProfile,
    ReliabilityPolicy,
)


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


#: Lockstep matching reports (:meth:`fd_common.node.FdNode.report_matching`): the writer keeps
#: its latest report for a late-joining master; the reader queues many (the replays of every
#: node's latest report may arrive in one burst), so no node's latest report is dropped.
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
    (:class:`fd_common.watchdog.InputWatch`: stale after ``stale_timeout``, so detected within
    ``stale_timeout`` plus one period). With the parameter ``qos_watchdog`` (the default) they
    are watched by DDS as well: ``watched_qos(stale_timeout, stale_timeout)`` on both sides; a
    deadline event or a lost liveliness makes the input stale at once. ``qos_watchdog:=false`` on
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
