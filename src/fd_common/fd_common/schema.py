"""One parameter schema for every node and core (no rclpy here).

A core declares its parameters as a frozen dataclass whose fields are made with
:func:`pfield`; the field metadata (unit, range, choices, read-only flag, description)
is the single source from which

* the node declares its ROS parameters with descriptors (``fd_common.ros``),
* YAML files are validated before a run (:func:`validate_mapping`),
* the README parameter tables are generated (:func:`markdown_table`).

Values are SI (REP 103). Validation errors are :class:`ParameterError` with a one-line
message that names the parameter and the bad value.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any


class FdError(ValueError):
    """Base of the project's errors; the message is a one-line reason for the user."""


class ParameterError(FdError):
    """A parameter value was refused; the message names the parameter and the value."""


@dataclass(frozen=True)
class ParamSpec:
    """Schema entry of one parameter.

    ``kind`` is one of ``float``, ``int``, ``bool``, ``str``, ``float_array``.
    ``lo``/``hi`` bound numbers (inclusive) and every element of a float array.
    ``length`` fixes an array's length (None: any length >= 1).
    ``read_only`` parameters can only be set at start-up (YAML / overrides).
    """

    name: str
    kind: str
    default: Any
    description: str = ''
    unit: str = ''
    lo: float | None = None
    hi: float | None = None
    choices: tuple[str, ...] | None = None
    length: int | None = None
    read_only: bool = False
    allow_empty: bool = False

    def full_description(self) -> str:
        unit = f' [{self.unit}]' if self.unit else ''
        return f'{self.description}{unit}'

    def validate(self, value: Any) -> Any:
        """Return ``value`` normalised to the spec's type or raise :class:`ParameterError`."""
        return _validate(self, value)


def pfield(default: Any, description: str, *, unit: str = '', lo: float | None = None,
           hi: float | None = None, choices: Sequence[str] | None = None,
           length: int | None = None, read_only: bool = False, allow_empty: bool = False):
    """Dataclass field carrying its parameter schema in ``metadata['fd']``."""
    meta = {'fd': dict(description=description, unit=unit, lo=lo, hi=hi,
                       choices=tuple(choices) if choices else None, length=length,
                       read_only=read_only, allow_empty=allow_empty)}
    if isinstance(default, (list, tuple)):
        default_t = tuple(default)
        return field(default_factory=lambda: default_t, metadata=meta)
    return field(default=default, metadata=meta)


def _kind_of(default: Any, annotation: Any) -> str:
    if isinstance(default, bool):
        return 'bool'
    if isinstance(default, int):
        return 'int'
    if isinstance(default, float):
        return 'float'
    if isinstance(default, str):
        return 'str'
    if isinstance(default, tuple):
        return 'float_array'
    raise TypeError(f'unsupported parameter default {default!r} ({annotation})')


def specs_of(cls_or_obj: Any, prefix: str = '') -> list[ParamSpec]:
    """Parameter specs of a dataclass made with :func:`pfield` fields."""
    out = []
    for f in dataclasses.fields(cls_or_obj):
        meta = f.metadata.get('fd')
        if meta is None:
            continue
        if f.default is not dataclasses.MISSING:
            default = f.default
        else:
            default = f.default_factory()  # type: ignore[misc]
        if isinstance(cls_or_obj, type):
            value = default
        else:
            value = getattr(cls_or_obj, f.name)
        kind = _kind_of(default, f.type)
        if kind == 'float_array':
            value = tuple(float(v) for v in value)
        out.append(ParamSpec(name=prefix + f.name, kind=kind, default=value, **meta))
    return out


def _finite(spec: ParamSpec, x: float) -> float:
    if not math.isfinite(x):
        raise ParameterError(f'{spec.name}: {x!r} is not a finite number')
    if spec.lo is not None and x < spec.lo:
        raise ParameterError(f'{spec.name}: {x!r} is below the minimum {spec.lo}'
                             f'{" " + spec.unit if spec.unit else ""}')
    if spec.hi is not None and x > spec.hi:
        raise ParameterError(f'{spec.name}: {x!r} is above the maximum {spec.hi}'
                             f'{" " + spec.unit if spec.unit else ""}')
    return x


def _validate(spec: ParamSpec, value: Any) -> Any:
    k = spec.kind
    if k == 'bool':
        if not isinstance(value, bool):
            raise ParameterError(f'{spec.name}: expected true/false, got {value!r}')
        return value
    if k == 'int':
        if isinstance(value, bool) or not isinstance(value, int):
            raise ParameterError(f'{spec.name}: expected an integer, got {value!r}')
        _finite(spec, float(value))
        return int(value)
    if k == 'float':
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ParameterError(f'{spec.name}: expected a number, got {value!r}')
        return _finite(spec, float(value))
    if k == 'str':
        if not isinstance(value, str):
            raise ParameterError(f'{spec.name}: expected a string, got {value!r}')
        if spec.choices is not None and value not in spec.choices:
            raise ParameterError(f'{spec.name}: {value!r} is not one of {", ".join(spec.choices)}')
        return value
    if k == 'float_array':
        if isinstance(value, (str, bytes)) or not isinstance(value, Iterable):
            raise ParameterError(f'{spec.name}: expected a list of numbers, got {value!r}')
        vals = list(value)
        if not vals and not spec.allow_empty:
            raise ParameterError(f'{spec.name}: the list is empty')
        if spec.length is not None and len(vals) != spec.length:
            raise ParameterError(f'{spec.name}: expected {spec.length} values, got {len(vals)}')
        out = []
        for v in vals:
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                raise ParameterError(f'{spec.name}: expected numbers, got {v!r}')
            out.append(_finite(spec, float(v)))
        return tuple(out)
    raise ParameterError(f'{spec.name}: unknown kind {k}')


def validate_mapping(specs: Iterable[ParamSpec], values: Mapping[str, Any], *,
                     strict: bool = True) -> dict[str, Any]:
    """Validate a name → value mapping (e.g. from YAML) against ``specs``.

    Returns the full set of values (defaults filled in). With ``strict`` unknown names
    are refused, so a typo in a YAML file is an error rather than silently ignored.
    """
    by_name = {s.name: s for s in specs}
    out = {s.name: s.default for s in by_name.values()}
    for name, value in values.items():
        if name not in by_name:
            if strict:
                raise ParameterError(f'{name}: unknown parameter')
            continue
        out[name] = by_name[name].validate(value)
    return out


def build(cls: type, values: Mapping[str, Any], prefix: str = '') -> Any:
    """Instantiate a params dataclass from validated ``prefix + name`` values."""
    kw = {}
    for f in dataclasses.fields(cls):
        key = prefix + f.name
        if key in values:
            kw[f.name] = values[key]
    obj = cls(**kw)
    check = getattr(obj, 'check', None)
    if check is not None:
        check()
    return obj


def replace_validated(obj: Any, **changes: Any) -> Any:
    """``dataclasses.replace`` with every change validated against the field's schema."""
    specs = {s.name: s for s in specs_of(type(obj))}
    clean = {}
    for k, v in changes.items():
        if k not in specs:
            raise ParameterError(f'{k}: unknown parameter')
        clean[k] = specs[k].validate(v)
    new = dataclasses.replace(obj, **clean)
    check = getattr(new, 'check', None)
    if check is not None:
        check()
    return new


def markdown_table(specs: Iterable[ParamSpec]) -> str:
    """A Markdown table of parameters for the README."""
    rows = ['| parameter | default | unit | range | runtime | description |',
            '|---|---|---|---|---|---|']
    for s in specs:
        if s.choices:
            rng = ' / '.join(s.choices)
        elif s.lo is not None or s.hi is not None:
            rng = f'[{"" if s.lo is None else s.lo}, {"" if s.hi is None else s.hi}]'
        else:
            rng = ''
        rows.append(f'| `{s.name}` | `{s.default}` | {s.unit} | {rng} | '
                    f'{"read-only" if s.read_only else "yes"} | {s.description} |')
    return '\n'.join(rows)


def flatten(mapping: dict[str, Any], prefix: str = '') -> dict[str, Any]:
    """Nested parameter mappings to dotted names, as ROS 2 does (``{'a': {'b': 1}}`` →
    ``{'a.b': 1}``)."""
    out: dict[str, Any] = {}
    for k, v in mapping.items():
        name = f'{prefix}{k}'
        if isinstance(v, dict):
            out.update(flatten(v, name + '.'))
        else:
            out[name] = v
    return out


def nest(flat: dict[str, Any]) -> dict[str, Any]:
    """Inverse of :func:`flatten` (tuples become lists), for writing parameter files."""
    out: dict[str, Any] = {}
    for k, v in flat.items():
        parts = k.split('.')
        d = out
        for p in parts[:-1]:
            d = d.setdefault(p, {})
        d[parts[-1]] = list(v) if isinstance(v, tuple) else v
    return out
