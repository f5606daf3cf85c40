"""Parameters of the ``recorder`` node (pure: the scenario validator imports this module).

See :mod:`fd_bringup.bag.recorder` for what the recorder does and
:mod:`fd_bringup.bag.layout` for the layout of the bags it writes.
"""

from __future__ import annotations

from fd_common.capture import RECORDED_TOPICS, is_pattern, topic_list
from fd_common.params import node_schema
from fd_common.schema import ParamSpec

#: Topics recorded when ``topics`` is empty (relative names resolve in the recorder's
#: namespace, the root namespace in the graph).
DEFAULT_TOPICS: tuple[str, ...] = RECORDED_TOPICS

__all__ = ['DEFAULT_TOPICS', 'RECORDER_SPECS', 'recorder_specs', 'node_specs', 'topic_list',
           'is_pattern']

RECORDER_SPECS: list[ParamSpec] = [
    ParamSpec('output', 'str', '', 'bag directory to create (must not exist); empty: '
              'fd_bag_<date>_<time> in the working directory', read_only=True),
    ParamSpec('storage', 'str', 'mcap', 'rosbag2 storage plugin of the segments',
              choices=('mcap', 'sqlite3'), read_only=True),
    ParamSpec('topics', 'str', '', 'comma list of topics to record; items with * ? [ are '
              'fnmatch patterns matched against the live graph; empty: every graph topic '
              '(road/profile, plant/*, controller/status, /<c>/damper_motion, valve_current, '
              'friction_force, drive_state, /diagnostics)', read_only=True),
    ParamSpec('segment_duration', 'float', 1.0, 'wall time after which the open segment is '
              'closed and a new one started; bounds what a SIGKILL can lose (0: one segment)',
              unit='s', lo=0.0, hi=86400.0, read_only=True),
    ParamSpec('merge_on_close', 'bool', True, 'when the recorder stops, merge the segments '
              'into one file (a plain one-file rosbag2 bag); false keeps the segments',
              read_only=True),
    ParamSpec('compression', 'str', 'none', 'compression of the merged file: none, or zstd '
              '(MCAP chunk compression, read by ros2 bag, Foxglove and rosbags as is; mcap '
              'storage with merge_on_close only)', choices=('none', 'zstd'), read_only=True),
    ParamSpec('log_time', 'str', 'auto', 'bag timestamp of a message: receive (wall clock at '
              'reception, as ros2 bag record), header (its header stamp: sim time in lockstep; '
              'node clock for types without a header) or auto (header in lockstep, receive in '
              'realtime)', choices=('auto', 'receive', 'header'), read_only=True),
    ParamSpec('queue_depth', 'int', 1000, 'KEEP_LAST depth of every subscription (the '
              'lockstep master keeps the recorder within recorder_lag steps, far below it)',
              lo=1, hi=1000000, read_only=True),
    ParamSpec('metadata_json', 'str', '', 'run metadata as a JSON object (fdsim passes the '
              'graph description: scenario, seed, mode and the parameters of every node)',
              read_only=True),
    ParamSpec('metadata_file', 'str', '', 'path of a JSON file with run metadata (merged '
              'under metadata_json)', read_only=True),
    ParamSpec('drain_time', 'float', 0.1, 'after SIGINT/SIGTERM keep taking messages until none '
              'arrived for this long (own process only), then close', unit='s', lo=0.0,
              hi=10.0, read_only=True),
    ParamSpec('drain_max', 'float', 10.0, 'longest drain after SIGINT/SIGTERM (the drain '
              'goes on while messages keep arriving: a recorder that fell behind on a loaded '
              'machine takes its backlog)', unit='s', lo=0.0, hi=60.0, read_only=True),
    ParamSpec('capture_nodes', 'str', '', 'with capture_dir (a captured lockstep run: the '
              'nodes keep what they publish, fd_common.capture): comma list of the nodes '
              'whose capture files the recorder waits for when it stops (at most drain_max) '
              'before it writes them into the bag', read_only=True),
    ParamSpec('discovery_period', 'float', 0.5, 'period of matching topic patterns against the '
              'graph (wall clock)', unit='s', lo=0.05, hi=60.0, read_only=True),
]


def recorder_specs() -> list[ParamSpec]:
    """The recorder's own parameters (without the common ones)."""
    return list(RECORDER_SPECS)


def node_specs() -> list[ParamSpec]:
    """Every parameter of the recorder node: the common ones plus :data:`RECORDER_SPECS`."""
    return node_schema(500.0, recorder_specs())
