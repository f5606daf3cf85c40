"""Pure core of the road / four-poster emulator (numpy only, no ROS).

>>> from fd_road.core import RoadModel, RoadParams
>>> z0, z0_dot = RoadModel(RoadParams(mode='bump', speed=20 / 3.6)).sample(1.045)
"""

from .model import HarmonicLines, RoadModel, describe, right_track_phases
from .params import (
    BUMP_READINGS,
    CORNERS,
    ISO_CLASSES,
    MODES,
    PATTERN_SIGNS,
    PATTERNS,
    PSEUDO_RANDOM_EXPONENT,
    SPEED_20KMH,
    SPEED_50KMH,
    THESIS_CH5_ROAD,
    THESIS_CH7_ROAD,
    WHEELBASE_LITERAL,
    RoadError,
    RoadParams,
    parse_corners,
    pattern_signs,
)
from .profile import Profile, load_profile
from .spectra import (
    ISO8608_GD0,
    ISO8608_N0,
    iso8608_lines,
    iso8608_psd,
    iso8608_rms,
    iso8608_spatial_psd,
    power_law_integral,
    pseudo_random_amplitudes,
    pseudo_random_rms,
    road_psd,
)

__all__ = [
    'BUMP_READINGS', 'PSEUDO_RANDOM_EXPONENT', 'THESIS_CH5_ROAD', 'THESIS_CH7_ROAD',
    'CORNERS', 'ISO8608_GD0', 'ISO8608_N0', 'ISO_CLASSES', 'MODES', 'PATTERNS', 'PATTERN_SIGNS',
    'SPEED_20KMH', 'SPEED_50KMH', 'WHEELBASE_LITERAL', 'HarmonicLines', 'Profile', 'RoadError',
    'RoadModel', 'RoadParams', 'describe', 'iso8608_lines', 'iso8608_psd', 'iso8608_rms',
    'iso8608_spatial_psd', 'load_profile', 'parse_corners', 'pattern_signs',
    'power_law_integral', 'pseudo_random_amplitudes', 'pseudo_random_rms', 'right_track_phases',
    'road_psd',
]
