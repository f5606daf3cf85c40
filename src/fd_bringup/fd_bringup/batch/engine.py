"""Batch engine: road, plant, four drives and the controller cores coupled in one process.

No rclpy here. :func:`simulate` runs a resolved :class:`~fd_bringup.scenario.Scenario` with
exactly the step scheme of the lockstep graph (:mod:`fd_common.lockstep`), building every
core from the scenario's per-node parameter dicts with the same builders the nodes use, so
a batch run reproduces the lockstep graph run bit for bit (the cross-validation script
``scripts/cross_validate.py`` checks it).

One exchange step ``k`` (``dt = 1/exchange_rate``, ``t_k = k * dt_ns * 1e-9`` with the
integer-nanosecond period of the graph):

1. road: ``z0, z0_dot = RoadModel.sample(t_k)``;
2. plant outputs of step k (its state after k steps; step 0 is the initial state), and, on
   the steps where the plant node publishes ``plant/working_space`` (``ws_publish_rate``:
   every step, or in lockstep scenarios the controller's samples), the sensor reading
   ``WorkingSpaceSensor.measure(plant.time, working_space)``;
3. on controller steps (``k % decimation == 0``) ``Controller.update(t_k, x_meas, valid,
   extras)``; the currents are held until the next controller step. Extras as the
   controller node fills them: plant state of step k (corner accelerations, absolute corner
   and wheel velocities; the wheel velocity uses the road rate of step k-1, which is what
   the plant node holds when it publishes step k; the working-space rate for
   ``velocity_source`` plant or ``signal_chain`` thesis) for the laws and chains that need
   it, the actuator pressures after step k-1 (the drive states stamped k-1) for the
   pressure laws, NaN at k = 0;
4. each drive: current clipped to +-rated (non-finite -> vent current) as the drive node
   does, the stuck-valve fault applied (``command_current``); ``fd, fn = drive.output(x_j,
   x_dot_j)``, ``fd = 0`` where ``friction_enabled`` is false, then ``drive.advance(i_j,
   x_dot_j, dt)``;
5. ``plant.step(z0, z0_dot, fd, dt)``.

Run dict (the format of :func:`fd_bringup.analysis.report.write_report`, plus the extra
signals of this engine); row ``i`` is exchange step ``k = i * record_every``:

``t`` (N,) [s]; ``cg_acc`` (N,) [m/s^2]; ``cg_disp`` (N,) [m]; ``pitch``, ``roll`` (N,)
[rad]; ``pitch_acc``, ``roll_acc`` (N,) [rad/s^2]; ``working_space``, ``working_space_rate``
(N,4) [m, m/s]; ``working_space_measured`` (N,4) [m] (the sensor output, held between
readings);
``corner_acc`` (N,4) [m/s^2]; ``unsprung_disp`` (N,4) [m]; ``unsprung_vel``,
``corner_vel`` (N,4) [m/s] (as in ``plant/state``, computed after the run);
``tyre_force`` (N,4) [N]; ``road``, ``road_rate`` (N,4) [m, m/s] (the road
of step k; note that ``plant/state`` of step k carries the road of step k-1); ``friction_force``,
``normal_force`` (N,4) [N] (friction force applied to the plant at step k and the pad
normal force at t_k); ``current`` (N,4) [A] (the current the valve saw over [t_k, t_k+1]);
``fn_demand`` (N,4) [N]; ``actuator_pressure``, ``supply_pressure`` (N,4) [Pa] and
``hydraulic_power`` (N,4) [W] (the drive state after advancing over [t_k, t_k+1], i.e.
what the drive node publishes in ``drive_state`` stamped k); ``q``, ``q_ddot`` (N,n)
[m, rad, m/s^2, rad/s^2]; ``step`` (N,) exchange-step indices; ``meta`` (dict).

Drives that cannot influence the plant (``friction_enabled`` false, or a corner that the
quarter car / 1-DOF rig does not occupy, whose input columns of the plant's transition
matrices are exactly zero) are not integrated unless ``all_drives`` is set or the law
uses the actuator pressure; their drive signals read NaN. The plant, sensor and
controller results are identical either way.

Loops. The default is a compiled step loop (:mod:`fd_bringup.batch.kernel`, numba when it
is installed, plain Python otherwise): the road of a block of steps is sampled at once with
:meth:`~fd_road.core.RoadModel.sample_each` (``sample`` bit for bit), and the plant and the
drives advance through the very kernels that :class:`~fd_drive.core.Drive`
(:mod:`fd_drive.core.kernel`: substeps, pad history, coulomb/stribeck law) and
:class:`~fd_plant.core.Plant` (:mod:`fd_plant.core.kernel`: explicit-loop step and output
map) call in the nodes, so a batch run stays bit-identical to the graph. The controller is
compiled too (:mod:`fd_controller.core.kernel`, the signal chain of
:class:`~fd_controller.core.Controller` on arrays, the laws of
:mod:`fd_controller.core.laws` compiled from their own source, bit for bit the Python
controller): with an ideal sensor and a law that reads no plant state (every law but
skyhook, groundhook, spring x friction switching, the thesis chain and the plant velocity
source) one call of
:func:`~fd_bringup.batch.kernel.run_periods` advances the plant, the drives and the
controller over a whole road block (4095 steps, or up to the next progress report);
otherwise the sensor and the extras run in Python and one call of
:func:`~fd_bringup.batch.kernel.run_steps` advances the plant and the drives over the
exchange steps of one controller period (5 at 500 Hz / 100 Hz), after one compiled
controller sample. ``controller='python'`` takes the Python controller once per period
instead (the engine as it was before the controller was compiled; the default without
numba, where the Python controller is the faster). Runs the compiled loop does not cover
take the Python loop, which steps the core objects (the Python controller among them) one
exchange step at a time exactly as the nodes do (same bits): runtime fault events
(``faults``), ``supply='shared'``, the plant's ``rk4`` integrator and unilateral tyre
(``tyre_model``), and pads with velocity memory (``friction_memory`` velocity_sign / both) or
the seven_parameter law; ``simulate(..., fast=False)`` forces it.

Speed (:func:`bench_batch`, one core of the 2-core development machine, 500 Hz exchange,
100 Hz controller, 20 drive substeps per step), 2026-12-17, the machine shared with other jobs
(load average 6-9): with the compiled controller about 280-300x real time for the full car
with four drives and 800-900x for the quarter car, against 110-130x and about 200x with the
Python controller in the same rounds (``batch_speedup_full_car`` 2.2-2.5,
``batch_speedup_quarter_car`` 3.8-4.6; before the fused step below, in alternating runs,
about 220x / 580x and 1.9-2.0 / 2.9-3.0). The fused step: the halves of an exchange step and
the drive kernels that take arrays are inlined into the compiled loops (no per-call
reference counting of array arguments, no 30-odd-argument calls through a tuple), the four
drives' substeps run interleaved, and the plant's products sum four rows at a time (the same
bits throughout). What is left of a full-car run with the compiled controller is nearly all
compiled arithmetic: the road's 200 sine-cosine pairs per step (about 45 % of the run), the
four drives' substeps, the plant, and the per-run set-up (the plant's discretisation) that
both controller options share; the Python controller takes about 25-30 us per period.
"""

from __future__ import annotations

import math
import os
import tempfile
import time
from collections.abc import Callable, Iterable, Mapping
from typing import Any

import numpy as np
import yaml
from fd_common.corners import CORNERS
from fd_common.jit import COMPILED
from fd_common.lockstep import decimation, dt_ns
from fd_common.schema import FdError
from fd_controller.core import Controller, ControllerExtras
from fd_controller.core import kernel as ckernel
from fd_controller.core.params import NEEDS_PRESSURE, needs_state
from fd_controller.params import build_controller
from fd_drive.core import Drive, SharedSupplyDrives
from fd_drive.core import kernel as dkernel
from fd_drive.params import command_current, effective_drive_params
from fd_plant.core import WorkingSpaceSensor, make_plant
from fd_plant.core import kernel as pkernel
from fd_plant.params import (
    apply_initial_state,
    apply_sensor_faults,
    build_model_params,
    build_sensor_params,
    ws_decimation,
)
from fd_road.params import build_road

from fd_bringup.batch import kernel as batch_kernel
from fd_bringup.registry import MODEL_NODES, node_specs
from fd_bringup.scenario import Scenario, flatten, load_scenario, nest

__all__ = [
    'BatchError', 'DRIVE_FQNS', 'plant_model_params', 'sensor_params', 'controller_params',
    'road_model', 'load', 'with_overrides', 'simulate', 'batch_rtf', 'bench_batch',
]

DRIVE_FQNS = tuple(f'/{c}/drive' for c in CORNERS)
_FAULTS = ('fault.ws_bias', 'fault.ws_noise', 'fault.ws_freeze', 'fault.ws_dropout')


class BatchError(FdError):
    """A batch run cannot be set up (unsupported scenario, bad fault schedule, ...)."""


# ------------------------------------------------------------------------------ builders
# The very builders the nodes use (the pure params modules of each package): one
# implementation, so a batch run is the lockstep graph run.
plant_model_params = build_model_params
sensor_params = build_sensor_params
controller_params = build_controller
road_model = build_road
_apply_sensor_faults = apply_sensor_faults


# ------------------------------------------------------------------------------ scenarios
#: node kind -> the rcl key of its every instance (the overrides' shorthand)
KIND_KEYS = {'road': '/road', 'plant': '/plant', 'controller': '/controller',
             'drive': '/**/drive', 'recorder': '/recorder'}


def _sections(overrides: Mapping[str, Mapping[str, Any]] | None) -> dict[str, Any]:
    """Override sections as an rcl parameter file: a node kind (``drive``: every drive) is
    turned into its rcl key (``/**/drive``); other keys are rcl keys already."""
    out: dict[str, Any] = {}
    for key, params in (overrides or {}).items():
        if not isinstance(params, Mapping):
            raise BatchError(f'overrides: section {key!r} is not a mapping')
        out[KIND_KEYS.get(str(key), str(key))] = {'ros__parameters': nest(flatten(dict(params)))}
    return out


def load(name: str, variant: str | None = None,
         overrides: Mapping[str, Mapping[str, Any]] | None = None, *,
         duration: float | None = None, seed: int | None = None) -> Scenario:
    """Load a scenario with parameter overrides, validated like a ``--params`` file.

    Parameters
    ----------
    name : str
        Shipped scenario name or YAML path.
    variant : str, optional
        Scenario variant.
    overrides : mapping, optional
        ``{section: {param: value}}``; a section is a node kind (``road``, ``plant``,
        ``controller``; ``drive`` means all four drives) or an rcl parameter-file key
        (``/rr/drive``, ``/**/drive``, ``/**``). Values may be
        nested (``{'quarter_car': {'zeta': 0.25}}``) or dotted (``'quarter_car.zeta'``).
        Drive parameters are mirrored into the controller's inverse map as
        :func:`~fd_bringup.scenario.load_scenario` does.
    duration, seed : optional
        Override the scenario's ``fdsim`` values.
    """
    if not overrides:
        return load_scenario(name, variant=variant, duration=duration, seed=seed)
    fd, path = tempfile.mkstemp(prefix='fd_overrides_', suffix='.yaml')
    try:
        with os.fdopen(fd, 'w') as fh:
            yaml.safe_dump(_sections(overrides), fh)
        return load_scenario(name, variant=variant, params_file=path, duration=duration,
                             seed=seed)
    finally:
        os.unlink(path)


def with_overrides(scn: Scenario, overrides: Mapping[str, Mapping[str, Any]]) -> Scenario:
    """Re-load ``scn`` (same source file, variant, duration and seed) with more overrides.

    Only works for scenarios loaded from a file without a ``--params`` file of their own.
    """
    return load(scn.source, scn.variant, overrides, duration=scn.duration, seed=scn.seed)


# ------------------------------------------------------------------------------ faults
def _targets(key: str) -> tuple[str, ...]:
    k = key.strip()
    if k in ('drive', '/**/drive'):
        return DRIVE_FQNS
    if k in DRIVE_FQNS:
        return (k,)
    for node in ('plant', 'controller', 'road'):
        if k in (node, '/' + node):
            return ('/' + node,)
    raise BatchError(f'faults: {key!r} names no node (plant, controller, road, drive, '
                     f'{", ".join(DRIVE_FQNS)})')


def _fault_events(faults: Iterable[Any] | None, n_steps: int, dt: float
                  ) -> dict[int, list[tuple[str, dict[str, Any]]]]:
    events: dict[int, list[tuple[str, dict[str, Any]]]] = {}
    for item in faults or ():
        try:
            t, key, changes = item
        except (TypeError, ValueError):
            raise BatchError(f'faults: {item!r} is not (time, node, {{param: value}})') from None
        t = float(t)
        if not (math.isfinite(t) and t >= 0.0):
            raise BatchError(f'faults: time {t!r} must be a finite number >= 0 s')
        k = int(math.ceil(t / dt - 1e-9))
        if k >= n_steps:
            continue
        for fqn in _targets(str(key)):
            events.setdefault(k, []).append((fqn, flatten(dict(changes))))
    return events


def _validated(fqn: str, values: dict[str, Any], changes: dict[str, Any]) -> dict[str, Any]:
    specs = {s.name: s for s in node_specs(MODEL_NODES[fqn])}
    new = dict(values)
    for name, v in changes.items():
        if name not in specs:
            raise BatchError(f'faults: {fqn}: {name}: unknown parameter')
        spec = specs[name]
        if spec.read_only:
            raise BatchError(f'faults: {fqn}: {name}: read-only at runtime')
        new[name] = spec.validate(list(v) if isinstance(v, tuple) else v)
    return new


# ------------------------------------------------------------------------------ engine
def _as_scenario(scn: Scenario | str) -> Scenario:
    return load_scenario(scn) if isinstance(scn, str) else scn


def _check_options(controller: str | None, record_every: int, supply: str) -> str:
    """The controller option resolved (``None``: compiled where numba is installed)."""
    if controller is None:
        controller = 'compiled' if COMPILED else 'python'
    if controller not in ('compiled', 'python'):
        raise BatchError(f'controller: {controller!r} is not compiled or python')
    if record_every < 1:
        raise BatchError(f'record_every: {record_every!r} must be >= 1')
    if supply not in ('per_node', 'shared'):
        raise BatchError(f'supply: {supply!r} is not per_node or shared')
    return controller


class _Run:
    """The cores of one run, built from the scenario's per-node parameter dicts as the nodes
    build them, with the fault-event schedule and the controller sample and drive command as
    the nodes take them. The Python loop's fault events change them (:meth:`apply_events`)."""

    def __init__(self, scn: Scenario, record_every: int,
                 faults: Iterable[Any] | None, duration: float | None,
                 all_drives: bool, supply: str) -> None:
        self.scn = scn
        self.record_every = record_every
        self.supply = supply
        self._rates(duration)
        self.events = _fault_events(faults, self.n_steps, self.step_ns * 1e-9)
        self._plant_and_sensor()
        self._controller_and_drives(all_drives)
        self.dt_plant = 1.0 / float(self.vals_plant['rate'])
        self.dt_drive = [1.0 / float(v['rate']) for v in self.vals_drive]
        self.nan4 = np.full(4, np.nan)
        self.progress_every = max(1, int(0.5 * self.rate))
        self.use_ck = False
        self.ck: tuple[Any, ...] = ()
        self.k_out = self.ones4 = np.empty(0)

    def _rates(self, duration: float | None) -> None:
        # exchange rate, step count, the node parameter dicts and the lockstep rate checks
        scn = self.scn
        rate = self.rate = float(scn.exchange_rate)
        self.step_ns = dt_ns(rate)
        dur = float(scn.duration if duration is None else duration)
        self.n_steps = int(round(dur * rate))
        self.vals_plant = dict(scn.nodes['/plant'])
        self.vals_ctrl = dict(scn.nodes['/controller'])
        self.vals_road = dict(scn.nodes['/road'])
        self.vals_drive = [dict(scn.nodes[f]) for f in DRIVE_FQNS]
        for name, v in (('/plant', self.vals_plant), ('/road', self.vals_road)):
            if decimation(rate, v['rate'], f'{name} rate') != 1:
                raise BatchError(f'{name}: rate {v["rate"]} Hz must equal the exchange rate '
                                 f'{rate} Hz (the lockstep plant needs a sample every step)')
        decim = self.decim = decimation(rate, self.vals_ctrl['rate'], 'controller rate')
        for f, v in zip(DRIVE_FQNS, self.vals_drive):
            if decimation(rate, v['rate'], f'{f} rate') != 1:
                raise BatchError(f'{f}: rate {v["rate"]} Hz must equal the exchange rate')
            if decimation(rate, v['command_rate'], f'{f} command_rate') != decim:
                raise BatchError(f'{f}: command_rate {v["command_rate"]} Hz differs from the '
                                 f'controller rate {self.vals_ctrl["rate"]} Hz (the lockstep '
                                 'graph would wait for commands that never come)')

    def _plant_and_sensor(self) -> None:
        vals_plant = self.vals_plant
        self.road = road_model(self.vals_road)
        plant = self.plant = make_plant(vals_plant['model'], plant_model_params(vals_plant))
        apply_initial_state(plant, vals_plant)    # as PlantNode: initial_body_displacement
        self.sensor = WorkingSpaceSensor(sensor_params(vals_plant), seed=vals_plant['seed'])
        _apply_sensor_faults(self.sensor, vals_plant)
        lm = plant.model
        sl = self.sl = lm.slices
        self.ws_sl, self.wsr_sl, self.ca_sl = (sl['working_space'], sl['working_space_rate'],
                                               sl['corner_acc'])
        self.q_sl, self.qd_sl, self.qdd_sl = sl['q'], sl['q_dot'], sl['q_ddot']
        self.cu = lm.c[sl['unsprung_disp'], :lm.n_q].copy()     # as PlantNode._velocity_maps
        self.du = lm.d[sl['unsprung_disp'], :4].copy()
        ws_decim = self.ws_decim = ws_decimation(vals_plant)
        if self.decim % ws_decim:
            raise BatchError(f'/plant: ws_publish_rate {vals_plant["ws_publish_rate"]:g} Hz '
                             'gives no sample at every controller step')
        self.ideal_sensor = (not self.sensor.params.enabled and not any(
            any(vals_plant[f]) for f in _FAULTS) and not any(
            fqn == '/plant' for evs in self.events.values() for fqn, _ in evs))
        # record the sensor output as it goes (held between readings, as a bag reader fills
        # plant/working_space) unless it is simply the true working space of every step
        self.rec_meas = not self.ideal_sensor or ws_decim > 1

    def _controller_and_drives(self, all_drives: bool) -> None:
        cp, dp = controller_params(self.vals_ctrl)
        self.cp = cp
        self.ctrl = Controller(cp, dp)
        vals_drive = self.vals_drive
        dparams = self.dparams = [effective_drive_params(v) for v in vals_drive]
        fric = self.fric = [bool(v['friction_enabled']) for v in vals_drive]
        self.rated = [p.rated_current for p in dparams]
        self.applied = [-r for r in self.rated]     # the drive nodes start in the vent position
        self.shared: SharedSupplyDrives | None = None
        drives: list[Drive | None]
        if self.supply == 'shared':
            sp = [effective_drive_params(dict(v, supply_mode='per_corner')) for v in vals_drive]
            self.shared = SharedSupplyDrives(sp)
            drives = [None] * 4
            active = [0, 1, 2, 3]
        else:
            plant = self.plant
            if plant.model_name == 'full_car':
                used = [True] * 4
            else:
                used = [j == plant.params.corner for j in range(4)]
            keep_all = all_drives or bool(self.events) or cp.law in NEEDS_PRESSURE
            active = [j for j in range(4) if keep_all or (fric[j] and used[j])]
            drives = [Drive(dparams[j]) if j in active else None for j in range(4)]
        self.drives, self.active, self.act_idx = drives, active, tuple(active)

    # ---- the step loop's choice
    def compile_controller(self, controller: str) -> None:
        """The compiled controller's arrays, if ``controller`` is compiled and supported."""
        self.use_ck = controller == 'compiled' and ckernel.supported(self.ctrl)
        if self.use_ck:
            self.ck = ckernel.arrays(self.ctrl)
            self.k_out = np.zeros((7, 4))
            self.ones4 = np.ones(4)

    def loop(self, fast: bool | None) -> str:
        """``periods`` (compiled loop with the controller inside), ``steps`` (compiled loop,
        one controller sample per period outside) or ``python`` (the core objects)."""
        plant, drives = self.plant, self.drives
        compiled = (fast is not False and self.shared is None and not self.events
                    and plant.params.integrator != 'rk4' and not plant.unilateral
                    and all(drives[j] is not None and drives[j].pad.compiled
                            for j in self.active))
        if fast and not compiled:
            raise BatchError('fast: this run needs the Python step loop (runtime fault events, '
                             "supply='shared', the rk4 integrator, the unilateral tyre, or a "
                             'seven_parameter / velocity_sign pad)')
        if not compiled:
            return 'python'
        if (self.use_ck and self.ideal_sensor
                and not needs_state(self.cp.law, self.cp.signal_chain,
                                    self.cp.velocity_source)):
            return 'periods'
        return 'steps'

    # ---- the controller sample and the drive command, as the nodes take them
    def applied_current(self, j: int, i: float) -> float:
        # as DriveNode._on_command + _exchange
        rated = self.rated
        if not math.isfinite(i):
            i = -rated[j]
        i = max(-rated[j], min(rated[j], i))
        return command_current(self.vals_drive[j], self.dparams[j], i)

    def control(self, t: float, x_meas: Any, valid: Any, extras: Any
                ) -> tuple[list[float], list[float], list[float]]:
        # one controller sample as the controller node takes it: commanded currents, the
        # normal-force demand and the currents the drives apply
        if valid is not None:
            valid = valid & np.isfinite(x_meas)
        out = self.ctrl.update(t, x_meas, valid, extras)
        cur = out.current.tolist()
        return cur, out.fn_demand.tolist(), [self.applied_current(j, cur[j]) for j in range(4)]

    def _ex(self, values: Any) -> np.ndarray:
        return self.nan4 if values is None else np.asarray(values, dtype=float)

    def control_compiled(self, t: float, x_meas: Any, valid: Any, extras: Any
                         ) -> tuple[list[float], list[float], list[float]]:
        # control through the compiled sample (the same bits)
        nan4, k_out = self.nan4, self.k_out
        k_pc, k_cc, k_tp, k_tz, k_fb, k_fa, k_es = self.ck
        x = np.asarray(x_meas, dtype=float)
        ok = self.ones4 if valid is None else (valid & np.isfinite(x)).astype(float)
        if extras is None:
            ckernel.sample(t, x, ok, nan4, nan4, nan4, nan4, nan4, k_pc, k_cc, k_tp, k_tz,
                           k_fb, k_fa, k_es, k_out)
        else:
            ex = self._ex
            ckernel.sample(t, x, ok, ex(extras.pressure), ex(extras.body_acc),
                           ex(extras.body_vel), ex(extras.wheel_vel), ex(extras.ws_rate),
                           k_pc, k_cc, k_tp, k_tz, k_fb, k_fa, k_es, k_out)
        cur = k_out[0].tolist()
        return cur, k_out[1].tolist(), [self.applied_current(j, cur[j]) for j in range(4)]

    def extras(self, cpar: Any, y: np.ndarray, wsr: np.ndarray, held: np.ndarray,
               pa: Any) -> ControllerExtras | None:
        # as the controller node fills them (plant/state of step k, drive_state of k-1)
        law = cpar.law
        state = needs_state(law, cpar.signal_chain, cpar.velocity_source)
        if not state and law not in NEEDS_PRESSURE:
            return None
        kw: dict[str, Any] = {}
        if law in NEEDS_PRESSURE:
            kw['pressure'] = self.nan4.copy() if pa is None else np.array(pa)
        if state:
            uv = self.cu @ y[self.qd_sl] + self.du @ held
            kw['body_acc'] = y[self.ca_sl].copy()
            kw['body_vel'] = uv + wsr
            kw['wheel_vel'] = uv
            kw['ws_rate'] = np.array(wsr)
        return ControllerExtras(**kw)

    # ---- runtime fault events (Python loop)
    def apply_events(self, evs: list[tuple[str, dict[str, Any]]], applied: list[float],
                     cur_cmd: list[float]) -> None:
        """Apply one step's parameter changes as the nodes apply a runtime ``ros2 param
        set``; ``applied`` (the drives' currents) is updated in place."""
        for fqn, changes in evs:
            if fqn == '/plant':
                self.vals_plant = vals_plant = _validated(fqn, self.vals_plant, changes)
                if any(n.startswith('sensor.') for n in changes):
                    self.sensor = WorkingSpaceSensor(sensor_params(vals_plant),
                                                     seed=vals_plant['seed'])
                _apply_sensor_faults(self.sensor, vals_plant)
                if any(n.startswith(vals_plant['model'] + '.') for n in changes):
                    raise BatchError('faults: runtime changes of the plant model are not '
                                     'supported by the batch engine')
            elif fqn == '/controller':
                self.vals_ctrl = _validated(fqn, self.vals_ctrl, changes)
                cp, dp = controller_params(self.vals_ctrl)
                self.cp = cp
                if any(n.startswith('drive.') for n in changes):
                    old = self.ctrl
                    self.ctrl = Controller(cp, dp)
                    self.ctrl._est = old._est   # as the controller node: bumpless
                else:
                    self.ctrl.set_params(cp)
            elif fqn == '/road':
                self.vals_road = _validated(fqn, self.vals_road, changes)
                self.road = road_model(self.vals_road)
            else:
                j = DRIVE_FQNS.index(fqn)
                self.vals_drive[j] = _validated(fqn, self.vals_drive[j], changes)
                new = effective_drive_params(self.vals_drive[j])
                if new != self.dparams[j]:
                    self.dparams[j] = new
                    self.rated[j] = new.rated_current
                    if self.drives[j] is not None:
                        self.drives[j].set_params(new)
                    elif self.shared is not None:
                        raise BatchError('faults: drive parameter changes are not '
                                         'supported with supply=shared')
                applied[j] = self.applied_current(j, cur_cmd[j])


class _Record:
    """Recording buffers; row ``i`` is exchange step ``k = i * record_every``."""

    def __init__(self, n_steps: int, record_every: int, ny: int) -> None:
        n_rec = self.n = (n_steps + record_every - 1) // record_every
        self.y = np.empty((n_rec, ny))           # plant output vector
        # the (n_rec, 4) signals are the planes of one block, which the compiled loops take
        # as one argument (batch_kernel.RS_SIGNALS: the signals in order, the last the road
        # rate of step k-1)
        self.block = np.full((batch_kernel.N_RS, n_rec, 4), np.nan)
        planes = dict(zip(batch_kernel.RS_SIGNALS, self.block))
        self.held = planes.pop('held')
        sig = self.signals = planes
        self.road, self.road_rate = sig['road'], sig['road_rate']
        self.fd, self.fn, self.cur = sig['friction_force'], sig['normal_force'], sig['current']
        self.dem, self.pa = sig['fn_demand'], sig['actuator_pressure']
        self.ps, self.pw = sig['supply_pressure'], sig['hydraulic_power']
        self.meas = sig['working_space_measured']

    def finish(self, run: _Run) -> None:
        """Fill what the loops leave: zero force from ignored drives, the ideal sensor."""
        for j in range(4):
            if j not in run.act_idx and run.shared is None:
                self.fd[:, j] = 0.0   # the plant saw no force from a drive it ignores / disabled
        if not run.rec_meas:
            self.meas[:] = self.y[:, run.ws_sl]


# ------------------------------------------------------------------------------ step loops
class _Compiled:
    """State of the compiled step loop (:mod:`fd_bringup.batch.kernel`): the plant's kernel
    buffers, the drives' kernel arrays and pad histories, the held commands, the road block."""

    def __init__(self, run: _Run) -> None:
        drives, active, decim = run.drives, run.active, run.decim
        self.f_pl, self.cd_pl, self.v_pl, self.tmp_pl, self.sub_pl = \
            run.plant.kernel_buffers(run.dt_plant)
        self.y = np.empty(self.cd_pl.shape[0])
        self.ws0, self.wsr0 = run.ws_sl.start, run.wsr_sl.start
        st = self.st = np.zeros((4, dkernel.N_STATE))
        kc = self.kc = np.zeros((4, len(dkernel.constants(run.dparams[0]))))
        sp = self.sp = np.zeros((4, 4))
        fp = self.fp = np.zeros((4, dkernel.N_FRICTION))
        dv = self.dv = np.zeros((4, batch_kernel.N_DV))   # the per-drive values (DV_*)
        nsub = self.nsub = np.ones(4, dtype=np.int64)
        cap = max([drives[j].pad.history_buffers()[0].shape[0] for j in active] + [2])
        ht = self.ht = np.zeros((4, cap))
        hv = self.hv = np.zeros((4, cap))
        hidx = self.hidx = np.zeros((4, 2), dtype=np.int64)
        for j in active:
            d = drives[j]
            st[j], kc[j] = d.kernel_arrays()
            b_t, b_v, b_i, fp[j] = d.pad.history_buffers()
            ht[j, :b_t.shape[0]], hv[j, :b_v.shape[0]], hidx[j] = b_t, b_v, b_i
            nsub[j], dv[j, batch_kernel.DV_H] = Drive.substep_count(d.p, run.dt_drive[j])
            sp[j] = d.spool_coefficients(dv[j, batch_kernel.DV_H])
            dv[j, batch_kernel.DV_KZ] = d.p.kz
            dv[j, batch_kernel.DV_TAU] = d.p.tau_l
            dv[j, batch_kernel.DV_QP] = d.p.pump_flow
        for j in range(4):
            dv[j, batch_kernel.DV_FRIC] = 1.0 if run.fric[j] else 0.0
            dv[j, batch_kernel.DV_RATED] = run.rated[j]
            dv[j, batch_kernel.DV_STUCK] = 1.0 if run.vals_drive[j].get('fault.stuck', False) \
                else 0.0
            dv[j, batch_kernel.DV_STUCK_I] = command_current(run.vals_drive[j], run.dparams[j],
                                                             0.0)
        self.act = np.array(run.act_idx, dtype=np.int64)
        self.cur_a = np.array(run.applied, dtype=float)
        self.dem_a = np.zeros(4)
        self.held = np.zeros(4)
        self.fd_buf = np.zeros(4)
        self.ws_steps = np.empty((decim, 4))
        self.all_four = len(active) == 4
        self.block = decim * max(1, 4096 // decim)
        self.road_k0 = self.road_end = 0
        self.z_blk = self.zd_blk = np.empty((0, 4))

    def road_block(self, run: _Run, k: int) -> None:
        """Sample the road of the next block of steps from step ``k`` at once."""
        self.road_k0, self.road_end = k, min(run.n_steps, k + self.block)
        self.z_blk, self.zd_blk = run.road.sample_each(
            (np.arange(self.road_k0, self.road_end, dtype=np.int64) * run.step_ns) * 1e-9)

    def grow_history(self) -> None:
        """A pad history is full: grow them all."""
        wide = 2 * self.ht.shape[1] + int(self.nsub.max())
        self.ht = np.hstack((self.ht, np.zeros((4, wide - self.ht.shape[1]))))
        self.hv = np.hstack((self.hv, np.zeros((4, wide - self.hv.shape[1]))))


def _report(progress: Callable[[float], None] | None, run: _Run, k0: int, k1: int) -> None:
    # progress of the exchange steps k0 .. k1-1 (about every 0.5 s of simulated time)
    if progress is not None:
        for kk in range(k0, k1):
            if kk % run.progress_every == 0:
                progress(kk / run.n_steps)


def _loop_periods(run: _Run, rec: _Record, s: _Compiled,
                  progress: Callable[[float], None] | None) -> None:
    """Compiled loop with the controller: one call of :func:`batch_kernel.run_periods` per
    road block (per progress report), many controller periods each."""
    n_steps = run.n_steps
    x_last = np.zeros(4)
    press = np.zeros(4)
    k_pc, k_cc, k_tp, k_tz, k_fb, k_fa, k_es = run.ck
    k = 0
    while k < n_steps:
        if k >= s.road_end:
            s.road_block(run, k)
        k_start = k
        k_end = s.road_end
        if progress is not None:
            k_end = min(k_end, (k // run.progress_every + 1) * run.progress_every)
        k = batch_kernel.run_periods(
            k, k_end, run.record_every, run.step_ns, run.decim, run.ws_decim, s.all_four,
            s.f_pl, s.cd_pl, s.v_pl, s.tmp_pl, s.y, s.sub_pl, s.wsr0, s.ws0,
            s.z_blk, s.zd_blk, s.road_k0, s.act, s.st, s.kc, s.sp, s.nsub, s.ht, s.hv,
            s.hidx, s.fp, s.dv, s.cur_a, s.dem_a, s.held, s.fd_buf, x_last, run.rec_meas,
            run.ones4, run.nan4, k_pc, k_cc, k_tp, k_tz, k_fb, k_fa, k_es, run.k_out,
            rec.y, rec.block, press)
        if k < k_end:
            s.grow_history()
        run.plant.time = batch_kernel.clock(run.plant.time, run.dt_plant, k - k_start)
        _report(progress, run, k_start, k)


def _loop_steps(run: _Run, rec: _Record, s: _Compiled,
                progress: Callable[[float], None] | None) -> None:
    """Compiled loop: one call of :func:`batch_kernel.run_steps` per controller period, after
    the sensor, the extras and one controller sample in Python (compiled or not)."""
    control = run.control_compiled if run.use_ck else run.control
    plant, sensor, ideal_sensor, rec_meas = run.plant, run.sensor, run.ideal_sensor, run.rec_meas
    n_steps, decim, ws_decim, record_every = run.n_steps, run.decim, run.ws_decim, run.record_every
    dt_plant, y, ws_steps, r_meas = run.dt_plant, s.y, s.ws_steps, rec.meas
    k = 0
    while k < n_steps:
        if k >= s.road_end:
            s.road_block(run, k)
        k0, k1 = k, min(k + decim, n_steps)
        pkernel.matvec(s.cd_pl, s.v_pl, y)        # plant outputs of step k0
        ws = y[run.ws_sl]
        if k0 % ws_decim == 0:                    # always: ws_decim divides decim
            if ideal_sensor:
                x_meas, valid = ws.copy(), None
            else:
                x_meas, valid = sensor.measure(plant.time, ws)
        if rec_meas and k0 % record_every == 0:
            r_meas[k0 // record_every] = x_meas
        x_last = x_meas
        if k0 % decim == 0:
            t = k0 * run.step_ns * 1e-9
            extras = run.extras(run.ctrl.params, y, y[run.wsr_sl], s.held,
                                None if k0 == 0 or not s.all_four else s.st[:, 1])
            _, fn_dem, applied = control(t, x_meas, valid, extras)
            s.cur_a[:] = applied
            s.dem_a[:] = fn_dem
        while k < k1:
            k = batch_kernel.run_steps(
                k, k1, record_every, s.f_pl, s.cd_pl, s.v_pl, s.tmp_pl, y, s.sub_pl, s.wsr0,
                s.z_blk, s.zd_blk, s.road_k0, s.act, s.st, s.kc, s.sp, s.nsub, s.ht, s.hv,
                s.hidx, s.fp, s.dv, s.cur_a, s.dem_a, s.held, s.fd_buf, rec.y, rec.block,
                ws_steps, s.ws0)
            if k < k1:
                s.grow_history()
        for m in range(1, k1 - k0):               # the plant's clock, and the sensor
            plant.time += dt_plant
            if (k0 + m) % ws_decim == 0:          # read when the plant node publishes
                if ideal_sensor:
                    x_last = ws_steps[m].copy()
                else:
                    x_last, _ = sensor.measure(plant.time, ws_steps[m])
            if rec_meas and (k0 + m) % record_every == 0:
                r_meas[(k0 + m) // record_every] = x_last
        plant.time += dt_plant
        _report(progress, run, k0, k1)


def _loop_python(run: _Run, rec: _Record, progress: Callable[[float], None] | None) -> None:
    """Python loop: the cores stepped one exchange step at a time, as the nodes step them
    (the runtime fault events applied before their step)."""
    plant, drives, shared, fric, events = run.plant, run.drives, run.shared, run.fric, run.events
    ws_sl, wsr_sl, act_idx = run.ws_sl, run.wsr_sl, run.act_idx
    n_steps, step_ns, decim, ws_decim = run.n_steps, run.step_ns, run.decim, run.ws_decim
    record_every, ideal_sensor, rec_meas = run.record_every, run.ideal_sensor, run.rec_meas
    dt_plant, dt_drive, progress_every = run.dt_plant, run.dt_drive, run.progress_every
    rec_y, rec_held, r_road, r_road_rate = rec.y, rec.held, rec.road, rec.road_rate
    r_fd, r_fn, r_cur, r_dem = rec.fd, rec.fn, rec.cur, rec.dem
    r_pa, r_ps, r_pw, r_meas = rec.pa, rec.ps, rec.pw, rec.meas
    out_vec = plant.output_vector
    pstep = plant.step
    sample = run.road.sample
    sensor = run.sensor
    fd_arr = np.zeros(4)
    road_dot_prev = np.zeros(4)
    applied = run.applied
    cur_cmd = [0.0] * 4
    fn_dem = [0.0] * 4
    fd = [0.0] * 4
    fn = [0.0] * 4
    pa_prev = None
    outs = [d.output if d is not None else None for d in drives]
    advs = [d.advance if d is not None else None for d in drives]
    i_rec = 0
    for k in range(n_steps):
        if k in events:
            run.apply_events(events[k], applied, cur_cmd)
            sample, sensor = run.road.sample, run.sensor
        t = k * step_ns * 1e-9
        z0, zd = sample(t)
        y = out_vec()
        ws = y[ws_sl]
        wsr = y[wsr_sl]
        if k % ws_decim == 0:       # the sensor is read when the plant node publishes
            if ideal_sensor:
                x_meas = ws.copy()
                valid = None
            else:
                x_meas, valid = sensor.measure(plant.time, ws)
        wsl = ws.tolist()
        wsrl = wsr.tolist()
        if k % decim == 0:
            extras = run.extras(run.ctrl.params, y, wsr, road_dot_prev, pa_prev)
            cur_cmd, fn_dem, applied = run.control(t, x_meas, valid, extras)
        if shared is not None:
            f_l, n_l = shared.output(wsl, wsrl)
            for j in range(4):
                fd[j] = f_l[j] if fric[j] else 0.0
                fn[j] = n_l[j]
            shared.advance(applied, wsrl, dt_drive[0])
            pa_prev = [v.pa for v in shared.valves]
        else:
            for j in act_idx:
                f_j, fn[j] = outs[j](wsl[j], wsrl[j])
                fd[j] = f_j if fric[j] else 0.0
                advs[j](applied[j], wsrl[j], dt_drive[j])
            if drives[0] is not None and drives[1] is not None and \
                    drives[2] is not None and drives[3] is not None:
                pa_prev = [drives[0].pa, drives[1].pa, drives[2].pa, drives[3].pa]
        if k % record_every == 0:
            rec_y[i_rec] = y
            r_road[i_rec] = z0
            r_road_rate[i_rec] = zd
            rec_held[i_rec] = road_dot_prev
            r_cur[i_rec] = applied
            r_dem[i_rec] = fn_dem
            if rec_meas:
                r_meas[i_rec] = x_meas
            if shared is not None:
                r_fd[i_rec] = fd
                r_fn[i_rec] = fn
                pw = shared.sp.pump_flow * shared.ps / 4.0
                for j in range(4):
                    r_pa[i_rec, j] = shared.valves[j].pa
                    r_ps[i_rec, j] = shared.ps
                    r_pw[i_rec, j] = pw
            else:
                for j in act_idx:
                    d = drives[j]
                    r_fd[i_rec, j] = fd[j]
                    r_fn[i_rec, j] = fn[j]
                    r_pa[i_rec, j] = d.pa
                    r_ps[i_rec, j] = d.ps
                    r_pw[i_rec, j] = d.p.pump_flow * d.ps
            i_rec += 1
        fd_arr[0], fd_arr[1], fd_arr[2], fd_arr[3] = fd
        pstep(z0, zd, fd_arr, dt_plant)
        road_dot_prev = zd
        if progress is not None and k % progress_every == 0:
            progress(k / n_steps)


# ------------------------------------------------------------------------------ run dict
def _run_dict(run: _Run, rec: _Record, loop: str, wall: float) -> dict[str, Any]:
    """The run dict (module docstring) from the recording and the cores after the run."""
    sl, ws_sl, wsr_sl, rec_y = run.sl, run.ws_sl, run.wsr_sl, rec.y
    steps = np.arange(rec.n, dtype=np.int64) * run.record_every
    # road rate the plant held when it published step k: that of step k-1 (0 at k = 0)
    uv = rec_y[:, run.qd_sl] @ run.cu.T + rec.held @ run.du.T
    out: dict[str, Any] = {
        't': steps * (run.step_ns * 1e-9),
        'step': steps,
        'pitch_acc': rec_y[:, sl['pitch_acc'].start].copy(),
        'roll_acc': rec_y[:, sl['roll_acc'].start].copy(),
        'unsprung_vel': uv,
        'corner_vel': uv + rec_y[:, wsr_sl],
        'cg_acc': rec_y[:, sl['cg_acc'].start].copy(),
        'cg_disp': rec_y[:, sl['cg_disp'].start].copy(),
        'pitch': rec_y[:, sl['pitch'].start].copy(),
        'roll': rec_y[:, sl['roll'].start].copy(),
        'working_space': rec_y[:, ws_sl].copy(),
        'working_space_rate': rec_y[:, wsr_sl].copy(),
        'corner_acc': rec_y[:, run.ca_sl].copy(),
        'unsprung_disp': rec_y[:, sl['unsprung_disp']].copy(),
        'tyre_force': rec_y[:, sl['tyre_force']].copy(),
        'q': rec_y[:, run.q_sl].copy(),
        'q_ddot': rec_y[:, run.qdd_sl].copy(),
    }
    out.update(rec.signals)
    out['meta'] = _meta(run, loop, wall)
    return out


def _meta(run: _Run, loop: str, wall: float) -> dict[str, Any]:
    plant, ctrl, scn, rate, n_steps = run.plant, run.ctrl, run.scn, run.rate, run.n_steps
    ks: Any
    if plant.model_name == 'full_car':
        ks = list(ctrl.params.k_corner)
    else:
        ks = float(ctrl.params.ks)
    return {
        'scenario': scn.name, 'variant': scn.variant, 'model': plant.model_name,
        'law': ctrl.params.law, 'exchange_rate': rate,
        'controller_rate': run.vals_ctrl['rate'],
        'duration': n_steps / rate, 'steps': n_steps, 'record_every': run.record_every,
        'wall_time': wall, 'rtf': (n_steps / rate) / wall if wall > 0 else math.inf,
        'drives_integrated': [CORNERS[j] for j in run.act_idx], 'supply': run.supply,
        'friction_enabled': run.fric, 'ks': ks, 'engine': 'batch',
        'loop': 'python' if loop == 'python' else 'compiled',
        'mu': [p.mu for p in run.dparams],
        # static tyre loads [N] (None: no tyre) for the lift-off count of the metrics
        'static_tyre_load': [float(w) if math.isfinite(w) else None
                             for w in plant.static_tyre_load],
        'tyre_model': str(getattr(plant.params, 'tyre_model', 'linear')),
        'liftoff_steps': plant.liftoff_steps.tolist(),
    }


# ------------------------------------------------------------------------------ simulate
def simulate(scn: Scenario | str, *, record_every: int = 1,
             faults: Iterable[tuple[float, str, Mapping[str, Any]]] | None = None,
             duration: float | None = None, all_drives: bool = False,
             supply: str = 'per_node',
             progress: Callable[[float], None] | None = None,
             fast: bool | None = None, controller: str | None = None) -> dict[str, Any]:
    """Run one scenario in the batch engine (see the module docstring for the scheme).

    Parameters
    ----------
    scn : Scenario or str
        Resolved scenario (or a shipped scenario name, default variant).
    record_every : int
        Record every N-th exchange step.
    faults : iterable of (t [s], node, {param: value}), optional
        Runtime parameter changes applied before the first step with ``t_k >= t``, as the
        nodes apply a runtime ``ros2 param set`` (sensor faults, drive faults and
        parameters, controller law and gains). A graph applies such changes at a wall-clock
        moment, so only the batch run is exactly repeatable.
    duration : float, optional
        Simulated time [s] (default ``scn.duration``); the run has
        ``round(duration * exchange_rate)`` steps.
    all_drives : bool
        Integrate every drive, also those that cannot influence the plant.
    supply : {'per_node', 'shared'}
        ``per_node``: one supply per drive node, as the graph (``supply_mode`` of each
        drive). ``shared``: the four valves on one pump (``SharedSupplyDrives``, the §7.2
        circuit; the graph has no such mode, so this is not comparable with a graph run).
    progress : callable, optional
        Called with the fraction done about every 0.5 s of simulated time.
    fast : bool, optional
        Step loop: None (default) the compiled loop (:mod:`fd_bringup.batch.kernel`) where it
        applies, else the Python loop; True requires the compiled loop (:class:`BatchError`
        where it does not apply); False forces the Python loop. Both give the same bits.
    controller : {None, 'compiled', 'python'}, optional
        Controller of the compiled loop: ``compiled`` (the default None where numba is
        installed) the compiled sample (:mod:`fd_controller.core.kernel`), inside the
        compiled loop over many controller periods (:func:`~fd_bringup.batch.kernel.
        run_periods`) when the sensor is ideal and the law reads no plant state, else one
        compiled call per period; ``python`` the Python :class:`~fd_controller.core.
        Controller` once per period (the default without numba). The Python loop always
        steps the Python controller. All give the same bits.

    Returns
    -------
    dict
        The run dict (module docstring).
    """
    scn = _as_scenario(scn)
    controller = _check_options(controller, record_every, supply)
    run = _Run(scn, record_every, faults, duration, all_drives, supply)
    rec = _Record(run.n_steps, record_every, run.plant.model.c.shape[0])
    t_wall = time.perf_counter()
    run.compile_controller(controller)
    loop = run.loop(fast)
    if loop == 'python':
        _loop_python(run, rec, progress)
    else:
        state = _Compiled(run)
        if loop == 'periods':
            _loop_periods(run, rec, state, progress)
        else:
            _loop_steps(run, rec, state, progress)
    wall = time.perf_counter() - t_wall
    rec.finish(run)
    return _run_dict(run, rec, loop, wall)


# ------------------------------------------------------------------------------ benchmark
_BENCH = {'full_car': ('full_car_random_50', None), 'quarter_car': ('quarter_car_random_50',
                                                                     None),
          'one_dof': ('quarter_car_random_50', None)}


def _bench_scenario(model: str, seconds: float) -> Scenario:
    if model not in _BENCH:
        raise BatchError(f'model: {model!r} is not one of {", ".join(_BENCH)}')
    name, variant = _BENCH[model]
    if model == 'one_dof':
        return load(name, variant, {'plant': {'model': 'one_dof', 'preset': 'pilot_rig'}},
                    duration=seconds)
    return load(name, variant, duration=seconds)


def batch_rtf(model: str = 'full_car', seconds: float = 2.0, *, repeats: int = 1,
              controller: str | None = None) -> float:
    """Real-time factor of the batch engine for ``model`` (best of ``repeats``).

    ``full_car``: the shipped ``full_car_random_50`` scenario (multivariable law, four
    drives integrated); ``quarter_car``: ``quarter_car_random_50`` (switched state feedback,
    one drive integrated: the three other corners cannot act on a quarter car); ``one_dof``:
    the same with the pilot-rig plant. Only the stepping loop is timed. ``controller`` as in
    :func:`simulate`.
    """
    scn = _bench_scenario(model, seconds)
    best = 0.0
    for _ in range(max(1, repeats)):
        run = simulate(scn, controller=controller)
        best = max(best, float(run['meta']['rtf']))
    return best


def bench_batch(seconds: float = 8.0, repeats: int = 5) -> dict[str, Any]:
    """Benchmark figures for ``fdsim bench``: real-time factors on one core.

    Each model runs ``repeats`` rounds after a short warm-up run (numba's compilation or
    cache load is not timed); a round is the same run twice back to back, with the compiled
    controller (the default) and with the Python controller (``controller='python'``, the
    engine as it was before the controller was compiled).

    Returns
    -------
    dict
        ``batch_rtf_<model>`` (best round, compiled controller) and its ``_rounds``;
        ``batch_rtf_<model>_python_controller`` (best round) and its ``_rounds``;
        ``batch_speedup_<model>``: the median over the rounds of the compiled run's real-time
        factor over the Python-controller run's, and its ``_rounds``; for ``full_car`` and
        ``quarter_car`` (simulated seconds per wall-clock second, exchange rate 500 Hz,
        controller 100 Hz, drive substep 1e-4 s).
    """
    out: dict[str, Any] = {}
    for model in ('full_car', 'quarter_car'):
        warm = _bench_scenario(model, 0.1)
        simulate(warm, controller='compiled')
        simulate(warm, controller='python')
        scn = _bench_scenario(model, seconds)
        fast: list[float] = []
        slow: list[float] = []
        for _ in range(max(1, repeats)):
            fast.append(float(simulate(scn, controller='compiled')['meta']['rtf']))
            slow.append(float(simulate(scn, controller='python')['meta']['rtf']))
        ratios = [f / s for f, s in zip(fast, slow)]
        out[f'batch_rtf_{model}'] = max(fast)
        out[f'batch_rtf_{model}_rounds'] = fast
        out[f'batch_rtf_{model}_python_controller'] = max(slow)
        out[f'batch_rtf_{model}_python_controller_rounds'] = slow
        out[f'batch_speedup_{model}'] = float(np.median(ratios))
        out[f'batch_speedup_{model}_rounds'] = ratios
    return out


def rms_summary(run: Mapping[str, Any], t_start: float = 0.0) -> dict[str, float]:
    """RMS values used by the cross-validation (SI units): CG acceleration and displacement,
    pitch, roll, and per corner working space, tyre force (about the mean) and friction
    force, over ``t >= t_start``."""
    t = np.asarray(run['t'])
    m = t >= t_start
    out: dict[str, float] = {}

    def r(x: np.ndarray, remove_mean: bool = False) -> float:
        x = np.asarray(x, dtype=float)[m]
        if remove_mean:
            x = x - x.mean()
        return float(np.sqrt(np.mean(x * x)))

    for key in ('cg_acc', 'cg_disp', 'pitch', 'roll'):
        if run.get(key) is not None:
            out[f'rms_{key}'] = r(run[key])
    for key, rm in (('working_space', False), ('tyre_force', True), ('friction_force', False)):
        arr = run.get(key)
        if arr is None:
            continue
        arr = np.asarray(arr, dtype=float)
        for j, c in enumerate(CORNERS):
            col = arr[:, j]
            if np.all(np.isfinite(col[m])):
                out[f'rms_{key}_{c}'] = r(col, rm)
    return out
