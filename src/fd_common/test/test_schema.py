"""The parameter schema and lockstep bookkeeping (pure)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import pytest
from fd_common.lockstep import StepInbox, decimation, dt_ns
from fd_common.schema import (
    ParameterError,
    ParamSpec,
    build,
    markdown_table,
    pfield,
    replace_validated,
    specs_of,
    validate_mapping,
)


@dataclass(frozen=True)
class P:
    mass: float = pfield(1.0, 'mass', unit='kg', lo=1e-6)
    n: int = pfield(3, 'count', lo=1, hi=10)
    law: str = pfield('a', 'law', choices=('a', 'b'))
    on: bool = pfield(True, 'switch')
    k: tuple = pfield((1.0, 2.0), 'gains', lo=0.0, length=2)

    def check(self) -> None:
        if self.law == 'b' and self.n < 2:
            raise ParameterError('n: law b needs n >= 2')


BAD = [('mass', -1.0), ('mass', math.nan), ('mass', math.inf), ('mass', 'x'), ('n', 2.5),
       ('n', 11), ('n', True), ('law', 'c'), ('law', 3), ('on', 1), ('k', [1.0]),
       ('k', [1.0, -1.0]), ('k', 'ab'), ('k', [1.0, math.nan])]


@pytest.mark.parametrize('name,value', BAD)
def test_bad_values_refused_with_named_reason(name, value):
    specs = specs_of(P)
    with pytest.raises(ParameterError) as ei:
        validate_mapping(specs, {name: value})
    msg = str(ei.value)
    assert msg.startswith(name) and '\n' not in msg


def test_unknown_name_refused_and_defaults_filled():
    specs = specs_of(P)
    with pytest.raises(ParameterError, match='unknown'):
        validate_mapping(specs, {'mas': 2.0})
    v = validate_mapping(specs, {'mass': 2})
    assert v['mass'] == 2.0 and isinstance(v['mass'], float) and v['n'] == 3


def test_build_runs_cross_checks():
    v = validate_mapping(specs_of(P), {'law': 'b', 'n': 1})
    with pytest.raises(ParameterError, match='law b'):
        build(P, v)
    p = replace_validated(P(), mass=3.0)
    assert p.mass == 3.0
    with pytest.raises(ParameterError):
        replace_validated(P(), mass=-3.0)


def test_markdown_table_lists_every_parameter():
    t = markdown_table(specs_of(P))
    for name in ('mass', 'n', 'law', 'on', 'k'):
        assert f'`{name}`' in t


def test_param_spec_read_only_flag():
    s = ParamSpec('rate', 'float', 500.0, 'rate', unit='Hz', lo=1.0, read_only=True)
    assert s.full_description().endswith('[Hz]') and s.read_only


def test_decimation_and_dt():
    assert decimation(500.0, 100.0) == 5
    assert decimation(1000.0, 1000.0) == 1
    with pytest.raises(ParameterError):
        decimation(500.0, 300.0)
    assert dt_ns(500.0) == 2_000_000 and dt_ns(1000.0) == 1_000_000


def test_step_inbox_waits_for_all_inputs_in_any_order():
    box = StepInbox(('road', 'fl', 'fr'))
    box.put('fl', 0, 1.0)
    box.put('road', 1, 'r1')
    assert box.take(0) is None
    box.put('road', 0, 'r0')
    box.put('fr', 0, 2.0)
    got = box.take(0)
    assert got == {'road': 'r0', 'fl': 1.0, 'fr': 2.0}
    box.put('fl', 0, 9.0)      # late duplicate of a consumed step
    assert box.dropped == 1
    assert box.take(1, ('road',)) == {'road': 'r1'}
