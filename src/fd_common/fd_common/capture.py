"""Capture files: what a node publishes, kept by the node itself for the run's bag (pure: no
rclpy; the node side is :class:`fd_common.node.FdNode`, the bag side
:mod:`fd_bringup.bag.capture`).

A lockstep graph recorded with ``capture`` (the default of ``fdsim run``) has no recorder
subscriptions on the model topics: each fd node serialises a message once, writes the CDR
bytes, the message's header stamp and the topic into its own capture file, and publishes the
same bytes. The recorder turns the capture files into the bag when the run ends. So a
recorded run carries the same DDS traffic as an unrecorded one, and nothing is lost between
a publisher and the bag.

File format (little-endian), ``<capture_dir>/<node>-<pid>.fdcap``:

* magic ``b'FDCAP01\\n'``;
* records, each a kind byte then its body:
  ``T`` topic: ``u16 id, u32 n`` and ``n`` bytes of JSON ``{"name", "type", "reliable",
  "transient_local", "depth"}`` and, for a topic kept as rows, ``"row"``;
  ``M`` message: ``u16 id, i64 stamp [ns], u32 n`` and ``n`` bytes of CDR;
  ``R`` row: the same with ``n`` bytes of float64 values, the fields of the topic's
  ``row`` layout (:class:`RowLayout`) in order;
  ``E`` end: the node closed the file (nothing follows).

Rows are for the analysis topics (``plant/state``, ``drive_state``, ``controller/status``):
while nobody subscribes to them on DDS the node writes their numbers instead of building and
serialising a message every step, and the recorder builds the messages when the run ends
(the same bytes: tested).

The file is written through a large buffer and flushed every ``flush_period`` seconds of
wall time: a node killed with SIGKILL loses at most what it published in that time (its
file then has no ``E`` record, and a truncated last record is ignored on reading).
"""

from __future__ import annotations

import fnmatch
import json
import os
import struct
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from fd_common.corners import CORNERS

__all__ = ['RECORDED_TOPICS', 'topic_list', 'is_pattern', 'CaptureFile', 'CaptureTopic',
           'RowLayout', 'row_extractor',
           'CaptureSet', 'CaptureContents', 'scan_capture', 'read_capture', 'capture_files',
           'capture_path', 'capture_stem', 'ends_closed', 'MAGIC', 'SUFFIX']

#: Topics a run bag holds when the recorder's ``topics`` is empty (relative names are in
#: the root namespace, where the recorder runs in the graph).
RECORDED_TOPICS: tuple[str, ...] = (
    'road/profile', 'plant/working_space', 'plant/state', 'controller/status',
    *[f'/{c}/{t}' for t in ('damper_motion', 'valve_current', 'friction_force', 'drive_state')
      for c in CORNERS],
    '/diagnostics',
)

MAGIC = b'FDCAP01\n'
SUFFIX = '.fdcap'
_TOPIC = struct.Struct('<cHI')
_MSG = struct.Struct('<cHqI')


def _absolute(name: str) -> str:
    return name if name.startswith('/') else '/' + name


def topic_list(text: str) -> list[str]:
    """The recorded topic items of a ``topics`` value (:data:`RECORDED_TOPICS` when empty)."""
    items = [t.strip() for t in text.split(',') if t.strip()]
    return items or list(RECORDED_TOPICS)


def is_pattern(item: str) -> bool:
    """True when a ``topics`` item is an fnmatch pattern rather than a topic name."""
    return any(ch in item for ch in '*?[')


class CaptureSet:
    """Which topics are captured: the recorder's ``topics`` items (:func:`topic_list`),
    relative names taken in the root namespace, patterns (:func:`is_pattern`) matched
    against the fully qualified name."""

    def __init__(self, text: str = '') -> None:
        items = [_absolute(t) for t in topic_list(text)]
        self.names = {t for t in items if not is_pattern(t)}
        self.patterns = [t for t in items if is_pattern(t)]

    def __contains__(self, topic: str) -> bool:
        return topic in self.names or any(fnmatch.fnmatchcase(topic, p) for p in self.patterns)

    def covers(self, item: str) -> bool:
        """Whether a ``topics`` item (a name or a pattern) is one the nodes capture."""
        return _absolute(item) in (self.patterns if is_pattern(item) else self)


@dataclass(frozen=True)
class RowLayout:
    """How a row holds a message: ``fields`` in row order, each ``(name, kind, n)`` with
    ``kind`` one of ``f8`` (a float64), ``u8`` (an unsigned integer), ``bool``, ``f8[]`` /
    ``bool[]`` (``n`` values); ``consts``: the fields that do not change (``header.frame_id``,
    a string); the header stamp is the record's stamp."""
    fields: tuple[tuple[str, str, int], ...]
    consts: tuple[tuple[str, str], ...] = ()

    @property
    def size(self) -> int:
        return sum(n for _, _, n in self.fields)

    def as_json(self) -> dict:
        return {'fields': [list(f) for f in self.fields], 'consts': dict(self.consts)}

    @classmethod
    def from_json(cls, d: dict) -> RowLayout:
        return cls(tuple((str(a), str(b), int(c)) for a, b, c in d['fields']),
                   tuple(sorted((str(k), str(v)) for k, v in d.get('consts', {}).items())))


@dataclass(frozen=True)
class CaptureTopic:
    name: str
    type: str
    reliable: bool = True
    transient_local: bool = False
    depth: int = 100
    row: RowLayout | None = None


_SCALARS = {'double': 'f8', 'float': 'f8', 'boolean': 'bool', 'int8': 'u8', 'uint8': 'u8',
            'int16': 'u8', 'uint16': 'u8', 'int32': 'u8', 'uint32': 'u8', 'int64': 'u8',
            'uint64': 'u8'}


def row_extractor(msg_type: Any) -> tuple[tuple[tuple[str, str, int], ...],
                                          Callable[[Any], bytes]] | None:
    """For a message type of a header and fixed-size numbers only (the exchange messages:
    ``DamperMotion``, ``FrictionForce``, ``ValveCommand``, ``RoadProfile``,
    ``WorkingSpace``), its row fields and ``msg -> row bytes``, one ``struct.pack`` of the
    fields in order (a tenth of what serialising the message costs); None for any other
    type (strings, sequences, nested messages: kept as CDR). Integers go through float64,
    exact below 2**53."""
    try:
        types = msg_type.get_fields_and_field_types()
    except AttributeError:
        return None
    items = list(types.items())
    if not items or items[0] != ('header', 'std_msgs/Header'):
        return None
    fields: list[tuple[str, str, int]] = []
    args: list[str] = []
    for name, t in items[1:]:
        base, _, rest = t.partition('[')
        if not name.isidentifier() or base not in _SCALARS:
            return None
        kind = _SCALARS[base]
        if rest:
            n = rest.rstrip(']')
            if not n.isdigit() or kind == 'u8':
                return None
            fields.append((name, kind + '[]', int(n)))
            args.append(f'*m.{name}')
        else:
            fields.append((name, kind, 1))
            args.append(f'm.{name}')
    size = sum(n for _, _, n in fields)
    pack = struct.Struct(f'<{size}d').pack
    fn = eval(f'lambda m: pack({", ".join(args)})', {'pack': pack})  # noqa: S307 (names checked)
    return tuple(fields), fn


def capture_stem(node_fqn: str) -> str:
    """How the capture files of node ``node_fqn`` begin (``/fl/drive`` -> ``fl_drive-``)."""
    return (node_fqn.strip('/').replace('/', '_') or 'node') + '-'


def capture_path(capture_dir: str | os.PathLike, node_fqn: str, pid: int | None = None) -> Path:
    """The capture file of node ``node_fqn`` (``/fl/drive`` -> ``fl_drive-<pid>.fdcap``); the
    pid keeps a restarted node from overwriting the file of the one before it."""
    pid = os.getpid() if pid is None else pid
    return Path(capture_dir) / f'{capture_stem(node_fqn)}{pid}{SUFFIX}'


class CaptureFile:
    """One node's capture file (see the module docstring). ``write`` is the hot path: one
    ``struct.pack`` and one buffered write."""

    def __init__(self, path: str | os.PathLike, *, flush_period: float = 1.0,
                 buffer_size: int = 1 << 20) -> None:
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._f = open(self.path, 'xb', buffering=buffer_size)  # noqa: SIM115 (closed by close())
        self._f.write(MAGIC)
        self.flush_period = float(flush_period)
        self._next_flush = time.monotonic() + self.flush_period
        self._n_check = 0
        self.topics: list[CaptureTopic] = []
        self.count = 0
        self.closed = False

    def add_topic(self, topic: CaptureTopic) -> int:
        """Declare a topic; returns its id for :meth:`write`."""
        for i, t in enumerate(self.topics):
            if t == topic:
                return i
        i = len(self.topics)
        d = {'name': topic.name, 'type': topic.type, 'reliable': topic.reliable,
             'transient_local': topic.transient_local, 'depth': topic.depth}
        if topic.row is not None:
            d['row'] = topic.row.as_json()
        body = json.dumps(d).encode()
        self._f.write(_TOPIC.pack(b'T', i, len(body)))
        self._f.write(body)
        self.topics.append(topic)
        return i

    def write(self, topic_id: int, stamp_ns: int, data: bytes, kind: bytes = b'M') -> None:
        """Keep one serialised message (``stamp_ns``: its bag timestamp); ``kind`` ``b'R'``:
        a row of the topic's layout (float64 bytes) instead."""
        if self.closed:
            return
        f = self._f
        f.write(_MSG.pack(kind, topic_id, stamp_ns, len(data)) + data)
        self.count += 1
        self._n_check += 1
        if self._n_check >= 256:      # the clock is read every 256 messages, not every one
            self._n_check = 0
            now = time.monotonic()
            if now >= self._next_flush:
                self._next_flush = now + self.flush_period
                f.flush()

    def close(self) -> None:
        """Write the end record and close (idempotent)."""
        if self.closed:
            return
        self.closed = True
        try:
            self._f.write(b'E')
        finally:
            self._f.close()


@dataclass
class CaptureContents:
    """What a capture file holds: its topics by id, whether it ended with the end record
    (the node closed it), and per message (in file order) its stamp, topic id and the
    offset and length of its CDR bytes in the file."""
    path: Path
    topics: dict[int, CaptureTopic]
    complete: bool
    stamps: list[int]
    topic_ids: list[int]
    offsets: list[int]
    lengths: list[int]
    rows: list[bool]      # the record is a row (else CDR)

    @property
    def count(self) -> int:
        return len(self.stamps)


def scan_capture(path: str | os.PathLike, buf: bytes | memoryview | None = None
                 ) -> CaptureContents:
    """Index a capture file (``buf``: its bytes, if already mapped). A file without the end
    record (its node was killed) gives what it holds up to the last whole record."""
    p = Path(path)
    if buf is None:
        buf = p.read_bytes()
    c = CaptureContents(p, {}, False, [], [], [], [], [])
    if len(buf) < len(MAGIC) and MAGIC.startswith(bytes(buf)):
        return c          # killed before its buffer was first written out: nothing
    if bytes(buf[:len(MAGIC)]) != MAGIC:
        raise ValueError(f'{p}: not a capture file (no {MAGIC!r} header)')
    pos, n = len(MAGIC), len(buf)
    msize, tsize = _MSG.size, _TOPIC.size
    while pos < n:
        kind = buf[pos]
        if kind == 0x4D or kind == 0x52:      # 'M', 'R'
            if pos + msize > n:
                break
            _, tid, ts, ln = _MSG.unpack_from(buf, pos)
            if pos + msize + ln > n:
                break
            c.stamps.append(ts)
            c.topic_ids.append(tid)
            c.offsets.append(pos + msize)
            c.lengths.append(ln)
            c.rows.append(kind == 0x52)
            pos += msize + ln
        elif kind == 0x54:                    # 'T'
            if pos + tsize > n:
                break
            _, tid, ln = _TOPIC.unpack_from(buf, pos)
            if pos + tsize + ln > n:
                break
            d = json.loads(bytes(buf[pos + tsize:pos + tsize + ln]))
            c.topics[tid] = CaptureTopic(
                d['name'], d['type'], bool(d['reliable']), bool(d['transient_local']),
                int(d['depth']), RowLayout.from_json(d['row']) if 'row' in d else None)
            pos += tsize + ln
        elif kind == 0x45:                    # 'E'
            c.complete = True
            break
        else:
            raise ValueError(f'{p}: corrupt capture file (record kind {kind!r} at byte {pos})')
    return c


def read_capture(path: str | os.PathLike) -> tuple[CaptureContents,
                                                   list[tuple[int, str, bool, bytes]]]:
    """A capture file's index and its records as ``(stamp_ns, topic, is_row, data)`` in
    file order (for tests and tools; the recorder maps the file instead)."""
    buf = Path(path).read_bytes()
    c = scan_capture(path, buf)
    msgs = [(ts, c.topics[t].name, r, buf[o:o + ln])
            for ts, t, o, ln, r in zip(c.stamps, c.topic_ids, c.offsets, c.lengths, c.rows)]
    return c, msgs


def capture_files(capture_dir: str | os.PathLike) -> list[Path]:
    """The capture files in ``capture_dir`` (sorted by name; none if it does not exist)."""
    d = Path(capture_dir)
    return sorted(d.glob('*' + SUFFIX)) if d.is_dir() else []


def ends_closed(path: str | os.PathLike) -> bool:
    """Cheap check that a capture file looks closed: its last byte is the end record's.
    (A killed node's last message may end in the same byte; :func:`read_capture` tells for
    sure.)"""
    try:
        with open(path, 'rb') as f:
            f.seek(-1, os.SEEK_END)
            return f.read(1) == b'E'
    except OSError:
        return False
