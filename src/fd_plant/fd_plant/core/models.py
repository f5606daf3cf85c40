"""Linear models of the three plants: 1-DOF rig, quarter car and 7-DOF ride model.

All three are linear second-order systems

    ``M q_ddot + C_q q_dot + K_q q = -K_qz z0 - C_qz z0_dot + W^T fd``

built here from a list of springs and dampers (each an elongation that is a linear
function of ``[q; z0]``), so that the stiffness matrix, the road input matrix, the energy
and the road's power all come from one description. Displacements are positive up and
measured from static equilibrium (gravity omitted); angles in rad, small.

Corner force convention (used by the whole package)
---------------------------------------------------
``fd[j]`` [N] is the damper force on **body corner j, positive up**; its reaction ``-fd[j]``
acts on the unsprung point below (the wheel, axle end, or - for the 1-DOF rig - the moving
base). This is ``L = [I4; -I4]`` of model-notes §2.3 and the same sign as (N1): a damper
that opposes the working-space rate has ``fd[j] * working_space_rate[j] <= 0``.
The quarter car and 1-DOF rig occupy a single corner (parameter ``corner``); the other
corners' inputs are ignored and their outputs read 0.

Inputs ``u`` (12) are ``[z0 (4) m; z0_dot (4) m/s; fd (4) N]`` in corner order fl, fr, rl, rr.
States ``X = [q; q_dot]``:

* ``one_dof``: ``q = [x1]`` (mass displacement, absolute) [m];
* ``quarter_car``: ``q = [x1, x2]`` (body, wheel) [m] (N1-N2);
* ``full_car``: ``q = [z, z5, z6, z_ax, alpha, beta, beta_ax]`` [m, m, m, m, rad, rad, rad]
  (N5), with ``zv = P q`` (N8): alpha nose-up, beta and beta_ax positive left side up.

The output vector of :func:`state_space` is listed by :func:`output_names`; the blocks are
(units): working_space (4, m) = body corner - unsprung point, working_space_rate (4, m/s),
corner_acc (4, m/s^2, body corners), unsprung_disp (4, m; the base for the 1-DOF rig),
tyre_force (4, N) = ``kt (z_unsprung - z0)`` (0 for the 1-DOF rig, which has no tyre),
road_force (4, N) = vertical force of the road/base on the vehicle, positive up (the road's
power is ``road_force . z0_dot``), cg_disp (m), cg_acc (m/s^2), pitch (rad), roll (rad),
pitch_acc (rad/s^2), roll_acc (rad/s^2), then q, q_dot, q_ddot.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg

from fd_plant.core.params import (
    CORNER_NAMES,
    FullCarParams,
    OneDofParams,
    PlantError,
    QuarterCarParams,
)

__all__ = ['LinearModel', 'linear_model', 'state_space', 'modal_analysis', 'p_matrix',
           'output_names', 'OUTPUT_BLOCKS', 'N_INPUTS']

N_INPUTS = 12
"""Length of the input vector ``[z0; z0_dot; fd]``."""

OUTPUT_BLOCKS: tuple[tuple[str, int], ...] = (
    ('working_space', 4), ('working_space_rate', 4), ('corner_acc', 4),
    ('unsprung_disp', 4), ('tyre_force', 4), ('road_force', 4),
    ('cg_disp', 1), ('cg_acc', 1), ('pitch', 1), ('roll', 1), ('pitch_acc', 1),
    ('roll_acc', 1),
)
"""Fixed output blocks (name, length); q, q_dot, q_ddot (n_q each) follow them."""

_Q_NAMES = {
    'one_dof': ('x1',),
    'quarter_car': ('x1', 'x2'),
    'full_car': ('z', 'z5', 'z6', 'z_ax', 'alpha', 'beta', 'beta_ax'),
}


@dataclass
class LinearModel:
    """Matrices of one plant (all numpy float arrays).

    Attributes
    ----------
    name : str
        Model name.
    q_names : tuple of str
        Names of the generalised coordinates.
    mass : ndarray (n, n)
        Mass matrix M [kg, kg*m^2].
    stiffness, damping : ndarray (n, n)
        ``K_q`` [N/m...], ``C_q`` [N*s/m...].
    a, b : ndarray (2n, 2n), (2n, 12)
        ``X_dot = a X + b u``.
    c, d : ndarray (ny, 2n), (ny, 12)
        ``y = c X + d u`` with the outputs of :func:`output_names`.
    k_full : ndarray (n+4, n+4)
        Potential energy ``V = 1/2 [q; z0]^T k_full [q; z0]`` [J].
    slices : dict
        Output name -> slice into ``y``.
    """

    name: str
    q_names: tuple[str, ...]
    mass: np.ndarray
    stiffness: np.ndarray
    damping: np.ndarray
    a: np.ndarray
    b: np.ndarray
    c: np.ndarray
    d: np.ndarray
    k_full: np.ndarray
    slices: dict[str, slice]

    @property
    def n_q(self) -> int:
        """Number of generalised coordinates."""
        return self.mass.shape[0]

    def deriv(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """State derivative ``a x + b u`` (x (2n,), u (12,))."""
        return self.a @ x + self.b @ u


def _unit(j: int) -> np.ndarray:
    e = np.zeros(4)
    e[j] = 1.0
    return e


def p_matrix(params: FullCarParams) -> np.ndarray:
    """Geometry matrix P (8x7) of model-notes (N8): ``zv = P q``.

    Rows are body corners fl, fr, rl, rr then the unsprung points below them; columns
    ``[z, z5, z6, z_ax, alpha, beta, beta_ax]``. The lateral half-spacings are
    ``track_front/2`` and ``track_rear/2``.
    """
    a, b = params.a, params.b
    hf, hr = 0.5 * params.track_front, 0.5 * params.track_rear
    return np.array([
        [1.0, 0.0, 0.0, 0.0, a, hf, 0.0],
        [1.0, 0.0, 0.0, 0.0, a, -hf, 0.0],
        [1.0, 0.0, 0.0, 0.0, -b, hr, 0.0],
        [1.0, 0.0, 0.0, 0.0, -b, -hr, 0.0],
        [0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0],
        [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, hr],
        [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, -hr],
    ])


@dataclass
class _Description:
    """Element description of a model, over ``[q (n); z0 (4)]``."""

    name: str
    mass: np.ndarray           # (n, n)
    spring_rows: np.ndarray    # (ns, n+4) elongations
    spring_k: np.ndarray       # (ns,) N/m
    damper_rows: np.ndarray    # (nd, n+4) elongation rates over [q_dot; z0_dot]
    damper_c: np.ndarray       # (nd,) N*s/m
    ws_q: np.ndarray           # (4, n) working space = ws_q q + ws_z z0
    ws_z: np.ndarray           # (4, 4)
    body_q: np.ndarray         # (4, n) body-corner displacement
    unsprung_q: np.ndarray     # (4, n) unsprung displacement = unsprung_q q + unsprung_z z0
    unsprung_z: np.ndarray     # (4, 4)
    kt: np.ndarray             # (4,) tyre stiffness for the tyre_force output
    cg: np.ndarray             # (n,)
    pitch: np.ndarray          # (n,)
    roll: np.ndarray           # (n,)


def _describe_one_dof(p: OneDofParams) -> _Description:
    e = _unit(p.corner)
    row = np.concatenate(([1.0], -e))
    ez = np.outer(e, e)
    return _Description(
        name='one_dof', mass=np.array([[p.m]]),
        spring_rows=row[None, :], spring_k=np.array([p.k]),
        damper_rows=row[None, :], damper_c=np.array([p.c]),
        ws_q=e[:, None], ws_z=-ez, body_q=e[:, None],
        unsprung_q=np.zeros((4, 1)), unsprung_z=ez, kt=np.zeros(4),
        cg=np.array([1.0]), pitch=np.zeros(1), roll=np.zeros(1))


def _describe_quarter(p: QuarterCarParams) -> _Description:
    e = _unit(p.corner)
    susp = np.concatenate(([1.0, -1.0], np.zeros(4)))
    tyre = np.concatenate(([0.0, 1.0], -e))
    return _Description(
        name='quarter_car', mass=np.diag([p.m1, p.m2]),
        spring_rows=np.vstack([susp, tyre]), spring_k=np.array([p.ks, p.kt]),
        damper_rows=np.vstack([susp, tyre]), damper_c=np.array([p.c, p.c0]),
        ws_q=np.outer(e, [1.0, -1.0]), ws_z=np.zeros((4, 4)),
        body_q=np.outer(e, [1.0, 0.0]), unsprung_q=np.outer(e, [0.0, 1.0]),
        unsprung_z=np.zeros((4, 4)), kt=p.kt * e,
        cg=np.array([1.0, 0.0]), pitch=np.zeros(2), roll=np.zeros(2))


def _describe_full(p: FullCarParams) -> _Description:
    pm = p_matrix(p)
    body, unsprung = pm[:4], pm[4:]
    susp = np.hstack([body - unsprung, np.zeros((4, 4))])
    tyre = np.hstack([unsprung, -np.eye(4)])
    ks = np.array([p.k1, p.k1, p.k2, p.k2])
    kt = np.full(4, p.k0)
    return _Description(
        name='full_car',
        mass=np.diag([p.m, p.m1, p.m1, p.m2, p.j_alpha, p.j_beta, p.j_beta_ax]),
        spring_rows=np.vstack([susp, tyre]), spring_k=np.concatenate([ks, kt]),
        damper_rows=np.vstack([susp, tyre]),
        damper_c=np.concatenate([np.asarray(p.c_corner, float), np.full(4, p.c0)]),
        ws_q=body - unsprung, ws_z=np.zeros((4, 4)), body_q=body, unsprung_q=unsprung,
        unsprung_z=np.zeros((4, 4)), kt=kt,
        cg=np.eye(7)[0], pitch=np.eye(7)[4], roll=np.eye(7)[5])


def _describe(params: object) -> _Description:
    if isinstance(params, OneDofParams):
        return _describe_one_dof(params)
    if isinstance(params, QuarterCarParams):
        return _describe_quarter(params)
    if isinstance(params, FullCarParams):
        return _describe_full(params)
    raise PlantError(f'params: {type(params).__name__} is not a plant parameter dataclass')


def linear_model(params: OneDofParams | QuarterCarParams | FullCarParams) -> LinearModel:
    """Build all matrices of the plant described by ``params``."""
    params.check()
    d = _describe(params)
    n = d.mass.shape[0]
    k_full = d.spring_rows.T @ (d.spring_k[:, None] * d.spring_rows)
    c_full = d.damper_rows.T @ (d.damper_c[:, None] * d.damper_rows)
    kq, kqz = k_full[:n, :n], k_full[:n, n:]
    cq, cqz = c_full[:n, :n], c_full[:n, n:]
    minv = np.diag(1.0 / np.diag(d.mass))  # all mass matrices here are diagonal
    a = np.zeros((2 * n, 2 * n))
    a[:n, n:] = np.eye(n)
    a[n:, :n] = -minv @ kq
    a[n:, n:] = -minv @ cq
    b = np.zeros((2 * n, N_INPUTS))
    b[n:, 0:4] = -minv @ kqz
    b[n:, 4:8] = -minv @ cqz
    b[n:, 8:12] = minv @ d.ws_q.T
    acc_c, acc_d = a[n:], b[n:]          # q_ddot = acc_c X + acc_d u
    zn = np.zeros((4, n))
    z4 = np.zeros((4, 4))

    def disp(rows_q: np.ndarray, rows_z: np.ndarray | None = None):
        rows_q = np.atleast_2d(rows_q)
        m = rows_q.shape[0]
        dz = np.zeros((m, 4)) if rows_z is None else rows_z
        return (np.hstack([rows_q, np.zeros((m, n))]),
                np.hstack([dz, np.zeros((m, 8))]))

    def acc(rows_q: np.ndarray):
        rows_q = np.atleast_2d(rows_q)
        return rows_q @ acc_c, rows_q @ acc_d

    kt = np.diag(d.kt)
    blocks = {
        'working_space': disp(d.ws_q, d.ws_z),
        'working_space_rate': (np.hstack([zn, d.ws_q]), np.hstack([z4, d.ws_z, z4])),
        'corner_acc': acc(d.body_q),
        'unsprung_disp': disp(d.unsprung_q, d.unsprung_z),
        'tyre_force': disp(kt @ d.unsprung_q, kt @ (d.unsprung_z - np.eye(4))),
        'road_force': (np.hstack([k_full[n:, :n], c_full[n:, :n]]),
                       np.hstack([k_full[n:, n:], c_full[n:, n:], -d.ws_z.T])),
        'cg_disp': disp(d.cg), 'cg_acc': acc(d.cg),
        'pitch': disp(d.pitch), 'roll': disp(d.roll),
        'pitch_acc': acc(d.pitch), 'roll_acc': acc(d.roll),
        'q': disp(np.eye(n)),
        'q_dot': (np.hstack([np.zeros((n, n)), np.eye(n)]), np.zeros((n, N_INPUTS))),
        'q_ddot': (acc_c, acc_d),
    }
    slices: dict[str, slice] = {}
    rows_c, rows_d = [], []
    i = 0
    for name, (cc, dd) in blocks.items():
        slices[name] = slice(i, i + cc.shape[0])
        i += cc.shape[0]
        rows_c.append(cc)
        rows_d.append(dd)
    return LinearModel(name=d.name, q_names=_Q_NAMES[d.name], mass=d.mass.copy(),
                       stiffness=kq.copy(), damping=cq.copy(), a=a, b=b,
                       c=np.vstack(rows_c), d=np.vstack(rows_d), k_full=k_full,
                       slices=slices)


def output_names(params: OneDofParams | QuarterCarParams | FullCarParams) -> list[str]:
    """Names of the rows of ``C``/``D`` from :func:`state_space` (e.g. ``tyre_force[rr]``)."""
    out = []
    for name, length in OUTPUT_BLOCKS:
        out += [f'{name}[{c}]' for c in CORNER_NAMES] if length == 4 else [name]
    qn = _Q_NAMES[_describe(params).name]
    out += list(qn) + [f'{s}_dot' for s in qn] + [f'{s}_ddot' for s in qn]
    return out


def state_space(params: OneDofParams | QuarterCarParams | FullCarParams):
    """Continuous state-space model of the plant with its viscous (passive) damping.

    Parameters
    ----------
    params : OneDofParams, QuarterCarParams or FullCarParams

    Returns
    -------
    A : ndarray (2n, 2n)
    B : ndarray (2n, 12)
        Inputs ``[z0 (4) m; z0_dot (4) m/s; fd (4) N]``.
    C : ndarray (ny, 2n)
    D : ndarray (ny, 12)
        Outputs as listed by :func:`output_names` (see the module docstring for units).
    """
    lm = linear_model(params)
    return lm.a.copy(), lm.b.copy(), lm.c.copy(), lm.d.copy()


def modal_analysis(params: OneDofParams | QuarterCarParams | FullCarParams):
    """Undamped natural frequencies and mode shapes (generalised eigenproblem K phi = w^2 M phi).

    Returns
    -------
    freqs_hz : ndarray (n,)
        Natural frequencies in ascending order [Hz].
    mode_shapes : ndarray (n, n)
        Column i is the mode of ``freqs_hz[i]`` over q, scaled to unit largest |entry| with
        that entry positive.
    """
    lm = linear_model(params)
    w2, phi = scipy.linalg.eigh(lm.stiffness, lm.mass)
    freqs = np.sqrt(np.clip(w2, 0.0, None)) / (2.0 * np.pi)
    idx = np.argmax(np.abs(phi), axis=0)
    scale = phi[idx, np.arange(phi.shape[1])]
    return freqs, phi / scale
