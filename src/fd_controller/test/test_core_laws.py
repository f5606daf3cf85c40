"""The control laws as laws: quadrant logic, spring cancellation, Lyapunov energy, sliding."""

from __future__ import annotations

import math

import numpy as np
import pytest
from fd_controller.core import laws

M1, KS, MU = 165.0, 12000.0, 0.4        # App. D quarter car / 1-DOF of th. §4.4
W1 = math.sqrt(KS / M1)
F_BODY = W1 / (2.0 * math.pi)           # body mode [Hz]
FN_MAX = 6.28e-4 * 6.0e6                # A * PAmax with PAmax = Ps = 60 bar [N]


def rk4_1dof(law, x0: float, v0: float, zeta: float, t_end: float, dt: float = 1e-4,
             sample: float | None = None):
    """Tiny 1-DOF closed loop ``M x'' = -k x - c x' + Fd``, ideal actuation.

    ``Fd = -mu*Fn*sgn(x')`` is applied directly (no drive dynamics). ``law(x, v) -> Fn``; with
    ``sample`` [s] the demand is a zero-order hold updated every ``sample`` s, otherwise it
    is re-evaluated at every RK stage (continuous-time law).
    Returns arrays t, x, v, fn (fn = demand acting over the step that starts at t).
    """
    c = 2.0 * zeta * math.sqrt(KS * M1)
    n = int(round(t_end / dt))
    hold = int(round(sample / dt)) if sample else 0
    ts, xs, vs, fns = np.empty(n + 1), np.empty(n + 1), np.empty(n + 1), np.empty(n + 1)
    x, v, fn_held = x0, v0, 0.0

    def acc(x: float, v: float) -> float:
        fn = fn_held if hold else law(x, v)
        return (-KS * x - c * v - MU * fn * laws.sgn(v)) / M1

    for k in range(n + 1):
        if hold and k % hold == 0:
            fn_held = law(x, v)
        ts[k], xs[k], vs[k] = k * dt, x, v
        fns[k] = fn_held if hold else law(x, v)
        if k == n:
            break
        a1 = acc(x, v)
        a2 = acc(x + 0.5 * dt * v, v + 0.5 * dt * a1)
        a3 = acc(x + 0.5 * dt * (v + 0.5 * dt * a1), v + 0.5 * dt * a2)
        a4 = acc(x + dt * (v + 0.5 * dt * a2), v + dt * a3)
        x, v = (x + dt * v + dt * dt / 6.0 * (a1 + a2 + a3),
                v + dt / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4))
    return ts, xs, vs, fns


# --- balance logic (N53) ---------------------------------------------------------------
@pytest.mark.parametrize('x, v, on', [(0.03, 0.2, False), (-0.03, -0.2, False),
                                      (-0.03, 0.2, True), (0.03, -0.2, True),
                                      (0.03, 0.0, False), (0.0, 0.2, False)])
def test_balance_logic_quadrants(x, v, on):
    b = 2.5
    fn, s = laws.balance_logic(x, v, b, KS)
    assert s == pytest.approx(x * v)
    assert fn == pytest.approx(b * KS * abs(x) if on else 0.0)
    assert fn >= 0.0


def test_balance_logic_cancels_spring_in_quadrants_2_and_4():
    """With mu*b = 1 the friction force equals minus the spring force where x*v < 0."""
    b = 1.0 / MU
    law = lambda x, v: laws.balance_logic(x, v, b, KS)[0]  # noqa: E731
    t, x, v, _ = rk4_1dof(law, 0.05, -0.5, 0.1, 1.0)   # starts in quadrant 4
    q24 = x * v < 0.0
    assert q24.sum() > 500            # the trajectory does visit quadrants 2 and 4
    fn = np.array([law(a, b_) for a, b_ in zip(x, v)])
    fd = -MU * fn * np.sign(v)
    spring = -KS * x
    np.testing.assert_allclose((spring + fd)[q24], 0.0, atol=1e-9 * KS * 0.05)
    assert np.all(fd[~q24] == 0.0)
    # There the only force left is viscous: x'' = -c x'/M (checked by finite difference)
    c = 2.0 * 0.1 * math.sqrt(KS * M1)
    acc = np.gradient(v, t)
    inner = q24 & np.roll(q24, 1) & np.roll(q24, -1)
    np.testing.assert_allclose(acc[inner], -c * v[inner] / M1, atol=2e-3 * KS * 0.05 / M1)


@pytest.mark.parametrize('zeta, b', [(0.1, 2.0), (0.0, 2.0), (0.1, 2.5), (0.0, 2.5)])
def test_appendix_b_energy_decreases_monotonically(zeta, b):
    """App. B (repaired, model-notes §7): V = k x^2/2 + M x'^2/2 never grows.

    With mu*b < 1 it also decays to zero. With mu*b = 1 exactly and no actuation lag the
    spring is cancelled as soon as the mass turns, so it creeps at its first extremum and
    keeps its spring energy: V still never grows, but it need not decay.
    """
    law = lambda x, v: laws.balance_logic(x, v, b, KS)[0]  # noqa: E731
    _, x, v, _ = rk4_1dof(law, 0.2, 0.0, zeta, 6.0)
    energy = 0.5 * KS * x**2 + 0.5 * M1 * v**2
    e0 = energy[0]
    assert np.max(np.diff(energy)) <= 1e-9 * e0      # integration tolerance
    if MU * b < 1.0:
        assert energy[-1] < 1e-4 * e0


def test_switched_state_feedback_branches_and_scaling():
    b, z1, z2 = 2.5, 0.2, 0.1
    x, v = 0.02, -0.3
    cw = 2.0 * W1 * M1 * abs(v)
    fn, _ = laws.switched_state_feedback(x, v, b, z1, z2, KS, M1)
    assert fn == pytest.approx(b * KS * abs(x) + z1 * cw)
    fn, _ = laws.switched_state_feedback(x, -v, b, z1, z2, KS, M1)
    assert fn == pytest.approx(z2 * cw)
    # friction scaling: the friction force of the z2 term is a viscous force of ratio z2
    fn, _ = laws.switched_state_feedback(x, -v, b, z1, z2, KS, M1, scale=1.0 / MU)
    assert MU * fn == pytest.approx(2.0 * z2 * W1 * M1 * abs(v))
    # tie-break x*v = 0 is "off" (z2 branch, zero at v = 0)
    assert laws.switched_state_feedback(x, 0.0, b, z1, z2, KS, M1)[0] == 0.0
    assert laws.switched_state_feedback(0.0, v, b, z1, 0.0, KS, M1)[0] == 0.0


def test_spring_friction_switching_inferred_force():
    """(N57): Fd inferred from (N1) decides; friction opposing the spring -> full demand."""
    b, c_v = 2.5, 0.0
    x, v = 0.02, -0.1
    fn_full = b * KS * abs(x)
    # friction on the body opposing the spring (q4: Fd = +mu*Fn > 0, Fs = -ks*x < 0)
    fd = +300.0
    acc = (fd - c_v * v - KS * x) / M1
    assert laws.spring_friction_switching(x, v, acc, b, KS, M1, c_v)[0] == pytest.approx(fn_full)
    # friction aiding the spring -> off
    acc = (-300.0 - c_v * v - KS * x) / M1
    assert laws.spring_friction_switching(x, v, acc, b, KS, M1, c_v)[0] == 0.0
    # no friction acting: sgn(0) = 0 gives half
    acc = (-c_v * v - KS * x) / M1
    assert laws.spring_friction_switching(x, v, acc, b, KS, M1, c_v)[0] == pytest.approx(
        0.5 * fn_full)


def test_force_tracking_and_lyapunov_switch():
    area = 6.28e-4
    x = 0.02
    pa_low, pa_high = 0.1 * KS * x / area, 2.0 * KS * x / area
    assert laws.force_tracking_smc(x, pa_low, KS, M1, area, FN_MAX)[0] == FN_MAX
    assert laws.force_tracking_smc(x, pa_high, KS, M1, area, FN_MAX)[0] == 0.0
    # signed (literal) reference never switches on in compression; magnitude does
    assert laws.force_tracking_smc(-x, pa_low, KS, M1, area, FN_MAX, 'signed')[0] == 0.0
    assert laws.force_tracking_smc(-x, pa_low, KS, M1, area, FN_MAX)[0] == FN_MAX
    # Lyapunov condition: only where x*v < 0
    assert laws.lyapunov_force_tracking(x, -0.1, pa_low, KS, M1, area, FN_MAX)[0] == FN_MAX
    assert laws.lyapunov_force_tracking(x, +0.1, pa_low, KS, M1, area, FN_MAX)[0] == 0.0
    assert laws.lyapunov_force_tracking(x, 0.0, pa_low, KS, M1, area, FN_MAX)[0] == 0.0


# --- relay sliding mode (N44-N47) --------------------------------------------------------
def test_relay_surfaces_agree():
    """The conventional surface with c1' = 1/c1 switches exactly where the thesis one does."""
    c1 = 0.5
    rng = np.random.default_rng(1)
    for x, v in rng.normal(size=(200, 2)) * [0.05, 0.3]:
        a = laws.relay_smc(x, v, c1, FN_MAX, 'thesis')
        b = laws.relay_smc(x, v, 1.0 / c1, FN_MAX, 'conventional')
        assert a[0] == b[0]
        assert b[1] == pytest.approx(a[1] / c1)


def test_relay_smc_reaches_surface_and_chatters():
    """1-DOF of th. §4.4 (zeta 0.1, x0 = 0.2 m), relay sampled at 100 Hz, ideal actuation.

    After the reaching phase (first crossing B in quadrant 4, then free flight to C, as in
    th. §4.4) the state stays in a layer about sigma = 0 that is thin compared with the free
    motion (whose sigma/x ratio is about sqrt(1 + (c1*w1)^2)), decays to the origin, and the
    demand chatters at a rate far above the body mode (sampling limits it to rate/2).
    (With small c1 the friction instead clamps the mass before the surface: th. §4.3.)
    """
    c1, rate = 0.5, 100.0
    law = lambda x, v: laws.relay_smc(x, v, c1, FN_MAX)[0]  # noqa: E731
    t, x, v, fn = rk4_1dof(law, 0.2, 0.0, 0.1, 4.0, sample=1.0 / rate)
    sigma = x + c1 * v
    on = fn[::100] > 0.0                               # the demand at each sample
    ts = t[::100]
    flips = np.flatnonzero(on[1:] != on[:-1])
    # reaching: the sliding phase starts once the switching becomes dense (gap < 0.2 s)
    gaps = np.diff(ts[flips])
    start = flips[np.argmax(gaps < 0.2)]
    t_reach = ts[start]
    sliding = t >= t_reach
    assert t_reach < 2.0
    rms = lambda a: float(np.sqrt(np.mean(a**2)))  # noqa: E731
    free_ratio = math.sqrt(1.0 + (c1 * W1) ** 2)
    assert rms(sigma[sliding]) / rms(x[sliding]) < 0.25 * free_ratio
    assert abs(x[-1]) < 0.02 * 0.2
    n_on = np.count_nonzero(on[start:-1] & ~on[start + 1:])  # on -> off transitions
    f_sw = n_on / (ts[-1] - t_reach)
    print(f'\nrelay SMC: reaching at {t_reach:.2f} s, switching frequency {f_sw:.1f} Hz '
          f'(body mode {F_BODY:.2f} Hz, sampling {rate:.0f} Hz)')
    assert f_sw > 5.0 * F_BODY
    assert f_sw <= rate / 2.0


# --- skyhook / groundhook ---------------------------------------------------------------
def test_skyhook_groundhook_directions():
    rng = np.random.default_rng(2)
    for vb, vw in rng.normal(size=(300, 2)):
        v = vb - vw
        for cont in (False, True):
            fn, _ = laws.skyhook(vb, v, 2000.0, FN_MAX, cont)
            assert 0.0 <= fn <= FN_MAX
            if fn > 0.0:       # friction force on the body opposes the body velocity
                assert -MU * fn * laws.sgn(v) * vb < 0.0
            fn, _ = laws.groundhook(vw, v, 1000.0, FN_MAX, cont)
            assert 0.0 <= fn <= FN_MAX
            if fn > 0.0:       # the reaction on the wheel opposes the wheel velocity
                assert MU * fn * laws.sgn(v) * vw < 0.0
    assert laws.skyhook(0.1, 0.2, 2000.0, FN_MAX, True)[0] == pytest.approx(200.0)
    assert laws.groundhook(-0.1, 0.2, 1000.0, FN_MAX, True)[0] == pytest.approx(100.0)


# --- anti-roll / anti-pitch ---------------------------------------------------------------
GEOM = dict(lever_front=1.025, lever_rear=3.204, track=1.462)


def test_roll_pitch_estimate_inverts_rigid_body_geometry():
    a, b, e = GEOM['lever_front'], GEOM['lever_rear'], GEOM['track']
    heave, alpha, beta = 0.01, 0.004, -0.007
    x = [heave + a * alpha + e / 2 * beta, heave + a * alpha - e / 2 * beta,
         heave - b * alpha + e / 2 * beta, heave - b * alpha - e / 2 * beta]
    al, be = laws.roll_pitch_from_working_spaces(x, **GEOM)
    assert al == pytest.approx(alpha)
    assert be == pytest.approx(beta)


def test_anti_roll_is_semi_active_and_opposes_growing_roll():
    e = GEOM['track']
    gains = dict(k_roll=2e4, c_roll=2500.0, k_pitch=0.0, c_pitch=0.0)
    beta, beta_d = 0.01, 0.05                 # left side rising and roll growing
    s = np.array([1.0, -1.0, 1.0, -1.0])
    x, v = s * e / 2 * beta, s * e / 2 * beta_d
    fn, surf = laws.anti_roll_pitch(x, v, **gains, **GEOM, mu=MU)
    fn = np.array(fn)
    assert np.all(fn > 0.0)
    u = -MU * fn * np.sign(v)                 # friction forces on the body
    moment = np.sum(s * e / 2 * u)
    assert moment == pytest.approx(-(2e4 * beta + 2500.0 * beta_d))
    assert np.all(u * v <= 0.0)               # dissipative at every corner
    # roll returning, stiffness only: the restoring moment would assist motion -> off
    fn, _ = laws.anti_roll_pitch(x, -v, k_roll=2e4, c_roll=0.0, k_pitch=0.0, c_pitch=0.0,
                                 **GEOM, mu=MU)
    assert fn == [0.0] * 4
    # pure heave has no roll or pitch: no demand
    fn, _ = laws.anti_roll_pitch([0.02] * 4, [0.1] * 4, 2e4, 2500.0, 2e5, 1.7e4, **GEOM,
                                 mu=MU)
    assert fn == [0.0] * 4
