"""Intra-process delivery between the nodes of one process (the composed process model).

rclcpp's component containers pass messages between nodes of the same process without DDS
("intra-process communication"); rclpy has no such thing, and on these machines a message
through DDS costs about 15-25 us of Python and C per hop (publish, take, deserialise,
dispatch), which is most of a composed lockstep step. This module does for rclpy what
``use_intra_process_comms`` does for rclcpp, for the nodes that opt in
(``intra_process: true``, set by the composed bring-up in lockstep mode):

* every subscription of an opted-in node, and the ``/clock`` subscription of its
  TimeSource, is registered per topic in the registry of its rclpy Context (the real DDS
  subscription still exists: the graph, ``ros2 topic info`` and the lockstep readiness check
  see it as before);
* a publisher of an opted-in node hands a message straight to the registered callbacks when
  every subscriber DDS has matched on its topic is one of them
  (``get_subscription_count() <= local subscribers``); as soon as a subscriber outside the
  process (another process, another Context, ``ros2 topic echo``) is matched, it publishes
  through DDS only, and the local subscribers get that copy - so nothing is delivered twice
  and nothing is lost for an outside observer;
* raw (serialised) subscriptions, such as the recorder's, get ``serialize_message(msg)``,
  the CDR DDS would carry, except the alignment padding: rclpy leaves there whatever its
  buffer held (the values decode the same; ``fd_bringup.bag.capture.canonical_cdr`` zeroes
  it);
* delivery is FIFO and never re-entrant: a publish from inside a callback is queued and
  served after that callback has returned (by the drain loop already running, or by the
  wrapper the executor calls the callback through, :meth:`IntraProcess.guard`), so no node
  sees a message while one of its own callbacks is half-way, and a lockstep cascade
  (clock -> road -> plant -> drives -> plant -> master -> clock ...) runs as a flat loop,
  not a recursion. A
  drain yields to the executor after ``budget`` seconds (parameter services, timers and
  DDS traffic are served) and resumes from a periodic timer.

Only for lockstep graphs: a realtime graph watches its streams (age checks, and with
``qos_watchdog`` DDS deadline and liveliness events, which intra-process delivery would not
feed) and runs on wall-clock timers, so the nodes use it in lockstep mode only. A
subscriber gets the very message object the publisher built; the fd nodes build a new
message for every publish and never modify a received one.
"""

from __future__ import annotations

import time
import weakref
from collections import deque
from collections.abc import Callable
from typing import Any

from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.serialization import serialize_message

__all__ = ['IntraProcess', 'IntraPublisher', 'registry']

_REGISTRIES: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


class _Entry:
    __slots__ = ('node', 'sub', 'callback', 'raw', 'alive', 'time_source')

    def __init__(self, node: Any, sub: Any, callback: Callable[[Any], None], raw: bool,
                 alive: Callable[[], bool] | None = None) -> None:
        self.node = node
        self.sub = sub
        self.callback = callback
        self.raw = raw
        self.alive = alive
        self.time_source = None


class IntraProcess:
    """Per-Context registry of local subscriptions and the delivery queue.

    A drain that used up its ``budget`` [s] leaves the rest of the queue to a periodic
    resume timer (``RESUME_PERIOD``; the EventsExecutor has no guard conditions, and an idle
    tick costs a few microseconds).
    """

    RESUME_PERIOD = 0.001   # s

    def __init__(self, budget: float = 0.1) -> None:
        self.subs: dict[str, list[_Entry]] = {}
        self.queue: deque[tuple[_Entry, Any]] = deque()
        self.draining = False
        self.depth = 0            # executor callbacks of local nodes running (see guard)
        self.budget = budget
        self.version = 0          # bumped on every registration change
        self.delivered = 0        # messages handed over without DDS
        self.via_dds = 0          # publishes that went through DDS (an outside subscriber)
        self._timer = None
        self._timer_node = None
        self._steady = Clock(clock_type=ClockType.STEADY_TIME)   # not sim time: /clock may wait

    # registration ------------------------------------------------------------------------
    def add(self, topic: str, node: Any, sub: Any, callback: Callable[[Any], None],
            raw: bool = False, alive: Callable[[], bool] | None = None) -> None:
        """Register the local subscription ``sub`` of ``node`` on the resolved ``topic``."""
        self.subs.setdefault(topic, []).append(_Entry(node, sub, callback, raw, alive))
        self.version += 1
        self._ensure_timer(node)

    def _ensure_timer(self, node: Any) -> None:
        if self._timer is None:
            self._timer_node = node
            self._timer = Node.create_timer(node, self.RESUME_PERIOD, self._resume,
                                            clock=self._steady)

    def add_clock(self, node: Any, time_source: Any) -> None:
        """Register the ``/clock`` subscription of ``node``'s TimeSource (use_sim_time).

        One TimeSource of the process (the hub, the first registered) serves every local
        node's clock: the others are attached to it, so one ``/clock`` delivery per tick sets
        every clock instead of one per node. Their own subscriptions stay registered (with
        no callback) so that the local-subscriber count stays exact.
        """
        sub = time_source._clock_sub
        e = _Entry(node, sub, time_source.clock_callback, False,
                   alive=lambda: time_source._clock_sub is sub)
        e.time_source = time_source
        hub = self._clock_hub()
        if hub is not None:
            hub.time_source.attach_clock(node.get_clock())
            e.callback = None
        self.subs.setdefault(sub.topic_name, []).append(e)
        self.version += 1
        self._ensure_timer(node)

    def _clock_hub(self) -> _Entry | None:
        for entries in self.subs.values():
            for e in entries:
                if e.time_source is not None and e.callback is not None:
                    return e
        return None

    def _promote_clock_hub(self) -> None:
        if self._clock_hub() is not None:
            return
        clocks = [e for entries in self.subs.values() for e in entries
                  if e.time_source is not None]
        if not clocks:
            return
        hub = clocks[0]
        hub.callback = hub.time_source.clock_callback
        for e in clocks[1:]:
            hub.time_source.attach_clock(e.node.get_clock())

    def remove_sub(self, sub: Any) -> None:
        """Forget the local subscription ``sub`` (before it is destroyed)."""
        self._drop(lambda e: e.sub is sub)

    def _drop(self, dead: Callable[[_Entry], bool]) -> None:
        for topic in list(self.subs):
            kept = [e for e in self.subs[topic] if not dead(e)]
            if kept:
                self.subs[topic] = kept
            else:
                del self.subs[topic]
        kept = [(e, m) for e, m in self.queue if not dead(e)]
        self.queue.clear()          # in place: a running drain holds this deque
        self.queue.extend(kept)
        self._promote_clock_hub()
        self.version += 1

    def remove_node(self, node: Any) -> None:
        """Forget every subscription of ``node`` (before it is destroyed)."""
        self._drop(lambda e: e.node is node)
        if self._timer_node is node:
            self._timer = None
            self._timer_node = None
            other = next((es[0].node for es in self.subs.values() if es), None)
            if other is not None:
                self._ensure_timer(other)

    def local(self, topic: str) -> list[_Entry]:
        entries = self.subs.get(topic)
        if not entries:
            return []
        return [e for e in entries if e.alive is None or e.alive()]

    # delivery ----------------------------------------------------------------------------
    def push(self, entries: list[_Entry], msg: Any) -> None:
        q = self.queue
        for e in entries:
            q.append((e, msg))
        if not self.draining and not self.depth:
            self.drain()

    def guard(self, callback: Callable[..., Any]) -> Callable[..., Any]:
        """``callback`` wrapped for the executor: what it publishes is delivered after it
        returns, never from inside it (a node's callback is not re-entered half-way)."""
        def guarded(*args: Any) -> Any:
            self.depth += 1
            try:
                return callback(*args)
            finally:
                self.depth -= 1
                if not self.depth and self.queue and not self.draining:
                    self.drain()
        return guarded

    def drain(self) -> None:
        if self.draining:
            return
        self.draining = True
        q = self.queue
        t_end = time.monotonic() + self.budget
        n = 0
        try:
            while q:
                e, msg = q.popleft()
                self.delivered += 1
                if e.raw:
                    e.callback(serialize_message(msg))
                else:
                    e.callback(msg)
                n += 1
                if not (n & 63) and time.monotonic() > t_end:
                    break
        finally:
            self.draining = False   # what is left is served by the resume timer

    def _resume(self) -> None:
        if self.queue:
            self.drain()


def registry(context: Any) -> IntraProcess:
    """The registry of ``context`` (created on first use)."""
    reg = _REGISTRIES.get(context)
    if reg is None:
        reg = IntraProcess()
        _REGISTRIES[context] = reg
    return reg


class IntraPublisher:
    """A publisher that delivers intra-process while every matched subscriber is local.

    Behaves like the rclpy Publisher it wraps (every other attribute is the Publisher's).
    The local subscriber list is re-read whenever the registry changes; the DDS matched
    count every ``REFRESH`` publishes (a subscriber outside the process is then served
    through DDS within ``REFRESH`` messages of being matched, on top of discovery itself).
    """

    REFRESH = 32

    __slots__ = ('_pub', '_reg', '_topic', '_ver', '_local', '_n_local', '_count', '_age')

    def __init__(self, pub: Any, reg: IntraProcess) -> None:
        self._pub = pub
        self._reg = reg
        self._topic = pub.topic_name
        self._ver = -1
        self._local: list[_Entry] = []
        self._n_local = 0
        self._count = 0
        self._age = 0

    def _refresh(self) -> None:
        reg = self._reg
        entries = reg.local(self._topic)
        self._local = [e for e in entries if e.callback is not None]
        self._n_local = len(entries)
        self._count = self._pub.get_subscription_count()
        self._ver = reg.version
        self._age = 0

    def _check(self) -> None:
        self._age += 1
        if self._ver != self._reg.version or self._age >= self.REFRESH:
            self._refresh()

    def publish(self, msg: Any) -> None:
        self._check()
        if self._n_local and self._count <= self._n_local:
            self._reg.push(self._local, msg)
            return
        self._reg.via_dds += 1
        self._pub.publish(msg)

    def wanted(self) -> bool:
        """True when someone (local or outside) is subscribed."""
        self._check()
        return self._n_local > 0 or self._count > 0

    @property
    def publisher(self) -> Any:
        return self._pub

    def __getattr__(self, name: str) -> Any:
        return getattr(self._pub, name)
