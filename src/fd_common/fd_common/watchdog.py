"""Watchdog of one input (:class:`InputWatch`: age and sequence check with hysteresis) and
:func:`finite`. Pure: no rclpy (the node side is ``FdNode.report_watch`` in
:mod:`fd_common.node`).
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass, field


@dataclass
class InputWatch:
    """Age / sequence check of one input with hysteresis.

    Stale when no fresh message arrived for ``timeout`` seconds (or when the node's QoS
    deadline / liveliness events say so, :meth:`force_stale`); leaves the stale state only
    after ``recover_count`` consecutive fresh messages. Times are node-clock seconds.

    Sequence: a sample whose step is below the last one is refused (out of order or replayed)
    while the input is fresh; while it is stale a lower step is taken as a restarted publisher
    (its counter starts again at 0) and begins a new sequence. ``recovered_step`` is the step
    of the sample that ended the last stale spell and ``recovered_from_step`` the step of the
    first sample of the run of fresh ones that ended it (both reported on /diagnostics, so an
    observer can count the samples the recovery took without timing them: a deadline event
    during the run restarts it, and the run then begins later).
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
    recovered_from_step: int = -1
    run_start_step: int = -1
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
            if self.fresh_run == 1:
                self.run_start_step = self.last_step
            if self.fresh_run >= self.recover_count:
                self.stale = False
                self.fresh_run = 0
                self.reason = ''
                self.recovered_step = self.last_step
                self.recovered_from_step = self.run_start_step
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
