"""The controller node in a private rclpy Context: runtime law/gain changes are validated,
bumpless and keep the node running.

The inputs are fed until the node has answered with a given number of valve commands (its
100 Hz timer), not for a wall-clock window, so a slow machine only makes the tests longer.
"""

from __future__ import annotations

import contextlib
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from typing import Any

import pytest

rclpy = pytest.importorskip('rclpy')

from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402

from fd_msgs.msg import ValveCommand, VehicleState, WorkingSpace  # noqa: E402

#: Longest wait for the next valve command before a feed gives up [s]: only a node that
#: stopped answering gets there.
STALL_S = 60.0


@dataclass
class _Rig:
    node: Any
    ex: Any
    pub: Any
    pub_state: Any
    got: list[ValveCommand] = field(default_factory=list)

    def feed(self, commands: int, x_of: Callable[[int], float],
             rate: float | None = None) -> None:
        """Publish working spaces (RR at ``x_of(n)`` [m], n = commands received so far in
        this feed) and, with ``rate``, plant states with that RR working-space rate [m/s],
        until the node has sent ``commands`` more valve commands."""
        start = len(self.got)
        last, t_last = start, time.monotonic()
        k = 0
        while len(self.got) < start + commands:
            m = WorkingSpace(step=k)
            m.x = [0.0, 0.0, 0.0, float(x_of(len(self.got) - start))]
            m.valid = [True] * 4
            self.pub.publish(m)
            if rate is not None:
                s = VehicleState(step=k)
                s.working_space_rate = [0.0, 0.0, 0.0, rate]
                self.pub_state.publish(s)
            k += 1
            self.ex.spin_once(timeout_sec=0.002)
            if len(self.got) != last:
                last, t_last = len(self.got), time.monotonic()
            elif time.monotonic() - t_last > STALL_S:
                raise AssertionError(f'no valve command for {STALL_S:g} s after '
                                     f'{len(self.got) - start} of {commands}')


@contextlib.contextmanager
def _rig() -> Iterator[_Rig]:
    """A realtime balance-logic controller acting on RR, with a publisher of its working
    spaces and plant states and a subscriber of its RR valve commands."""
    from fd_common.qos import stream_qos, watched_qos
    from fd_controller.node import ControllerNode

    from fd_bringup import procs
    domain = procs.allocate_domain()
    procs.apply_ros_env(domain)
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=domain)
    try:
        node = ControllerNode(context=ctx, parameter_overrides=[
            Parameter('time_mode', value='realtime'), Parameter('law', value='balance_logic'),
            Parameter('corners', value=[0.0, 0.0, 0.0, 1.0])])
        io = rclpy.create_node('io', context=ctx)
        rig = _Rig(node=node, ex=SingleThreadedExecutor(context=ctx),
                   # a realtime node watches its inputs (deadline + MANUAL_BY_TOPIC
                   # liveliness): offer it
                   pub=io.create_publisher(WorkingSpace, 'plant/working_space',
                                           watched_qos(0.05, 0.05)),
                   pub_state=io.create_publisher(VehicleState, 'plant/state',
                                                 stream_qos(False)))
        io.create_subscription(ValveCommand, 'rr/valve_current', rig.got.append, 100)
        rig.ex.add_node(node)
        rig.ex.add_node(io)
        yield rig
        rig.ex.shutdown()
        node.destroy_node()
        io.destroy_node()
    finally:
        rclpy.try_shutdown(context=ctx)
        procs.release_domain(domain)


def test_runtime_law_change_is_accepted_validated_and_bumpless():
    with _rig() as rig:
        node, got = rig.node, rig.got
        rig.feed(100, lambda n: 0.01 - 0.005 * n / 100)   # extension shrinking: quadrant 4, on
        assert got and max(m.normal_force_demand for m in got[-20:]) > 0
        bad = node.set_parameters([Parameter('b', value=float('nan'))])
        assert not bad[0].successful and 'b' in bad[0].reason
        bad = node.set_parameters([Parameter('law', value='no_such_law')])
        assert not bad[0].successful
        ok = node.set_parameters([Parameter('law', value='passive')])
        assert ok[0].successful and node.ctrl.params.law == 'passive'
        n = len(got)
        rig.feed(50, lambda n: 0.005 - 0.005 * n / 50)
        tail = got[n + 5:]
        assert tail and all(m.normal_force_demand == 0.0 for m in tail)
        ok = node.set_parameters([Parameter('law', value='balance_logic'),
                                  Parameter('b', value=2.0)])
        assert all(r.successful for r in ok)
        rig.feed(50, lambda n: 0.003 - 0.003 * n / 50)
        assert max(m.normal_force_demand for m in got[-20:]) > 0


def test_runtime_switch_to_the_plant_velocity_subscribes_plant_state():
    """velocity_source plant at run time: the node subscribes plant/state, gives zero demand
    until a plant rate arrives, then acts on that rate; an unknown source is refused."""
    def held(n: int) -> float:
        return 0.01          # held: the differentiator gives 0

    with _rig() as rig:
        node, got = rig.node, rig.got
        assert node._state_sub is None
        rig.feed(50, held)
        assert got and all(m.normal_force_demand == 0.0 for m in got[-20:])
        bad = node.set_parameters([Parameter('velocity_source', value='transducer')])
        assert not bad[0].successful and 'velocity_source' in bad[0].reason
        ok = node.set_parameters([Parameter('velocity_source', value='plant')])
        assert ok[0].successful and node.ctrl.params.velocity_source == 'plant'
        assert node._state_sub is not None
        n = len(got)
        rig.feed(30, held)                            # no plant rate yet: zero demand
        assert all(m.normal_force_demand == 0.0 for m in got[n:])
        rig.feed(100, held, rate=-0.1)                # x*v < 0 on the plant rate: on
        assert max(m.normal_force_demand for m in got[-20:]) > 0
