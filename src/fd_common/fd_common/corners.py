"""The four corners of the car, in the one order every topic, array and table uses.

``fl`` front left, ``fr`` front right, ``rl`` rear left, ``rr`` rear right (REP 103 body
frame: x forward, y left). Pure: no rclpy.
"""

from __future__ import annotations

#: corner names, in the order of every per-corner array
CORNERS: tuple[str, str, str, str] = ('fl', 'fr', 'rl', 'rr')

#: corner name -> index into per-corner arrays
CORNER_INDEX: dict[str, int] = {c: i for i, c in enumerate(CORNERS)}

__all__ = ['CORNERS', 'CORNER_INDEX']
