"""7-DOF ride model: modes against an independent construction, symmetry, statics."""

import math

import numpy as np
import pytest
import scipy.linalg
from fd_plant.core import PRESETS, FullCarParams, make_plant, modal_analysis, state_space


def _energy_matrices(p: FullCarParams) -> tuple[np.ndarray, np.ndarray]:
    """M and K written from T and V by hand (no P matrix), K as the Hessian of V."""
    hf, hr = p.track_front / 2, p.track_rear / 2

    def potential(q: np.ndarray) -> float:
        z, z5, z6, zax, al, be, bax = q
        body = (z + p.a * al + hf * be, z + p.a * al - hf * be,
                z - p.b * al + hr * be, z - p.b * al - hr * be)
        wheel = (z5, z6, zax + hr * bax, zax - hr * bax)
        ks = (p.k1, p.k1, p.k2, p.k2)
        v = sum(0.5 * k * (zb - zw) ** 2 for k, zb, zw in zip(ks, body, wheel))
        return v + sum(0.5 * p.k0 * zw ** 2 for zw in wheel)

    n, h = 7, 1.0   # V is quadratic: central differences are exact up to rounding
    k = np.zeros((n, n))
    eye = np.eye(n)
    for i in range(n):
        for j in range(n):
            k[i, j] = (potential(h * (eye[i] + eye[j])) - potential(h * (eye[i] - eye[j]))
                       - potential(h * (eye[j] - eye[i])) + potential(-h * (eye[i] + eye[j])))
            k[i, j] /= 4 * h * h
    m = np.diag([p.m, p.m1, p.m1, p.m2, p.j_alpha, p.j_beta, p.j_beta_ax])
    return m, k


@pytest.mark.parametrize('preset', ['orion_literal', 'orion_wheelbase'])
def test_natural_frequencies_match_independent_eigenproblem(preset):
    p = PRESETS[preset]
    m, k = _energy_matrices(p)
    w2 = scipy.linalg.eigvalsh(k, m)
    want = np.sqrt(w2) / (2 * math.pi)
    got, shapes = modal_analysis(p)
    np.testing.assert_allclose(got, want, rtol=1e-9)
    # Each mode shape satisfies the hand-built eigenproblem.
    for f, phi in zip(got, shapes.T):
        w2i = (2 * math.pi * f) ** 2
        np.testing.assert_allclose(k @ phi, w2i * (m @ phi), atol=1e-6 * np.abs(k @ phi).max())


def test_literal_reading_modes_sanity():
    """Sanity only: model-notes §2.5 quotes these figures for the literal reading."""
    got, _ = modal_analysis(PRESETS['orion_literal'])
    quoted = [1.17, 1.44, 2.38, 13.0, 17.4, 17.4, 29.1]
    np.testing.assert_allclose(got, quoted, rtol=0.02)


def test_undamped_state_matrix_has_the_modal_frequencies():
    p = FullCarParams(c_corner=(0.0,) * 4, c0=0.0)
    a, *_ = state_space(p)
    ev = np.linalg.eigvals(a)
    assert np.abs(ev.real).max() < 1e-8 * np.abs(ev).max()
    freqs = np.sort(np.abs(ev.imag))[::2] / (2 * math.pi)
    np.testing.assert_allclose(freqs, modal_analysis(p)[0], rtol=1e-7)


def _run(plant, road, fd_fn, dt=1e-3, t_end=3.0):
    n = int(round(t_end / dt))
    out = []
    for k in range(n):
        z0, z0d = road(k * dt)
        fd = fd_fn(plant)
        plant.step(z0, z0d, fd, dt)
        out.append(plant.outputs())
    return out


def _friction(plant, force=150.0):
    ws_rate = plant.outputs().working_space_rate
    return -force * np.sign(ws_rate)


def test_symmetric_input_gives_no_roll():
    p = PRESETS['orion_literal']
    plant = make_plant('full_car', p)
    w, amp, delay = 2 * math.pi * 1.7, 0.02, 0.3

    def road(t):
        front, rear = amp * math.sin(w * t), amp * math.sin(w * (t - delay))
        dfront, drear = amp * w * math.cos(w * t), amp * w * math.cos(w * (t - delay))
        return (np.array([front, front, rear, rear]), np.array([dfront, dfront, drear, drear]))

    out = _run(plant, road, _friction)
    bounce = max(abs(o.cg_disp) for o in out)
    assert bounce > 1e-3
    for o in out:
        assert abs(o.roll) <= 1e-12 * bounce
        assert abs(o.q[6]) <= 1e-12 * bounce          # axle roll
        assert abs(o.roll_acc) <= 1e-9 * bounce
        assert abs(o.q[1] - o.q[2]) <= 1e-12 * bounce  # front wheels move together
        np.testing.assert_allclose(o.working_space[0], o.working_space[1], atol=1e-12 * bounce)


def test_antisymmetric_input_gives_no_bounce_or_pitch():
    plant = make_plant('full_car')
    w, amp = 2 * math.pi * 2.3, 0.01

    def road(t):
        s, ds = amp * math.sin(w * t), amp * w * math.cos(w * t)
        return np.array([s, -s, s, -s]), np.array([ds, -ds, ds, -ds])

    out = _run(plant, road, lambda pl: np.zeros(4), t_end=2.0)
    roll = max(abs(o.roll) for o in out)
    assert roll > 1e-4
    for o in out:
        assert abs(o.cg_disp) < 1e-12 * roll and abs(o.pitch) < 1e-12 * roll
        assert abs(o.q[3]) < 1e-12 * roll  # axle bounce


def test_internal_force_pair_keeps_total_tyre_load():
    """Damper forces are internal: in static equilibrium the tyre forces sum to zero."""
    plant = make_plant('full_car', FullCarParams(c_corner=(3000.0,) * 4, c0=500.0))
    fd = np.array([0.0, 0.0, 0.0, 200.0])
    for _ in range(100):
        plant.step(np.zeros(4), np.zeros(4), fd, 0.2)
    o = plant.outputs()
    assert abs(o.tyre_force.sum()) < 1e-8
    assert o.working_space[3] > 0.0          # the pushed corner extends
    assert o.roll < 0.0                       # right side rises: roll (left up) negative
    np.testing.assert_allclose(o.q_ddot, 0.0, atol=1e-9)


def test_outputs_equal_state_space_c_x_plus_d_u():
    p = PRESETS['orion_wheelbase']
    plant = make_plant('full_car', p)
    rng = np.random.default_rng(3)
    plant.reset(rng.normal(size=14) * 1e-2)
    z0, z0d, fd = rng.normal(size=4) * 1e-2, rng.normal(size=4) * 1e-1, rng.normal(size=4) * 50
    dt = 2e-3
    plant.step(z0, z0d, fd, dt)
    a, b, c, d = state_space(p)
    u_end = np.concatenate([z0 + z0d * dt, z0d, fd])
    y = c @ plant.state + d @ u_end
    o = plant.outputs()
    np.testing.assert_allclose(o.q_ddot, (a @ plant.state + b @ u_end)[7:], rtol=1e-12)
    np.testing.assert_allclose(np.concatenate([o.working_space, o.working_space_rate,
                                               o.corner_acc]), y[:12], rtol=1e-12)
    # Working space and tyre force by definition from q and the P geometry.
    q = o.q
    hf = p.track_front / 2
    fl_body = q[0] + p.a * q[4] + hf * q[5]
    assert o.working_space[0] == pytest.approx(fl_body - q[1], rel=1e-12)
    assert o.tyre_force[0] == pytest.approx(p.k0 * (q[1] - u_end[0]), rel=1e-12)
