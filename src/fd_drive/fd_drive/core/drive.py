"""Dynamic model of the electrohydraulic friction-damper drive (thesis §4.2.2).

State of one drive: supply pressure Ps [Pa], actuator pressure PA [Pa], spool position z [m]
and velocity z_dot [m/s], plus the friction pad's histories. Per exchange step k::

    fd, fn = drive.output(x_k, xdot_k)      # friction force on the body corner, Fn(t_k)
    drive.advance(current_k, xdot_k, dt)    # hydraulics over [t_k, t_k + dt], current held

Equations: pump + relief + supply hose (N27-N29, N32), valve orifice flows with the
Eryilmaz-Wilson leakage law (N33-N34), actuator chamber (N31-N32), spool second order
(N35) clipped to +-u, pad normal force ``Fn = A*PA*H(PA)`` (N22), friction (N23).

Numerics. ``advance`` splits ``dt`` into ``n = ceil(dt/max_substep)`` equal substeps. The
spool uses the exact zero-order-hold transition of its linear model (then the end-stop
clip). The pressures take one linearly implicit Euler step per substep in which each orifice
is replaced by its secant conductance ``G = Q/dP`` frozen at the start of the substep
(Picard linearisation), and the relief valve is solved exactly implicitly (piecewise
linear). The new pressures are then convex combinations of the old pressure and the
neighbouring pressures plus the pump source: no overshoot, no sign change, no NaN however
stiff (tiny volumes give pressure poles of MHz), and the fixed point is the exact
equilibrium. The square-root law is smoothed below ``laminar_pressure`` so that G stays
finite at dP = 0. The bulk modulus (pressure dependent with ``dissolving_air``) is frozen
over a substep. The step is first order; ``max_substep`` 1e-4 s resolves the spool
(105 Hz) and the default pressure poles (< 100 Hz) well.

Implementation. :class:`Drive` keeps its state in the float64 vector of
:mod:`fd_drive.core.kernel` (``ps``, ``pa``, ``z``, ``zd``, ``t`` are views of it as floats);
``output`` and ``advance`` are one call each of the compiled ``drive_output`` /
``drive_advance`` (substeps, pad history, coulomb/stribeck law), the same functions the batch
engine's compiled loop calls; pads with velocity memory or the seven-parameter law evaluate
their law in Python (:class:`~fd_drive.core.friction.FrictionPad`).
:class:`SharedSupplyDrives` keeps its valves' states in the rows of one such matrix and
integrates through the compiled ``shared_substeps``, built from the same per-valve pieces as
the single drive's substeps (spool step, flow areas, secant conductance, chamber step).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from . import kernel
from .friction import FrictionPad
from .hydraulics import flow_areas, orifice, spool_transition
from .params import DriveError, DriveParams
from .static_map import static_pressure, static_supply_pressure

__all__ = ['Drive', 'DriveState', 'SharedSupplyDrives']


@dataclass(frozen=True, slots=True)
class DriveState:
    """Snapshot of one drive.

    Instantaneous flows are evaluated at the present pressures and spool position; the
    ``*_mean`` flows are the averages over the last :meth:`Drive.advance` call of the flows
    the integrator actually used (they conserve volume exactly with a constant B).
    """

    t: float                 # s, drive clock (sum of the dt advanced since reset)
    ps: float                # Pa, supply pressure (gauge)
    pa: float                # Pa, actuator pressure (gauge)
    z: float                 # m, spool position (+ opens supply -> actuator)
    z_dot: float             # m/s, spool velocity
    current: float           # A, drive current held over the last step
    q1: float                # m^3/s, supply -> actuator flow
    q3: float                # m^3/s, actuator -> tank flow
    qrv: float               # m^3/s, relief-valve flow
    normal_force: float      # N, pad normal force A*PA*H(PA) now
    hydraulic_power: float   # W, pump power Qp*Ps (eq. 5.10-5.11); share Qp*Ps/n if shared
    q1_mean: float           # m^3/s, mean supply -> actuator flow over the last advance
    q3_mean: float           # m^3/s, mean actuator -> tank flow over the last advance
    qrv_mean: float          # m^3/s, mean relief flow over the last advance


def _state_field(i: int, doc: str) -> property:
    """A float attribute stored in element ``i`` of the drive's (or valve's) kernel state
    vector ``_st``."""
    def get(self: Drive | _Valve) -> float:
        return float(self._st[i])

    def put(self: Drive | _Valve, value: float) -> None:
        self._st[i] = value
    return property(get, put, doc=doc)


class _Valve:
    """Spool + chamber of one valve (used by :class:`SharedSupplyDrives`); ``pa``, ``z``,
    ``zd`` and the mean flows are views of the valve's row of the kernel state matrix."""

    __slots__ = ('p', 'current', 'va', 'pad', '_st')

    def __init__(self, p: DriveParams, st: np.ndarray) -> None:
        self.p = p
        self._st = st
        self.current = 0.0
        self.va = p.actuator_volume
        self.pad = FrictionPad(p)

    pa = _state_field(1, 'Actuator pressure [Pa] (gauge).')
    z = _state_field(2, 'Spool position [m] (+ opens supply -> actuator).')
    zd = _state_field(3, 'Spool velocity [m/s].')
    q1m = _state_field(5, 'Mean supply -> actuator flow over the last advance [m^3/s].')
    q3m = _state_field(6, 'Mean actuator -> tank flow over the last advance [m^3/s].')


def _warm_up(d: Drive) -> None:
    """Call the drive's compiled kernels once on scratch copies (no effect on ``d``): numba
    compiles them, or loads them from its cache, on the first call, which would otherwise
    delay the first exchange step of a realtime drive node."""
    ht, hv, hidx, fp = (a.copy() for a in d.pad.history_buffers())
    st = d._st.copy()
    kernel.drive_output(st, d._kc, ht, hv, hidx, fp, 0.0)
    kernel.drive_advance(st, d._kc, np.zeros(4), 0.0, 1, 1e-6, ht, hv, hidx, 0.0)


def relief_closed_warning(ps: float, p: DriveParams, t: float) -> str:
    """Text of the once-only warning that the relief valve has closed (Ps < Pc)."""
    return (f'drive: relief valve closed at t = {t:.4g} s (Ps = {ps / 1e5:.4g} bar < Pc = '
            f'{p.cracking_pressure / 1e5:.4g} bar): the pump flow {p.pump_flow:.3g} m^3/s does '
            f'not keep it open, so the supply is below the thesis\'s assumption of §4.2.2 '
            f'(ideal_supply true holds Ps = Pc)')


class _ReliefWatch:
    """Once-only warning when a physical supply falls below the cracking pressure."""

    __slots__ = ('warnings', '_taken', '_warned')

    def __init__(self) -> None:
        self.warnings: list[str] = []
        self._taken = 0
        self._warned = False

    def check(self, ps: float, p: DriveParams, t: float) -> None:
        if not self._warned and not p.ideal_supply and ps < p.cracking_pressure:
            self._warned = True
            self.warnings.append(relief_closed_warning(ps, p, t))

    def take_new(self) -> list[str]:
        new = self.warnings[self._taken:]
        self._taken = len(self.warnings)
        return new


def _check_dt(dt: float) -> None:
    if not (dt > 0.0 and math.isfinite(dt)):
        raise DriveError(f'dt: {dt!r} s must be a finite number > 0')


def _check_current(i: float) -> None:
    if not math.isfinite(i):
        raise DriveError(f'current: {i!r} A is not a finite number')


class Drive:
    """One friction-damper drive with its own pump and relief valve (per-corner supply).

    Parameters
    ----------
    params : DriveParams
        Checked with :meth:`DriveParams.check`.
    current : float, optional
        Initial drive current for :meth:`reset` [A]; default ``-rated_current``.
    """

    def __init__(self, params: DriveParams, current: float | None = None) -> None:
        params.check()
        #: state vector of the compiled kernels: ps, pa, z, z_dot, t, q1/q3/qrv means
        self._st = np.zeros(kernel.N_STATE)
        self.p = params
        self.pad = FrictionPad(params)
        self._spool_cache: dict[float, np.ndarray] = {}
        self._relief = _ReliefWatch()
        self._configure(params)
        self.reset(current)
        _warm_up(self)

    def _configure(self, p: DriveParams) -> None:
        self._kc = kernel.constants_array(p)
        self._kz = p.kz
        self._k = p.discharge_coefficient * math.pi * p.valve_bore
        self._cr = math.sqrt(2.0 / p.oil_density)

    # state, stored in the kernels' vector (floats in, floats out) ------------------------
    ps = _state_field(0, 'Supply pressure [Pa] (gauge).')
    pa = _state_field(1, 'Actuator pressure [Pa] (gauge).')
    z = _state_field(2, 'Spool position [m] (+ opens supply -> actuator).')
    zd = _state_field(3, 'Spool velocity [m/s].')
    t = _state_field(4, 'Drive clock [s] (sum of the dt advanced since reset).')
    _q1m = _state_field(5, 'Mean supply -> actuator flow over the last advance [m^3/s].')
    _q3m = _state_field(6, 'Mean actuator -> tank flow over the last advance [m^3/s].')
    _qrvm = _state_field(7, 'Mean relief flow over the last advance [m^3/s].')

    def kernel_arrays(self) -> tuple[np.ndarray, np.ndarray]:
        """``(st, c)``: the state and constant vectors the compiled kernels work on
        (:mod:`fd_drive.core.kernel`); shared, not copies."""
        return self._st, self._kc

    def spool_coefficients(self, h: float) -> np.ndarray:
        """Spool ZOH transition ``[p11, p12, p21, p22]`` for a substep ``h`` [s] (zeros for the
        static spool), as :meth:`advance` uses it."""
        c = self._spool_cache.get(h)
        if c is None:
            if len(self._spool_cache) > 64:
                self._spool_cache.clear()
            if self.p.spool_model == 'second_order':
                c = np.array(spool_transition(self.p.spool_wn, self.p.spool_damping, h),
                             dtype=float)
            else:
                c = np.zeros(4)
            self._spool_cache[h] = c
        return c

    @staticmethod
    def substep_count(p: DriveParams, dt: float) -> tuple[int, float]:
        """``(n, h)``: the ``n = ceil(dt/max_substep)`` equal substeps of ``h = dt/n`` [s]."""
        n = max(1, math.ceil(dt / p.max_substep - 1e-9))
        return n, dt / n

    # ------------------------------------------------------------------------------------
    def reset(self, current: float | None = None, *, t: float = 0.0) -> None:
        """Put the drive in the static equilibrium of ``current`` [A] at time ``t`` [s].

        ``current=None`` means ``-rated_current``: spool at -u, minimum (back-) pressure, the
        damper released. The normal-force history is filled with the equilibrium value.
        """
        p = self.p
        i = -p.rated_current if current is None else float(current)
        _check_current(i)
        z = max(-p.underlap, min(p.underlap, p.kz * i))
        self.t = t
        self.current = i
        self.z = z
        self.zd = 0.0
        self.ps = float(static_supply_pressure(z, p))
        self.pa = float(static_pressure(z, p, ps=self.ps))
        self._q1m = self._q3m = self._qrvm = 0.0
        q1, q3, qrv = self._flows()
        self._q1m, self._q3m, self._qrvm = q1, q3, qrv
        self.pad.reset(t, p.pad_area * self.pa if self.pa > 0.0 else 0.0)
        self._relief.check(self.ps, p, t)

    @property
    def warnings(self) -> list[str]:
        """Warnings issued so far (each kind once): the relief valve of a physical supply
        (``ideal_supply`` false) closing, i.e. Ps falling below the cracking pressure."""
        return self._relief.warnings

    def take_new_warnings(self) -> list[str]:
        """Warnings issued since the last call (for a node's logger)."""
        return self._relief.take_new()

    def set_params(self, params: DriveParams) -> None:
        """Swap in new parameters between exchange steps, keeping the hydraulic state and
        the pad's memory (pressures, spool, clock, Fn and velocity histories)."""
        params.check()
        self.p = params
        self.pad.p = params
        self._spool_cache.clear()
        self._configure(params)
        u = params.underlap
        self.z = max(-u, min(u, self.z))

    def normal_force(self) -> float:
        """Present pad normal force A*PA*H(PA) [N] (N22)."""
        return self.p.pad_area * self.pa if self.pa > 0.0 else 0.0

    def output(self, x: float, x_dot: float) -> tuple[float, float]:
        """Friction force on the body corner and the present normal force.

        Parameters
        ----------
        x : float
            Working space x1 - x2 [m].
        x_dot : float
            Working-space rate [m/s].

        Returns
        -------
        (friction_force [N], normal_force [N])
            ``Fd = -mu*Fn(t - tauL)*sgn(x_dot)`` under the default law and memory, and
            ``Fn(t)`` (undelayed, as a pad load cell would read it).
        """
        pad = self.pad
        if pad.compiled:
            ht, hv, hidx, fp = pad.history_buffers()
            fd, fn = kernel.drive_output(self._st, self._kc, ht, hv, hidx, fp, x_dot)
            return float(fd), float(fn)
        fn = self.p.pad_area * self.pa if self.pa > 0.0 else 0.0
        return pad.force(self.t, x, x_dot, fn), fn

    def advance(self, current: float, x_dot: float, dt: float) -> None:
        """Integrate the hydraulics over ``dt`` [s] with the drive ``current`` [A] held.

        ``x_dot`` [m/s] is accepted for friction laws with velocity state (unused by the
        hydraulics). Substeps: ``ceil(dt/max_substep)`` (:meth:`substep_count`), run by
        :func:`fd_drive.core.kernel.drive_advance`, which also appends the normal-force
        samples to the pad's history and trims it.
        """
        _check_dt(dt)
        current = float(current)
        _check_current(current)
        p = self.p
        n, h = self.substep_count(p, dt)
        sp = self.spool_coefficients(h)
        pad = self.pad
        zt = self._kz * current
        while True:
            ht, hv, hidx, _ = pad.history_buffers()
            if kernel.drive_advance(self._st, self._kc, sp, zt, n, h, ht, hv, hidx, p.tau_l):
                break
            pad.reserve(n)
        self.current = current
        self._relief.check(self.ps, p, self.t)

    def _flows(self) -> tuple[float, float, float]:
        p = self.p
        a1, a3 = flow_areas(self.z, p, p.leakage)
        q1 = orifice(a1, self.ps - self.pa, p)[0]
        q3 = orifice(a3, self.pa - p.tank_pressure, p)[0]
        qrv = 0.0 if p.ideal_supply else max(self.ps - p.cracking_pressure, 0.0) / p.relief_gain
        return q1, q3, qrv

    def report(self) -> tuple[float, float, float, float, float, float, float]:
        """``(ps, pa, z, q1_mean, q3_mean, qrv_mean, hydraulic_power)``: what the drive
        reports every exchange step, without the instantaneous flows of :meth:`state`."""
        return (self.ps, self.pa, self.z, self._q1m, self._q3m, self._qrvm,
                self.p.pump_flow * self.ps)

    def state(self) -> DriveState:
        """Snapshot of the drive (:class:`DriveState`)."""
        q1, q3, qrv = self._flows()
        return DriveState(t=self.t, ps=self.ps, pa=self.pa, z=self.z, z_dot=self.zd,
                          current=self.current, q1=q1, q3=q3, qrv=qrv,
                          normal_force=self.normal_force(),
                          hydraulic_power=self.p.pump_flow * self.ps,
                          q1_mean=self._q1m, q3_mean=self._q3m, qrv_mean=self._qrvm)


class SharedSupplyDrives:
    """Several drives on one pump + relief valve + supply line (thesis §7.2 circuit).

    The supply ODE receives the sum of the valves' Q1. The supply fields (``pump_flow``
    = flow of the one pump, ``cracking_pressure``, ``relief_gain``, ``hose_volume`` = whole
    supply line, ``ideal_supply``, the bulk model of the line) are taken from
    ``params_list[0]``; valve, chamber and pad fields are per drive. The pressures are
    integrated jointly with the same linearly implicit step as :class:`Drive` (the arrow-
    shaped Jacobian is eliminated in O(n)). A graph of per-node drives can approximate this
    with :func:`~fd_drive.core.params.split_supply` (exact when the valves draw alike).

    Parameters
    ----------
    params_list : sequence of DriveParams
        One per drive, corner order FL, FR, RL, RR.
    currents : sequence of float, optional
        Initial currents [A]; default ``-rated_current`` each.
    """

    def __init__(self, params_list: Sequence[DriveParams],
                 currents: Sequence[float] | None = None) -> None:
        if len(params_list) < 1:
            raise DriveError('params_list: at least one drive is needed')
        for q in params_list:
            q.check()
        self.params = tuple(params_list)
        self.sp = self.params[0]
        self.n = len(self.params)
        #: kernel arrays: per-valve state rows and constants, the supply vector
        self._st = np.zeros((self.n, kernel.N_STATE))
        self._kc = np.array([kernel.constants_array(q) for q in self.params])
        self._kv = np.array([kernel.shared_valve_array(q) for q in self.params])
        self._sup = kernel.supply_array(self.sp)
        self.valves = [_Valve(q, self._st[j]) for j, q in enumerate(self.params)]
        self._spool_cache: dict[float, np.ndarray] = {}
        self._relief = _ReliefWatch()
        self.reset(currents)

    def reset(self, currents: Sequence[float] | None = None, *, t: float = 0.0) -> None:
        """Static equilibrium of the shared circuit at ``currents`` [A] (time ``t`` [s])."""
        if currents is None:
            currents = [-q.rated_current for q in self.params]
        if len(currents) != self.n:
            raise DriveError(f'currents: expected {self.n} values, got {len(currents)}')
        sp = self.sp
        self.t = t
        for v, i in zip(self.valves, currents):
            _check_current(float(i))
            v.current = float(i)
            v.z = max(-v.p.underlap, min(v.p.underlap, v.p.kz * v.current))
            v.zd = 0.0
        # supply pressure: bisection on the steady flow balance of the whole circuit
        if sp.ideal_supply:
            ps = sp.cracking_pressure
        else:
            def excess(ps_: float) -> float:
                q = sp.pump_flow - max(ps_ - sp.cracking_pressure, 0.0) / sp.relief_gain
                for v in self.valves:
                    pa = float(static_pressure(v.z, v.p, ps=ps_))
                    a1, _ = flow_areas(v.z, v.p, v.p.leakage)
                    q -= a1 * math.sqrt(2.0 * max(ps_ - pa, 0.0) / v.p.oil_density)
                return q
            lo = max(v.p.tank_pressure for v in self.valves)
            hi = sp.cracking_pressure + sp.relief_gain * sp.pump_flow
            for _ in range(80):
                mid = 0.5 * (lo + hi)
                if excess(mid) > 0.0:
                    lo = mid
                else:
                    hi = mid
            ps = 0.5 * (lo + hi)
        self.ps = ps
        for v in self.valves:
            v.pa = float(static_pressure(v.z, v.p, ps=ps))
            v.q1m = v.q3m = 0.0
            v.pad.reset(t, v.p.pad_area * max(v.pa, 0.0))
        self._qrvm = 0.0
        self._relief.check(ps, sp, t)

    @property
    def warnings(self) -> list[str]:
        """Warnings issued so far: the shared relief valve closing (see :class:`Drive`)."""
        return self._relief.warnings

    def take_new_warnings(self) -> list[str]:
        """Warnings issued since the last call."""
        return self._relief.take_new()

    def output(self, x: Sequence[float], x_dot: Sequence[float]
               ) -> tuple[list[float], list[float]]:
        """Friction forces [N] and present normal forces [N] of all drives."""
        fd, fn = [], []
        for v, xi, vi in zip(self.valves, x, x_dot):
            f = v.p.pad_area * v.pa if v.pa > 0.0 else 0.0
            fd.append(v.pad.force(self.t, xi, vi, f))
            fn.append(f)
        return fd, fn

    def advance(self, currents: Sequence[float], x_dot: Sequence[float], dt: float) -> None:
        """Integrate the shared circuit over ``dt`` [s] with the ``currents`` [A] held."""
        _check_dt(dt)
        if len(currents) != self.n:
            raise DriveError(f'currents: expected {self.n} values, got {len(currents)}')
        hmax = min(q.max_substep for q in self.params)
        n = max(1, math.ceil(dt / hmax - 1e-9))
        h = dt / n
        vals = self.valves
        zt = np.empty(self.n)
        for j, (v, i) in enumerate(zip(vals, currents)):
            i = float(i)
            _check_current(i)
            v.current = i
            zt[j] = v.p.kz * i
        ts = np.empty(n)
        fns = np.empty((self.n, n))
        ps, t, sqrv = kernel.shared_substeps(n, h, self._kc, self._kv, self._st,
                                             self.spool_coefficients(h), zt, self._sup,
                                             self.ps, self.t, ts, fns)
        self.ps, self.t = float(ps), float(t)
        self._qrvm = sqrv / n
        for v, fn in zip(vals, fns):
            v.pad.extend(ts, fn)
            v.pad.trim(t)
        self._relief.check(self.ps, self.sp, self.t)

    def spool_coefficients(self, h: float) -> np.ndarray:
        """Spool ZOH transitions of the valves for a substep ``h`` [s], one row
        ``[p11, p12, p21, p22]`` per valve (as :meth:`advance` uses them)."""
        c = self._spool_cache.get(h)
        if c is None:
            if len(self._spool_cache) > 64:
                self._spool_cache.clear()
            c = np.array([spool_transition(q.spool_wn, q.spool_damping, h)
                          for q in self.params], dtype=float)
            self._spool_cache[h] = c
        return c

    @property
    def supply_power(self) -> float:
        """Pump power Qp*Ps of the shared supply [W]."""
        return self.sp.pump_flow * self.ps

    def state(self) -> list[DriveState]:
        """Snapshots of the drives; ``hydraulic_power`` is the share Qp*Ps/n."""
        out = []
        sp = self.sp
        qrv = 0.0 if sp.ideal_supply else max(self.ps - sp.cracking_pressure, 0.0) / sp.relief_gain
        for v in self.valves:
            p = v.p
            a1, a3 = flow_areas(v.z, p, p.leakage)
            q1 = orifice(a1, self.ps - v.pa, p)[0]
            q3 = orifice(a3, v.pa - p.tank_pressure, p)[0]
            out.append(DriveState(t=self.t, ps=self.ps, pa=v.pa, z=v.z, z_dot=v.zd,
                                  current=v.current, q1=q1, q3=q3, qrv=qrv / self.n,
                                  normal_force=p.pad_area * max(v.pa, 0.0),
                                  hydraulic_power=self.supply_power / self.n,
                                  q1_mean=v.q1m, q3_mean=v.q3m, qrv_mean=self._qrvm / self.n))
        return out
