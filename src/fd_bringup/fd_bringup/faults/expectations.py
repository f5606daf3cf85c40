"""How each fault shows in the graph: the /diagnostics filter and the stream signatures of its
detection, of its safe state and of a restarted node's rejoining (pure: no rclpy; the
:class:`~fd_bringup.faults.monitor.Monitor` applies them). Faults that no node can detect
get a note instead.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from fd_common.corners import CORNERS

from fd_bringup.faults.schedule import Fault
from fd_bringup.scenario import Scenario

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
    """Detection and safe-state signatures of one fault (see
    :mod:`fd_bringup.faults.report`)."""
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
