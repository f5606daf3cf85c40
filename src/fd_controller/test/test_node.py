"""The controller node in a private rclpy Context: runtime law/gain changes are validated,
bumpless and keep the node running."""

from __future__ import annotations

import time

import pytest

rclpy = pytest.importorskip('rclpy')

from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402

from fd_msgs.msg import ValveCommand, WorkingSpace  # noqa: E402


def test_runtime_law_change_is_accepted_validated_and_bumpless():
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
        got: list[ValveCommand] = []
        io.create_subscription(ValveCommand, 'rr/valve_current', got.append, 100)
        from fd_common.qos import watched_qos
        # a realtime node watches its inputs (deadline + MANUAL_BY_TOPIC liveliness): offer it
        pub = io.create_publisher(WorkingSpace, 'plant/working_space',
                                  watched_qos(0.05, 0.05))
        ex = SingleThreadedExecutor(context=ctx)
        ex.add_node(node)
        ex.add_node(io)

        def feed(seconds: float, x_of_t) -> None:
            t0 = time.monotonic()
            k = 0
            while time.monotonic() - t0 < seconds:
                m = WorkingSpace(step=k)
                m.x = [0.0, 0.0, 0.0, float(x_of_t(time.monotonic() - t0))]
                m.valid = [True] * 4
                pub.publish(m)
                k += 1
                ex.spin_once(timeout_sec=0.002)

        feed(1.0, lambda t: 0.01 - 0.005 * t)        # extension shrinking: quadrant 4, on
        assert got and max(m.normal_force_demand for m in got[-20:]) > 0
        bad = node.set_parameters([Parameter('b', value=float('nan'))])
        assert not bad[0].successful and 'b' in bad[0].reason
        bad = node.set_parameters([Parameter('law', value='no_such_law')])
        assert not bad[0].successful
        ok = node.set_parameters([Parameter('law', value='passive')])
        assert ok[0].successful and node.ctrl.params.law == 'passive'
        n = len(got)
        feed(0.5, lambda t: 0.005 - 0.005 * t)
        tail = got[n + 5:]
        assert tail and all(m.normal_force_demand == 0.0 for m in tail)
        ok = node.set_parameters([Parameter('law', value='balance_logic'),
                                  Parameter('b', value=2.0)])
        assert all(r.successful for r in ok)
        feed(0.5, lambda t: 0.003 - 0.003 * t)
        assert max(m.normal_force_demand for m in got[-20:]) > 0
        ex.shutdown()
        node.destroy_node()
        io.destroy_node()
    finally:
        rclpy.try_shutdown(context=ctx)
        procs.release_domain(domain)


def test_runtime_switch_to_the_plant_velocity_subscribes_plant_state():
    """velocity_source plant at run time: the node subscribes plant/state, gives zero demand
    until a plant rate arrives, then acts on that rate; an unknown source is refused."""
    from fd_controller.node import ControllerNode

    from fd_bringup import procs
    from fd_msgs.msg import VehicleState
    domain = procs.allocate_domain()
    procs.apply_ros_env(domain)
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=domain)
    try:
        node = ControllerNode(context=ctx, parameter_overrides=[
            Parameter('time_mode', value='realtime'), Parameter('law', value='balance_logic'),
            Parameter('corners', value=[0.0, 0.0, 0.0, 1.0])])
        assert node._state_sub is None
        io = rclpy.create_node('io', context=ctx)
        got: list[ValveCommand] = []
        io.create_subscription(ValveCommand, 'rr/valve_current', got.append, 100)
        from fd_common.qos import stream_qos, watched_qos
        pub = io.create_publisher(WorkingSpace, 'plant/working_space',
                                  watched_qos(0.05, 0.05))
        pub_state = io.create_publisher(VehicleState, 'plant/state', stream_qos(False))
        ex = SingleThreadedExecutor(context=ctx)
        ex.add_node(node)
        ex.add_node(io)

        def feed(seconds: float, rate: float | None) -> None:
            t0 = time.monotonic()
            k = 0
            while time.monotonic() - t0 < seconds:
                m = WorkingSpace(step=k)
                m.x = [0.0, 0.0, 0.0, 0.01]          # held: the differentiator gives 0
                m.valid = [True] * 4
                pub.publish(m)
                if rate is not None:
                    s = VehicleState(step=k)
                    s.working_space_rate = [0.0, 0.0, 0.0, rate]
                    pub_state.publish(s)
                k += 1
                ex.spin_once(timeout_sec=0.002)

        feed(0.5, None)
        assert got and all(m.normal_force_demand == 0.0 for m in got[-20:])
        bad = node.set_parameters([Parameter('velocity_source', value='transducer')])
        assert not bad[0].successful and 'velocity_source' in bad[0].reason
        ok = node.set_parameters([Parameter('velocity_source', value='plant')])
        assert ok[0].successful and node.ctrl.params.velocity_source == 'plant'
        assert node._state_sub is not None
        n = len(got)
        feed(0.3, None)                               # no plant rate yet: zero demand
        assert all(m.normal_force_demand == 0.0 for m in got[n:])
        feed(1.0, -0.1)                               # x*v < 0 on the plant rate: on
        assert max(m.normal_force_demand for m in got[-20:]) > 0
        ex.shutdown()
        node.destroy_node()
        io.destroy_node()
    finally:
        rclpy.try_shutdown(context=ctx)
        procs.release_domain(domain)
