"""Reading fd run bags: finding the bag data of a path, topic counts and QoS, the serialised
records in order, decoding them, the run metadata (rosbags only: no rclpy).

The readers (:func:`iterate` and everything built on it, such as
:func:`fd_bringup.analysis.run_arrays.load_run_arrays`) accept a run bag, one segment, a plain
rosbag2 bag directory, a bare ``.mcap`` / ``.db3`` file, or a run directory holding one of
those under ``bag/``. A run bag is read from its complete segments, so a run killed before
its first rotation or during one still reads what was closed.
"""

from __future__ import annotations

import json
import os
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from rosbags.rosbag2 import Reader

from fd_bringup.bag.layout import (
    CUSTOM_KEY,
    METADATA_TOPIC,
    RUN_METADATA_FILE,
    SEG_RE,
    BagError,
    is_bag_dir,
    yaml_load,
)
from fd_bringup.bag.typestore import bag_typestore, ensure_type


@dataclass
class BagLayout:
    """Where the data of a bag argument is: ``parts`` are rosbag2 bag folders or files."""

    root: Path
    kind: str                     # 'run' | 'bag' | 'file'
    parts: list[Path] = field(default_factory=list)
    incomplete: list[Path] = field(default_factory=list)   # segments without metadata.yaml



def _segments(root: Path) -> tuple[list[Path], list[Path]]:
    done, partial = [], []
    try:
        entries = sorted(root.iterdir())
    except OSError:
        return [], []
    for d in entries:
        if d.is_dir() and SEG_RE.match(d.name):
            (done if is_bag_dir(d) else partial).append(d)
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
    if is_bag_dir(p):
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
            if d.is_dir() and not SEG_RE.match(d.name) and (
                    is_bag_dir(d) or _segments(d)[0]):
                if not any(d.is_relative_to(b) for b in out):
                    out.append(d)
        if out:
            break
    if not out:
        raise BagError(f'{p}: no bag in this directory or below it')
    return out


def _open_reader(part: Path):
    try:
        r = Reader(part)
        r.open()
    except FileNotFoundError as e:
        raise BagError(f'{part}: {e}') from None
    except Exception as e:
        raise BagError(f'{part}: unreadable bag ({_one_line(e)})') from None
    return r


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
            info = yaml_load((part / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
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
