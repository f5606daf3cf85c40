"""Message types of fd bags: the rosbags type store with fd_msgs, the definitions a bag stores,
and the raw CDR header fields read without deserialising (rosbags only: no rclpy).
"""

from __future__ import annotations

import os
import struct
from collections.abc import Sequence
from functools import lru_cache
from pathlib import Path
from typing import Any

from fd_common.repo import find_repo
from rosbags.typesys import Stores, get_types_from_idl, get_types_from_msg, get_typestore

from fd_bringup.bag.layout import BagError


def msg_dirs(pkg: str = 'fd_msgs') -> list[Path]:
    """Folders that may hold ``<pkg>``'s ``.msg`` files: the source tree, then the ament
    prefixes (``<prefix>/share/<pkg>/msg``)."""
    out: list[Path] = []
    repo = find_repo()
    if repo is not None:
        out.append(repo / 'src' / pkg / 'msg')
    for pre in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep):
        if pre:
            out.append(Path(pre) / 'share' / pkg / 'msg')
    return [p for p in out if p.is_dir()]


@lru_cache(maxsize=1)
def typestore():
    """rosbags typestore of ROS 2 Jazzy with fd_msgs registered from their ``.msg`` files."""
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
