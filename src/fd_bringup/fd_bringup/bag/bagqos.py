"""The one conversion between rclpy QoS profiles and the QoS records a bag stores.

A bag keeps, per topic, the QoS its publishers offered (rosbags ``Qos``, written with
:func:`fd_bringup.bag.bagio.qos`). The recorder converts what it subscribed with into that
record (:func:`to_bag`); replay and the live view convert it back into the profile they
publish or subscribe with (:func:`from_bag`). Only reliability, durability and depth carry
over: deadlines, lifespans and liveliness are left at the RMW defaults on both sides.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from fd_bringup.bag import bagio

__all__ = ['profile', 'to_bag', 'from_bag']


def profile(*, reliable: bool, transient_local: bool, depth: int) -> QoSProfile:
    """A keep-last rclpy profile with the given reliability, durability and depth."""
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST, depth=int(depth),
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=(DurabilityPolicy.TRANSIENT_LOCAL if transient_local
                    else DurabilityPolicy.VOLATILE))


def to_bag(q: QoSProfile, depth: int = 100) -> Any:
    """The rosbags QoS record of the rclpy profile ``q``."""
    return bagio.qos(reliable=q.reliability == ReliabilityPolicy.RELIABLE,
                     transient_local=q.durability == DurabilityPolicy.TRANSIENT_LOCAL,
                     depth=depth)


def from_bag(records: Sequence[Any], min_depth: int = 1) -> QoSProfile:
    """The rclpy profile of a bag topic's first stored QoS record (reliable, volatile,
    depth 100 when the bag stores none), with a depth of at least ``min_depth``."""
    from rosbags.interfaces import QosDurability, QosReliability
    reliable, durable, depth = True, False, 100
    if records:
        r = records[0]
        reliable = r.reliability != QosReliability.BEST_EFFORT
        durable = r.durability == QosDurability.TRANSIENT_LOCAL
        depth = int(r.depth or 100)
    return profile(reliable=reliable, transient_local=durable, depth=max(depth, min_depth))
