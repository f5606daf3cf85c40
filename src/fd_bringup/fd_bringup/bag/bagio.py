"""Bags of fd runs: writing rolling segments, reading them back, run arrays (no rclpy).

Everything here uses ``rosbags`` only, so the analysis and the tests read bags without ROS.

Layout of a recorded run (``fd_bringup.bag.recorder`` writes it through
:class:`SegmentedWriter`)::

    RUN_BAG/                      a rosbag2 bag (ros2 bag info / play RUN_BAG)
      metadata.yaml               rosbag2 metadata (version 9) listing every closed segment file
      run_metadata.json           scenario, seed, git revision, parameters of every node
      seg_00000.mcap              hard links to the segment files (copies if links fail)
      seg_00001.mcap
      seg_00000/                  each segment is itself a complete rosbag2 bag:
        metadata.yaml               its own metadata (with the run metadata in custom_data)
        seg_00000.mcap
      seg_00001/ ...

When the writer is closed with ``merge`` (what the recorder does at the end of a run), the
segments are merged into one file and the bag becomes a plain one-file rosbag2 bag::

    RUN_BAG/
      metadata.yaml               rosbag2 metadata (version 9)
      run_metadata.json
      RUN_BAG_0.mcap              every message, one file for Foxglove, ros2 bag, mcap tools

The merge writes the new file beside the segments and replaces the top-level metadata.yaml
atomically before it removes them, so a crash during the merge still leaves the segments.

A segment is closed (MCAP summary written, metadata.yaml written, top-level metadata.yaml
rewritten atomically) every ``segment_duration`` seconds of wall time, so a SIGKILL loses at
most the open segment: the messages received in the last ``segment_duration`` s plus the time
one rotation takes. SIGINT and SIGTERM close the open segment and lose nothing. The run
metadata is also the first message of the first segment, on ``/fd/run_metadata``
(std_msgs/String, JSON, transient-local QoS so a replay re-latches it).

Readers (:func:`iterate`, :func:`load_run_arrays`) accept a run bag, one segment, a plain
rosbag2 bag directory, a bare ``.mcap`` / ``.db3`` file, or a run directory holding one of
those under ``bag/``. A run bag is read from its complete segments, so a run killed before
its first rotation or during one still reads what was closed.
"""

from __future__ import annotations

import json
import math
import os
import re
import shutil
import struct
import time
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from fd_common.corners import CORNERS
from fd_common.schema import FdError

METADATA_TOPIC = '/fd/run_metadata'
METADATA_TYPE = 'std_msgs/msg/String'
RUN_METADATA_FILE = 'run_metadata.json'
SEGMENT_PREFIX = 'seg_'
BAG_VERSION = 9          # rosbag2 metadata version of ROS 2 Jazzy (QoS in its v9 form)
CUSTOM_KEY = 'fd.run_metadata'

_SEG_RE = re.compile(r'^seg_(\d{5,})$')


class BagError(FdError):
    """A bag is missing, empty, truncated, corrupt or lacks what was asked for."""


# --------------------------------------------------------------------------------------------
# Types
# --------------------------------------------------------------------------------------------

def msg_dirs(pkg: str = 'fd_msgs') -> list[Path]:
    """Folders that may hold ``<pkg>``'s ``.msg`` files: the source tree, then the ament
    prefixes (``<prefix>/share/<pkg>/msg``)."""
    out: list[Path] = []
    try:
        from fd_bringup.procs import REPO
        out.append(Path(REPO) / 'src' / pkg / 'msg')
    except Exception:  # pragma: no cover - procs is pure, but never let it break reading
        pass
    for pre in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep):
        if pre:
            out.append(Path(pre) / 'share' / pkg / 'msg')
    return [p for p in out if p.is_dir()]


@lru_cache(maxsize=1)
def typestore():
    """rosbags typestore of ROS 2 Jazzy with fd_msgs registered from their ``.msg`` files."""
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore
    ts = get_typestore(Stores.ROS2_JAZZY)
    dirs = msg_dirs('fd_msgs')
    if not dirs:
        raise BagError('fd_msgs .msg files not found (neither in the source tree nor in '
                       'AMENT_PREFIX_PATH)')
    add: dict[str, Any] = {}
    for p in sorted(dirs[0].glob('*.msg')):
        add.update(get_types_from_msg(p.read_text(), f'fd_msgs/msg/{p.stem}'))
    ts.register(add)
    return ts


def ensure_type(msgtype: str, topic: str = '?'):
    """Make sure ``msgtype`` (``pkg/msg/Name``) is known, registering it from an ament share
    folder if needed; returns the typestore or raises :class:`BagError`."""
    ts = typestore()
    if msgtype in ts.fielddefs:
        return ts
    parts = msgtype.split('/')
    if len(parts) == 3 and parts[1] == 'msg':
        from rosbags.typesys import get_types_from_msg
        for d in msg_dirs(parts[0]):
            f = d / f'{parts[2]}.msg'
            if f.is_file():
                try:
                    ts.register(get_types_from_msg(f.read_text(), msgtype))
                except Exception as e:
                    raise BagError(f'{msgtype}: cannot parse {f} ({e})') from None
                return ts
    raise BagError(f'unknown message type {msgtype!r} on topic {topic} (not in the ROS 2 '
                   'Jazzy typestore, fd_msgs or any ament share folder)')


def has_header(msgtype: str) -> bool:
    """True when the type's first field is a ``std_msgs/Header`` named ``header``."""
    ts = ensure_type(msgtype)
    fields = ts.fielddefs[msgtype][1]
    return bool(fields) and fields[0][0] == 'header' and \
        fields[0][1][1] == 'std_msgs/msg/Header'


# --------------------------------------------------------------------------------------------
# Raw CDR helpers (cheap: no deserialisation)
# --------------------------------------------------------------------------------------------

def _endian(data: bytes | memoryview) -> str:
    return '<' if data[1] & 1 else '>'


def header_stamp_ns(data: bytes | memoryview) -> int:
    """Header stamp [ns] of a CDR message whose first field is a std_msgs/Header."""
    sec, nsec = struct.unpack_from(_endian(data) + 'iI', data, 4)
    return sec * 1_000_000_000 + nsec


def header_step(data: bytes | memoryview) -> int:
    """The ``uint64 step`` that follows the header in every fd message (raw CDR)."""
    e = _endian(data)
    (n,) = struct.unpack_from(e + 'I', data, 12)
    rel = 12 + n                    # offset after the frame_id string, from the CDR origin
    rel = (rel + 7) & ~7            # uint64 alignment
    return struct.unpack_from(e + 'Q', data, 4 + rel)[0]


# --------------------------------------------------------------------------------------------
# QoS of recorded topics
# --------------------------------------------------------------------------------------------

def qos(*, reliable: bool = True, transient_local: bool = False, depth: int = 100):
    """A rosbags QoS record (what a bag stores as a topic's offered QoS)."""
    from rosbags.interfaces import (
        Qos,
        QosDurability,
        QosHistory,
        QosLiveliness,
        QosReliability,
        QosTime,
    )
    zero = QosTime(0, 0)          # 0 = the RMW default (no deadline / lifespan / lease)
    return Qos(QosHistory.KEEP_LAST, int(depth),
               QosReliability.RELIABLE if reliable else QosReliability.BEST_EFFORT,
               QosDurability.TRANSIENT_LOCAL if transient_local else QosDurability.VOLATILE,
               zero, zero, QosLiveliness.AUTOMATIC, zero, False)


# --------------------------------------------------------------------------------------------
# Small things
# --------------------------------------------------------------------------------------------

def _yaml_dump(obj: Any) -> str:
    dumper = getattr(yaml, 'CSafeDumper', yaml.SafeDumper)
    return yaml.dump(obj, Dumper=dumper, default_flow_style=False, sort_keys=False)


def _yaml_load(text: str) -> Any:
    loader = getattr(yaml, 'CSafeLoader', yaml.SafeLoader)
    return yaml.load(text, Loader=loader)


def _atomic_write(path: Path, text: str) -> None:
    tmp = path.with_name(path.name + '.tmp')
    with open(tmp, 'w', encoding='utf-8') as f:
        f.write(text)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


# --------------------------------------------------------------------------------------------
# Writing: rolling segments
# --------------------------------------------------------------------------------------------

@dataclass
class _Topic:
    name: str
    msgtype: str
    qos: list[Any]
    conn: Any = None


class SegmentedWriter:
    """A rosbag2 bag written as rolling, individually complete segments (see module doc).

    Parameters
    ----------
    path : path-like
        Bag directory to create; must not exist.
    storage : {'mcap', 'sqlite3'}
        rosbag2 storage plugin.
    segment_duration : float
        Wall time [s] after which :meth:`maybe_rotate` closes the open segment (0: never).
    custom_data : dict of str, optional
        Stored in every segment's and the top-level metadata.yaml ``custom_data``.
    clock : callable
        Monotonic wall clock [s] (injectable for tests).

    Never used as a context manager: call :meth:`close` (a ``with`` block would abort the
    bag when a KeyboardInterrupt passes through it).
    """

    def __init__(self, path: str | os.PathLike, *, storage: str = 'mcap',
                 segment_duration: float = 1.0, custom_data: dict[str, str] | None = None,
                 clock: Callable[[], float] = time.monotonic,
                 compression: str = 'none') -> None:
        from rosbags.rosbag2 import StoragePlugin
        self.root = Path(path)
        if compression not in COMPRESSIONS:
            raise BagError(f'compression {compression!r} is not one of {", ".join(COMPRESSIONS)}')
        if compression != 'none' and storage != 'mcap':
            raise BagError(f'compression {compression!r} needs the mcap storage (the merged '
                           'file\'s chunks are compressed)')
        self.compression = compression
        if self.root.exists():
            raise BagError(f'{self.root}: exists already (a bag is never overwritten)')
        if storage not in ('mcap', 'sqlite3'):
            raise BagError(f'storage {storage!r} is not mcap or sqlite3')
        self.storage = storage
        self._plugin = StoragePlugin.MCAP if storage == 'mcap' else StoragePlugin.SQLITE3
        self.suffix = '.mcap' if storage == 'mcap' else '.db3'
        self.segment_duration = float(segment_duration)
        self.custom_data = dict(custom_data or {})
        self.clock = clock
        self.topics: list[_Topic] = []
        self.segments: list[dict[str, Any]] = []   # rosbag2 info of every closed segment
        self.total = 0
        self.index = -1
        self.seg_count = 0
        self.seg_t0 = 0.0
        self._writer: Any = None
        self.closed = False
        self.merged: Path | None = None
        self.root.mkdir(parents=True)
        self._open_segment()

    # topics -----------------------------------------------------------------------------
    def add_topic(self, topic: str, msgtype: str, offered_qos: Sequence[Any] = ()) -> int:
        """Register a topic; returns the handle for :meth:`write`."""
        ensure_type(msgtype, topic)
        for i, t in enumerate(self.topics):
            if t.name == topic:
                if t.msgtype != msgtype:
                    raise BagError(f'topic {topic} already recorded as {t.msgtype}, not '
                                   f'{msgtype}')
                return i
        t = _Topic(topic, msgtype, list(offered_qos))
        self.topics.append(t)
        self._connect(t)
        return len(self.topics) - 1

    def _connect(self, t: _Topic) -> None:
        t.conn = self._writer.add_connection(t.name, t.msgtype, typestore=typestore(),
                                             offered_qos_profiles=t.qos)

    # segments ---------------------------------------------------------------------------
    def seg_name(self, i: int) -> str:
        return f'{SEGMENT_PREFIX}{i:05d}'

    def _open_segment(self) -> None:
        from rosbags.rosbag2 import Writer
        self.index += 1
        w = Writer(self.root / self.seg_name(self.index), version=BAG_VERSION,
                   storage_plugin=self._plugin)
        for k, v in self.custom_data.items():
            w.set_custom_data(k, v)
        w.open()
        self._writer = w
        self.seg_count = 0
        self.seg_t0 = self.clock()
        for t in self.topics:
            self._connect(t)

    def _close_segment(self, keep_empty: bool) -> None:
        w, self._writer = self._writer, None
        name = self.seg_name(self.index)
        seg_dir = self.root / name
        if self.seg_count == 0 and not keep_empty:
            try:
                w.close()
            finally:
                shutil.rmtree(seg_dir, ignore_errors=True)
            return
        w.close()
        src = seg_dir / f'{name}{self.suffix}'
        dst = self.root / src.name
        try:
            os.link(src, dst)
        except OSError:
            shutil.copy2(src, dst)
        info = _yaml_load((seg_dir / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
        self.segments.append(info)
        self._write_top()

    def _write_top(self) -> None:
        _atomic_write(self.root / 'metadata.yaml',
                      _yaml_dump({'rosbag2_bagfile_information': merge_infos(self.segments)}))

    def write(self, handle: int, timestamp: int, data: bytes | memoryview) -> None:
        """Write one serialised (CDR) message with bag timestamp ``timestamp`` [ns]."""
        self._writer.write(self.topics[handle].conn, int(timestamp), data)
        self.seg_count += 1
        self.total += 1

    def due(self, now: float | None = None) -> bool:
        """True when the open segment should be closed (long enough and not empty)."""
        if self.segment_duration <= 0 or self.seg_count == 0:
            return False
        return (self.clock() if now is None else now) - self.seg_t0 >= self.segment_duration

    def maybe_rotate(self, now: float | None = None) -> bool:
        """Close the open segment and start a new one if :meth:`due`; True if rotated."""
        if not self.due(now):
            return False
        self._close_segment(keep_empty=False)
        self._open_segment()
        return True

    def close(self, merge: bool = False) -> None:
        """Close the open segment and write the final top-level metadata (idempotent); with
        ``merge``, then merge the segments into one file (:meth:`merge_segments`)."""
        if self.closed:
            return
        self.closed = True
        if self._writer is not None:
            self._close_segment(keep_empty=not self.segments)
        if merge:
            self.merge_segments()

    def merge_segments(self) -> Path:
        """Rewrite the closed segments as one file ``<bag>_0<suffix>`` of a plain rosbag2 bag
        (messages in time order per segment, segments in order; the topics' types, stored
        definitions and offered QoS kept); returns its path. The top-level metadata.yaml
        is replaced atomically before the segments are removed."""
        from rosbags.rosbag2 import Reader, Writer
        tmp = self.root / '.merging'
        shutil.rmtree(tmp, ignore_errors=True)
        w = Writer(tmp, version=BAG_VERSION, storage_plugin=self._plugin)
        if self.compression == 'zstd':
            # MCAP chunk compression: the file stays one plain MCAP that ros2 bag, Foxglove
            # and rosbags read without a decompression step
            from rosbags.rosbag2 import CompressionFormat, CompressionMode
            w.set_compression(CompressionMode.STORAGE, CompressionFormat.ZSTD)
        for k, v in self.custom_data.items():
            w.set_custom_data(k, v)
        w.open()
        try:
            conns: dict[str, Any] = {}
            for t in self.topics:
                conns[t.name] = w.add_connection(t.name, t.msgtype, typestore=typestore(),
                                                 offered_qos_profiles=t.qos)
            for seg in sorted(d for d in self.root.iterdir() if _SEG_RE.match(d.name)
                              and _is_bag_dir(d)):
                r = Reader(seg)
                r.open()
                try:
                    for c, ts_ns, data in r.messages():
                        w.write(conns[c.topic], ts_ns, data)
                finally:
                    r.close()
        finally:
            w.close()
        name = f'{self.root.name}_0{self.suffix}'
        os.replace(tmp / f'.merging{self.suffix}', self.root / name)
        info = _yaml_load((tmp / 'metadata.yaml').read_text())
        bi = info['rosbag2_bagfile_information']
        bi['relative_file_paths'] = [name]
        for f in bi.get('files', []):
            f['path'] = name
        _atomic_write(self.root / 'metadata.yaml', _yaml_dump(info))
        shutil.rmtree(tmp, ignore_errors=True)
        for d in list(self.root.iterdir()):
            if _SEG_RE.match(d.name.split('.')[0]):
                if d.is_dir():
                    shutil.rmtree(d, ignore_errors=True)
                else:
                    d.unlink(missing_ok=True)
        self.merged = self.root / name
        return self.merged


def merge_infos(infos: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """One rosbag2 metadata (``rosbag2_bagfile_information``) over several bag files."""
    if not infos:
        raise BagError('no segment to merge')
    first = infos[0]
    topics: dict[tuple[str, str], dict[str, Any]] = {}
    files: list[dict[str, Any]] = []
    start = None
    end = None
    count = 0
    for info in infos:
        n = int(info.get('message_count', 0))
        count += n
        if n:
            s = int(info['starting_time']['nanoseconds_since_epoch'])
            e = s + int(info['duration']['nanoseconds'])
            start = s if start is None else min(start, s)
            end = e if end is None else max(end, e)
        for tw in info.get('topics_with_message_count', []):
            md = tw['topic_metadata']
            key = (md['name'], md['type'])
            if key not in topics:
                topics[key] = {'topic_metadata': dict(md), 'message_count': 0}
            topics[key]['message_count'] += int(tw['message_count'])
        files += list(info.get('files', []))
    out = dict(first)
    out['relative_file_paths'] = [f['path'] for f in files]
    out['files'] = files
    out['message_count'] = count
    out['starting_time'] = {'nanoseconds_since_epoch': start if start is not None else
                            int(first['starting_time']['nanoseconds_since_epoch'])}
    out['duration'] = {'nanoseconds': (end - start) if start is not None else 0}
    out['topics_with_message_count'] = list(topics.values())
    return out


#: compression of the merged bag file: none, or zstd chunks inside the MCAP file
COMPRESSIONS = ('none', 'zstd')


def write_bag(path: str | os.PathLike, messages: Iterable[tuple[str, str, int, Any]], *,
              storage: str = 'mcap', segment_duration: float = 0.0,
              metadata: dict[str, Any] | None = None,
              offered_qos: dict[str, Sequence[Any]] | None = None,
              clock: Callable[[], float] = time.monotonic, merge: bool = False,
              compression: str = 'none') -> Path:
    """Write ``(topic, msgtype, timestamp_ns, message)`` records as an fd run bag.

    ``message`` is a rosbags message object (serialised here) or raw CDR bytes. With
    ``metadata`` the run metadata is stored as the recorder stores it; with ``merge`` the
    segments are merged into one file at the end, as the recorder does. For tests and tools.
    """
    custom = {CUSTOM_KEY: json.dumps(metadata, sort_keys=True)} if metadata is not None else {}
    w = SegmentedWriter(path, storage=storage, segment_duration=segment_duration,
                        custom_data=custom, clock=clock, compression=compression)
    handles: dict[str, int] = {}
    ts = typestore()
    try:
        if metadata is not None:
            (Path(path) / RUN_METADATA_FILE).write_text(json.dumps(metadata, indent=1))
        first = True
        for topic, msgtype, stamp, msg in messages:
            if first and metadata is not None:
                h = w.add_topic(METADATA_TOPIC, METADATA_TYPE,
                                [qos(transient_local=True, depth=1)])
                String = ts.types[METADATA_TYPE]
                w.write(h, stamp, ts.serialize_cdr(String(data=json.dumps(metadata)),
                                                   METADATA_TYPE))
            first = False
            if topic not in handles:
                q = (offered_qos or {}).get(topic, [qos()])
                handles[topic] = w.add_topic(topic, msgtype, q)
            data = msg if isinstance(msg, (bytes, bytearray, memoryview)) else \
                ts.serialize_cdr(msg, msgtype)
            w.write(handles[topic], stamp, data)
            w.maybe_rotate()
    finally:
        w.close(merge=merge)
    return Path(path)


# --------------------------------------------------------------------------------------------
# Reading
# --------------------------------------------------------------------------------------------

@dataclass
class BagLayout:
    """Where the data of a bag argument is: ``parts`` are rosbag2 bag folders or files."""

    root: Path
    kind: str                     # 'run' | 'bag' | 'file'
    parts: list[Path] = field(default_factory=list)
    incomplete: list[Path] = field(default_factory=list)   # segments without metadata.yaml


def _is_bag_dir(p: Path) -> bool:
    return (p / 'metadata.yaml').is_file()


def _segments(root: Path) -> tuple[list[Path], list[Path]]:
    done, partial = [], []
    try:
        entries = sorted(root.iterdir())
    except OSError:
        return [], []
    for d in entries:
        if d.is_dir() and _SEG_RE.match(d.name):
            (done if _is_bag_dir(d) else partial).append(d)
    return done, partial


def resolve(path: str | os.PathLike) -> BagLayout:
    """Find the bag data of ``path`` (see the module docstring) or raise :class:`BagError`."""
    p = Path(path)
    if not p.exists():
        raise BagError(f'{p}: no such bag (file or directory not found)')
    if p.is_file():
        if p.suffix not in ('.mcap', '.db3'):
            raise BagError(f'{p}: not a bag (expected a bag directory, .mcap or .db3 file)')
        if p.stat().st_size == 0:
            raise BagError(f'{p}: empty file')
        return BagLayout(p, 'file', [p])
    done, partial = _segments(p)
    if done or partial:
        if not done:
            raise BagError(f'{p}: no complete segment ({len(partial)} unfinished: the recorder '
                           'was killed before closing its first segment)')
        return BagLayout(p, 'run', done, partial)
    if _is_bag_dir(p):
        return BagLayout(p, 'bag', [p])
    for sub in ('bag', 'recording'):
        if (p / sub).is_dir():
            try:
                return resolve(p / sub)
            except BagError:
                pass
    raise BagError(f'{p}: not a rosbag2 bag (no metadata.yaml and no segments)')


def find_bags(path: str | os.PathLike) -> list[Path]:
    """Bags under a run directory: ``path`` itself if it is one, else its children and
    grandchildren that are (sorted)."""
    p = Path(path)
    try:
        resolve(p)
        return [p]
    except BagError:
        if not p.is_dir():
            raise
    out: list[Path] = []
    for depth in (1, 2):
        pattern = '/'.join(['*'] * depth)
        for d in sorted(p.glob(pattern)):
            if d.is_dir() and not _SEG_RE.match(d.name) and (
                    _is_bag_dir(d) or _segments(d)[0]):
                if not any(d.is_relative_to(b) for b in out):
                    out.append(d)
        if out:
            break
    if not out:
        raise BagError(f'{p}: no bag in this directory or below it')
    return out


def _open_reader(part: Path):
    from rosbags.rosbag2 import Reader
    try:
        r = Reader(part)
        r.open()
    except FileNotFoundError as e:
        raise BagError(f'{part}: {e}') from None
    except Exception as e:
        raise BagError(f'{part}: unreadable bag ({_one_line(e)})') from None
    return r


def bag_typestore(connections: Sequence[Any]):
    """A typestore of the message definitions a bag part stores for its connections (what
    the recorder wrote, whatever the .msg files say today), as rosbags' ``AnyReader`` builds
    it; types without a stored definition come from :func:`typestore`."""
    key = tuple(sorted({(c.msgtype, getattr(c.msgdef, 'format', None).name
                         if getattr(c, 'msgdef', None) is not None else 'NONE',
                         getattr(c.msgdef, 'data', '') if getattr(c, 'msgdef', None) is not None
                         else '') for c in connections}))
    return _typestore_of(key)


@lru_cache(maxsize=32)
def _typestore_of(key: tuple[tuple[str, str, str], ...]):
    from rosbags.typesys import Stores, get_types_from_idl, get_types_from_msg, get_typestore
    types: dict[str, Any] = {}
    for msgtype, fmt, data in key:
        if fmt == 'MSG' and data:
            types.update(get_types_from_msg(data, msgtype))
        elif fmt == 'IDL' and data:
            sep = '=' * 80 + '\n'
            for part in (data.split(sep)[1:] if data.startswith(f'{sep}IDL: ') else [data]):
                types.update(get_types_from_idl(part.split('\n', 1)[1] if
                                                part.startswith('IDL: ') else part))
    ts = get_typestore(Stores.EMPTY)
    base = typestore()
    ts.register({k: v for k, v in base.fielddefs.items() if k not in types})
    ts.register(types)
    return ts


def _one_line(e: BaseException) -> str:
    text = str(e).strip().splitlines()
    return f'{type(e).__name__}: {text[0] if text else ""}'.rstrip(': ')


@dataclass
class Record:
    """One message of a bag, still serialised."""

    topic: str
    msgtype: str
    timestamp: int            # bag (log) time [ns]
    data: bytes
    typestore: Any = field(default=None, repr=False, compare=False)   # the bag's definitions


def topic_counts(path: str | os.PathLike) -> dict[str, tuple[str, int]]:
    """topic -> (msgtype, message count) over the whole bag (from its metadata)."""
    lay = resolve(path)
    out: dict[str, tuple[str, int]] = {}
    for part in lay.parts:
        r = _open_reader(part)
        try:
            for c in r.connections:
                t, n = out.get(c.topic, (c.msgtype, 0))
                out[c.topic] = (c.msgtype, n + int(c.msgcount))
        finally:
            r.close()
    return out


def topic_qos(path: str | os.PathLike) -> dict[str, tuple[str, list[Any]]]:
    """topic -> (msgtype, offered QoS profiles as rosbags ``Qos``) from the bag metadata."""
    out: dict[str, tuple[str, list[Any]]] = {}
    for part in resolve(path).parts:
        r = _open_reader(part)
        try:
            for c in r.connections:
                if c.topic not in out:
                    out[c.topic] = (c.msgtype, list(getattr(c.ext, 'offered_qos_profiles', [])))
        finally:
            r.close()
    return out


def iterate(path: str | os.PathLike, topics: Iterable[str] | None = None, *,
            require: bool = True) -> Iterator[Record]:
    """Serialised messages of a bag (all parts in order; each part in time order).

    ``topics`` restricts to those topics; with ``require`` a listed topic the bag does not
    have, or has no messages on, is an error. Corrupt or truncated data raise
    :class:`BagError` naming the file.
    """
    lay = resolve(path)
    want = None if topics is None else set(topics)
    counts = topic_counts(path) if (want and require) else {}
    if want and require:
        for t in sorted(want):
            if t not in counts:
                raise BagError(f'{lay.root}: topic {t} not in the bag (topics: '
                               f'{", ".join(sorted(counts))})')
            if counts[t][1] == 0:
                raise BagError(f'{lay.root}: topic {t} has no messages')
    total = 0
    for part in lay.parts:
        r = _open_reader(part)
        try:
            conns = [c for c in r.connections if want is None or c.topic in want]
            if not conns:
                continue
            try:
                ts = bag_typestore(r.connections)
            except Exception as e:
                raise BagError(f'{part}: unreadable message definitions ({_one_line(e)})') \
                    from None
            try:
                for c, ts_ns, data in r.messages(connections=conns):
                    total += 1
                    yield Record(c.topic, c.msgtype, ts_ns, bytes(data), ts)
            except BagError:
                raise
            except Exception as e:
                raise BagError(f'{part}: corrupt or truncated bag ({_one_line(e)})') from None
        finally:
            r.close()
    if total == 0 and want is None:
        raise BagError(f'{lay.root}: empty bag (no messages)')


def decode(rec: Record) -> Any:
    """Deserialise one :class:`Record` (rosbags message object) with the definition stored in
    its bag (so a bag written before a message changed still reads as it was written); a
    record without one uses today's definitions."""
    ts = rec.typestore if rec.typestore is not None and rec.msgtype in rec.typestore.fielddefs \
        else ensure_type(rec.msgtype, rec.topic)
    try:
        return ts.deserialize_cdr(rec.data, rec.msgtype)
    except Exception as e:
        raise BagError(f'corrupt message on {rec.topic} at {rec.timestamp} ns '
                       f'({_one_line(e)})') from None


def read_messages(path: str | os.PathLike, topics: Iterable[str] | None = None
                  ) -> Iterator[tuple[str, int, Any]]:
    """(topic, bag time [ns], decoded message) of a bag."""
    for rec in iterate(path, topics):
        yield rec.topic, rec.timestamp, decode(rec)


def read_run_metadata(path: str | os.PathLike) -> dict[str, Any]:
    """The run metadata stored with a bag ({} if it has none): ``run_metadata.json``, else
    the custom data of its metadata.yaml, else the ``/fd/run_metadata`` message."""
    lay = resolve(path)
    for base in (lay.root, lay.root.parent):
        f = base / RUN_METADATA_FILE
        if lay.kind != 'file' and f.is_file():
            try:
                return json.loads(f.read_text())
            except (OSError, ValueError) as e:
                raise BagError(f'{f}: unreadable run metadata ({_one_line(e)})') from None
    text = None
    part = lay.parts[0]
    if part.is_dir():
        try:
            info = _yaml_load((part / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
            text = (info.get('custom_data') or {}).get(CUSTOM_KEY)
        except Exception as e:
            raise BagError(f'{part}: unreadable metadata.yaml ({_one_line(e)})') from None
    has_topic = METADATA_TOPIC in topic_counts(path)
    if text:
        try:
            return json.loads(text)
        except ValueError as e:
            raise BagError(f'{lay.root}: bad run metadata ({_one_line(e)})') from None
    if has_topic:
        for rec in iterate(path, [METADATA_TOPIC], require=False):
            try:
                return json.loads(decode(rec).data)
            except ValueError as e:
                raise BagError(f'{lay.root}: bad {METADATA_TOPIC} ({_one_line(e)})') from None
    return {}


# --------------------------------------------------------------------------------------------
# Run arrays for the analysis
# --------------------------------------------------------------------------------------------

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
    from fd_plant.core import static_tyre_loads
    from fd_plant.params import build_model_params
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
