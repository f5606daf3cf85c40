"""Lockstep bookkeeping shared by the nodes and the batch engine (no rclpy).

Time is an integer exchange-step index ``k``; sim time is ``k * dt_ns`` nanoseconds exactly.
A node of rate ``r`` acts on the steps where ``k % decimation(exchange_rate, r) == 0``.

One exchange step ``k`` of the graph, in causal order (the batch engine runs the same order):

1. the master publishes ``/clock`` = t_k; the road publishes its profile for step k;
2. the plant has published its state at t_k (motions, working spaces, state) at the end of
   step k-1 (or at start-up for k = 0);
3. on controller steps the controller turns the working spaces of step k into currents for
   step k;
4. each drive, once it has the motion of step k (and on controller steps the current of step
   k), outputs the friction force of step k and advances its hydraulics over [t_k, t_k+1];
5. the plant, once it has the road and the four friction forces of step k, integrates over
   [t_k, t_k+1] and publishes the outputs stamped k+1; the master then advances the clock.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

from fd_common.schema import ParameterError


def decimation(exchange_rate: float, rate: float, name: str = 'rate') -> int:
    """Steps per sample of a node of ``rate`` Hz in a graph exchanging at ``exchange_rate``."""
    ratio = exchange_rate / rate
    n = int(round(ratio))
    if n < 1 or abs(ratio - n) > 1e-9 * max(1.0, ratio):
        raise ParameterError(f'{name}: {rate} Hz does not divide the exchange rate '
                             f'{exchange_rate} Hz into a whole number of steps')
    return n


def dt_ns(rate: float) -> int:
    """Exchange period in integer nanoseconds (exact for the usual rates)."""
    return int(round(1e9 / rate))


class StepInbox:
    """Collects the inputs of each step: ``put(name, step, value)``; ``take(step)`` returns
    the dict of all ``names`` once every one has arrived for that step, else None.

    Samples of steps older than the last taken one are dropped and counted (late duplicates).
    """

    def __init__(self, names: Iterable[str]) -> None:
        self.names = tuple(names)
        self._slots: dict[int, dict[str, Any]] = {}
        self.last_taken = -1
        self.dropped = 0

    def put(self, name: str, step: int, value: Any) -> None:
        if step <= self.last_taken:
            self.dropped += 1
            return
        self._slots.setdefault(step, {})[name] = value

    def ready(self, step: int, names: Iterable[str] | None = None) -> bool:
        slot = self._slots.get(step)
        if slot is None:
            return False
        need = self.names if names is None else names
        return all(n in slot for n in need)

    def take(self, step: int, names: Iterable[str] | None = None) -> dict[str, Any] | None:
        if not self.ready(step, names):
            return None
        slot = self._slots.pop(step)
        self.last_taken = step
        for old in [k for k in self._slots if k < step]:
            del self._slots[old]
        return slot

    def peek(self, step: int) -> dict[str, Any]:
        return self._slots.get(step, {})

    def pending(self) -> int:
        return len(self._slots)


# -- readiness by DDS matching -------------------------------------------------------------
#
# The ROS graph (``count_publishers``/``count_subscribers``) learns of a remote endpoint from
# the rmw's discovery info, which can be ahead of DDS matching the endpoint with the local
# ones by up to a second here; a sample published by a writer that has not matched a reader
# yet reaches it only through the reliable protocol's repair (a heartbeat period later), and
# a lockstep run started on the graph counts alone lost up to 0.9 s on its first steps.
# So every lockstep node reports how many peers DDS has matched with each of its endpoints
# (:func:`encode_matching`), and the master starts only when every endpoint on a topic of its
# readiness list is matched with all of that topic's expected peers (:func:`matching_missing`).

Endpoint = tuple[str, str, int]
"""``(kind, topic, matched)``: ``kind`` is ``pub`` or ``sub``, ``topic`` the fully qualified
name, ``matched`` the number of peers DDS has matched (subscribers of a publisher, publishers
of a subscription)."""


def encode_matching(endpoints: Iterable[Endpoint]) -> list[tuple[str, str]]:
    """Key/value pairs of a matching report (``'pub /topic'``, ``'2'``), sorted."""
    return sorted((f'{kind} {topic}', str(int(n))) for kind, topic, n in endpoints)


def decode_matching(pairs: Iterable[tuple[str, str]]) -> list[Endpoint]:
    """Inverse of :func:`encode_matching`; malformed pairs are skipped."""
    out = []
    for key, value in pairs:
        kind, _, topic = key.partition(' ')
        if kind not in ('pub', 'sub') or not topic:
            continue
        try:
            out.append((kind, topic, int(value)))
        except ValueError:
            continue
    return out


def matching_missing(ready: Iterable[tuple[str, int, int]],
                     reports: dict[str, list[Endpoint]],
                     nodes: Iterable[str] = ()) -> list[str]:
    """What keeps a lockstep graph from starting, by DDS matching; empty when it may start.

    ``ready`` lists ``(topic, publishers, subscribers)`` (fully qualified names); ``reports``
    maps a node to its endpoints; every node of ``nodes`` must have reported. An endpoint on a
    listed topic must be matched with at least that topic's expected number of peers (a
    publisher with ``subscribers``, a subscription with ``publishers``); endpoints on other
    topics are not waited for (a stray reader with an incompatible QoS must not stall a run).
    """
    need = {t: (p, s) for t, p, s in ready}
    missing = [f'{n}: no matching report' for n in nodes if n not in reports]
    for node in sorted(reports):
        for kind, topic, n in reports[node]:
            if topic not in need:
                continue
            want = need[topic][1] if kind == 'pub' else need[topic][0]
            if n < want:
                peers = 'subscribers' if kind == 'pub' else 'publishers'
                missing.append(f'{node}: {kind} {topic} matched {n}/{want} {peers}')
    return missing
