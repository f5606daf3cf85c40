"""Writing fd run bags: rolling, individually complete segments, merged at the end (rosbags
only: no rclpy). The layout is described in :mod:`fd_bringup.bag.layout`.

A segment is closed (MCAP summary written, metadata.yaml written, top-level metadata.yaml
rewritten atomically) every ``segment_duration`` seconds of wall time, so a SIGKILL loses at
most the open segment: the messages received in the last ``segment_duration`` s plus the time
one rotation takes. SIGINT and SIGTERM close the open segment and lose nothing.

Closed with ``merge`` (what the recorder does at the end of a run), the writer merges the
segments into one file: it writes the new file beside the segments and replaces the top-level
metadata.yaml atomically before it removes them, so a crash during the merge still leaves the
segments.
"""

from __future__ import annotations

import json
import os
import shutil
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from rosbags.rosbag2 import CompressionFormat, CompressionMode, Reader, StoragePlugin, Writer

from fd_bringup.bag.bagqos import qos
from fd_bringup.bag.layout import (
    BAG_VERSION,
    CUSTOM_KEY,
    METADATA_TOPIC,
    METADATA_TYPE,
    RUN_METADATA_FILE,
    SEG_RE,
    SEGMENT_PREFIX,
    BagError,
    atomic_write,
    is_bag_dir,
    yaml_dump,
    yaml_load,
)
from fd_bringup.bag.typestore import ensure_type, typestore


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
        self.last_ts = -(1 << 63)
        self.in_order = True      # every message so far written in time order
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
        info = yaml_load((seg_dir / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
        self.segments.append(info)
        self._write_top()

    def _write_top(self) -> None:
        atomic_write(self.root / 'metadata.yaml',
                      yaml_dump({'rosbag2_bagfile_information': merge_infos(self.segments)}))

    def write(self, handle: int, timestamp: int, data: bytes | memoryview) -> None:
        """Write one serialised (CDR) message with bag timestamp ``timestamp`` [ns]."""
        ts = int(timestamp)
        self._writer.write(self.topics[handle].conn, ts, data)
        if ts < self.last_ts:
            self.in_order = False
        self.last_ts = ts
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
        if len(self.segments) == 1 and self.in_order and self.compression == 'none':
            return self._adopt_segment()
        tmp = self.root / '.merging'
        shutil.rmtree(tmp, ignore_errors=True)
        w = Writer(tmp, version=BAG_VERSION, storage_plugin=self._plugin)
        if self.compression == 'zstd':
            # MCAP chunk compression: the file stays one plain MCAP that ros2 bag, Foxglove
            # and rosbags read without a decompression step
            w.set_compression(CompressionMode.STORAGE, CompressionFormat.ZSTD)
        for k, v in self.custom_data.items():
            w.set_custom_data(k, v)
        w.open()
        try:
            conns: dict[str, Any] = {}
            for t in self.topics:
                conns[t.name] = w.add_connection(t.name, t.msgtype, typestore=typestore(),
                                                 offered_qos_profiles=t.qos)
            for seg in sorted(d for d in self.root.iterdir() if SEG_RE.match(d.name)
                              and is_bag_dir(d)):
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
        self._merged_into(name, yaml_load((tmp / 'metadata.yaml').read_text()))
        shutil.rmtree(tmp, ignore_errors=True)
        return self.merged

    def _adopt_segment(self) -> Path:
        """:meth:`merge_segments` of a bag of one segment written in time order: that
        segment's file already is the merged file; it is renamed, not rewritten."""
        seg = next(d for d in self.root.iterdir() if SEG_RE.match(d.name) and is_bag_dir(d))
        info = yaml_load((seg / 'metadata.yaml').read_text())
        name = f'{self.root.name}_0{self.suffix}'
        os.replace(seg / f'{seg.name}{self.suffix}', self.root / name)
        self._merged_into(name, info)
        return self.merged

    def _merged_into(self, name: str, info: dict[str, Any]) -> None:
        """The bag is now the one file ``name`` (rosbag2 metadata ``info`` of it): the
        top-level metadata.yaml replaced atomically, then the segments removed."""
        bi = info['rosbag2_bagfile_information']
        bi['relative_file_paths'] = [name]
        for f in bi.get('files', []):
            f['path'] = name
        atomic_write(self.root / 'metadata.yaml', yaml_dump(info))
        for d in list(self.root.iterdir()):
            if SEG_RE.match(d.name.split('.')[0]):
                if d.is_dir():
                    shutil.rmtree(d, ignore_errors=True)
                else:
                    d.unlink(missing_ok=True)
        self.merged = self.root / name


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
