"""The fault report: what happened to each fault, as ``faults.json`` and as a table.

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

from collections.abc import Iterable, Sequence
from dataclasses import asdict, dataclass
from typing import Any


def _elapsed(start: float | None, end: float | None) -> float | None:
    """``end - start``; None while either time is unknown."""
    return None if start is None or end is None else end - start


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
        return _elapsed(self.injected, self.detected)

    @property
    def safe_latency(self) -> float | None:
        return _elapsed(self.injected, self.safe)

    @property
    def rejoin_latency(self) -> float | None:
        return _elapsed(self.restarted, self.rejoined)

    @property
    def startup_latency(self) -> float | None:
        """Restart to the restarted process's first log record: its start-up (interpreter,
        imports, node creation), which depends on the machine's load, not on the graph."""
        return _elapsed(self.restarted, self.up)

    @property
    def rejoin_after_up(self) -> float | None:
        """From the restarted node's first log record to its rejoining: discovery and
        matching, the graph's own part of the rejoin."""
        return _elapsed(self.up, self.rejoined)

    def as_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d.update(detection_latency=self.detection_latency, safe_latency=self.safe_latency,
                 rejoin_latency=self.rejoin_latency, startup_latency=self.startup_latency,
                 rejoin_after_up=self.rejoin_after_up)
        return d


def fault_report(scenario: str, mode: str, records: Iterable[FaultRecord], errors: Iterable[str],
                 diag_log: Sequence[tuple[float, float, str, int, str]],
                 t0: float | None) -> dict[str, Any]:
    """The report of a run (``faults.json``): the fault records, the injector's errors and the
    /diagnostics transitions the monitor saw from ``t0`` (monotonic; the graph up) on."""
    diags = [] if t0 is None else [
        {'t': round(t, 6), 'status': n, 'level': lvl, 'message': m}
        for mono, t, n, lvl, m in diag_log if mono >= t0]
    return {'mode': mode, 'scenario': scenario,
            'time_base': ('wall time [s] after the graph was up' if mode ==
                          'realtime' else 'sim time [s] (/clock seen by the monitor)'),
            'faults': [r.as_dict() for r in records], 'errors': list(errors),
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
