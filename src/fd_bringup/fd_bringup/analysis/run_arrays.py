"""Run arrays of a recorded run: its bag read into the analysis run dict
(:mod:`fd_bringup.analysis.report`), and the run metadata normalised for reports (plant loads,
damping and spring rates from the recorded parameters).

The only module of the analysis that reads bags (through :mod:`fd_bringup.bag.reader`,
rosbags only: no rclpy).
"""

from __future__ import annotations

import math
import os
from typing import Any

import numpy as np
from fd_common.corners import CORNERS
from fd_plant.core import static_tyre_loads
from fd_plant.params import build_model_params

from fd_bringup.bag.layout import BagError
from fd_bringup.bag.reader import decode, iterate, read_run_metadata, resolve, topic_counts

_STATE_SCALARS = ('cg_acc', 'cg_disp', 'pitch', 'roll', 'pitch_acc', 'roll_acc')
_STATE_CORNERS = ('working_space', 'working_space_rate', 'tyre_force', 'corner_acc', 'road',
                  'unsprung_disp', 'corner_vel', 'unsprung_vel')


def _node_params(doc: dict[str, Any]) -> dict[str, dict[str, Any]]:
    nodes = doc.get('nodes') or {}
    out = {}
    for fqn, spec in nodes.items():
        if isinstance(spec, dict):
            out[fqn] = dict(spec.get('params', spec))
    if not out:
        scn = doc.get('scenario')
        if isinstance(scn, dict) and isinstance(scn.get('nodes'), dict):
            out = {k: dict(v) for k, v in scn['nodes'].items()}
    return out


def spring_rates(plant: dict[str, Any]) -> float | list[float] | None:
    """Corner spring rates [N/m] from the plant parameters (None if unknown)."""
    model = plant.get('model')
    try:
        if model == 'full_car':
            k1, k2 = float(plant['full_car.k1']), float(plant['full_car.k2'])
            return [k1, k1, k2, k2]
        if model == 'quarter_car':
            return float(plant['quarter_car.ks'])
        if model == 'one_dof':
            return float(plant['one_dof.k'])
    except (KeyError, TypeError, ValueError):
        return None
    return None


def plant_loads_and_damping(plant: dict[str, Any]) -> dict[str, Any]:
    """From the plant's recorded parameters: the static tyre load of each corner [N] (None
    where there is no tyre) and the viscous damping rate of each corner [N*s/m] (the
    passive damper, or the residual damping beside a friction damper); ``{}`` when the
    parameters do not build a plant model."""
    model = plant.get('model')
    if model not in ('full_car', 'quarter_car', 'one_dof'):
        return {}
    try:
        p = build_model_params({'preset': '', **plant})   # what the plant node built
    except Exception:   # parameters of another version: no loads, the report says less
        return {}
    out: dict[str, Any] = {'static_tyre_load': [float(w) if math.isfinite(w) else None
                                                for w in static_tyre_loads(p)]}
    if model == 'full_car':
        out['c_viscous'] = [float(c) for c in p.c_corner]
    elif model == 'quarter_car':
        out['c_viscous'] = float(p.c)
    return out


def run_meta(doc: dict[str, Any], path: str | os.PathLike | None = None) -> dict[str, Any]:
    """Normalised run metadata for reports: scenario, variant, seed, mode, git_rev, params."""
    scn = doc.get('scenario')
    meta: dict[str, Any] = {}
    if isinstance(scn, dict):
        meta['scenario'] = scn.get('name', '')
        for k in ('variant', 'duration', 'exchange_rate', 'controller_rate'):
            if k in scn:
                meta[k] = scn[k]
        if 'seed' in scn:
            meta['seed'] = scn['seed']
    elif scn is not None:
        meta['scenario'] = str(scn)
    for k in ('seed', 'mode', 'git_rev', 'variant'):
        if doc.get(k) is not None:
            meta[k] = doc[k]
    params = _node_params(doc)
    meta['params'] = params
    plant = params.get('/plant')
    if plant:
        ks = spring_rates(plant)
        if ks is not None:
            meta['ks'] = ks
        meta.setdefault('model', plant.get('model'))
        for k, v in plant_loads_and_damping(plant).items():
            meta.setdefault(k, v)
        meta.setdefault('exchange_rate', plant.get('exchange_rate'))
    ctrl = params.get('/controller')
    if ctrl and 'law' in ctrl:
        meta['law'] = ctrl['law']
    if path is not None:
        meta['bag'] = str(path)
    return meta


def _ffill(a: np.ndarray) -> tuple[np.ndarray, int]:
    """Forward-fill NaN rows of a (N,) or (N,k) array; returns (filled, rows filled)."""
    bad = np.isnan(a) if a.ndim == 1 else np.all(np.isnan(a), axis=1)
    if not bad.any():
        return a, 0
    idx = np.where(~bad, np.arange(a.shape[0]), 0)
    np.maximum.accumulate(idx, out=idx)
    out = a[idx]
    first = np.argmax(~bad) if (~bad).any() else a.shape[0]
    out[:first] = np.nan
    return out, int(bad.sum())


def load_run_arrays(path: str | os.PathLike) -> dict[str, Any]:
    """Arrays of a recorded run in the analysis run-dict format (:mod:`analysis.report`).

    Rows are the plant states (``/plant/state``) sorted by their exchange-step index
    ``step``; every other topic is aligned on the same ``step`` field (the controller's
    100 Hz commands are held until the next sample; a missing row is held from the previous
    one and counted in ``meta['filled']``).

    Returns
    -------
    dict
        ``t`` (N,) [s] (sim time in lockstep; time since the first state in realtime),
        ``step`` (N,), ``cg_acc`` [m/s^2], ``cg_disp`` [m], ``pitch``, ``roll`` [rad],
        ``pitch_acc``, ``roll_acc`` [rad/s^2]; (N,4) ``working_space`` [m],
        ``working_space_rate`` [m/s], ``tyre_force`` [N], ``corner_acc`` [m/s^2],
        ``road`` [m], ``unsprung_disp`` [m], ``corner_vel``, ``unsprung_vel`` [m/s],
        ``working_space_measured`` [m] (plant/working_space), ``friction_force``,
        ``normal_force`` [N] (<c>/friction_force), ``actuator_pressure``,
        ``supply_pressure`` [Pa], ``hydraulic_power`` [W] (<c>/drive_state), ``current``
        [A], ``fn_demand`` [N] (<c>/valve_current) — corner keys only when recorded —
        and ``meta`` (:func:`run_meta` plus ``topics``: message counts, ``filled``).
    """
    lay = resolve(path)
    counts = topic_counts(path)
    if sum(n for _, n in counts.values()) == 0:
        raise BagError(f'{lay.root}: empty bag (no messages)')
    state_topic = '/plant/state'
    if state_topic not in counts:
        raise BagError(f'{lay.root}: topic {state_topic} not in the bag (topics: '
                       f'{", ".join(sorted(counts)) or "none"})')
    if counts[state_topic][1] == 0:
        raise BagError(f'{lay.root}: topic {state_topic} has no messages')
    doc = read_run_metadata(path)
    meta = run_meta(doc, lay.root)
    meta['topics'] = {t: n for t, (_, n) in sorted(counts.items())}

    corner_topics: dict[str, tuple[str, int]] = {}
    for i, c in enumerate(CORNERS):
        for kind in ('friction_force', 'drive_state', 'valve_current'):
            t = f'/{c}/{kind}'
            if counts.get(t, ('', 0))[1] > 0:
                corner_topics[t] = (kind, i)
    wanted = [state_topic] + list(corner_topics)
    if counts.get('/plant/working_space', ('', 0))[1] > 0:
        wanted.append('/plant/working_space')

    states: dict[int, tuple[int, Any]] = {}
    corner: dict[str, dict[int, Any]] = {t: {} for t in corner_topics}
    measured: dict[int, Any] = {}
    for rec in iterate(path, wanted, require=False):
        m = decode(rec)
        step = int(m.step)
        if rec.topic == state_topic:
            if step not in states:
                st = m.header.stamp
                states[step] = (st.sec * 1_000_000_000 + st.nanosec, m)
        elif rec.topic == '/plant/working_space':
            measured.setdefault(step, m.x)
        else:
            corner[rec.topic].setdefault(step, m)
    steps = np.array(sorted(states), dtype=np.int64)
    stamps = np.array([states[int(k)][0] for k in steps], dtype=np.int64)
    lockstep = meta.get('mode') == 'lockstep' or (stamps.size and stamps[0] < 10**15)
    try:   # lockstep nodes may run a few lookahead steps past the end while stopping: cut
        n_end = int(round(float(meta['duration']) * float(meta['exchange_rate'])))
    except (KeyError, TypeError, ValueError):
        n_end = None
    if lockstep and n_end is not None and steps.size and steps[-1] > n_end:
        cut = steps <= n_end
        steps, stamps = steps[cut], stamps[cut]
    t = (stamps - (0 if lockstep else stamps[0])).astype(float) * 1e-9
    keep = np.concatenate(([True], np.diff(t) > 0)) if t.size else np.zeros(0, bool)
    if not keep.all():
        steps, stamps, t = steps[keep], stamps[keep], t[keep]
    n = steps.size
    rows = {int(k): i for i, k in enumerate(steps)}
    msgs = [states[int(k)][1] for k in steps]
    out: dict[str, Any] = {'t': t, 'step': steps}
    for key in _STATE_SCALARS:
        out[key] = np.array([float(getattr(m, key)) for m in msgs])
    for key in _STATE_CORNERS:
        out[key] = np.array([np.asarray(getattr(m, key), dtype=float) for m in msgs]
                            ).reshape(n, 4)
    filled: dict[str, int] = {}

    def grid(width: int = 4) -> np.ndarray:
        return np.full((n, width), np.nan)

    if measured:
        a = grid()
        for k, x in measured.items():
            if k in rows:
                a[rows[k]] = np.asarray(x, dtype=float)
        out['working_space_measured'], filled['working_space_measured'] = _ffill(a)
    fields = {'friction_force': ('friction_force', 'normal_force'),
              'drive_state': ('actuator_pressure', 'supply_pressure', 'hydraulic_power'),
              'valve_current': ('current', 'fn_demand')}
    src_field = {'fn_demand': 'normal_force_demand'}
    for kind, keys in fields.items():
        if not any(k == kind for k, _ in corner_topics.values()):
            continue
        arrays = {key: grid() for key in keys}
        for topic, (k2, ci) in corner_topics.items():
            if k2 != kind:
                continue
            for step, m in corner[topic].items():
                r = rows.get(step)
                if r is None:
                    continue
                for key in keys:
                    arrays[key][r, ci] = float(getattr(m, src_field.get(key, key)))
        for key in keys:
            a = arrays[key]
            nfill = 0
            for j in range(4):
                col, nf = _ffill(a[:, j])
                a[:, j] = col
                nfill = max(nfill, nf)
            out[key] = a
            if kind != 'valve_current':
                filled[key] = nfill
    meta['filled'] = {k: v for k, v in filled.items() if v}
    meta['samples'] = int(n)
    if n < 2:
        raise BagError(f'{lay.root}: only {n} plant state(s): too short to analyse')
    if not math.isfinite(float(t[-1])):
        raise BagError(f'{lay.root}: bad time stamps in {state_topic}')
    out['meta'] = meta
    return out
