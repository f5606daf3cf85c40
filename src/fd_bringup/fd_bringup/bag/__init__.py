"""Bags: the segmented rosbag2 writer and reader, QoS records, the recorder and replay nodes.
"""
