"""Capture files into the bag (rosbags only: no rclpy).

The nodes of a lockstep graph recorded with capture keep what they publish in capture files
(:mod:`fd_common.capture`); the recorder waits for them when the run ends
(:func:`wait_closed`) and writes their messages into its bag in time order
(:func:`merge_captures`). ``python -m fd_bringup.bag.capture DIR BAG`` writes the capture
files of ``DIR`` into a new bag ``BAG`` by hand (what is left when the recorder itself was
killed).
"""

from __future__ import annotations

import argparse
import mmap
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from fd_common.capture import (
    SUFFIX,
    CaptureContents,
    RowLayout,
    capture_files,
    capture_stem,
    ends_closed,
    scan_capture,
)

from fd_bringup.bag import bagqos
from fd_bringup.bag.typestore import typestore
from fd_bringup.bag.writer import SegmentedWriter

__all__ = ['run_files', 'wait_closed', 'merge_captures', 'main']


def run_files(capture_dir: str | Path, since: float | None = None) -> list[Path]:
    """The capture files of ``capture_dir`` written to at or after wall time ``since``
    (None: all): those of an earlier run into the same folder are left out."""
    files = capture_files(capture_dir)
    if since is None:
        return files
    out = []
    for f in files:
        try:
            if f.stat().st_mtime >= since:
                out.append(f)
        except OSError:
            continue
    return out


def _missing(capture_dir: Path, nodes: Sequence[str], since: float | None) -> list[str]:
    files = run_files(capture_dir, since)
    names = [f.name for f in files]
    out = [n for n in nodes if not any(x.startswith(capture_stem(n)) for x in names)]
    out += [f.name for f in files if not ends_closed(f)]
    return out


def wait_closed(capture_dir: str | Path, nodes: Sequence[str], timeout: float, *,
                since: float | None = None, sleep: Callable[[float], None] = time.sleep,
                clock: Callable[[], float] = time.monotonic) -> list[str]:
    """Wait until every node of ``nodes`` has a capture file in ``capture_dir`` and every
    file there (of this run: :func:`run_files` with ``since``) is closed, at most ``timeout``
    seconds; returns what is still missing or open (empty: all there)."""
    d = Path(capture_dir)
    t_end = clock() + timeout
    while True:
        missing = _missing(d, nodes, since)
        if not missing or clock() >= t_end:
            return missing
        sleep(0.05)


def canonical_cdr(msgtype: str) -> Callable[[bytes], bytes]:
    """``data -> data`` with the alignment padding zeroed: rclpy's ``serialize_message``
    leaves in the padding bytes whatever its buffer held (the values are the same, the bytes
    are not reproducible), DDS and rosbags write zeros; the length is padded to a multiple
    of 4 like a DDS payload. Decoded and encoded again with the
    bag's type store; a message that does not decode as its type is kept as it came."""
    st = typestore()
    des, ser = st.deserialize_cdr, st.serialize_cdr

    def fix(data: bytes) -> bytes:
        try:
            out = ser(des(data, msgtype), msgtype)
        except Exception:  # never lose a message over its padding
            return data
        # and to a whole number of 4 bytes, zero-filled, as a DDS payload
        return bytes(out) + bytes(-len(out) % 4)
    return fix


def row_builder(msgtype: str, layout: RowLayout) -> Callable[[int, bytes], bytes]:
    """``(stamp_ns, row) -> CDR`` of a topic kept as rows (:class:`fd_common.capture.
    RowLayout`): the message built with the bag's type store, its header stamp the record's,
    padded like a DDS payload (:func:`canonical_cdr`)."""
    st = typestore()
    cls, ser = st.types[msgtype], st.serialize_cdr
    header, time_ = st.types['std_msgs/msg/Header'], st.types['builtin_interfaces/msg/Time']
    consts: dict[str, Any] = dict(layout.consts)
    frame = consts.pop('header.frame_id', '')
    plan, pos = [], 0
    for name, kind, n in layout.fields:
        if kind not in ('f8', 'u8', 'bool', 'f8[]', 'bool[]'):
            raise ValueError(f'{msgtype}: row field {name} of unknown kind {kind!r}')
        plan.append((name, kind, pos, n))
        pos += n
    size = pos

    def build(ts: int, data: bytes) -> bytes:
        a = np.frombuffer(data, dtype='<f8')
        if a.size != size:
            raise ValueError(f'{msgtype}: a row of {a.size} values, its layout has {size}')
        kw = dict(consts)
        for name, kind, i, n in plan:
            if kind == 'f8':
                kw[name] = float(a[i])
            elif kind == 'u8':
                kw[name] = int(a[i])
            elif kind == 'bool':
                kw[name] = bool(a[i])
            elif kind == 'f8[]':
                kw[name] = a[i:i + n].copy()
            else:
                kw[name] = a[i:i + n] != 0.0
        kw['header'] = header(stamp=time_(sec=ts // 1_000_000_000, nanosec=ts % 1_000_000_000),
                              frame_id=frame)
        out = ser(cls(**kw), msgtype)
        return bytes(out) + bytes(-len(out) % 4)
    return build


_CDR_DTYPES = {'float64': '<f8', 'float32': '<f4', 'uint64': '<u8', 'int64': '<i8',
               'uint32': '<u4', 'int32': '<i4', 'uint16': '<u2', 'int16': '<i2',
               'uint8': 'u1', 'int8': 'i1', 'byte': 'u1', 'char': 'u1', 'bool': 'u1'}


def _base_type(node: Any) -> str | None:
    """The primitive type name of a rosbags field definition (element type of an array or
    sequence), None for a nested message or a string."""
    kind, detail = node
    if getattr(kind, 'name', '') == 'BASE':
        return detail[0] if detail[0] in _CDR_DTYPES else None
    if getattr(kind, 'name', '') in ('ARRAY', 'SEQUENCE'):
        return _base_type(detail[0])
    return None


class RowEncoder:
    """Many rows of one layout to CDR at once: a row layout gives messages of one fixed
    size (its strings are constants, its arrays of fixed length), so every message is a
    template (:func:`row_builder` of a zero row) with the row's numbers and the stamp
    written at fixed byte offsets. The offsets are found by building messages that differ
    in one value from the template; :meth:`encode` checks its first and last message
    against :func:`row_builder` and falls back to it when they differ."""

    def __init__(self, msgtype: str, layout: RowLayout) -> None:
        self.slow = row_builder(msgtype, layout)
        self.size = layout.size
        self.ok = False
        try:
            self._probe(msgtype, layout)
        except Exception:  # any surprise: message by message
            self.ok = False

    def _probe(self, msgtype: str, layout: RowLayout) -> None:
        defs = dict(typestore().fielddefs[msgtype][1])
        zero = np.zeros(self.size)
        tmpl = self.slow(0, zero.tobytes())
        self.template = np.frombuffer(tmpl, dtype=np.uint8)
        self.slots: list[tuple[int, int, str, bool]] = []   # row index, offset, dtype, bool

        def offset(b: bytes) -> int:
            d = np.flatnonzero(np.frombuffer(b, dtype=np.uint8) != self.template)
            if len(b) != len(tmpl) or d.size == 0:
                raise ValueError('not a fixed layout')
            return int(d[0])
        j = 0
        for name, kind, n in layout.fields:
            base = _base_type(defs[name])
            if base is None:
                raise ValueError(f'{name}: no primitive type')
            dt = _CDR_DTYPES[base]
            # a value whose lowest byte is not zero in its CDR type (little-endian)
            mark = 1.0 + (2.0 ** -52 if dt == '<f8' else 2.0 ** -23) if dt in ('<f8', '<f4') \
                else 1.0
            for _ in range(n):
                r = zero.copy()
                r[j] = mark
                self.slots.append((j, offset(self.slow(0, r.tobytes())), dt,
                                   kind.startswith('bool')))
                j += 1
        self.sec_off = offset(self.slow(1_000_000_000, zero.tobytes()))
        self.nsec_off = offset(self.slow(1, zero.tobytes()))
        self.ok = True

    def encode(self, stamps: np.ndarray, rows: np.ndarray) -> list[bytes]:
        """CDR of ``rows`` (n x size float64) stamped ``stamps`` [ns]."""
        n = len(stamps)
        if not self.ok or n == 0:
            return [self.slow(int(t), r.tobytes()) for t, r in zip(stamps, rows)]
        m = len(self.template)
        out = np.tile(self.template, (n, 1))

        def put(off: int, dt: str, vals: np.ndarray) -> None:
            w = np.dtype(dt).itemsize
            out[:, off:off + w] = np.ascontiguousarray(vals.astype(dt)).view(np.uint8).reshape(n, w)
        put(self.sec_off, '<i4', stamps // 1_000_000_000)
        put(self.nsec_off, '<u4', stamps % 1_000_000_000)
        for j, off, dt, is_bool in self.slots:
            put(off, dt, rows[:, j] != 0.0 if is_bool else rows[:, j])
        msgs = [bytes(row) for row in out.reshape(n, m)]
        for k in {0, n - 1}:
            if msgs[k] != self.slow(int(stamps[k]), rows[k].tobytes()):
                self.ok = False
                return [self.slow(int(t), r.tobytes()) for t, r in zip(stamps, rows)]
        return msgs


class _RowStream:
    """The CDR of one row topic's records, encoded a chunk at a time (:class:`RowEncoder`)
    in the order they are asked for."""

    CHUNK = 20000

    def __init__(self, enc: RowEncoder, buf: Any, c: CaptureContents) -> None:
        self.enc, self.buf, self.c = enc, buf, c
        self.seqs: list[int] = []
        self.pos = 0
        self.out: list[bytes] = []
        self.i = 0

    def next(self) -> bytes:
        if self.i == len(self.out):
            ks = self.seqs[self.pos:self.pos + self.CHUNK]
            self.pos += len(ks)
            c, buf = self.c, self.buf
            rows = np.stack([np.frombuffer(buf, dtype='<f8', count=c.lengths[k] // 8,
                                           offset=c.offsets[k]) for k in ks])
            if rows.shape[1] != self.enc.size:
                raise ValueError(f'{c.path}: rows of {rows.shape[1]} values, their layout '
                                 f'has {self.enc.size}')
            self.out = self.enc.encode(np.array([c.stamps[k] for k in ks], dtype=np.int64),
                                       rows)
            self.i = 0
        self.i += 1
        return self.out[self.i - 1]


def merge_captures(writer: SegmentedWriter, files: Sequence[Path], *,
                   before_first: Callable[[int], None] | None = None
                   ) -> tuple[dict[int, int], list[CaptureContents]]:
    """Write the messages of capture ``files`` into ``writer`` in the order of their stamps
    (equal stamps: in the order of the files, then of each file), the CDR padding zeroed
    (:func:`canonical_cdr`), rows built into messages (:func:`row_builder`). Returns the messages
    written per writer handle and the files' contents (``complete`` False: a node that
    did not close its file, its last whole record is the end). ``before_first(stamp)`` runs
    before the first message is written (the recorder writes the run metadata there)."""
    counts: dict[int, int] = {}
    contents: list[CaptureContents] = []
    maps: list[Any] = []
    handles: list[dict[int, int]] = []
    parts: list[tuple[np.ndarray, ...]] = []
    fixes: list[dict[int, Callable[..., bytes]]] = []
    fix_for: dict[str, Callable[[bytes], bytes]] = {}
    try:
        for fi, f in enumerate(files):
            with open(f, 'rb') as fh:
                size = fh.seek(0, 2)
                mm = mmap.mmap(fh.fileno(), 0, access=mmap.ACCESS_READ) if size else b''
            maps.append(mm)
            c = scan_capture(f, mm)
            contents.append(c)
            handles.append({tid: writer.add_topic(t.name, t.type, [bagqos.qos(
                reliable=t.reliable, transient_local=t.transient_local, depth=t.depth)])
                for tid, t in c.topics.items()})
            fixes.append({tid: fix_for.setdefault(t.type, canonical_cdr(t.type))
                          for tid, t in c.topics.items() if t.row is None})
            n = c.count
            parts.append((np.asarray(c.stamps, dtype=np.int64), np.full(n, fi, dtype=np.int64),
                          np.arange(n, dtype=np.int64)))
        if not parts or not sum(len(p[0]) for p in parts):
            return counts, contents
        ts = np.concatenate([p[0] for p in parts])
        fidx = np.concatenate([p[1] for p in parts])
        seq = np.concatenate([p[2] for p in parts])
        order = np.lexsort((seq, fidx, ts))
        if before_first is not None:
            before_first(int(ts[order[0]]))
        streams: dict[tuple[int, int], _RowStream] = {}
        ts_o, fi_o, k_o = ts[order].tolist(), fidx[order].tolist(), seq[order].tolist()
        for fi, k in zip(fi_o, k_o):     # each row topic's records, in the order written
            c = contents[fi]
            if c.rows[k]:
                key = (fi, c.topic_ids[k])
                st = streams.get(key)
                if st is None:
                    t = c.topics[key[1]]
                    st = streams[key] = _RowStream(RowEncoder(t.type, t.row), maps[fi], c)
                st.seqs.append(k)
        for t, fi, k in zip(ts_o, fi_o, k_o):
            c = contents[fi]
            tid = c.topic_ids[k]
            h = handles[fi][tid]
            if c.rows[k]:
                data = streams[(fi, tid)].next()
            else:
                o = c.offsets[k]
                data = fixes[fi][tid](maps[fi][o:o + c.lengths[k]])
            writer.write(h, t, data)
            counts[h] = counts.get(h, 0) + 1
    finally:
        for mm in maps:
            if isinstance(mm, mmap.mmap):
                mm.close()
    return counts, contents


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog='python -m fd_bringup.bag.capture',
                                 description='Write the capture files of a folder into a new '
                                 'bag (what the recorder does when a captured run ends).')
    ap.add_argument('capture_dir', type=Path)
    ap.add_argument('bag', type=Path, help='bag folder to create (must not exist)')
    ap.add_argument('--storage', default='mcap', choices=('mcap', 'sqlite3'))
    args = ap.parse_args(argv)
    files = capture_files(args.capture_dir)
    if not files:
        print(f'error: no *{SUFFIX} files in {args.capture_dir}', file=sys.stderr)
        return 2
    try:
        w = SegmentedWriter(args.bag, storage=args.storage, segment_duration=0.0)
    except Exception as e:
        print(f'error: {e}', file=sys.stderr)
        return 2
    try:
        counts, contents = merge_captures(w, files)
    except ValueError as e:
        print(f'error: {e}', file=sys.stderr)
        return 2
    finally:
        w.close(merge=True)
    open_ = [c.path.name for c in contents if not c.complete]
    print(f'{sum(counts.values())} messages from {len(files)} capture file(s) into {args.bag}'
          + (f' (not closed by their node: {", ".join(open_)})' if open_ else ''))
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
