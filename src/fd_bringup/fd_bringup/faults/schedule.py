"""Fault schedules: the fault list of a scenario, parsed and validated before the run.

A scenario lists its faults under ``fdsim.faults`` (or a file given with ``--faults``)::

    fdsim:
      faults:
        - {at: 2.0, node: /plant, set: {fault.ws_freeze: [0, 0, 0, 1]}, duration: 1.0}
        - {at: 3.0, kill: /rr/drive, restart_after: 1.0}
        - {at: 1.0, topic: /rr/valve_current, drop_rate: 0.2, latency: 0.01}

Kinds of fault
--------------
``set``
    parameters of one node through its parameter service (exactly what ``ros2 param set``
    does by hand): working-space sensor dropout, freeze, noise burst and bias (``/plant``
    ``fault.ws_dropout|ws_freeze|ws_noise|ws_bias``, four corners), valve stuck
    (``fault.stuck`` + ``fault.stuck_position``), loss of supply pressure
    (``fault.pump_failure``), air in the oil (``fault.bulk_modulus_factor``), friction change
    (``fault.mu_factor``) on a drive, or any other runtime parameter. ``duration`` restores
    the scenario's values afterwards. Values are validated against the node's schema and its
    runtime read-only set before the run starts.
``kill``
    SIGKILL of one node process (per-node process model), restarted after ``restart_after``
    seconds when given. Realtime only: the lockstep barrier would wait for the dead node.
``topic``
    message ``drop_rate`` (0..1) and added ``latency`` (s) on one graph topic: a
    :mod:`fd_bringup.faults.relay` process sits between the publisher and the subscriber (the
    subscriber is remapped to ``/fault<topic>``; pass-through until ``at``). Realtime and
    per-node only (a dropped sample would stall the lockstep barrier).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml
from fd_common.corners import CORNERS
from fd_common.schema import FdError, ParameterError

from fd_bringup.registry import MODEL_NODES, node_specs
from fd_bringup.scenario import Scenario, _read_yaml, flatten


class FaultError(FdError):
    """A fault schedule is malformed or cannot be applied; one-line message."""


@dataclass
class Fault:
    """One scheduled fault (see the module docstring)."""

    index: int
    at: float
    kind: str                      # set | kill | topic
    target: str                    # node fqn (set, kill) or topic (topic)
    values: dict[str, Any] = field(default_factory=dict)
    duration: float | None = None
    restart_after: float | None = None
    drop_rate: float = 0.0
    latency: float = 0.0
    label: str = ''


#: topic -> (message type, subscriber fqn) of the graph's streams a relay can sit on
def topic_table() -> dict[str, tuple[str, str]]:
    t = {'/plant/working_space': ('fd_msgs/msg/WorkingSpace', '/controller'),
         '/road/profile': ('fd_msgs/msg/RoadProfile', '/plant')}
    for c in CORNERS:
        t[f'/{c}/valve_current'] = ('fd_msgs/msg/ValveCommand', f'/{c}/drive')
        t[f'/{c}/damper_motion'] = ('fd_msgs/msg/DamperMotion', f'/{c}/drive')
        t[f'/{c}/friction_force'] = ('fd_msgs/msg/FrictionForce', '/plant')
    return t


def runtime_read_only(kind: str) -> set[str]:
    """Names a running node of ``kind`` refuses to change (schema + node safety set)."""
    from fd_common.node import FdNode  # noqa: PLC0415 (pure module: node modules import rclpy)
    ro = {s.name for s in node_specs(kind) if s.read_only} | set(FdNode.RUNTIME_READ_ONLY)
    if kind == 'drive':
        from fd_drive.node import RUNTIME_READ_ONLY  # noqa: PLC0415 (pure module: node modules import rclpy)
        ro |= set(RUNTIME_READ_ONLY)
    elif kind == 'controller':
        from fd_controller.node import RUNTIME_READ_ONLY  # noqa: PLC0415 (pure module: node modules import rclpy)
        ro |= set(RUNTIME_READ_ONLY)
    return ro


def _fqn(name: Any, where: str) -> str:
    n = str(name)
    if not n.startswith('/'):
        n = '/' + n
    if n not in MODEL_NODES:
        raise FaultError(f'{where}: node {name!r} is not a node of the graph '
                         f'({", ".join(MODEL_NODES)})')
    return n


def _num(item: dict, key: str, where: str, lo: float, hi: float,
         default: float | None = None) -> float | None:
    if key not in item:
        return default
    v = item[key]
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) \
            or not (lo <= v <= hi):
        raise FaultError(f'{where}: {key}: {v!r} must be a number in [{lo:g}, {hi:g}]')
    return float(v)


def parse_faults(raw: Any, scn: Scenario | None = None, *, mode: str = 'realtime',
                 process_model: str = 'per-node', where: str = 'faults') -> list[Fault]:
    """Validate a fault list (``fdsim.faults``); raises :class:`FaultError` (one line)."""
    if raw is None:
        return []
    if not isinstance(raw, list):
        raise FaultError(f'{where}: expected a list of faults, got {type(raw).__name__}')
    out: list[Fault] = []
    topics = topic_table()
    for i, item in enumerate(raw):
        w = f'{where}[{i}]'
        if not isinstance(item, dict):
            raise FaultError(f'{w}: expected a mapping, got {item!r}')
        kinds = [k for k in ('set', 'kill', 'topic') if k in item]
        if len(kinds) != 1:
            raise FaultError(f'{w}: give exactly one of set, kill, topic (got '
                             f'{", ".join(kinds) or "none"})')
        kind = kinds[0]
        allowed = {'at', 'label', 'duration', kind} | {
            'set': {'node'}, 'kill': {'restart_after'}, 'topic': {'drop_rate', 'latency'}}[kind]
        extra = sorted(set(map(str, item)) - allowed)
        if extra:
            raise FaultError(f'{w}: unknown key(s) {", ".join(extra)} for a {kind} fault')
        at = _num(item, 'at', w, 0.0, 1e6)
        if at is None:
            raise FaultError(f'{w}: at (time of the fault, s) is missing')
        f = Fault(index=i, at=at, kind=kind, target='', label=str(item.get('label', '')),
                  duration=_num(item, 'duration', w, 0.0, 1e6))
        if kind == 'set':
            f.target = _fqn(item.get('node', ''), w)
            vals = item['set']
            if not isinstance(vals, dict) or not vals:
                raise FaultError(f'{w}: set must be a non-empty mapping of parameters')
            fnode = MODEL_NODES[f.target]
            specs = {s.name: s for s in node_specs(fnode)}
            ro = runtime_read_only(fnode)
            for name, v in flatten(vals).items():
                if name not in specs:
                    raise FaultError(f'{w}: {f.target}: {name}: unknown parameter')
                if name in ro:
                    raise FaultError(f'{w}: {f.target}: {name}: read-only at runtime')
                try:
                    f.values[name] = specs[name].validate(v)
                except ParameterError as e:
                    raise FaultError(f'{w}: {f.target}: {e}') from None
        elif kind == 'kill':
            f.target = _fqn(item['kill'], w)
            f.restart_after = _num(item, 'restart_after', w, 0.0, 1e6)
            if mode != 'realtime':
                raise FaultError(f'{w}: kill faults need realtime mode (the lockstep barrier '
                                 'would wait for the killed node forever)')
            if process_model != 'per-node':
                raise FaultError(f'{w}: kill faults need the per-node process model')
        else:
            f.target = str(item['topic'])
            if f.target not in topics:
                raise FaultError(f'{w}: topic {f.target!r} is not a relayable stream '
                                 f'({", ".join(sorted(topics))})')
            f.drop_rate = _num(item, 'drop_rate', w, 0.0, 1.0, 0.0) or 0.0
            f.latency = _num(item, 'latency', w, 0.0, 10.0, 0.0) or 0.0
            if mode != 'realtime' or process_model != 'per-node':
                raise FaultError(f'{w}: topic faults need realtime mode and the per-node '
                                 'process model (a dropped sample stalls the lockstep barrier)')
        if scn is not None and at > scn.duration:
            raise FaultError(f'{w}: at {at:g} s is after the end of the run '
                             f'({scn.duration:g} s)')
        if not f.label:
            f.label = describe_fault(f)
        out.append(f)
    return out


def describe_fault(f: Fault) -> str:
    if f.kind == 'set':
        vals = ', '.join(f'{k}={list(v) if isinstance(v, tuple) else v}'
                         for k, v in f.values.items())
        return f'{f.target} {vals}'
    if f.kind == 'kill':
        return f'kill {f.target}' + (f', restart after {f.restart_after:g} s'
                                     if f.restart_after is not None else '')
    return f'{f.target} drop {f.drop_rate:g}, latency {f.latency:g} s'


def load_fault_file(path: str | Path) -> Any:
    """The fault list of a YAML file: a list, or a mapping with ``faults`` or
    ``fdsim.faults``."""
    p = Path(path)
    try:
        text = p.read_text()
    except OSError as e:
        raise FaultError(f'{p}: cannot read ({e.strerror})') from None
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError:
        _read_yaml(p)   # raises the scenario loader's one-line message
        raise
    if isinstance(data, dict):
        data = data.get('faults', (data.get('fdsim') or {}).get('faults'))
    return data
