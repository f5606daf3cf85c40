"""Drive parameters: schema, example YAML, cross-field checks, shared-supply split."""

import dataclasses
import os

import pytest
import yaml
from fd_common.schema import ParameterError, build, specs_of, validate_mapping
from fd_drive.core import DriveParams, split_supply

CONFIG = os.path.join(os.path.dirname(__file__), '..', 'config', 'drive.yaml')


def test_example_yaml_is_valid_and_holds_the_defaults():
    with open(CONFIG) as fh:
        values = yaml.safe_load(fh)['/**/drive']['ros__parameters']
    p = build(DriveParams, validate_mapping(specs_of(DriveParams), values))
    assert p == DriveParams()


def test_every_field_has_a_description():
    for s in specs_of(DriveParams):
        assert s.description, s.name


def test_kz_spans_the_underlap_at_rated_current():
    p = DriveParams(rated_current=2.0)
    assert p.kz * p.rated_current == pytest.approx(p.underlap)


def test_cross_field_checks():
    with pytest.raises(ParameterError, match='tank_pressure'):
        DriveParams(tank_pressure=7e6).check()
    with pytest.raises(ParameterError, match='mu_static'):
        DriveParams(friction_model='stribeck', mu=0.5, mu_static=0.3).check()
    with pytest.raises(ParameterError, match='bulk_model'):
        DriveParams(bulk_model='foam').check()


def test_split_supply_relief_flows_add_up():
    p = DriveParams()
    q = split_supply(p, 4)
    ps = p.cracking_pressure + 1e5
    assert 4 * (ps - q.cracking_pressure) / q.relief_gain == pytest.approx(
        (ps - p.cracking_pressure) / p.relief_gain)
    assert q.pump_flow * 4 == pytest.approx(p.pump_flow)
    assert q.hose_volume * 4 == pytest.approx(p.hose_volume)
    assert dataclasses.replace(q, pump_flow=p.pump_flow, hose_volume=p.hose_volume,
                               relief_gain=p.relief_gain) == p
