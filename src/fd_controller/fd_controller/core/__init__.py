"""Pure core of the fd controller: laws, rate estimation, demand -> current (no rclpy)."""

from .controller import Controller, ControllerExtras, ControlOutput
from .differentiator import RateEstimator, design_filter, frequency_response
from .params import LAWS, ControllerError, ControllerParams, preset

__all__ = [
    'LAWS',
    'ControlOutput',
    'Controller',
    'ControllerError',
    'ControllerExtras',
    'ControllerParams',
    'RateEstimator',
    'design_filter',
    'frequency_response',
    'preset',
]
