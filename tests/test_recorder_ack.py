"""The recorder's acknowledgements to the lockstep master (``recorder/ack``): sent when the
master can be waiting for them (on a ``/clock`` tick, on the first state at or past it, on
the timer), not after every state; the master's two waits (the recorder lag, the end of the
run) are still answered as soon as the state they wait for is written.

The node runs in-process and its callbacks are called directly (no spinning, so no timer
fires and nothing depends on the machine's speed)."""

from __future__ import annotations

import pytest
from rclpy.parameter import Parameter
from rclpy.serialization import serialize_message
from rosgraph_msgs.msg import Clock

from fd_msgs.msg import VehicleState

DT_NS = 2_000_000          # 500 Hz exchange
DECIM = 10                 # /clock at 50 Hz: one tick every ten steps


class _Acks:
    """Stands in for the ack publisher: keeps the steps acknowledged."""

    def __init__(self) -> None:
        self.steps: list[int] = []

    def publish(self, msg) -> None:
        self.steps.append(int(msg.data))


@pytest.fixture
def rec(ctx, tmp_path):
    from fd_bringup.bag.recorder import RecorderNode
    node = RecorderNode(context=ctx, parameter_overrides=[
        Parameter('output', value=str(tmp_path / 'bag')),
        Parameter('time_mode', value='lockstep'),
        Parameter('topics', value='plant/state')])
    node.ack_pub = _Acks()
    yield node
    node.close()
    node.destroy_node()


def _state(node, k: int) -> None:
    s = VehicleState()
    s.step = k
    s.header.stamp.sec, s.header.stamp.nanosec = divmod(k * DT_NS, 1_000_000_000)
    node._on_msg(node.state_handle, serialize_message(s))


def _tick(node, k: int) -> None:
    c = Clock()
    c.clock.sec, c.clock.nanosec = divmod(k * DT_NS, 1_000_000_000)
    node._on_tick(c)


def test_one_acknowledgement_per_tick_when_the_states_run_ahead_of_the_clock(rec):
    """The plant runs ahead of the clock (the road's look-ahead): each tick is answered at
    once with the newest state written, and the states in between send nothing."""
    n = 200
    _tick(rec, 0)
    for k in range(n + 1):
        _state(rec, k)
        if k % DECIM == 5:                     # the tick T arrives with the state T + 5 in
            _tick(rec, k - 5)
    acks = rec.ack_pub.steps
    assert acks == sorted(set(acks)) and acks[0] == 0
    assert len(acks) <= 2 * (n // DECIM + 1)            # not one per state (201 of them)
    assert rec.ack == max(acks) <= n


def test_a_tick_ahead_of_the_states_is_answered_by_the_state_that_reaches_it(rec):
    """The master waits on the recorder: it has ticked T and the state T is not written yet.
    The recorder acknowledges what it has on the tick and the state T the moment it is in
    (the master's lag and end-of-run waits end without the timer)."""
    for k in range(0, 35):
        _state(rec, k)
    _tick(rec, 40)
    assert rec.ack_pub.steps[-1] == 34           # what it had on the tick
    for k in range(35, 40):
        _state(rec, k)
    assert rec.ack_pub.steps[-1] == 34           # nothing the master waits for
    _state(rec, 40)
    assert rec.ack_pub.steps[-1] == 40           # the state of the tick, at once
    n_before = len(rec.ack_pub.steps)
    for k in range(41, 50):
        _state(rec, k)
    assert len(rec.ack_pub.steps) == n_before    # past the tick: quiet until the next one


def test_the_final_state_is_acknowledged_whichever_arrives_first(rec):
    """End of run: the master waits for the acknowledgement of its last step, whether the
    last tick or the last state reaches the recorder first."""
    for k in range(0, 101):
        _state(rec, k)
    _tick(rec, 100)                               # the state came first
    assert rec.ack_pub.steps[-1] == 100
    _tick(rec, 110)                               # the tick comes first
    for k in range(101, 111):
        _state(rec, k)
    assert rec.ack_pub.steps[-1] == 110


def test_the_timer_acknowledges_without_a_clock(rec):
    """Without a master (a recorder run by hand, realtime) the timer acknowledges the newest
    state written."""
    for k in range(7):
        _state(rec, k)
    rec._on_timer()
    assert rec.ack_pub.steps[-1] == 6
