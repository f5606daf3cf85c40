"""The bag library of fd runs in one namespace: writing rolling segments, reading them back
(rosbags only: no rclpy, so the analysis and the tests read bags without ROS).

Each subject lives in its own module; this one only re-exports their public names for the
callers that use ``bagio.iterate``, ``bagio.write_bag`` and so on:

* :mod:`fd_bringup.bag.layout`: the on-disk layout of a run bag, its names and
  :class:`BagError`;
* :mod:`fd_bringup.bag.typestore`: the type store (fd_msgs, the definitions a bag stores)
  and the raw CDR header fields;
* :mod:`fd_bringup.bag.writer`: :class:`SegmentedWriter` and :func:`write_bag`;
* :mod:`fd_bringup.bag.reader`: :func:`resolve`, :func:`iterate`, :func:`decode`, the run
  metadata.

The QoS records a bag stores are :mod:`fd_bringup.bag.bagqos`; the run arrays of the
analysis (``load_run_arrays``, ``run_meta``) are :mod:`fd_bringup.analysis.run_arrays`.
"""

from __future__ import annotations

from fd_bringup.bag.layout import (
    BAG_VERSION,
    CUSTOM_KEY,
    METADATA_TOPIC,
    METADATA_TYPE,
    RUN_METADATA_FILE,
    SEGMENT_PREFIX,
    BagError,
)
from fd_bringup.bag.reader import (
    BagLayout,
    Record,
    decode,
    find_bags,
    iterate,
    read_messages,
    read_run_metadata,
    resolve,
    topic_counts,
    topic_qos,
)
from fd_bringup.bag.typestore import (
    bag_typestore,
    ensure_type,
    has_header,
    header_stamp_ns,
    header_step,
    msg_dirs,
    typestore,
)
from fd_bringup.bag.writer import COMPRESSIONS, SegmentedWriter, merge_infos, write_bag

__all__ = [
    'BAG_VERSION', 'CUSTOM_KEY', 'METADATA_TOPIC', 'METADATA_TYPE', 'RUN_METADATA_FILE',
    'SEGMENT_PREFIX', 'BagError',
    'BagLayout', 'Record', 'decode', 'find_bags', 'iterate', 'read_messages',
    'read_run_metadata', 'resolve', 'topic_counts', 'topic_qos',
    'bag_typestore', 'ensure_type', 'has_header', 'header_stamp_ns', 'header_step', 'msg_dirs',
    'typestore',
    'COMPRESSIONS', 'SegmentedWriter', 'merge_infos', 'write_bag',
]
