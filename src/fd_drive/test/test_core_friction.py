"""Friction pad: dissipation, frictional memory, readings (a)/(b), Stribeck and 7-parameter."""

import dataclasses
import math

import numpy as np
import pytest
from fd_drive.core import Drive, DriveParams, sgn

P = DriveParams()


def run_random(p, steps=600, dt=1e-3, seed=0):
    rng = np.random.default_rng(seed)
    d = Drive(p, current=0.0)
    x = 0.0
    out = []
    for k in range(steps):
        v = 0.0 if k % 37 == 0 else rng.normal(scale=0.2)
        fd, fn = d.output(x, v)
        out.append((fd, fn, v))
        d.advance(rng.uniform(-1.5, 1.5), v, dt)
        x += v * dt
    return np.array(out)


@pytest.mark.parametrize('v_eps', [0.0, 0.01])
@pytest.mark.parametrize('model', ['coulomb', 'stribeck'])
def test_friction_power_never_positive_under_reading_a(v_eps, model):
    p = dataclasses.replace(P, v_eps=v_eps, friction_model=model, viscous_coefficient=50.0)
    r = run_random(p)
    fd, fn, v = r.T
    assert np.all(fd * v <= 0.0)
    assert np.all(fn >= 0.0)
    mu_max = p.mu_static if model == 'stribeck' else p.mu
    assert np.all(np.abs(fd) <= mu_max * fn.max() + p.viscous_coefficient * np.abs(v) + 1e-9)


def test_sgn_of_zero_is_zero():
    assert sgn(0.0) == 0.0 and sgn(-0.0) == 0.0
    assert sgn(2.0) == 1.0 and sgn(-1e-30) == -1.0
    assert sgn(0.0, 0.1) == 0.0
    d = Drive(P, current=0.5)
    assert d.output(0.0, 0.0)[0] == 0.0


def _step_run(p, dt, steps=150, k0=20, v=lambda k: 0.1):
    d = Drive(p)                      # released: i = -rated
    fds, fns, vs = [], [], []
    for k in range(steps):
        fd, fn = d.output(0.0, v(k))
        fds.append(fd)
        fns.append(fn)
        vs.append(v(k))
        d.advance(1.0 if k >= k0 else -1.0, v(k), dt)
    return np.array(fds), np.array(fns), np.array(vs)


def test_step_in_normal_force_appears_tau_l_later():
    dt = 1e-3
    m = round(P.tau_l / dt)
    fd, fn, _ = _step_run(P, dt)
    np.testing.assert_allclose(fd[m:], -P.mu * fn[:-m], rtol=1e-9, atol=1e-9)
    # before tau_l the friction still reflects the initial (released) normal force
    np.testing.assert_allclose(fd[:m], -P.mu * fn[0], rtol=1e-12)
    k_change = np.argmax(np.abs(np.diff(fn)) > 1.0)
    assert np.argmax(np.abs(np.diff(fd)) > P.mu * 1.0) == k_change + m


def test_delay_not_multiple_of_step_interpolates():
    dt = 1.5e-3                       # tau_l/dt = 26.67
    fd, fn, _ = _step_run(P, dt)
    lag = P.tau_l / dt
    lo_k, hi_k = math.floor(lag), math.ceil(lag)
    for k in range(hi_k, len(fd)):
        a, b = -P.mu * fn[k - lo_k], -P.mu * fn[k - hi_k]
        assert min(a, b) - 1e-6 <= fd[k] <= max(a, b) + 1e-6


def test_reading_b_transport_delay_lags_the_velocity_sign():
    p = dataclasses.replace(P, friction_memory='velocity_sign', sign_memory='delay')
    dt = 1e-3
    m = round(p.tau_l / dt)
    k_rev = 60

    def vel(k):
        return 0.1 if k < k_rev else -0.1
    fd, fn, v = _step_run(p, dt, k0=0, v=vel)
    for k in range(len(fd)):
        vd = v[max(k - m, 0)]
        assert fd[k] == pytest.approx(-p.mu * fn[k] * math.copysign(1.0, vd), rel=1e-12)
    # positive power for tau_l after the reversal, bounded by mu*max(Fn)
    assert np.any(fd * v > 0.0)
    assert np.all(np.abs(fd) <= p.mu * fn.max() + 1e-9)


def test_reading_both_delays_force_and_sign():
    p = dataclasses.replace(P, friction_memory='both', sign_memory='delay')
    dt = 1e-3
    m = round(p.tau_l / dt)

    def vel(k):
        return 0.1 if k < 70 else -0.1
    fd, fn, v = _step_run(p, dt, v=vel)
    for k in range(m, len(fd)):
        assert fd[k] == pytest.approx(-p.mu * fn[k - m] * math.copysign(1.0, v[k - m]),
                                      rel=1e-9)


def _const_fn_run(p, v_of_t, dt, t_end, current=0.5):
    """Drive at a fixed current (constant normal force after the run-in) under the
    velocity ``v_of_t``; returns t, fd, fn, v sampled at the exchange instants."""
    d = Drive(p, current=current)
    n = int(round(t_end / dt))
    out = np.empty((n, 4))
    for k in range(n):
        t = k * dt
        v = v_of_t(t)
        fd, fn = d.output(0.0, v)
        out[k] = (t, fd, fn, v)
        d.advance(current, v, dt)
    return out.T


def test_reading_b_lag_relaxes_exponentially_after_a_reversal():
    """Analytic case: constant Fn, v reverses at t_r: Fd = -mu*Fn*(s + (s0 - s)*exp(-dt/tau))
    with the exact first-order solution, so Fd changes sign tau*ln2 after the reversal."""
    p = dataclasses.replace(P, friction_memory='velocity_sign')
    assert p.sign_memory == 'lag'
    dt, t_r = 1e-3, 0.1
    t, fd, fn, v = _const_fn_run(p, lambda t: 0.1 if t < t_r - 1e-12 else -0.1, dt, 0.3)
    fn0 = fn[0]
    np.testing.assert_allclose(fn, fn0, rtol=1e-9)          # constant normal force
    after = t >= t_r - 1e-12
    w = -1.0 + 2.0 * np.exp(-(t[after] - (t_r - dt)) / p.tau_l)
    np.testing.assert_allclose(fd[after], -p.mu * fn0 * w, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(fd[~after], -p.mu * fn0, rtol=1e-12)
    t_cross = t[after][np.argmax(fd[after] > 0.0)] - t_r
    assert t_cross == pytest.approx(p.tau_l * math.log(2.0), abs=2 * dt)


@pytest.mark.parametrize('memory', ['velocity_sign', 'both'])
def test_reading_b_positive_power_only_within_tau_l_of_a_reversal(memory):
    """Under (b) Fd*v may be positive, but only for at most tauL after the last velocity
    reversal, and |Fd| never exceeds mu times the normal force it is built from."""
    p = dataclasses.replace(P, friction_memory=memory)
    rng = np.random.default_rng(3)
    dt = 2e-3
    d = Drive(p, current=0.0)
    t_rev = -1.0
    s_prev = 0.0
    worst = 0.0
    n_pos = 0
    fn_hist = []
    phase = rng.uniform(0, 2 * np.pi, 3)
    for k in range(3000):
        t = k * dt
        # multi-harmonic velocity with reversals at many spacings (0.7 .. 15 Hz)
        v = (0.10 * math.sin(2 * math.pi * 0.7 * t + phase[0])
             + 0.05 * math.sin(2 * math.pi * 4.0 * t + phase[1])
             + 0.03 * math.sin(2 * math.pi * 15.0 * t + phase[2]))
        if v != 0.0 and math.copysign(1.0, v) != s_prev:
            t_rev, s_prev = t, math.copysign(1.0, v)
        fd, fn = d.output(0.0, v)
        fn_hist.append(fn)
        # velocity_sign: |Fd| <= mu*Fn(t) at every instant; both: <= mu*max of the history
        bound = fn if memory == 'velocity_sign' else max(fn_hist)
        assert abs(fd) <= p.mu * bound * (1 + 1e-12)
        if fd * v > 0.0:
            n_pos += 1
            worst = max(worst, t - t_rev)
        d.advance(rng.uniform(-1.0, 1.0), v, dt)
    assert n_pos > 0                     # the memory does show
    assert worst <= p.tau_l + 1e-12


@pytest.mark.parametrize('f', [1.0, 5.0, 12.5, 20.0])
def test_reading_b_lag_dissipates_on_every_sinusoid(f):
    """Mean friction power on v = V sin(wt) at constant Fn (describing function of the
    relay through the first-order lag): -(2/pi)*mu*Fn*V/(1 + (w*tau)^2) < 0 at every w."""
    p = dataclasses.replace(P, friction_memory='velocity_sign')
    dt, vamp = 5e-5, 0.1          # fine exchange step: the sampled sign adds ~w*dt/2 of phase
    cycles = 10
    t_end = 1.0 + cycles / f
    t, fd, fn, v = _const_fn_run(p, lambda t: vamp * math.sin(2 * math.pi * f * t), dt, t_end)
    m = t >= t_end - cycles / f
    power = np.mean(fd[m] * v[m])
    wt = 2 * math.pi * f * p.tau_l
    expect = -(2 / math.pi) * p.mu * fn[-1] * vamp / (1 + wt * wt)
    assert power < 0.0
    assert power == pytest.approx(expect, rel=0.05)


def test_transport_delay_pumps_energy_near_half_the_inverse_delay():
    """The cause of the full-car divergence under a pure delay of sgn(v): the mean power
    on v = V sin(wt) is -(2/pi)*mu*Fn*V*cos(w*tau), positive for 1/(4 tau) < f < 3/(4 tau),
    largest at f = 1/(2 tau) = 12.5 Hz, where the wheel hop sits."""
    p = dataclasses.replace(P, friction_memory='velocity_sign', sign_memory='delay')
    dt, vamp, f = 2e-4, 0.1, 1.0 / (2 * P.tau_l)
    cycles = 10
    t_end = 1.0 + cycles / f
    t, fd, fn, v = _const_fn_run(p, lambda t: vamp * math.sin(2 * math.pi * f * t), dt, t_end)
    m = t >= t_end - cycles / f
    power = np.mean(fd[m] * v[m])
    assert power == pytest.approx((2 / math.pi) * p.mu * fn[-1] * vamp, rel=0.05)


def test_stribeck_limits():
    p = dataclasses.replace(P, friction_model='stribeck', tau_l=0.0, mu_static=0.6)
    d = Drive(p, current=0.5)
    fn = d.normal_force()
    assert d.output(0.0, 10.0)[0] == pytest.approx(-p.mu * fn, rel=1e-9)
    assert d.output(0.0, -1e-7)[0] == pytest.approx(p.mu_static * fn, rel=1e-6)


def test_seven_parameter_stick_breakaway_slide():
    p = dataclasses.replace(P, friction_model='seven_parameter', tangential_stiffness=1e6,
                            mu_static=0.5, dwell_time_constant=1e-2, stribeck_velocity=0.01)
    d = Drive(p, current=0.5)
    fn = d.normal_force()
    dt, v = 1e-3, 0.02
    x = 0.0
    fds = []
    for _ in range(300):
        fd, _ = d.output(x, v)
        fds.append(fd)
        d.advance(0.5, v, dt)
        x += v * dt
    fds = np.array(fds)
    # pre-sliding: linear spring from the anchor until breakaway
    assert fds[1] == pytest.approx(-p.tangential_stiffness * v * dt, rel=1e-9)
    assert np.min(fds) >= -(p.mu_static * fn) - 1e-6     # never beyond full static friction
    # breakaway when the spring force exceeds (mu + mu_s(t2))*Fn, t2 = dwell since t = 0
    spring = p.tangential_stiffness * v * dt * np.arange(len(fds))
    k_b = int(np.argmax(np.abs(fds + spring) > 1e-6))
    t2 = k_b * dt
    mus = (p.mu_static - p.mu) * t2 / (t2 + p.dwell_time_constant)
    assert spring[k_b] > (p.mu + mus) * fn >= spring[k_b - 1]
    # steady sliding: Coulomb + Stribeck term at the (delayed) sliding velocity
    expected = -(p.mu + mus / (1 + (v / p.stribeck_velocity) ** 2)) * fn
    assert fds[-1] == pytest.approx(expected, rel=1e-9)
    # velocity reversal: force continuous, then opposite sign
    f_prev = fds[-1]
    fd, _ = d.output(x - 1e-6, -v)
    assert abs(fd - f_prev) <= p.tangential_stiffness * 1e-6 + 1e-9
    for _ in range(200):
        x -= v * dt
        d.advance(0.5, -v, dt)
        fd, _ = d.output(x, -v)
    assert p.mu * fn <= fd <= p.mu_static * fn
