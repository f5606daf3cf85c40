"""Stepping plant with a common API for the 1-DOF rig, the quarter car and the 7-DOF car.

Why an exact discretisation
---------------------------
Between two exchanges with the drives the plant is linear and its inputs are simple
functions of time: the corner forces ``fd`` are held constant (zero-order hold) and the
road is the ramp ``z0(t_k) + z0_dot(t_k) * tau`` (first-order hold, consistent with the
rate that is also fed to the tyre dampers). The solution over one period is then exactly
``X+ = Phi X + G u`` with ``Phi = expm(A dt)`` and ``G`` from the exponential of an
augmented matrix. Compared with a Runge-Kutta scheme this has no step-size error, is
unconditionally stable (stiff tyre/axle modes at 13-30 Hz do not limit dt) and costs one
small dense matrix-vector product per period; the matrices are computed once per dt and
cached. The product (and the output map) is an explicit-loop kernel
(:mod:`fd_plant.core.kernel`, compiled with numba when installed) shared with the batch
engine, so the plant node and the batch engine give the same bits. A classical RK4
integrator on the same held inputs is kept as a reference (``integrator='rk4'``) for
convergence tests.

Road hold
---------
FOH was chosen over ZOH because a road given with its rate would otherwise be
inconsistent inside the period (held displacement but non-zero rate). For a road that is
piecewise linear at the exchange instants the result is exact for any dt. Outputs
(accelerations included) are evaluated at the end of the period with the held inputs:
road ``z0 + z0_dot dt``, rate ``z0_dot`` and force ``fd``.

Unilateral tyre
---------------
``tyre_model: unilateral`` keeps the linear system and replaces the road seen by a tyre that
would pull on the road: if at the start of a period the dynamic tyre force
``kt (z_u - z0) + c0 (z_u_dot - z0_dot)`` exceeds the tyre's static load W
(:func:`~fd_plant.core.params.static_tyre_loads`), the period is run with the road
``z_u - W/kt`` and the rate ``z_u_dot``, for which the contact force (static load minus
dynamic force) is exactly zero: the wheel flies, its tyre unloaded, until the road catches
up. The switch is decided once per period (explicit, like the held damper force).
:attr:`Plant.liftoff_steps` counts the periods each tyre spent lifted. The compiled batch
loop does not cover it (the batch engine steps this object instead).

See :mod:`fd_plant.core.models` for the state, input and force sign conventions.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg

from fd_plant.core import kernel
from fd_plant.core.models import N_INPUTS, LinearModel, linear_model
from fd_plant.core.params import (
    PRESETS,
    FullCarParams,
    OneDofParams,
    PlantError,
    QuarterCarParams,
    group_of,
    static_tyre_loads,
)

__all__ = ['Plant', 'PlantOutputs', 'make_plant', 'discretise']

_CLASSES = {'one_dof': OneDofParams, 'quarter_car': QuarterCarParams,
            'full_car': FullCarParams}
_CACHE_SIZE = 16


@dataclass
class PlantOutputs:
    """Plant outputs at the end of a step (own arrays, corner order fl, fr, rl, rr).

    Attributes
    ----------
    working_space : ndarray (4,)
        Body corner minus unsprung point (base for the 1-DOF rig), positive in extension [m].
    working_space_rate : ndarray (4,)
        Its rate [m/s].
    corner_acc : ndarray (4,)
        Vertical acceleration of the body corners [m/s^2].
    unsprung_disp : ndarray (4,)
        Unsprung point (wheel, axle end; base for the 1-DOF rig) displacement [m].
    tyre_force : ndarray (4,)
        ``kt (z_unsprung - z0)``, dynamic tyre spring force, negative in compression [N]
        (0 for the 1-DOF rig).
    road_force : ndarray (4,)
        Vertical force of the road/base on the vehicle, positive up (tyre spring and damper;
        for the 1-DOF rig spring, damper and damper reaction) [N].
    cg_disp, cg_acc : float
        Body (CG) bounce [m] and its acceleration [m/s^2].
    pitch, roll : float
        Body pitch (nose up) and roll (left up) [rad] (0 for the single-corner models).
    pitch_acc, roll_acc : float
        Their accelerations [rad/s^2].
    q, q_dot, q_ddot : ndarray (n,)
        Generalised coordinates [m or rad] and their derivatives.
    time : float
        Plant time [s].
    """

    working_space: np.ndarray
    working_space_rate: np.ndarray
    corner_acc: np.ndarray
    unsprung_disp: np.ndarray
    tyre_force: np.ndarray
    road_force: np.ndarray
    cg_disp: float
    cg_acc: float
    pitch: float
    roll: float
    pitch_acc: float
    roll_acc: float
    q: np.ndarray
    q_dot: np.ndarray
    q_ddot: np.ndarray
    time: float


def discretise(a: np.ndarray, b: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact discretisation with fd held and z0 ramped at z0_dot over one period.

    Parameters
    ----------
    a : ndarray (ns, ns)
    b : ndarray (ns, 12)
        Continuous model ``X_dot = a X + b u``, ``u = [z0; z0_dot; fd]``.
    dt : float
        Period [s].

    Returns
    -------
    phi : ndarray (ns, ns)
    gamma : ndarray (ns, 12)
        ``X(dt) = phi X(0) + gamma u(0)`` when ``u(t) = u(0)`` except
        ``z0(t) = z0(0) + z0_dot(0) t``.
    """
    ns, m = a.shape[0], N_INPUTS
    big = np.zeros((ns + m + 4, ns + m + 4))
    big[:ns, :ns] = a
    big[:ns, ns:ns + m] = b
    big[ns:ns + 4, ns + m:] = np.eye(4)  # d(z0)/dt = w, w = z0_dot held
    e = scipy.linalg.expm(big * dt)
    phi = e[:ns, :ns].copy()
    gamma = e[:ns, ns:ns + m].copy()
    gamma[:, 4:8] += e[:ns, ns + m:]
    return phi, gamma


class Plant:
    """A stepping plant (one of the three models) with a common API.

    Build with :func:`make_plant`. The internal buffer ``[X; z0; z0_dot; fd]`` holds the
    state and the inputs in force at the end of the last step.

    Attributes
    ----------
    model_name : str
        ``one_dof``, ``quarter_car`` or ``full_car``.
    params : dataclass
        The parameters the plant was built with.
    model : LinearModel
        The continuous matrices.
    time : float
        Plant time [s].
    """

    def __init__(self, model_name: str, params: OneDofParams | QuarterCarParams
                 | FullCarParams) -> None:
        self.model_name = model_name
        self.params = params
        self.model: LinearModel = linear_model(params)
        self.n_q = self.model.n_q
        self.n_x = 2 * self.n_q
        self._substeps = int(params.substeps)
        self._rk4 = params.integrator == 'rk4'
        nx = self.n_x
        self._v = np.zeros(nx + N_INPUTS)
        self._tmp = np.zeros(nx + 4)
        self._cd = np.hstack([self.model.c, self.model.d])
        self._y = np.zeros(self._cd.shape[0])
        sl = self.model.slices
        self._sl = tuple(sl[k] for k in ('working_space', 'working_space_rate', 'corner_acc',
                                         'unsprung_disp', 'tyre_force', 'road_force', 'q',
                                         'q_dot', 'q_ddot'))
        self._sc = tuple(sl[k].start for k in ('cg_disp', 'cg_acc', 'pitch', 'roll',
                                               'pitch_acc', 'roll_acc'))
        self._cache: dict[float, np.ndarray] = {}
        self._dt = -1.0
        self._f = np.zeros((nx + 4, nx + N_INPUTS))
        self._mass_diag = np.diag(self.model.mass).copy()
        # unilateral tyre: static loads, unsprung maps and tyre constants per corner
        self.unilateral = getattr(params, 'tyre_model', 'linear') == 'unilateral'
        self.static_tyre_load = np.array(static_tyre_loads(params), dtype=float)
        n = self.n_q
        self._u_q = self.model.c[sl['unsprung_disp'], :n].copy()
        tf = self.model.c[sl['tyre_force'], :n]
        with np.errstate(divide='ignore', invalid='ignore'):
            rows = np.abs(self._u_q).sum(axis=1)
            self._kt = np.where(rows > 0.0, np.abs(tf).sum(axis=1) / rows, 0.0)
        self._c0 = float(getattr(params, 'c0', 0.0))
        #: exchange periods each tyre spent lifted (tyre_model unilateral)
        self.liftoff_steps = np.zeros(4, dtype=np.int64)
        self.time = 0.0
        # load the compiled kernels now (numba compiles or loads them on the first call),
        # not at a node's first step; no effect on the state
        kernel.matvec(self._cd, self._v, self._y)
        kernel.advance(self._f, self._v, self._tmp, 0)

    # ------------------------------------------------------------------ state
    def reset(self, x0: np.ndarray | None = None, *, z0: np.ndarray | None = None,
              time: float = 0.0) -> None:
        """Set the state (default: static equilibrium, zeros), road position and time.

        Parameters
        ----------
        x0 : ndarray (2n,), optional
            ``[q; q_dot]`` [m, rad, m/s, rad/s].
        z0 : ndarray (4,), optional
            Road displacement under each corner at the reset [m] (default 0).
        time : float
            Plant time after the reset [s].
        """
        nx = self.n_x
        v = self._v
        v[:] = 0.0
        if x0 is not None:
            x0 = np.asarray(x0, dtype=float)
            if x0.shape != (nx,) or not np.all(np.isfinite(x0)):
                raise PlantError(f'x0: expected {nx} finite values, got {x0!r}')
            v[:nx] = x0
        if z0 is not None:
            v[nx:nx + 4] = z0
        self.time = float(time)
        self.liftoff_steps[:] = 0

    @property
    def state(self) -> np.ndarray:
        """Copy of the state ``[q; q_dot]`` (2n,)."""
        return self._v[:self.n_x].copy()

    @property
    def inputs(self) -> np.ndarray:
        """Copy of the inputs in force at the end of the last step ``[z0; z0_dot; fd]``."""
        return self._v[self.n_x:].copy()

    # ------------------------------------------------------------------ stepping
    def _prepare(self, dt: float) -> None:
        if not (np.isfinite(dt) and dt > 0.0):
            raise PlantError(f'dt: {dt!r} must be a finite number > 0 s')
        f = self._cache.get(dt)
        if f is None:
            h = dt / self._substeps
            nx = self.n_x
            f = np.zeros((nx + 4, nx + N_INPUTS))
            if not self._rk4:
                phi, gamma = discretise(self.model.a, self.model.b, h)
                f[:nx, :nx] = phi
                f[:nx, nx:] = gamma
            f[nx:, nx:nx + 4] = np.eye(4)
            f[nx:, nx + 4:nx + 8] = h * np.eye(4)
            if len(self._cache) >= _CACHE_SIZE:
                self._cache.pop(next(iter(self._cache)))
            self._cache[dt] = f
        self._f = f
        self._dt = dt

    def step(self, z0: np.ndarray, z0_dot: np.ndarray, fd: np.ndarray, dt: float) -> None:
        """Advance the plant by one exchange period.

        Parameters
        ----------
        z0 : array (4,)
            Road displacement under each corner at the start of the period [m].
        z0_dot : array (4,)
            Road rate, held over the period; the road is ramped ``z0 + z0_dot * tau`` [m/s].
        fd : array (4,)
            Damper force on each body corner, positive up, held over the period [N].
        dt : float
            Period [s]; matrices are cached per distinct value.
        """
        if dt != self._dt:
            self._prepare(dt)
        v = self._v
        nx = self.n_x
        v[nx:nx + 4] = z0
        v[nx + 4:nx + 8] = z0_dot
        v[nx + 8:] = fd
        if self.unilateral:
            self._lift_off()
        if self._rk4:
            for _ in range(self._substeps):
                self._rk4_step(dt / self._substeps)
        else:
            kernel.advance(self._f, v, self._tmp, self._substeps)
        self.time += dt

    def _lift_off(self) -> None:
        """Unilateral tyre: replace the road input of lifted tyres (module docstring)."""
        v = self._v
        n, nx = self.n_q, self.n_x
        zu = self._u_q @ v[:n]
        zud = self._u_q @ v[n:nx]
        for j in range(4):
            kt = self._kt[j]
            w = self.static_tyre_load[j]
            if kt <= 0.0 or not np.isfinite(w):
                continue
            dyn = kt * (zu[j] - v[nx + j]) + self._c0 * (zud[j] - v[nx + 4 + j])
            if dyn > w:
                v[nx + j] = zu[j] - w / kt
                v[nx + 4 + j] = zud[j]
                self.liftoff_steps[j] += 1

    def kernel_buffers(self, dt: float) -> tuple[np.ndarray, np.ndarray, np.ndarray,
                                                   np.ndarray, int]:
        """``(f, cd, v, tmp, substeps)`` of the compiled step for periods of ``dt`` [s].

        The transition ``f``, the output map ``cd = [C D]``, the buffer ``v = [X; z0; z0_dot;
        fd]`` and its scratch, shared with this plant (not copies; layout in
        :mod:`fd_plant.core.kernel`). Setting the inputs in ``v``, calling
        ``kernel.advance(f, v, tmp, substeps)`` and adding ``dt`` to :attr:`time` is exactly
        :meth:`step`; ``kernel.matvec(cd, v, y)`` is :meth:`output_vector`. Not available with
        the rk4 reference integrator.
        """
        if self._rk4:
            raise PlantError('kernel_buffers: the rk4 integrator has no transition matrix')
        if self.unilateral:
            raise PlantError('kernel_buffers: the unilateral tyre switches its road input in '
                             'step(), which the compiled step does not do')
        if dt != self._dt:
            self._prepare(dt)
        return self._f, self._cd, self._v, self._tmp, self._substeps

    def _rk4_step(self, h: float) -> None:
        v = self._v
        nx = self.n_x
        a, b = self.model.a, self.model.b
        x = v[:nx].copy()
        u0 = v[nx:].copy()
        um = u0.copy()
        um[0:4] += 0.5 * h * u0[4:8]
        ue = u0.copy()
        ue[0:4] += h * u0[4:8]
        k1 = a @ x + b @ u0
        k2 = a @ (x + 0.5 * h * k1) + b @ um
        k3 = a @ (x + 0.5 * h * k2) + b @ um
        k4 = a @ (x + h * k3) + b @ ue
        v[:nx] = x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        v[nx:nx + 4] = ue[0:4]

    # ------------------------------------------------------------------ outputs
    def output_vector(self) -> np.ndarray:
        """All outputs as one vector (order of :func:`fd_plant.core.output_names`); a view
        into an internal buffer, overwritten by the next call."""
        kernel.matvec(self._cd, self._v, self._y)
        return self._y

    def outputs(self) -> PlantOutputs:
        """Outputs at the end of the last step, with the held inputs (see module doc).

        The arrays are views into one freshly allocated vector, so they stay valid.
        """
        y = np.empty(self._cd.shape[0])
        kernel.matvec(self._cd, self._v, y)
        s = self._sl
        c = self._sc
        return PlantOutputs(
            y[s[0]], y[s[1]], y[s[2]], y[s[3]], y[s[4]], y[s[5]],
            float(y[c[0]]), float(y[c[1]]), float(y[c[2]]), float(y[c[3]]),
            float(y[c[4]]), float(y[c[5]]), y[s[6]], y[s[7]], y[s[8]], self.time)

    def energy(self) -> float:
        """Mechanical energy [J]: kinetic + suspension springs + tyre springs.

        Spring elongations use the current road displacement (``z0 + z0_dot dt`` of the last
        step), so the tyre energy is ``1/2 kt (z_unsprung - z0)^2``.
        """
        v = self._v
        n, nx = self.n_q, self.n_x
        qd = v[n:nx]
        w = np.concatenate([v[:n], v[nx:nx + 4]])
        return float(0.5 * np.dot(self._mass_diag * qd, qd)
                     + 0.5 * w @ self.model.k_full @ w)


def make_plant(model: str, params: OneDofParams | QuarterCarParams | FullCarParams | str
               | None = None) -> Plant:
    """Build a :class:`Plant`.

    Parameters
    ----------
    model : str
        ``one_dof``, ``quarter_car`` or ``full_car``.
    params : params dataclass, preset name, or None
        None uses the dataclass defaults (Appendix D values); a string is looked up in
        :data:`fd_plant.core.PRESETS`.

    Returns
    -------
    Plant
        At rest (zero state, time 0).
    """
    if model not in _CLASSES:
        raise PlantError(f'model: {model!r} is not one of {", ".join(_CLASSES)}')
    if params is None:
        params = _CLASSES[model]()
    elif isinstance(params, str):
        if params not in PRESETS:
            raise PlantError(f'preset: {params!r} is not one of {", ".join(PRESETS)}')
        params = PRESETS[params]
    if not isinstance(params, _CLASSES[model]):
        raise PlantError(f'params: a {group_of(params)} parameter set cannot build a '
                         f'{model} plant')
    return Plant(model, params)
