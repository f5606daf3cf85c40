"""The live view's car geometry follows the plant state (pure: no ROS)."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest
from fd_bringup.live.viz_geometry import (
    CarGeometry,
    body_corner_heights,
    corner_heights,
    friction_colour,
    quaternion_rpy,
    scene,
    state_from_vehicle_state,
)
from fd_plant.core.models import p_matrix
from fd_plant.core.params import FullCarParams

GEOM = CarGeometry(a=1.025, b=3.204, track_front=1.462, track_rear=1.40)
FL, FR, RL, RR = range(4)


def test_pure_heave_moves_every_corner_alike():
    z = body_corner_heights(GEOM, 0.031, 0.0, 0.0)
    np.testing.assert_allclose(z, [0.031] * 4, rtol=0, atol=1e-15)


def test_rep103_pitch_moves_front_and_rear_opposite_by_a_and_b_theta():
    theta = 0.01      # REP 103: positive about y-left is nose down
    z = body_corner_heights(GEOM, 0.0, theta, 0.0)
    np.testing.assert_allclose(z[[FL, FR]], -GEOM.a * theta, atol=1e-15)
    np.testing.assert_allclose(z[[RL, RR]], +GEOM.b * theta, atol=1e-15)


def test_roll_moves_left_and_right_opposite_by_half_track():
    phi = 0.02        # positive about x-forward: left side up
    z = body_corner_heights(GEOM, 0.0, 0.0, phi)
    np.testing.assert_allclose(z[[FL, FR]], [0.5 * GEOM.track_front * phi,
                                             -0.5 * GEOM.track_front * phi], atol=1e-15)
    np.testing.assert_allclose(z[[RL, RR]], [0.5 * GEOM.track_rear * phi,
                                             -0.5 * GEOM.track_rear * phi], atol=1e-15)


def test_corner_heights_agree_with_the_plants_geometry_matrix():
    """The plant's zv = P q (alpha nose-up, the thesis's sign) against the state message:
    pitch in VehicleState is alpha, the drawing uses theta = -alpha."""
    params = FullCarParams(track_rear=1.40)
    geom = CarGeometry.from_plant_params({'full_car.a': params.a, 'full_car.b': params.b,
                                          'full_car.track_front': params.track_front,
                                          'full_car.track_rear': params.track_rear})
    rng = np.random.default_rng(3)
    for _ in range(5):
        q = rng.normal(0.0, 0.01, 7)
        zv = p_matrix(params) @ q
        msg = SimpleNamespace(model='full_car', cg_disp=q[0], pitch=q[4], roll=q[5],
                              unsprung_disp=zv[4:], road=np.zeros(4),
                              friction_force=np.zeros(4), working_space=zv[:4] - zv[4:])
        st = state_from_vehicle_state(msg)
        np.testing.assert_allclose(corner_heights(geom, st), zv[:4], atol=1e-15)
        np.testing.assert_allclose(st.unsprung, zv[4:])


def test_quarter_car_body_is_working_space_plus_wheel():
    msg = SimpleNamespace(model='quarter_car', cg_disp=0.02, pitch=0.0, roll=0.0,
                          unsprung_disp=[0, 0, 0, 0.005], road=[0, 0, 0, 0.01],
                          friction_force=[0, 0, 0, 300.0], working_space=[0, 0, 0, 0.015])
    st = state_from_vehicle_state(msg)
    np.testing.assert_allclose(corner_heights(GEOM, st), [0, 0, 0, 0.02])


def test_from_plant_params_reads_nested_and_flat_and_keeps_defaults():
    g = CarGeometry.from_plant_params({'full_car': {'a': 1.2, 'b': 1.3}, 'model': 'full_car'})
    assert (g.a, g.b, g.track_front) == (1.2, 1.3, CarGeometry().track_front)
    g = CarGeometry.from_plant_params({'full_car.track_rear': 1.5, 'full_car.a': -1})
    assert (g.a, g.track_rear) == (CarGeometry().a, 1.5)


@pytest.mark.parametrize('force', [-1e9, -500.0, -1e-9, 0.0, 1e-9, 250.0, 1e9, math.nan,
                                   math.inf, -math.inf])
def test_friction_colour_is_bounded(force):
    rgba = friction_colour(force, 1000.0)
    assert len(rgba) == 4 and all(0.0 <= c <= 1.0 for c in rgba)
    assert rgba[3] == 1.0


def test_friction_colour_saturates_and_signs():
    up, down, zero = friction_colour(1e6, 1000.0), friction_colour(-1e6, 1000.0), \
        friction_colour(0.0, 1000.0)
    assert up[0] > 0.8 and up[2] < 0.2          # up: red
    assert down[2] > 0.8 and down[0] < 0.2      # down: blue
    assert zero[0] == zero[1] == zero[2]        # none: grey
    assert friction_colour(2000.0, 1000.0) == up
    assert friction_colour(100.0, 0.0) == zero  # a bad full scale is grey, not a crash


def test_quaternion_is_unit_and_matches_simple_rotations():
    for r, p, y in [(0.1, -0.2, 0.3), (math.pi / 2, 0, 0), (0, 0.01, 0)]:
        assert math.isclose(sum(c * c for c in quaternion_rpy(r, p, y)), 1.0, rel_tol=1e-12)
    x, y, z, w = quaternion_rpy(0.0, 0.2)
    assert (x, z) == (0.0, 0.0) and math.isclose(y, math.sin(0.1))


def test_scene_places_struts_between_wheel_and_body_and_colours_them():
    st = state_from_vehicle_state(SimpleNamespace(
        model='full_car', cg_disp=0.01, pitch=0.0, roll=0.0,
        unsprung_disp=[0.002, 0.0, 0.0, 0.0], road=[0.001, 0, 0, 0],
        friction_force=[800.0, -800.0, 0.0, 0.0], working_space=[0.008, 0.01, 0.01, 0.01]))
    ms = scene(GEOM, st, friction_full_scale=1000.0)
    by = {(m['ns'], m['id']): m for m in ms}
    assert {ns for ns, _ in by} == {'body', 'wheel', 'pad', 'strut', 'axle'}
    assert sum(1 for ns, _ in by if ns == 'strut') == 4
    for m in ms:
        assert m['type'] in ('CUBE', 'CYLINDER')
        assert all(s > 0 for s in m['scale'])
        assert all(0.0 <= c <= 1.0 for c in m['color'])
    s0, s1 = by[('strut', 0)], by[('strut', 1)]
    # strut 0 spans wheel centre (moved 2 mm) to body corner (moved 10 mm): 8 mm shorter
    # than at rest; strut 1's wheel did not move: 10 mm longer than strut 0 minus 2 mm
    assert math.isclose(s1['scale'][2] - s0['scale'][2], 0.002, abs_tol=1e-12)
    assert s0['color'][0] > s0['color'][2] and s1['color'][2] > s1['color'][0]
    assert math.isclose(by[('pad', 0)]['pose']['position'][2] -
                        by[('pad', 1)]['pose']['position'][2], 0.001, abs_tol=1e-12)
    assert math.isclose(by[('wheel', 0)]['pose']['position'][2] -
                        by[('wheel', 1)]['pose']['position'][2], 0.002, abs_tol=1e-12)
