"""Republish a recorded run, so any node can run against it (:func:`play`; the command line
is ``ros2_ws/fdsim replay BAG``, :mod:`fd_bringup.commands.replay`).

Messages go out serialised, exactly as recorded, on their recorded topics with the QoS the
bag stores for them (the lockstep streams are re-latched: transient-local), in bag-time
order. ``rate`` R plays R times as fast as recorded (1: the recorded timing; 0: as fast as
possible). ``clock`` publishes ``/clock`` = bag time before every new timestamp, so nodes
with ``use_sim_time`` follow the replay. ``loop`` starts over at the end (the clock then
jumps back).
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import rclpy
from fd_common.msgtypes import message_class
from fd_common.qos import QOS_CLOCK
from rclpy.executors import ExternalShutdownException
from rosgraph_msgs.msg import Clock

from fd_bringup.bag import bagqos
from fd_bringup.bag.layout import BagError
from fd_bringup.bag.reader import iterate, topic_counts, topic_qos
from fd_common import sched

__all__ = ['Played', 'play', 'replay_topics']


@dataclass
class Played:
    """What a replay sent: ``messages`` on ``topics`` topics in ``seconds`` of wall time."""
    messages: int
    topics: int
    seconds: float


def replay_topics(bag: str, topics: Sequence[str] | None = None, *,
                  clock: bool = False) -> list[str]:
    """The topics a replay of ``bag`` publishes: ``topics`` (default: all in the bag), each
    checked against the bag (:class:`BagError` naming it otherwise); ``/clock`` left out
    when ``clock`` (the replay then drives it). Reads only the bag's index: no ROS."""
    counts = topic_counts(bag)
    if sum(n for _, n in counts.values()) == 0:
        raise BagError(f'{bag}: empty bag (no messages)')
    out = list(counts) if topics is None else list(topics)
    for t in out:
        if t not in counts:
            raise BagError(f'{bag}: topic {t} not in the bag (topics: '
                           f'{", ".join(sorted(counts))})')
        if counts[t][1] == 0 and topics is not None:
            raise BagError(f'{bag}: topic {t} has no messages')
    if clock and '/clock' in out:
        out.remove('/clock')
    return out


def play(bag: str, topics: Sequence[str], *, rate: float = 1.0, clock: bool = False,
         loop: bool = False, delay: float = 0.5, wait_subscribers: int = 0, depth: int = 1000,
         ros_args: Sequence[str] = (), view: Any = None, argv0: str = 'replay') -> Played:
    """Replay ``topics`` of ``bag`` (see the module doc) in a node ``fd_replay`` of its own
    rclpy context, until the bag ends (or, with ``loop``, until interrupted). ``delay``: the
    wait after creating the publishers (discovery) [s]; ``wait_subscribers``: before that,
    wait up to 30 s for this many subscriptions in total; ``depth``: the least KEEP_LAST
    depth of the publishers; ``view``: a live view offered every record
    (:class:`fd_bringup.live.liveview.LiveView`). Ctrl-C ends it cleanly."""
    if rate < 0:
        raise BagError(f'rate must be >= 0, got {rate:g}')
    conns = topic_qos(bag)
    rclpy.init(args=[argv0, *ros_args])
    node = None
    sent = 0
    t_wall0 = time.monotonic()
    try:
        node = rclpy.create_node('fd_replay')
        sched.realtime_priority()   # it keeps the recorded timing: a realtime publisher
        pubs = {}
        for t in topics:
            mt, prof = conns[t]
            pubs[t] = node.create_publisher(message_class(mt), t, bagqos.from_bag(prof, depth))
        clock_pub = node.create_publisher(Clock, '/clock', QOS_CLOCK) if clock else None
        if wait_subscribers > 0:
            deadline = time.monotonic() + 30.0
            while time.monotonic() < deadline and rclpy.ok():
                if sum(p.get_subscription_count() for p in pubs.values()) >= wait_subscribers:
                    break
                time.sleep(0.02)
        time.sleep(max(0.0, delay))
        want = set(topics)
        t_wall0 = time.monotonic()
        while True:
            start_wall = time.monotonic()
            ts0 = None
            last_clock = -1
            for rec in iterate(bag, want, require=False):
                if not rclpy.ok():
                    break
                if ts0 is None:
                    ts0 = rec.timestamp
                if rate > 0:
                    target = start_wall + (rec.timestamp - ts0) * 1e-9 / rate
                    wait = target - time.monotonic()
                    if wait > 0:
                        time.sleep(wait)
                if clock_pub is not None and rec.timestamp > last_clock:
                    last_clock = rec.timestamp
                    m = Clock()
                    m.clock.sec, m.clock.nanosec = divmod(rec.timestamp, 1_000_000_000)
                    clock_pub.publish(m)
                pubs[rec.topic].publish(rec.data)
                sent += 1
                if view is not None:
                    view.offer_record(rec)
            if not loop or not rclpy.ok():
                break
        time.sleep(0.3)     # let reliable samples reach late readers before tearing down
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return Played(sent, len(topics), time.monotonic() - t_wall0)
