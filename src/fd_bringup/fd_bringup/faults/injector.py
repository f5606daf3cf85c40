"""Fault injection for a running graph: schedule, injector, monitor and the fault report.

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

Timing
------
Realtime: ``at`` is wall time in seconds after the graph is up (every watchdog of the
plant, controller and drives reports fresh inputs on /diagnostics); the run's ``duration``
counts from the same moment. Lockstep: ``at`` is sim time; the injector watches ``/clock``
and sets the parameters when it has passed ``at``, so the injection lands a few exchange
steps late (the report gives the sim time seen just before and after the parameter call).
Step-exact injection would need the master to hold the clock; it is not implemented.

The report
----------
For each fault: when it was injected (the parameter call or the signal), when it was
detected (first WARN/ERROR transition on /diagnostics of a node that watches the faulted
input, or the fault's signature in the streams: a corner flagged invalid, a frozen reading,
a stale corner in ``plant/state``, ...) and when it was made safe (the safe reaction seen in
the streams: zero friction force at a stale corner, zero demand at an invalid corner, the
drives' safe state, zero demand on stale working spaces), and for a restarted node when it
was up again (its first ``/rosout`` record: the start-up of a process, which takes seconds on
a loaded machine) and when it rejoined (its data used again). Faults that no node can detect
(a frozen but valid reading, a bias) are reported as such: "not made safe" is a finding, not
a failure of the injector. Written as ``faults.json`` in the run directory and printed as a
table.
"""

from __future__ import annotations

import copy
import json
import math
import signal
import threading
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import yaml
from fd_common.corners import CORNERS
from fd_common.schema import FdError, ParameterError

from fd_bringup import procs
from fd_bringup.scenario import NODES, Scenario, flatten, node_specs

RELAY_PREFIX = '/fault'


class FaultError(FdError):
    """A fault schedule is malformed or cannot be applied; one-line message."""


# --------------------------------------------------------------------------------------------
# Schedule
# --------------------------------------------------------------------------------------------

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
    from fd_common.node import FdNode
    ro = {s.name for s in node_specs(kind) if s.read_only} | set(FdNode.RUNTIME_READ_ONLY)
    if kind == 'drive':
        from fd_drive.node import RUNTIME_READ_ONLY
        ro |= set(RUNTIME_READ_ONLY)
    elif kind == 'controller':
        from fd_controller.node import RUNTIME_READ_ONLY
        ro |= set(RUNTIME_READ_ONLY)
    return ro


def _fqn(name: Any, where: str) -> str:
    n = str(name)
    if not n.startswith('/'):
        n = '/' + n
    if n not in NODES:
        raise FaultError(f'{where}: node {name!r} is not a node of the graph '
                         f'({", ".join(NODES)})')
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
            fnode = NODES[f.target][0]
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
    from fd_bringup.scenario import _read_yaml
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


# --------------------------------------------------------------------------------------------
# Processes the injector kills and restarts
# --------------------------------------------------------------------------------------------

class ManagedProcess:
    """Stands in for a :class:`~fd_bringup.procs.NodeProcess` in ``run_graph``'s table: a
    planned kill is not a failure of the run, and a restart swaps in a new process."""

    def __init__(self, proc: procs.NodeProcess) -> None:
        self.current = proc
        self.name = proc.name
        self.down = False
        self.restarts = 0
        self._old: list[procs.NodeProcess] = []

    def poll(self) -> int | None:
        return None if self.down else self.current.poll()

    def alive(self) -> bool:
        return not self.down and self.current.alive()

    @property
    def pid(self) -> int | None:
        return self.current.pid

    def signal(self, sig: int) -> None:
        self.current.signal(sig)

    def kill(self) -> None:
        self.down = True
        self.current.signal(signal.SIGKILL)
        self.current.stop(timeout=2.0)
        self._old.append(self.current)

    def restart(self) -> None:
        new = copy.copy(self.current)
        self.restarts += 1
        new.name = f'{self.name}#restart{self.restarts}'
        new.proc = None
        new._log = None
        self.current = new.start(boost=True)   # into a busy graph: see NodeProcess.start
        self.down = False

    def stop(self, timeout: float = 10.0) -> int | None:
        if self.down:
            return None
        return self.current.stop(timeout)

    def log_text(self) -> str:
        return ''.join(p.log_text() for p in self._old + [self.current])

    def last_error(self) -> str:
        return self.current.last_error()


# --------------------------------------------------------------------------------------------
# Monitor: what the graph says and does after each fault
# --------------------------------------------------------------------------------------------

@dataclass
class FaultRecord:
    """What happened to one fault (times in s after t0; sim times in s)."""

    index: int
    label: str
    kind: str
    target: str
    at: float
    injected: float | None = None
    apply_s: float | None = None
    injected_sim: tuple[float, float] | None = None
    result: str = ''
    detected: float | None = None
    detected_by: str = ''
    safe: float | None = None
    safe_by: str = ''
    cleared: float | None = None
    restarted: float | None = None
    up: float | None = None          # the restarted node's first /rosout record (its stamp)
    rejoined: float | None = None
    notes: str = ''

    @property
    def detection_latency(self) -> float | None:
        if self.detected is None or self.injected is None:
            return None
        return self.detected - self.injected

    @property
    def safe_latency(self) -> float | None:
        if self.safe is None or self.injected is None:
            return None
        return self.safe - self.injected

    @property
    def rejoin_latency(self) -> float | None:
        if self.rejoined is None or self.restarted is None:
            return None
        return self.rejoined - self.restarted

    @property
    def startup_latency(self) -> float | None:
        """Restart to the restarted process's first log record: its start-up (interpreter,
        imports, node creation), which depends on the machine's load, not on the graph."""
        if self.up is None or self.restarted is None:
            return None
        return self.up - self.restarted

    @property
    def rejoin_after_up(self) -> float | None:
        """From the restarted node's first log record to its rejoining: discovery and
        matching, the graph's own part of the rejoin."""
        if self.rejoined is None or self.up is None:
            return None
        return self.rejoined - self.up

    def as_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d.update(detection_latency=self.detection_latency, safe_latency=self.safe_latency,
                 rejoin_latency=self.rejoin_latency, startup_latency=self.startup_latency,
                 rejoin_after_up=self.rejoin_after_up)
        return d


Pred = Callable[[str, Any], bool]


@dataclass
class Expect:
    """How a fault shows: a /diagnostics filter and stream predicates."""

    diag: Callable[[str], bool] | None = None
    detect: Pred | None = None
    detect_text: str = ''
    safe: Pred | None = None
    safe_text: str = ''
    rejoin: Pred | None = None
    topics: tuple[str, ...] = ()
    note: str = ''


def _corner_of(fqn: str) -> int | None:
    c = fqn.strip('/').split('/')[0]
    return CORNERS.index(c) if c in CORNERS else None


def _flagged(values: Any) -> list[int]:
    return [i for i, v in enumerate(values) if v >= 0.5]


def expectation(f: Fault, scn: Scenario | None) -> Expect:
    """Detection and safe-state signatures of one fault (see the module docstring)."""
    if f.kind in ('kill', 'topic'):
        if f.kind == 'kill':
            publisher = f.target
        else:
            publisher = {'valve_current': '/controller', 'friction_force': None,
                         'working_space': '/plant', 'damper_motion': '/plant',
                         'profile': '/road'}[f.target.rsplit('/', 1)[-1]]
            if publisher is None:
                publisher = f.target.rsplit('/', 1)[0] + '/drive'
            if f.target.endswith('valve_current'):
                return _drive_stale(_corner_of(f.target), f)
            if f.target.endswith('damper_motion'):
                return Expect(note='no watchdog on damper_motion: the drive holds the last '
                              'motion')
        i = _corner_of(publisher) if publisher else None
        if publisher and publisher.endswith('/drive') and i is not None:
            c = CORNERS[i]
            return _topic_note(f, Expect(
                diag=lambda n, c=c: n.startswith('/plant:') and f'{c}_friction' in n,
                detect=lambda t, m, i=i: t == 'plant/state' and m.friction_stale[i],
                detect_text=f'plant/state friction_stale[{c}]',
                safe=lambda t, m, i=i: (t == 'plant/state' and m.friction_stale[i]
                                        and m.friction_force[i] == 0.0),
                safe_text=f'plant applies 0 N at {c}',
                rejoin=lambda t, m, i=i: t == 'plant/state' and not m.friction_stale[i],
                topics=('plant/state',)))
        if publisher == '/controller':
            return _drive_stale(None, f)
        if publisher == '/plant':
            return _topic_note(f, Expect(
                diag=lambda n: n.startswith('/controller:') and 'working_space' in n,
                detect=lambda t, m: t == 'controller/status' and m.inputs_stale,
                detect_text='controller/status inputs_stale',
                safe=lambda t, m: (t == 'controller/status' and m.inputs_stale
                                   and not any(m.normal_force_demand)),
                safe_text='controller zero demand',
                rejoin=lambda t, m: t == 'controller/status' and not m.inputs_stale,
                topics=('controller/status',)))
        return Expect(note='no watchdog on road/profile: the plant holds the last profile')
    # parameter faults
    v = f.values
    if f.target == '/plant':
        drop = _flagged(v.get('fault.ws_dropout', ()))
        freeze = _flagged(v.get('fault.ws_freeze', ()))
        noise = [(i, s) for i, s in enumerate(v.get('fault.ws_noise', ())) if s > 0]
        bias = [(i, b) for i, b in enumerate(v.get('fault.ws_bias', ())) if b != 0]
        if drop:
            # the signature is in the stream (the corner flagged invalid); the controller's
            # only diagnostic is the staleness of the whole stream, which a dropout is not
            # (a loaded machine can make the stream stale at the same moment)
            return Expect(
                diag=lambda n: False,
                detect=lambda t, m: t == 'plant/working_space' and not all(
                    m.valid[i] for i in drop),
                detect_text='working_space flagged invalid',
                safe=lambda t, m: t == 'controller/status' and all(
                    m.x[i] == 0.0 and m.x_dot[i] == 0.0 and m.normal_force_demand[i] == 0.0
                    for i in drop),
                safe_text='controller zero demand at the dropped corner(s)',
                topics=('plant/working_space', 'controller/status'))
        if freeze or noise or bias:
            return _sensor_signature(freeze, noise, bias)
    i = _corner_of(f.target)
    if f.target.endswith('/drive') and i is not None:
        base = dict(scn.nodes[f.target]) if scn is not None else {}
        topic = f'/{CORNERS[i]}/drive_state'
        if v.get('fault.stuck'):
            pos = float(v.get('fault.stuck_position', base.get('fault.stuck_position', 0.0)))
            u = float(base.get('underlap', 1e-4))
            return Expect(
                diag=lambda n: False,
                detect=lambda t, m: t == topic and abs(m.spool_position - pos * u) < 0.05 * u,
                detect_text='spool at the stuck position',
                note='a stuck valve cannot be made safe by the graph', topics=(topic,))
        if v.get('fault.pump_failure'):
            pc = float(base.get('cracking_pressure', 6e6))
            return Expect(
                diag=lambda n: False,
                detect=lambda t, m: t == topic and m.supply_pressure < 0.5 * pc,
                detect_text='supply pressure below half the cracking pressure',
                note='loss of supply: the pad force falls to the back-pressure level',
                topics=(topic,))
    return Expect(note='parameter change; no detector in the graph for it')


def _topic_note(f: Fault, exp: Expect) -> Expect:
    if f.kind == 'topic' and not exp.note:
        exp.note = ('the subscriber\'s watchdog reacts only to gaps longer than its '
                    'stale_timeout (latency above it, or runs of dropped messages)')
    return exp


def _drive_stale(i: int | None, f: Fault) -> Expect:
    idx = list(range(4)) if i is None else [i]
    names = tuple(f'/{CORNERS[j]}/drive_state' for j in idx)
    seen: dict[str, bool] = {}

    def safe(t: str, m: Any) -> bool:
        if t in names:
            seen[t] = bool(m.safe_state)
        return all(seen.get(n, False) for n in names)

    return _topic_note(f, Expect(
        diag=lambda n: any(n.startswith(f'/{CORNERS[j]}/drive:') and 'command' in n
                           for j in idx),
        detect=lambda t, m: t in names and m.safe_state,
        detect_text='drive_state safe_state',
        safe=safe, safe_text='drive(s) in the safe state (vent current)',
        rejoin=lambda t, m: t in names and not m.safe_state,
        topics=names))


def _sensor_signature(freeze: list[int], noise: list[tuple[int, float]],
                      bias: list[tuple[int, float]]) -> Expect:
    true: dict[int, list[float]] = {}
    frozen = {i: [None, 0, None] for i in freeze}   # last value, run length, true at start

    def detect(t: str, m: Any) -> bool:
        if t == 'plant/state':
            true[int(m.step)] = list(m.working_space)
            if len(true) > 200:
                del true[min(true)]
            return False
        if t != 'plant/working_space':
            return False
        tr = true.get(int(m.step))
        for i, st in frozen.items():
            x = m.x[i]
            if st[0] == x:
                st[1] += 1
            else:
                st[0], st[1], st[2] = x, 0, (tr[i] if tr else None)
            if st[1] >= 25 and tr is not None and st[2] is not None and \
                    abs(tr[i] - st[2]) > 1e-4:
                return True
        if tr is None:
            return False
        for i, s in noise:
            if abs(m.x[i] - tr[i]) > 2.0 * s:
                return True
        for i, b in bias:
            if abs(m.x[i] - tr[i]) > 0.5 * abs(b):
                return True
        return False

    return Expect(diag=lambda n: n.startswith('/controller:'), detect=detect,
                  detect_text='measured vs true working space',
                  note='a valid but wrong reading is not detected by any node: not made safe',
                  topics=('plant/state', 'plant/working_space'))


class Monitor:
    """A probe in a background thread that records /diagnostics and the streams the faults
    need, and decides detection / safe / rejoin times."""

    def __init__(self, domain: int, lockstep: bool, topics: set[str]) -> None:
        from diagnostic_msgs.msg import DiagnosticArray
        from fd_common.node import QOS_CLOCK, stream_qos
        from rcl_interfaces.msg import Log
        from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
        from rosgraph_msgs.msg import Clock

        from fd_bringup.probe import Probe
        from fd_msgs.msg import ControllerStatus, DriveState, VehicleState, WorkingSpace

        types = {'plant/state': VehicleState, 'plant/working_space': WorkingSpace,
                 'controller/status': ControllerStatus}
        types.update({f'/{c}/drive_state': DriveState for c in CORNERS})
        self.lock = threading.Lock()
        self.probe = Probe(domain, name='fd_fault_monitor')
        self.t0: float | None = None
        self.sim: float = 0.0
        self.lockstep = lockstep
        self.diag_level: dict[str, int] = {}
        self.diag_log: list[tuple[float, float, str, int, str]] = []
        self.active: list[tuple[FaultRecord, Expect, dict[str, int]]] = []
        self.rejoining: list[tuple[FaultRecord, Expect]] = []
        self.starting: dict[str, FaultRecord] = {}     # logger name -> restarted record
        n = self.probe.node
        # TRANSIENT_LOCAL like the nodes' rosout writers: the first records of a restarted
        # node, logged before discovery matched it with this reader, still arrive
        n.create_subscription(Log, '/rosout', self._on_log,
                              QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE,
                                         durability=DurabilityPolicy.TRANSIENT_LOCAL))
        n.create_subscription(DiagnosticArray, '/diagnostics', self._on_diag,
                              QoSProfile(depth=200, reliability=ReliabilityPolicy.RELIABLE))
        if lockstep:
            n.create_subscription(Clock, '/clock', self._on_clock, QOS_CLOCK)
        q = stream_qos(lockstep)
        for t in sorted(topics):
            n.create_subscription(types[t], t, lambda m, t=t: self._on_msg(t, m), q)
        self._stop = False
        self._th = threading.Thread(target=self._run, daemon=True, name='fd-fault-monitor')
        self._th.start()

    def _run(self) -> None:
        while not self._stop:
            self.probe.executor.spin_once(timeout_sec=0.05)

    def now(self) -> float:
        """Time base of the report: sim time in lockstep, wall time after t0 in realtime."""
        if self.lockstep:
            return self.sim
        return time.monotonic() - (self.t0 if self.t0 is not None else time.monotonic())

    def _on_clock(self, msg: Any) -> None:
        self.sim = msg.clock.sec + msg.clock.nanosec * 1e-9

    def level(self, name: str) -> int | None:
        return self.diag_level.get(name)

    def _on_diag(self, arr: Any) -> None:
        with self.lock:
            now = self.now()
            for st in arr.status:
                lvl = st.level[0] if isinstance(st.level, bytes) else int(st.level)
                prev = self.diag_level.get(st.name)
                self.diag_level[st.name] = lvl
                if prev != lvl:
                    self.diag_log.append((time.monotonic(), now, st.name, lvl, st.message))
                if lvl == 0 or prev == lvl:
                    continue
                for rec, exp, snap in self.active:
                    if rec.detected is None and exp.diag is not None and exp.diag(st.name) \
                            and snap.get(st.name, 0) == 0 and rec.injected is not None:
                        rec.detected = now
                        rec.detected_by = f'/diagnostics {st.name}: {st.message}'

    def _on_msg(self, topic: str, msg: Any) -> None:
        with self.lock:
            now = self.now()
            for rec, exp, _snap in self.active:
                if rec.injected is None:
                    continue
                if rec.detected is None and exp.detect is not None and exp.detect(topic, msg):
                    rec.detected = now
                    rec.detected_by = exp.detect_text
                if rec.safe is None and exp.safe is not None and exp.safe(topic, msg):
                    rec.safe = now
                    rec.safe_by = exp.safe_text
            for rec, exp in list(self.rejoining):
                if rec.restarted is not None and rec.rejoined is None and exp.rejoin is not None \
                        and exp.rejoin(topic, msg):
                    rec.rejoined = now
                    self.rejoining.remove((rec, exp))

    def _on_log(self, msg: Any) -> None:
        with self.lock:
            rec = self.starting.pop(msg.name, None)
            if rec is None or rec.up is not None:
                return
            now = self.now()
            if not self.lockstep:
                # when the node logged it (its clock is the system clock in realtime), not
                # when this reader was matched with the node's rosout writer and got it
                age = time.time() - (msg.stamp.sec + msg.stamp.nanosec * 1e-9)
                now -= min(max(age, 0.0), now - (rec.restarted or 0.0))
            rec.up = now

    def arm(self, rec: FaultRecord, exp: Expect) -> None:
        with self.lock:
            self.active.append((rec, exp, dict(self.diag_level)))

    def arm_rejoin(self, rec: FaultRecord, exp: Expect) -> None:
        with self.lock:
            if exp.rejoin is not None:
                self.rejoining.append((rec, exp))
            # the logger name of node /rr/drive is rr.drive
            self.starting[rec.target.strip('/').replace('/', '.')] = rec

    def close(self) -> None:
        self._stop = True
        self._th.join(5.0)
        self.probe.close()


# --------------------------------------------------------------------------------------------
# Injector
# --------------------------------------------------------------------------------------------

class FaultInjector:
    """Applies a fault schedule to a graph started by :func:`fd_bringup.graph.run_graph`.

    ``extra_ros_args()`` gives the remaps for the relays; ``on_started`` (the run_graph hook)
    starts the relays, waits until the graph is up, and starts the schedule; ``report()``
    after the run.
    """

    READY_LIMIT_FACTOR = 10.0

    def __init__(self, scn: Scenario, faults: list[Fault], *, mode: str, domain: int,
                 out_dir: Path, log: Callable[[str], None] = print,
                 ready_timeout: float = 60.0) -> None:
        self.scn = scn
        self.faults = faults
        self.mode = mode
        self.domain = domain
        self.out_dir = Path(out_dir)
        self.log = log
        self.ready_timeout = ready_timeout
        self.records = [FaultRecord(index=f.index, label=f.label, kind=f.kind, target=f.target,
                                    at=f.at) for f in faults]
        self.expects = [expectation(f, scn) for f in faults]
        self.relays: dict[str, str] = {}   # topic -> relay node fqn
        for f in faults:
            if f.kind == 'topic' and f.target not in self.relays:
                self.relays[f.target] = '/fault_relay' + f.target.replace('/', '_')
        self.monitor: Monitor | None = None
        self.svc = None
        self._thread: threading.Thread | None = None
        self._stop = threading.Event()
        self.errors: list[str] = []
        self.t_ready: float | None = None

    # graph hooks ------------------------------------------------------------------------
    def extra_ros_args(self) -> dict[str, list[str]]:
        out: dict[str, list[str]] = {}
        table = topic_table()
        for topic in self.relays:
            sub = table[topic][1]
            out.setdefault(sub, []).extend(['-r', f'{topic}:={RELAY_PREFIX}{topic}'])
        return out

    def on_started(self, running: dict[str, Any]) -> None:
        from fd_bringup.probe import Probe
        table = topic_table()
        env = procs.ros_env(self.domain)
        for topic, fqn in self.relays.items():
            msg_type, sub = table[topic]
            st = self.scn.nodes[sub]['stale_timeout']
            name = fqn.strip('/')
            p = procs.NodeProcess(fqn, 'fd_bringup', 'fault_relay', [
                '-r', f'__node:={name}', '-p', f'time_mode:={self.mode}',
                '-p', f'input:={topic}', '-p', f'output:={RELAY_PREFIX}{topic}',
                '-p', f'msg_type:={msg_type}', '-p', f'stale_timeout:={st}',
                '-p', f'seed:={self.scn.seed}'], env=env, log_dir=self.out_dir / 'logs')
            running[fqn] = p.start()
        for f in self.faults:
            if f.kind == 'kill' and not isinstance(running.get(f.target), ManagedProcess):
                if f.target not in running:
                    raise FaultError(f'kill {f.target}: no such process in this run')
                running[f.target] = ManagedProcess(running[f.target])
        topics: set[str] = set()
        for e in self.expects:
            topics.update(e.topics)
        self.monitor = Monitor(self.domain, self.mode == 'lockstep', topics)
        self.svc = Probe(self.domain, name='fd_fault_injector')
        self._wait_ready(running)
        self._thread = threading.Thread(target=self._schedule, args=(running,), daemon=True,
                                        name='fd-fault-schedule')
        self._thread.start()

    def _wait_ready(self, running: dict[str, Any]) -> None:
        """Waits for the graph to carry traffic, bounded by progress: it gives up when the
        processes have used no CPU for ``ready_timeout`` seconds (a hung start-up), and in any
        case after ``READY_LIMIT_FACTOR * ready_timeout`` (nodes that run but never publish),
        so a loaded machine's slow start-up cannot eat the window."""
        mon = self.monitor
        assert mon is not None
        names = [f'/plant: {c}_friction' for c in CORNERS] + ['/controller: working_space'] + \
            [f'/{c}/drive: command' for c in CORNERS]
        t0 = since = time.monotonic()
        cpu_seen = -1.0
        while True:
            for n, p in running.items():
                if p.poll() is not None:
                    raise FaultError(f'node {n} died before the faults started: '
                                     f'{p.last_error()}')
            if self.mode == 'lockstep':
                if mon.sim > 0.0:
                    break
            elif all(mon.level(n) == 0 for n in names):
                break
            now = time.monotonic()
            cpu = sum(c for c in (procs.cpu_seconds(p.pid) for p in running.values()
                                  if getattr(p, 'pid', None) is not None) if c == c)
            if cpu > cpu_seen + 0.02:
                cpu_seen, since = cpu, now
            stalled = now - since > self.ready_timeout
            if stalled or now - t0 > self.READY_LIMIT_FACTOR * self.ready_timeout:
                missing = [n for n in names if mon.level(n) != 0]
                why = (f'no progress (no CPU used) for {self.ready_timeout:g} s' if stalled
                       else f'not up after {self.READY_LIMIT_FACTOR * self.ready_timeout:g} s')
                raise FaultError(f'graph {why} (not fresh: '
                                 f'{", ".join(missing) or "/clock"})')
            time.sleep(0.02)
        mon.t0 = time.monotonic()
        self.t_ready = mon.t0
        self.log(f'faults: graph up, {len(self.faults)} fault(s) scheduled')

    # schedule ---------------------------------------------------------------------------
    def _clock(self) -> float:
        assert self.monitor is not None
        return self.monitor.now()

    def _wait_until(self, t: float) -> bool:
        while not self._stop.is_set():
            if self._clock() >= t:
                return True
            time.sleep(0.002 if self.mode == 'lockstep' else 0.005)
        return False

    def _schedule(self, running: dict[str, Any]) -> None:
        events: list[tuple[float, int, str]] = []
        for k, f in enumerate(self.faults):
            events.append((f.at, k, 'inject'))
            if f.duration is not None and f.kind in ('set', 'topic'):
                events.append((f.at + f.duration, k, 'clear'))
            if f.kind == 'kill' and f.restart_after is not None:
                events.append((f.at + f.restart_after, k, 'restart'))
        events.sort()
        for t, k, what in events:
            if not self._wait_until(t):
                return
            try:
                self._do(k, what, running)
            except Exception as e:  # report, never kill the run
                msg = f'fault {k} ({self.faults[k].label}) {what}: {e}'.splitlines()[0]
                self.errors.append(msg)
                self.records[k].notes = (self.records[k].notes + ' ' + msg).strip()
                self.log('faults: ' + msg)
        # stay alive until the run ends: a restarted node gets SIGTERM when the thread that
        # started it exits (PR_SET_PDEATHSIG follows the parent thread, see procs)
        self._stop.wait()

    def _set(self, fqn: str, values: dict[str, Any]) -> tuple[bool, str]:
        from fd_bringup.probe import set_parameters
        plain = {k: list(v) if isinstance(v, tuple) else v for k, v in values.items()}
        res = set_parameters(self.svc, fqn, plain, atomic=True)
        ok = all(r.successful for r in res)
        return ok, '; '.join(r.reason for r in res if r.reason)

    def _do(self, k: int, what: str, running: dict[str, Any]) -> None:
        f, rec, exp = self.faults[k], self.records[k], self.expects[k]
        mon = self.monitor
        assert mon is not None
        if what == 'inject':
            t_call, sim0 = mon.now(), mon.sim
            if f.kind == 'set':
                mon.arm(rec, exp)
                rec.injected = t_call
                ok, reason = self._set(f.target, f.values)
                rec.result = 'applied' if ok else f'refused: {reason}'
            elif f.kind == 'topic':
                mon.arm(rec, exp)
                rec.injected = t_call
                ok, reason = self._set(self.relays[f.target],
                                       {'drop_rate': f.drop_rate, 'latency': f.latency})
                rec.result = 'applied' if ok else f'refused: {reason}'
            else:
                mon.arm(rec, exp)
                rec.injected = t_call
                running[f.target].kill()
                rec.result = 'killed (SIGKILL)'
            rec.apply_s = mon.now() - t_call
            if self.mode == 'lockstep':
                rec.injected_sim = (sim0, mon.sim)
            if exp.note:
                rec.notes = exp.note
            self.log(f'faults: t={rec.injected:.3f} s {rec.label}: {rec.result}')
        elif what == 'clear':
            if f.kind == 'set':
                base = self.scn.nodes[f.target]
                self._set(f.target, {n: base[n] for n in f.values})
            else:
                self._set(self.relays[f.target], {'drop_rate': 0.0, 'latency': 0.0})
            rec.cleared = mon.now()
            self.log(f'faults: t={rec.cleared:.3f} s cleared {rec.label}')
        elif what == 'restart':
            mon.arm_rejoin(rec, exp)
            rec.restarted = mon.now()
            running[f.target].restart()
            self.log(f'faults: t={rec.restarted:.3f} s restarted {f.target}')

    # end --------------------------------------------------------------------------------
    def close(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(5.0)
        if self.monitor is not None:
            self.monitor.close()
        if self.svc is not None:
            self.svc.close()
            self.svc = None

    def report(self) -> dict[str, Any]:
        mon = self.monitor
        t0 = mon.t0 if mon is not None and mon.t0 is not None else None
        diags = [] if t0 is None else [
            {'t': round(t, 6), 'status': n, 'level': lvl, 'message': m}
            for mono, t, n, lvl, m in mon.diag_log if mono >= t0]
        return {'mode': self.mode, 'scenario': self.scn.name,
                'time_base': ('wall time [s] after the graph was up' if self.mode ==
                              'realtime' else 'sim time [s] (/clock seen by the monitor)'),
                'faults': [r.as_dict() for r in self.records], 'errors': list(self.errors),
                'diagnostics': diags}


def _fmt(v: float | None) -> str:
    return '-' if v is None else f'{v:.3f}'


def report_table(report: dict[str, Any]) -> str:
    """The fault report as a fixed-width table."""
    rows = [f'fault report ({report["scenario"]}, {report["mode"]}; times: '
            f'{report["time_base"]})',
            f'{"#":>2} {"fault":44s} {"injected":>9} {"detected":>9} {"+det":>7} '
            f'{"safe":>9} {"+safe":>7} {"rejoin":>7} {"(up)":>7}  '
            'detected by / safe by / notes']
    for r in report['faults']:
        who = ' / '.join(x for x in (r['detected_by'], r['safe_by'], r['notes'], r['result'])
                         if x)
        rows.append(f'{r["index"]:>2} {r["label"][:44]:44s} {_fmt(r["injected"]):>9} '
                    f'{_fmt(r["detected"]):>9} {_fmt(r["detection_latency"]):>7} '
                    f'{_fmt(r["safe"]):>9} {_fmt(r["safe_latency"]):>7} '
                    f'{_fmt(r["rejoin_latency"]):>7} {_fmt(r.get("startup_latency")):>7}  '
                    f'{who}')
    for e in report['errors']:
        rows.append(f'error: {e}')
    return '\n'.join(rows)


def run_with_faults(scn: Scenario, faults: list[Fault] | Any = None, *, mode: str = 'realtime',
                    process_model: str = 'per-node', out_dir: Path,
                    record: dict[str, Any] | None = None, domain: int | None = None,
                    log: Callable[[str], None] = print, print_table: bool = True,
                    ready_extra: str = '') -> tuple[Any, dict[str, Any]]:
    """Run ``scn`` with its fault schedule (``faults`` or ``scn.meta['faults']``); returns
    (RunResult, report) and writes ``faults.json`` into ``out_dir``. ``ready_extra``: as
    :func:`fd_bringup.graph.run_graph` (observers that must see the run from t_0)."""
    from fd_bringup.graph import run_graph
    if faults is None:
        faults = scn.meta.get('faults')
    if not (isinstance(faults, list) and all(isinstance(f, Fault) for f in faults)):
        faults = parse_faults(faults, scn, mode=mode, process_model=process_model,
                              where=f'{scn.name}: fdsim.faults')
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    own = domain is None
    if own:
        domain = procs.allocate_domain()
    inj = FaultInjector(scn, faults, mode=mode, domain=domain, out_dir=out_dir, log=log)
    try:
        res = run_graph(scn, mode=mode, process_model=process_model, out_dir=out_dir,
                        record=record, domain=domain, log=log, on_started=inj.on_started,
                        extra_ros_args=inj.extra_ros_args(), ready_extra=ready_extra)
    finally:
        inj.close()
        if own:
            procs.release_domain(domain)
    rep = inj.report()
    (out_dir / 'faults.json').write_text(json.dumps(rep, indent=1, default=list))
    if print_table:
        log(report_table(rep))
    return res, rep


def main(argv: list[str] | None = None) -> int:
    """``python -m fd_bringup.faults.injector --scenario S [--faults F.yaml] [--mode realtime]``."""
    import argparse
    import sys

    from fd_bringup.scenario import load_scenario
    ap = argparse.ArgumentParser(prog='fd_bringup.faults.injector', description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('--scenario', required=True)
    ap.add_argument('--variant', default=None)
    ap.add_argument('--faults', default=None, help='YAML with a fault list (default: the '
                    "scenario's fdsim.faults)")
    ap.add_argument('--mode', choices=('realtime', 'lockstep'), default='realtime')
    ap.add_argument('--duration', type=float, default=None)
    ap.add_argument('--out', default=None)
    args = ap.parse_args(argv)
    try:
        scn = load_scenario(args.scenario, variant=args.variant, duration=args.duration,
                            mode=args.mode)
        raw = load_fault_file(args.faults) if args.faults else scn.meta.get('faults')
        faults = parse_faults(raw, scn, mode=args.mode, where=args.faults or scn.name)
        out = Path(args.out) if args.out else procs.REPO / 'runs' / \
            f'{scn.name}-faults-{time.strftime("%Y%m%d-%H%M%S")}'
        run_with_faults(scn, faults, mode=args.mode, out_dir=out)
    except FdError as e:
        print(f'error: faults: {e}', file=sys.stderr)
        return 2
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
