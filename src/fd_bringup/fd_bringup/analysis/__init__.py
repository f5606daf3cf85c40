"""Pure analysis core of fd runs: ISO 2631-1 weighting, ride metrics, plots and reports.

No rclpy here, and no bag reading outside :mod:`.run_arrays` (a recorded run read into the
run dict, through the rosbags-only bag reader): callers pass numpy arrays (SI units, corner
order FL, FR, RL, RR). Plotting needs matplotlib (Agg canvas, no display).
"""

from .iso2631 import (
    AnalysisError,
    crest_factor_weighted,
    mtvv,
    running_rms,
    vdv,
    weight_signal,
    weighted_rms,
    weighting_gain,
    weighting_tf,
)
from .metrics import comfort_metrics, compare_runs, percent_change

__all__ = [
    'AnalysisError', 'crest_factor_weighted', 'mtvv', 'running_rms', 'vdv', 'weight_signal',
    'weighted_rms', 'weighting_gain', 'weighting_tf', 'comfort_metrics', 'compare_runs',
    'percent_change',
]
