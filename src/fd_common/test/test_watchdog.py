"""The watchdog of one input without rclpy (:class:`fd_common.watchdog.InputWatch`)."""

from __future__ import annotations

from fd_common.watchdog import InputWatch, finite


def test_input_watch_hysteresis_and_the_step_that_ended_the_stale_spell():
    """Stale until ``recover_count`` consecutive fresh samples; the step of the sample that
    ended the spell is kept (the drive reports it, so a test counts the recovery's commands
    without timing them); a stale spell restarts the count; a lower step while fresh is
    refused, while stale it starts a new sequence (a restarted publisher)."""
    w = InputWatch('x', timeout=0.05, recover_count=3)
    assert w.check(0.0) and w.reason == 'no message yet'
    for i, st in enumerate((10, 15, 20)):
        assert w.fresh(0.01 * i, st)
    assert not w.stale and w.recovered_step == 20 and w.recovered_from_step == 10
    assert not w.fresh(0.03, 5) and w.rejected == 1           # out of order while fresh
    assert not w.check(0.07) and w.check(0.0801)               # 0.05 s after the last one
    assert w.reason == 'older than 0.05 s' and w.stale_count == 1
    w.fresh(0.09, 25)
    w.force_stale(0.095, 'QoS deadline missed')                # while stale: count restarts
    assert w.fresh_run == 0 and w.reason == 'older than 0.05 s'
    for t, st in ((0.1, 1), (0.11, 2), (0.12, 3)):              # restarted publisher
        assert w.fresh(t, st)
    # the run that ended the spell began after the deadline event: at step 1, not 25
    assert not w.stale and w.recovered_step == 3 and w.recovered_from_step == 1
    assert w.rejected == 1
    assert w.take_change() is False and w.take_change() is None


def test_finite_is_false_for_any_nan_or_inf():
    assert finite([]) and finite((0.0, -1.5, 1e300))
    assert not finite([0.0, float('nan')]) and not finite([float('-inf')])
