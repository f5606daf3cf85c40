"""Control laws as pure scalar functions: normal-force demand Fn* >= 0 [N] per corner.

Conventions (model-notes §1, §6): ``x = x_body - x_wheel`` is the working space [m],
extension positive; ``v`` is its rate [m/s]. The damper force on the body is
``Fd = -mu*Fn*sgn(v)`` (N23), so a law can only choose *how much* to oppose the relative
motion, never its direction. ``sgn(0) = 0``.

Every function returns ``(fn, surface)``: the demand [N] (not yet capped) and the value of the
law's switching function (unit depends on the law, documented per function). Tie-breaks on a
switching function that is exactly zero are "off" unless stated otherwise.
"""

from __future__ import annotations

import math
from collections.abc import Sequence


def sgn(v: float) -> float:
    """Sign with ``sgn(0) = 0`` (thesis App. B footnote)."""
    return 1.0 if v > 0.0 else (-1.0 if v < 0.0 else 0.0)


# --- sliding-mode laws (th. 4.31-4.45) --------------------------------------------------
def relay_smc(x: float, v: float, c1: float, fn_max: float,
              surface: str = 'thesis') -> tuple[float, float]:
    """Relay sliding-mode law (N44-N45): ``Fn* = fn_max*H(sigma)``, ``H(0) = 0``.

    ``surface='thesis'``: sigma = x + c1*v [m] (c1 in s, th. 4.31);
    ``surface='conventional'``: sigma = v + c1*x [m/s] (c1 in 1/s).
    """
    sigma = x + c1 * v if surface == 'thesis' else v + c1 * x
    return (fn_max if sigma > 0.0 else 0.0), sigma


def force_tracking_surface(x: float, pa: float, ks: float, m1: float, area: float,
                           reference: str = 'magnitude') -> float:
    """Force-tracking error (N48) ``sigma_F = (Fs_ref - A*PA)/M1`` [m/s^2].

    ``reference='signed'``: Fs_ref = ks*x (literal th. 4.38; a compressed spring never
    switches the law on); ``'magnitude'``: Fs_ref = ks*|x| (Fn >= 0 tracks |Fs|).
    """
    fs = ks * abs(x) if reference == 'magnitude' else ks * x
    return (fs - area * pa) / m1


def force_tracking_smc(x: float, pa: float, ks: float, m1: float, area: float,
                       fn_max: float, reference: str = 'magnitude') -> tuple[float, float]:
    """Force-tracking relay (N49): ``Fn* = fn_max*H(sigma_F)``; surface sigma_F [m/s^2]."""
    s = force_tracking_surface(x, pa, ks, m1, area, reference)
    return (fn_max if s > 0.0 else 0.0), s


def lyapunov_force_tracking(x: float, v: float, pa: float, ks: float, m1: float, area: float,
                            fn_max: float, reference: str = 'magnitude') -> tuple[float, float]:
    """Force tracking switched by the Lyapunov condition x*v < 0 (N50-N51).

    ``Fn* = fn_max*H(sigma_F)`` when x*v < 0, else 0 (the literal (N51) averages the two
    branches at x*v = 0; here that tie is "off"). Surface: sigma_F [m/s^2].
    """
    s = force_tracking_surface(x, pa, ks, m1, area, reference)
    return (fn_max if (s > 0.0 and x * v < 0.0) else 0.0), s


# --- switched state feedback (th. 5.1-5.8) ----------------------------------------------
def balance_logic(x: float, v: float, b: float, ks: float) -> tuple[float, float]:
    """Balance logic (N53): ``Fn* = b*ks*|x|`` if x*v < 0, else 0; surface x*v [m^2/s]."""
    s = x * v
    return (b * ks * abs(x) if s < 0.0 else 0.0), s


def switched_state_feedback(x: float, v: float, b: float, z1: float, z2: float, ks: float,
                            m1: float, scale: float = 1.0) -> tuple[float, float]:
    """Switched state feedback (N58).

    ``Fn* = b*ks*|x| + 2*z1*w1*M1*|v|*scale`` if x*v < 0, ``2*z2*w1*M1*|v|*scale`` otherwise
    (x*v = 0 is "off", i.e. the z2 branch, which is 0 at v = 0), ``w1 = sqrt(ks/M1)``.
    ``scale`` = 1 (literal normal-force gain) or 1/mu_assumed (friction-level ratio z).
    Surface: x*v [m^2/s].
    """
    s = x * v
    cw = 2.0 * math.sqrt(ks * m1) * abs(v) * scale    # 2*w1*M1*|v| [N]
    if s < 0.0:
        return b * ks * abs(x) + z1 * cw, s
    return z2 * cw, s


def spring_friction_switching(x: float, v: float, body_acc: float, b: float, ks: float,
                              m1: float, c_v: float) -> tuple[float, float]:
    """Spring x friction switching (N57): ``Fn* = (b*ks/2)*|x|*(1 - sgn(Fs*Fd))``.

    ``Fs = -ks*x`` and the damper force is inferred from (N1):
    ``Fd = M1*x1_ddot + c_v*v + ks*x``; ``body_acc`` is x1_ddot [m/s^2].
    The literal ``sgn(0) = 0`` is kept: with no friction acting the inferred Fd is 0 and the
    law demands half of ``b*ks*|x|``, which is what lets it switch on at all (an "off"
    tie-break would lock it off). Surface: Fs*Fd [N^2].
    """
    fs = -ks * x
    fd = m1 * body_acc + c_v * v + ks * x
    s = fs * fd
    return 0.5 * b * ks * abs(x) * (1.0 - sgn(s)), s


def multivariable_corner(x: float, v: float, k_j: float, b_mv: float) -> tuple[float, float]:
    """Per-corner multivariable law (N62, simulated case b = g = 0).

    ``Fn_j* = b_mv*k_j*|x_j|`` if x_j*v_j < 0, else 0; surface x_j*v_j [m^2/s].
    """
    return balance_logic(x, v, b_mv, k_j)


# --- skyhook / groundhook baselines (semi-active clipped forms) -------------------------
def skyhook(v_body: float, v: float, c_sky: float, fn_max: float,
            continuous: bool) -> tuple[float, float]:
    """Semi-active skyhook; ``v_body`` is the absolute body velocity at the corner [m/s].

    The friction force on the body, ``-mu*Fn*sgn(v)``, has the skyhook direction
    ``-sgn(v_body)`` exactly when ``v_body*v > 0``. On-off: ``fn_max`` there; continuous
    (clipped): ``min(c_sky*|v_body|, fn_max)`` there; 0 elsewhere. Surface v_body*v [m^2/s^2].
    """
    s = v_body * v
    if s <= 0.0:
        return 0.0, s
    return (min(c_sky * abs(v_body), fn_max) if continuous else fn_max), s


def groundhook(v_wheel: float, v: float, c_ground: float, fn_max: float,
               continuous: bool) -> tuple[float, float]:
    """Semi-active groundhook; ``v_wheel`` is the absolute wheel velocity [m/s].

    The reaction on the wheel, ``+mu*Fn*sgn(v)``, opposes the wheel velocity exactly when
    ``v_wheel*v < 0``. On-off: ``fn_max`` there; continuous: ``min(c_ground*|v_wheel|,
    fn_max)``; 0 elsewhere. Surface: v_wheel*v [m^2/s^2] (on when negative).
    """
    s = v_wheel * v
    if s >= 0.0:
        return 0.0, s
    return (min(c_ground * abs(v_wheel), fn_max) if continuous else fn_max), s


# --- anti-roll / anti-pitch (team design, th. §7.5 / §8.3) ------------------------------
def roll_pitch_from_working_spaces(x: Sequence[float], lever_front: float,
                                   lever_rear: float, track: float) -> tuple[float, float]:
    """Pitch and roll [rad] estimated from the four working spaces by (N63).

    ``alpha = ((x1 + x2) - (x3 + x4))/(2(a + b))`` (nose up positive),
    ``beta = ((x1 - x2) + (x3 - x4))/(2E)`` (left side up positive; mean of both axles).
    Working spaces are body-minus-wheel, so these are the *suspension* pitch and roll (body
    relative to the axles), the part the dampers act on. The same map applies to rates.
    """
    alpha = ((x[0] + x[1]) - (x[2] + x[3])) / (2.0 * (lever_front + lever_rear))
    beta = ((x[0] - x[1]) + (x[2] - x[3])) / (2.0 * track)
    return alpha, beta


def anti_roll_pitch(x: Sequence[float], v: Sequence[float], k_roll: float, c_roll: float,
                    k_pitch: float, c_pitch: float, lever_front: float, lever_rear: float,
                    track: float, mu: float) -> tuple[list[float], list[float]]:
    """Semi-active anti-roll / anti-pitch law (team design for the thesis's §8.3 future work).

    1. Estimate suspension pitch ``alpha`` and roll ``beta`` and their rates from the working
       spaces and rates by (N63).
    2. Desired restoring moments ``M_beta = -(k_roll*beta + c_roll*beta_dot)`` and
       ``M_alpha = -(k_pitch*alpha + c_pitch*alpha_dot)`` [N*m].
    3. Allocate them to body-corner forces by least squares over the lever arms,
       ``u_j* = r_j*M_beta/sum(r^2) + l_j*M_alpha/sum(l^2)`` with roll arms
       ``r = E/2*[+1, -1, +1, -1]`` and pitch arms ``l = [a, a, -b, -b]`` [N].
    4. Clip semi-actively: the corner's friction force ``-mu*Fn_j*sgn(v_j)`` can deliver
       ``u_j*`` only if ``u_j* * v_j < 0``; then ``Fn_j* = |u_j*|/mu``, otherwise 0.

    The stiffness part therefore only acts while roll/pitch grows (it "stiffens the
    appropriate suspension units", th. §7.5); on the way back it is off, so the device stays
    dissipative. Returns per-corner demands [N] and surfaces ``u_j* * v_j`` [W].
    """
    alpha, beta = roll_pitch_from_working_spaces(x, lever_front, lever_rear, track)
    alpha_d, beta_d = roll_pitch_from_working_spaces(v, lever_front, lever_rear, track)
    m_beta = -(k_roll * beta + c_roll * beta_d)
    m_alpha = -(k_pitch * alpha + c_pitch * alpha_d)
    h = 0.5 * track
    r = (h, -h, h, -h)
    lv = (lever_front, lever_front, -lever_rear, -lever_rear)
    sr = 4.0 * h * h
    sl = 2.0 * (lever_front * lever_front + lever_rear * lever_rear)
    fn = [0.0] * 4
    surf = [0.0] * 4
    for j in range(4):
        u = r[j] * m_beta / sr + lv[j] * m_alpha / sl
        s = u * v[j]
        surf[j] = s
        if s < 0.0:
            fn[j] = abs(u) / mu
    return fn, surf
