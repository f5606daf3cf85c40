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
