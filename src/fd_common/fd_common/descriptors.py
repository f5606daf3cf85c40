"""ROS parameter descriptors of the schema entries (:class:`fd_common.schema.ParamSpec`):
type, description with unit, range, read-only; and the value a spec's default is declared with.
"""

from __future__ import annotations

from typing import Any

from rcl_interfaces.msg import (
    FloatingPointRange,
    IntegerRange,
    ParameterDescriptor,
    ParameterType,
)

from fd_common.schema import ParamSpec

BIG = 1.0e300
BIG_INT = 2**62

_PTYPE = {'float': ParameterType.PARAMETER_DOUBLE, 'int': ParameterType.PARAMETER_INTEGER,
          'bool': ParameterType.PARAMETER_BOOL, 'str': ParameterType.PARAMETER_STRING,
          'float_array': ParameterType.PARAMETER_DOUBLE_ARRAY}


def descriptor(spec: ParamSpec) -> ParameterDescriptor:
    """ROS descriptor of a schema entry: type, description with unit, range, read-only."""
    d = ParameterDescriptor(name=spec.name, type=_PTYPE[spec.kind],
                            description=spec.full_description(), read_only=spec.read_only)
    if spec.kind == 'float' and (spec.lo is not None or spec.hi is not None):
        d.floating_point_range = [FloatingPointRange(
            from_value=-BIG if spec.lo is None else float(spec.lo),
            to_value=BIG if spec.hi is None else float(spec.hi), step=0.0)]
    elif spec.kind == 'int' and (spec.lo is not None or spec.hi is not None):
        d.integer_range = [IntegerRange(
            from_value=-BIG_INT if spec.lo is None else int(spec.lo),
            to_value=BIG_INT if spec.hi is None else int(spec.hi), step=1)]
    if spec.choices:
        d.additional_constraints = 'one of: ' + ', '.join(spec.choices)
    return d


def param_value(spec: ParamSpec, value: Any) -> Any:
    """The value ``spec``'s parameter is declared with (float arrays as lists of floats)."""
    if spec.kind == 'float_array':
        return [float(v) for v in value]
    return value
