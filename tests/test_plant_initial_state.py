"""Node ``plant`` with ``initial_body_displacement`` (thesis §4.5 free response): the first
published state is the displaced body with the wheel at equilibrium; the default is the
static equilibrium; bad values are refused in one line, at start-up and at runtime, and the
node keeps its values."""

from __future__ import annotations

import math
import time

import numpy as np
import pytest
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock


class _Capture:
    """Stands in for a publisher: keeps what is published, counts as subscribed."""

    def __init__(self) -> None:
        self.msgs: list = []

    def publish(self, msg) -> None:
        self.msgs.append(msg)

    def get_subscription_count(self) -> int:
        return 1


def _node(ctx, **params):
    from fd_plant.node import PlantNode
    return PlantNode(context=ctx, parameter_overrides=[Parameter(k, value=v)
                                                      for k, v in params.items()])


def _first_state(node):
    """The state message the node publishes at step 0 (on the first /clock tick)."""
    node.pub_state = _Capture()
    node._on_clock(Clock())
    assert node.pub_state.msgs and node.pub_state.msgs[0].step == 0
    return node.pub_state.msgs[0]


def test_first_published_state_is_the_displaced_body_with_the_wheel_at_equilibrium(ctx):
    node = _node(ctx, model='quarter_car', initial_body_displacement=0.2)
    try:
        assert node.describe_parameter('initial_body_displacement').read_only
        s = _first_state(node)
        assert list(s.q) == [0.2, 0.0] and list(s.q_dot) == [0.0, 0.0]
        assert s.working_space[3] == pytest.approx(0.2) and s.tyre_force[3] == 0.0
        assert s.cg_disp == pytest.approx(0.2)
        assert np.array_equal(node.plant.state, [0.2, 0.0, 0.0, 0.0])
    finally:
        node.destroy_node()


@pytest.mark.parametrize('model', ['one_dof', 'full_car'])
def test_other_models_start_with_the_sprung_mass_displaced(ctx, model):
    node = _node(ctx, model=model, initial_body_displacement=-0.05)
    try:
        s = _first_state(node)
        assert s.q[0] == -0.05 and all(v == 0.0 for v in s.q[1:])
        assert all(v == 0.0 for v in s.q_dot)
    finally:
        node.destroy_node()


def test_default_is_the_static_equilibrium_at_rest(ctx):
    node = _node(ctx, model='quarter_car')
    try:
        assert node.values['initial_body_displacement'] == 0.0
        s = _first_state(node)
        assert all(v == 0.0 for v in (*s.q, *s.q_dot, *s.working_space, *s.tyre_force))
    finally:
        node.destroy_node()


def test_runtime_change_refused_node_keeps_its_value_and_state(ctx):
    node = _node(ctx, model='quarter_car', initial_body_displacement=0.2)
    try:
        for bad in (0.1, math.nan, math.inf, 5.0):
            res = node.set_parameters([Parameter('initial_body_displacement', value=bad)])
            assert not res[0].successful
            assert 'initial_body_displacement' in res[0].reason and '\n' not in res[0].reason
            assert node.get_parameter('initial_body_displacement').value == 0.2
            assert node.values['initial_body_displacement'] == 0.2
        assert np.array_equal(node.plant.state, [0.2, 0.0, 0.0, 0.0])
    finally:
        node.destroy_node()


@pytest.mark.parametrize('bad', [math.nan, math.inf, 1.5])
def test_bad_start_value_refused_with_the_parameter_named(ctx, bad):
    from fd_common.schema import ParameterError
    with pytest.raises(ParameterError, match='initial_body_displacement'):
        _node(ctx, model='quarter_car', initial_body_displacement=bad)


@pytest.mark.graph
def test_bad_start_value_is_a_one_line_error_of_the_process(launch):
    p = launch('plant_bad', 'fd_plant', 'plant',
               ['-p', 'model:=quarter_car', '-p', 'initial_body_displacement:=.nan'])
    deadline = time.monotonic() + 60
    while p.alive() and time.monotonic() < deadline:
        time.sleep(0.1)
    assert p.poll() == 2
    assert 'Traceback' not in p.log_text()
    assert 'initial_body_displacement' in p.last_error()
