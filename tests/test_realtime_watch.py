"""The realtime watchdog of a node whose own process did not run for a while
(``FdNode.report_watch`` with the node's lateness, ``fd_common.node``).

In-process, no spinning: the node's pacing is driven by hand.
"""

from __future__ import annotations

import time

import rclpy
from fd_common.node import FdNode
from fd_common.schema import ParamSpec
from fd_common.watchdog import InputWatch
from rclpy.parameter import Parameter

RATE = 500.0


class _Node(FdNode):
    def __init__(self, **kw) -> None:
        super().__init__('rt_watch', [ParamSpec('dummy', 'int', 0, 'unused')],
                         default_rate=RATE, **kw)


def test_a_stalled_node_does_not_take_its_inputs_for_stale(domain):
    """Periods missed while the node's process did not run are served in a burst before the
    inputs that arrived meanwhile are taken; their age is taken when each period was due, so
    a publisher that never stopped is not reported stale. A node that keeps pace reports an
    input that stopped after ``stale_timeout``."""
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=domain)
    node = None
    try:
        node = _Node(context=ctx, parameter_overrides=[Parameter('time_mode', value='realtime')])
        watch = InputWatch('x', timeout=0.05, recover_count=1)
        seen: list[bool] = []
        node.start_realtime(lambda: seen.append(
            node.report_watch(watch, 'x', node.now_s(), 'stale', 'fresh')))
        # the last input came 0.19 s ago, just before the process stopped running; the first
        # period it owes was due 0.18 s ago (90 periods owed)
        watch.fresh(node.now_s() - 0.19)
        assert not watch.stale
        node._rt_t0 = time.monotonic() - 0.2
        node._rt_done = int(0.02 * RATE)
        node._rt_tick()
        assert len(seen) >= 90 and not any(seen), seen
        assert node.rt_lateness >= 0.17
        # the same input age while the node keeps pace (its next period due now): stale
        node._rt_t0 = time.monotonic() - 0.2
        node._rt_done = int(0.2 * RATE)
        seen.clear()
        node._rt_tick()
        assert seen and seen[-1] is True
        assert watch.reason.startswith('older than')
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown(context=ctx)
