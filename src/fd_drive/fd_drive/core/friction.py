"""Friction pad: friction force from the pad normal force and the sliding velocity.

Sign convention (model-notes N1/N14): the returned force ``Fd`` [N] acts on the body corner,
positive up, with the reaction on the wheel; ``v`` is the working-space rate
``x_dot = d(x1 - x2)/dt`` [m/s]. Under reading (a) ``Fd*v <= 0`` always; under reading (b)
``Fd*v`` may be positive for a bounded time after a velocity reversal.

Laws (``friction_model``)
-------------------------
``coulomb`` (N23)
    ``Fd = -mu * Fn_m * sgn(v_m)``.
``stribeck`` (th. 2.44, levels scaled by the normal force)
    ``Fd = -Fn_m*[mu + (mu_static - mu)*exp(-(|v_m|/v_s)^delta)]*sgn(v_m) - k_v*v``.
``seven_parameter`` (N24-N26, levels scaled by Fn(t); tauL on the Stribeck term only)
    pre-sliding spring ``Fd = -k_tang*(x - x_anchor)`` while stuck, breakaway when it exceeds
    ``(mu + mu_s(t2))*Fn`` with ``mu_s(t2) = mu_s_a + (mu_s_inf - mu_s_a)*t2/(t2 + gamma)``,
    ``mu_s_inf = mu_static - mu``; sliding
    ``Fd = -[mu*Fn + k_v*|v| + mu_s*Fn/(1 + (v(t-tauL)/v_s)^2)]*sgn(v)``; a velocity
    reversal re-enters sticking with the anchor placed so that the force is continuous.
    The pre-sliding spring stores and returns energy, so ``Fd*v`` may be briefly positive.

The memory ``tauL`` (``friction_memory``): ``normal_force`` -> ``Fn_m = Fn(t - tauL)``,
``v_m = v(t)`` (reading (a)); ``velocity_sign`` -> ``Fn_m = Fn(t)`` with the velocity
memory below (reading (b)); ``both`` -> ``Fn_m = Fn(t - tauL)`` with the velocity memory.
The normal-force history is sampled at every internal substep of the drive and
interpolated linearly. Before the first sample the histories are taken as constant.

Velocity memory (``sign_memory``, coulomb and stribeck laws):

``lag`` (default)
    the friction coefficient relaxes toward its steady value: ``tauL*dw/dt = c(v) - w``
    with ``c(v) = mu*sgn(v)`` (coulomb) or ``[mu + (mu_static - mu)*exp(-(|v|/v_s)^delta)]
    *sgn(v)`` (stribeck), and ``Fd = -Fn_m*w`` (``- k_v*v``). Solved exactly between two
    exchange instants with ``c`` of the newer velocity held over the interval (tauL = 0
    gives the static law). §5.6 itself calls the measured 40 ms pure delay "approximately
    a first order lag (Pade approximations)". Properties: ``|w| <= max|c|``, so
    ``|Fd| <= mu*Fn_m`` (coulomb); after a velocity reversal ``Fd*v > 0`` for at most
    ``tauL*ln 2`` (w starts at most at the old steady value); on ``v = V sin(wt)`` at
    constant Fn the mean power is ``-(2/pi)*mu*Fn*V/(1 + (w*tauL)^2) < 0`` at every
    frequency.
``delay``
    the transport delay as printed in model-notes (b): ``v_m = v(t - tauL)``, the velocity
    history sampled at the exchange instants and held. On ``v = V sin(wt)`` its mean power
    is ``-(2/pi)*mu*Fn*V*cos(w*tauL)``, positive for ``1/(4 tauL) < f < 3/(4 tauL)``
    (6.25-18.75 Hz) and largest at ``1/(2 tauL)`` = 12.5 Hz: it feeds the wheel-hop modes
    (13-17 Hz), and with balance logic (Fn proportional to |x|) the feed grows with the
    amplitude, so a car with little viscous damping at the corners diverges until the
    pressure saturates.

Implementation: the normal-force history lives in float64 buffers handled by the compiled
functions of :mod:`fd_drive.core.kernel` (trim, linear interpolation, append), and the
coulomb and stribeck laws with an undelayed velocity (``normal_force`` memory, the default)
are evaluated there too (:func:`~fd_drive.core.kernel.pad_force`), so the drive nodes and the
batch engine run one implementation. The velocity memory (lag state or history) and the
seven-parameter law stay in Python (the batch engine then steps these same objects).
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Sequence

import numpy as np

from . import kernel
from .params import DriveParams

__all__ = ['FrictionPad', 'sgn']

_T_TOL = 1e-9   # s, tolerance when matching history time stamps
_MIN_CAPACITY = 1024
_MAX_PREALLOC = 1 << 16


def sgn(v: float, v_eps: float = 0.0) -> float:
    """Sign with sgn(0) = 0, or tanh(v/v_eps) if ``v_eps`` > 0."""
    if v_eps > 0.0:
        return math.tanh(v / v_eps)
    return 1.0 if v > 0.0 else (-1.0 if v < 0.0 else 0.0)


class FrictionPad:
    """Friction law with the frictional memory of one pad.

    Parameters
    ----------
    p : DriveParams
        Uses ``mu``, ``tau_l``, ``friction_memory``, ``friction_model`` and the Stribeck /
        seven-parameter fields, ``v_eps``.
    """

    def __init__(self, p: DriveParams) -> None:
        # normal-force history: samples (ht[i], hv[i]) for hidx[0] <= i < hidx[1] (s, N)
        self._ht = np.zeros(_MIN_CAPACITY)
        self._hv = np.zeros(_MIN_CAPACITY)
        self._hidx = np.zeros(2, dtype=np.int64)
        self._v_t: deque[float] = deque()     # s, time stamps of the velocity history
        self._v_v: deque[float] = deque()     # m/s, velocity history
        self.p = p
        self.reset(0.0, 0.0)

    @property
    def p(self) -> DriveParams:
        """Parameters; assigning new ones keeps the histories (memory) of the pad."""
        return self._p

    @p.setter
    def p(self, p: DriveParams) -> None:
        self._p = p
        self._delay_fn = p.friction_memory in ('normal_force', 'both') and \
            p.friction_model != 'seven_parameter'
        vel_mem = p.friction_memory in ('velocity_sign', 'both')
        self._lag_v = vel_mem and p.sign_memory == 'lag' and \
            p.friction_model != 'seven_parameter'
        self._delay_v = (vel_mem and not self._lag_v) or p.friction_model == 'seven_parameter'
        self._fp = kernel.friction_array(p)
        #: True when :func:`fd_drive.core.kernel.pad_force` evaluates this pad's law
        self.compiled = bool(self._fp[0] >= 0.0) and not self._delay_v and not self._lag_v
        # room for about two live windows of the tau_l delay (the buffers also grow on demand)
        need = min(2 * (int(math.ceil(p.tau_l / p.max_substep)) + 64), _MAX_PREALLOC)
        if self._ht.shape[0] < need:
            self._grow(need - self._ht.shape[0])

    @property
    def fn_t(self) -> list[float]:
        """Time stamps [s] of the live normal-force history (a copy)."""
        i0, n = self._hidx
        return self._ht[i0:n].tolist()

    @property
    def fn_v(self) -> list[float]:
        """Normal forces [N] of the live normal-force history (a copy)."""
        i0, n = self._hidx
        return self._hv[i0:n].tolist()

    def history_buffers(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The arrays the compiled kernels work on: ``(ht, hv, hidx, fp)`` (see
        :mod:`fd_drive.core.kernel`); shared, not copies."""
        return self._ht, self._hv, self._hidx, self._fp

    def reset(self, t: float, fn: float) -> None:
        """Clear the histories; the normal force has been ``fn`` [N] up to time ``t`` [s]."""
        self._ht[0] = t
        self._hv[0] = fn
        self._hidx[0] = 0
        self._hidx[1] = 1
        self._v_t.clear()
        self._v_v.clear()
        # seven-parameter state
        self._stuck = True              # pad stuck (pre-sliding)
        self._anchor: float | None = None   # m, pre-sliding anchor
        self._t_stick = t               # s, start of the present stick
        self._mus_a = 0.0               # 1, Stribeck level at the end of the last slide
        self._mus = 0.0                 # 1, static-friction excess frozen at breakaway
        self._last_fd = 0.0             # N
        self._last_v = 0.0              # m/s
        # lagged friction coefficient w (sign_memory 'lag'): value at the last committed
        # exchange instant and the value at the latest call
        self._w_t: float | None = None  # s, time of the latest call
        self._w_prev = 0.0              # 1, w at the previous exchange instant
        self._w_tprev = t               # s, that instant
        self._w = 0.0                   # 1, w at the latest call

    # -- histories -----------------------------------------------------------------------
    def _grow(self, m: int) -> None:
        """Enlarge the history buffers so that ``m`` more samples fit after the live ones."""
        i0, n = (int(v) for v in self._hidx)
        live = n - i0
        cap = max(2 * self._ht.shape[0], live + m + _MIN_CAPACITY)
        ht = np.zeros(cap)
        hv = np.zeros(cap)
        ht[:live] = self._ht[i0:n]
        hv[:live] = self._hv[i0:n]
        self._ht, self._hv = ht, hv
        self._hidx[0] = 0
        self._hidx[1] = live

    def reserve(self, m: int) -> None:
        """Make room for ``m`` more normal-force samples (compacts or grows the buffers)."""
        if not kernel.hist_reserve(self._ht, self._hv, self._hidx, m):
            self._grow(m)

    def push(self, t: float, fn: float) -> None:
        """Append one normal-force sample ``fn`` [N] at time ``t`` [s] (after the last)."""
        self.reserve(1)
        n = int(self._hidx[1])
        self._ht[n] = t
        self._hv[n] = fn
        self._hidx[1] = n + 1

    def extend(self, ts: Sequence[float], fns: Sequence[float]) -> None:
        """Append normal-force samples ``fns`` [N] at the increasing times ``ts`` [s]."""
        m = len(ts)
        self.reserve(m)
        n = int(self._hidx[1])
        self._ht[n:n + m] = ts
        self._hv[n:n + m] = fns
        self._hidx[1] = n + m

    def trim(self, t: float) -> None:
        """Drop normal-force samples no longer needed for queries at or after ``t`` [s]."""
        kernel.hist_trim(self._ht, self._hidx, t - self.p.tau_l)

    def delayed_normal_force(self, t: float) -> float:
        """Normal force at ``t - tau_l`` [N] (linear interpolation of the history)."""
        return float(kernel.hist_delayed(self._ht, self._hv, self._hidx, t, self.p.tau_l))

    def _record_velocity(self, t: float, v: float) -> None:
        vt, vv = self._v_t, self._v_v
        if vt and t <= vt[-1] + _T_TOL:
            vv[-1] = v
            return
        vt.append(t)
        vv.append(v)

    def _delayed_velocity(self, t: float) -> float:
        tq = t - self.p.tau_l + _T_TOL
        vt, vv = self._v_t, self._v_v
        while len(vt) > 1 and vt[1] <= tq:
            vt.popleft()
            vv.popleft()
        return vv[0]

    def _lagged_coefficient(self, t: float, c_ss: float) -> float:
        """Signed friction coefficient ``w`` [1] at ``t`` [s] relaxing toward ``c_ss``.

        ``tau_l*dw/dt = c_ss - w`` solved exactly over the interval since the previous
        exchange instant with ``c_ss`` (the steady-state value at the present velocity) held
        over it; a second call at the same instant recomputes from the same start (as the
        velocity history replaces its last sample). The first call starts in steady state.
        """
        if self._w_t is None:
            self._w_prev = c_ss
            self._w_tprev = t
            self._w_t = t
        elif t > self._w_t + _T_TOL:
            self._w_prev = self._w
            self._w_tprev = self._w_t
            self._w_t = t
        tau = self.p.tau_l
        h = t - self._w_tprev
        a = math.exp(-h / tau) if tau > 0.0 else 0.0
        self._w = c_ss + (self._w_prev - c_ss) * a
        return self._w

    # -- force ---------------------------------------------------------------------------
    def force(self, t: float, x: float, v: float, fn_now: float) -> float:
        """Friction force [N] on the body corner at time ``t`` [s].

        Parameters
        ----------
        t : float
            Time [s] (the drive's internal clock).
        x : float
            Working space x1 - x2 [m] (used by the pre-sliding spring only).
        v : float
            Working-space rate [m/s].
        fn_now : float
            Present pad normal force Fn(t) [N].
        """
        if self.compiled:
            return float(kernel.pad_force(self._ht, self._hv, self._hidx, self._fp, t, v,
                                          fn_now))
        p = self.p
        fn = self.delayed_normal_force(t) if self._delay_fn else fn_now
        model = p.friction_model
        if self._lag_v:
            if model == 'coulomb':
                c_ss = p.mu * sgn(v, p.v_eps)
                return -fn * self._lagged_coefficient(t, c_ss)
            av = abs(v) / p.stribeck_velocity
            coef = p.mu + (p.mu_static - p.mu) * math.exp(-(av ** p.stribeck_exponent))
            w = self._lagged_coefficient(t, coef * sgn(v, p.v_eps))
            return -fn * w - p.viscous_coefficient * v
        if self._delay_v:
            self._record_velocity(t, v)
            vm = self._delayed_velocity(t)
        else:
            vm = v
        if model == 'coulomb':
            return -p.mu * fn * sgn(vm, p.v_eps)
        if model == 'stribeck':
            av = abs(vm) / p.stribeck_velocity
            coef = p.mu + (p.mu_static - p.mu) * math.exp(-(av ** p.stribeck_exponent))
            return -fn * coef * sgn(vm, p.v_eps) - p.viscous_coefficient * v
        return self._seven(t, x, v, vm, fn_now)

    def _seven(self, t: float, x: float, v: float, v_del: float, fn: float) -> float:
        p = self.p
        k = p.tangential_stiffness
        mus_inf = p.mu_static - p.mu
        if self._anchor is None:
            self._anchor = x
        if not self._stuck and (v == 0.0 or v * self._last_v < 0.0):
            # velocity reversal: stick, keep the force continuous
            self._stuck = True
            self._anchor = x + self._last_fd / k
            self._t_stick = t
            self._mus_a = self._mus / (1.0 + (v_del / p.stribeck_velocity) ** 2)
        if self._stuck:
            t2 = max(t - self._t_stick, 0.0)
            mus = self._mus_a + (mus_inf - self._mus_a) * t2 / (t2 + p.dwell_time_constant)
            f = -k * (x - self._anchor)
            lim = (p.mu + mus) * fn
            # break away only when the spring force opposes the motion and exceeds the limit
            if abs(f) <= lim or f * v >= 0.0:
                f = max(-lim, min(lim, f))
                self._anchor = x + f / k
                self._last_fd, self._last_v = f, v
                return f
            self._stuck = False
            self._mus = mus
        f = -(p.mu * fn + p.viscous_coefficient * abs(v)
              + self._mus * fn / (1.0 + (v_del / p.stribeck_velocity) ** 2)) * sgn(v, p.v_eps)
        self._last_fd, self._last_v = f, v
        return f
