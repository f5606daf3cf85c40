"""Shared schema and ROS helpers of the fd graph."""
