"""Bags: the run bag layout (``layout``), the type store and CDR headers (``typestore``), the
segmented rosbag2 writer (``writer``) and reader (``reader``), all re-exported by ``bagio``;
QoS records (``bagqos``); the recorder and replay nodes.
"""
