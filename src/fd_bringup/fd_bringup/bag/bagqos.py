"""QoS of recorded topics: the QoS records a bag stores, and the one conversion between them
and rclpy QoS profiles.

A bag keeps, per topic, the QoS its publishers offered (rosbags ``Qos``, made with
:func:`qos`). The recorder converts what it subscribed with into that record
(:func:`to_bag`); replay and the live view convert it back into the profile they publish or
subscribe with (:func:`from_bag`). Only reliability, durability and depth carry over:
deadlines, lifespans and liveliness are left at the RMW defaults on both sides. rclpy is
imported only by the conversions, so the bag writer stays free of it.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

from rosbags.interfaces import (
    Qos,
    QosDurability,
    QosHistory,
    QosLiveliness,
    QosReliability,
    QosTime,
)

if TYPE_CHECKING:
    from rclpy.qos import QoSProfile

__all__ = ['qos', 'profile', 'to_bag', 'from_bag']


def qos(*, reliable: bool = True, transient_local: bool = False, depth: int = 100):
    """A rosbags QoS record (what a bag stores as a topic's offered QoS)."""
    zero = QosTime(0, 0)          # 0 = the RMW default (no deadline / lifespan / lease)
    return Qos(QosHistory.KEEP_LAST, int(depth),
               QosReliability.RELIABLE if reliable else QosReliability.BEST_EFFORT,
               QosDurability.TRANSIENT_LOCAL if transient_local else QosDurability.VOLATILE,
               zero, zero, QosLiveliness.AUTOMATIC, zero, False)


def profile(*, reliable: bool, transient_local: bool, depth: int) -> QoSProfile:
    """A keep-last rclpy profile with the given reliability, durability and depth."""
    from rclpy.qos import (  # noqa: PLC0415 (pure: bag.writer imports this, no rclpy)
        DurabilityPolicy,
        HistoryPolicy,
        QoSProfile,
        ReliabilityPolicy,
    )
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST, depth=int(depth),
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=(DurabilityPolicy.TRANSIENT_LOCAL if transient_local
                    else DurabilityPolicy.VOLATILE))


def to_bag(q: QoSProfile, depth: int = 100) -> Any:
    """The rosbags QoS record of the rclpy profile ``q``."""
    from rclpy.qos import DurabilityPolicy, ReliabilityPolicy  # noqa: PLC0415 (pure: bag.writer imports this, no rclpy)
    return qos(reliable=q.reliability == ReliabilityPolicy.RELIABLE,
               transient_local=q.durability == DurabilityPolicy.TRANSIENT_LOCAL,
               depth=depth)


def from_bag(records: Sequence[Any], min_depth: int = 1) -> QoSProfile:
    """The rclpy profile of a bag topic's first stored QoS record (reliable, volatile,
    depth 100 when the bag stores none), with a depth of at least ``min_depth``."""
    reliable, durable, depth = True, False, 100
    if records:
        r = records[0]
        reliable = r.reliability != QosReliability.BEST_EFFORT
        durable = r.durability == QosDurability.TRANSIENT_LOCAL
        depth = int(r.depth or 100)
    return profile(reliable=reliable, transient_local=durable, depth=max(depth, min_depth))
