"""Road parameters: schema, cross-field checks, example YAML files, describe()."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import pytest
import yaml
from fd_common.schema import (
    FdError,
    ParameterError,
    build,
    replace_validated,
    specs_of,
    validate_mapping,
)
from fd_road.core import (
    MODES,
    SPEED_20KMH,
    WHEELBASE_LITERAL,
    RoadModel,
    RoadParams,
    describe,
    parse_corners,
)

CONFIG = Path(__file__).resolve().parents[1] / 'config'


def _one_line(exc: BaseException) -> str:
    msg = str(exc)
    assert msg and '\n' not in msg
    return msg


def test_defaults_are_valid_and_documented():
    p = RoadParams()
    p.check()
    specs = specs_of(RoadParams)
    assert len({s.name for s in specs}) == len(dataclasses.fields(RoadParams))
    for s in specs:
        assert s.description, s.name
        if s.kind == 'float':
            assert s.unit, f'{s.name} has no unit'
    assert p.mode == 'zero'
    assert math.isclose(p.wheelbase, 1.025 + 3.204)
    assert math.isclose(WHEELBASE_LITERAL, 4.229)


def test_negative_speed_refused_by_schema_and_check():
    with pytest.raises(ParameterError) as e:
        validate_mapping(specs_of(RoadParams), {'speed': -1.0})
    assert 'speed' in _one_line(e.value)
    with pytest.raises(ParameterError) as e:
        RoadParams(mode='four_poster', speed=-3.0).check()
    assert 'speed' in _one_line(e.value)
    with pytest.raises(FdError):
        RoadModel(RoadParams(mode='road_sine', speed=-1.0))


@pytest.mark.parametrize('mode', ['road_sine', 'pseudo_random', 'iso8608', 'bump'])
def test_zero_speed_refused_where_needed(mode):
    with pytest.raises(ParameterError) as e:
        RoadParams(mode=mode, speed=0.0).check()
    assert 'speed' in _one_line(e.value)


def test_zero_speed_allowed_on_the_four_poster():
    RoadModel(RoadParams(mode='four_poster', speed=0.0))


def test_nan_amplitude_refused_through_schema():
    with pytest.raises(ParameterError) as e:
        validate_mapping(specs_of(RoadParams), {'amplitude': float('nan')})
    assert 'amplitude' in _one_line(e.value)
    with pytest.raises(ParameterError):
        replace_validated(RoadParams(), amplitude=float('nan'))
    with pytest.raises(ParameterError):
        RoadModel(RoadParams(mode='four_poster', amplitude=float('nan')))


def test_unknown_mode_and_pattern_refused():
    with pytest.raises(ParameterError) as e:
        validate_mapping(specs_of(RoadParams), {'mode': 'washboard'})
    assert 'washboard' in _one_line(e.value)
    with pytest.raises(ParameterError):
        RoadModel(RoadParams(mode='washboard'))
    with pytest.raises(ParameterError):
        RoadModel(RoadParams(mode='four_poster', pattern='twist'))
    with pytest.raises(ParameterError):
        validate_mapping(specs_of(RoadParams), {'modes': 'zero'})  # typo'd name


def test_cross_field_checks():
    with pytest.raises(ParameterError):
        RoadParams(mode='sine_sweep', sweep_kind='log', sweep_f0=0.0).check()
    with pytest.raises(ParameterError):
        RoadParams(mode='sine_sweep', sweep_steps=()).check()
    with pytest.raises(ParameterError):
        RoadParams(mode='iso8608', iso_n_min=3.0, iso_n_max=2.0).check()
    with pytest.raises(ParameterError):
        RoadParams(mode='bump', bump_corners='rx').check()
    with pytest.raises(ParameterError):
        RoadParams(mode='bump', bump_corners=' , ').check()
    with pytest.raises(ParameterError):
        RoadParams(mode='csv').check()


def test_frequency_above_rig_limit():
    with pytest.raises(ParameterError) as e:
        RoadParams(mode='four_poster', frequency=30.0).check()
    assert '30' in _one_line(e.value)
    with pytest.raises(ParameterError):
        RoadParams(mode='sine_sweep', sweep_steps=(1.0, 26.0)).check()
    with pytest.raises(ParameterError):
        RoadParams(mode='sine_sweep', sweep_kind='linear', sweep_f1=40.0).check()
    m = RoadModel(RoadParams(mode='four_poster', frequency=30.0, enforce_limits=False))
    assert len(m.warnings) == 1 and '30' in m.warnings[0]


def test_parse_corners():
    assert parse_corners('rr') == (3,)
    assert parse_corners('fr, FL') == (0, 1)
    assert parse_corners('fl fl rl') == (0, 2)


@pytest.mark.parametrize('name', ['road_default.yaml', 'four_poster_bounce.yaml',
                                  'bump_rr.yaml'])
def test_example_yaml_files_build(name):
    doc = yaml.safe_load((CONFIG / name).read_text())
    values = validate_mapping(specs_of(RoadParams), doc['road']['ros__parameters'])
    p = build(RoadParams, values)
    m = RoadModel(p)
    z, zd = m.sample(1.0)
    assert z.shape == (4,) and zd.shape == (4,)
    assert m.warnings == []
    if name == 'bump_rr.yaml':
        assert math.isclose(p.speed, SPEED_20KMH)


@pytest.mark.parametrize('mode', [m for m in MODES if m != 'csv'])
def test_describe_is_one_line(mode):
    p = RoadParams(mode=mode)
    text = describe(p)
    assert text and '\n' not in text and mode.split('_')[0] in text
