"""The on-disk format of fd run bags that the writer and the reader share: layout, names,
the error type and the metadata.yaml helpers (rosbags only: no rclpy).

Layout of a recorded run (``fd_bringup.bag.recorder`` writes it through
:class:`~fd_bringup.bag.writer.SegmentedWriter`)::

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

The run metadata is also the first message of the first segment, on ``/fd/run_metadata``
(std_msgs/String, JSON, transient-local QoS so a replay re-latches it).
"""

from __future__ import annotations

import os
import re
from pathlib import Path
from typing import Any

import yaml
from fd_common.schema import FdError

METADATA_TOPIC = '/fd/run_metadata'
METADATA_TYPE = 'std_msgs/msg/String'
RUN_METADATA_FILE = 'run_metadata.json'
SEGMENT_PREFIX = 'seg_'
BAG_VERSION = 9          # rosbag2 metadata version of ROS 2 Jazzy (QoS in its v9 form)
CUSTOM_KEY = 'fd.run_metadata'

#: name of a segment folder (and, with a suffix, of its hard-linked file)
SEG_RE = re.compile(r'^seg_(\d{5,})$')


class BagError(FdError):
    """A bag is missing, empty, truncated, corrupt or lacks what was asked for."""


def is_bag_dir(p: Path) -> bool:
    """True when ``p`` holds a rosbag2 ``metadata.yaml`` (a closed bag or segment)."""
    return (p / 'metadata.yaml').is_file()


def yaml_dump(obj: Any) -> str:
    """``obj`` as the YAML of a rosbag2 metadata.yaml (keys in order, block style)."""
    dumper = getattr(yaml, 'CSafeDumper', yaml.SafeDumper)
    return yaml.dump(obj, Dumper=dumper, default_flow_style=False, sort_keys=False)


def yaml_load(text: str) -> Any:
    """A metadata.yaml's content (the C loader when PyYAML has it)."""
    loader = getattr(yaml, 'CSafeLoader', yaml.SafeLoader)
    return yaml.load(text, Loader=loader)


def atomic_write(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` through a synced temporary file and a rename: a reader
    sees the old file or the new one, never a torn one."""
    tmp = path.with_name(path.name + '.tmp')
    with open(tmp, 'w', encoding='utf-8') as f:
        f.write(text)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)
