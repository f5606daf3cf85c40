"""Parameter dataclasses, presets, flat naming and the example YAML files."""

import pathlib

import pytest
import yaml
from fd_common.schema import ParameterError, replace_validated
from fd_plant.core import (
    PRESETS,
    FullCarParams,
    OneDofParams,
    QuarterCarParams,
    SensorParams,
    flat_specs,
    flatten_nested,
    make_plant,
    params_from_flat,
)

CONFIG = pathlib.Path(__file__).resolve().parents[1] / 'config'


def test_defaults_and_presets_are_valid():
    for cls in (OneDofParams, QuarterCarParams, FullCarParams, SensorParams):
        cls().check()
    for name, p in PRESETS.items():
        p.check()
        model = {'OneDofParams': 'one_dof', 'QuarterCarParams': 'quarter_car',
                 'FullCarParams': 'full_car'}[type(p).__name__]
        make_plant(model, name)


def test_a_b_readings():
    lit, alt = PRESETS['orion_literal'], PRESETS['orion_wheelbase']
    assert lit.wheelbase_for_delay == pytest.approx(lit.a + lit.b)
    assert alt.a == pytest.approx(1.025)
    assert alt.a + alt.b == pytest.approx(alt.wheelbase_for_delay) == pytest.approx(2.5)


def test_quarter_car_damping_follows_n3():
    p = QuarterCarParams()
    assert p.c == pytest.approx(2 * 0.25 * (12000 / 165) ** 0.5 * 165)   # ~704 N s/m


@pytest.mark.parametrize('change', [{'m1': -1.0}, {'ks': 0.0}, {'zeta': float('nan')},
                                    {'corner': 4}])
def test_bad_quarter_values_are_refused(change):
    with pytest.raises(ParameterError):
        replace_validated(QuarterCarParams(), **change)


def test_check_refuses_nonpositive_and_non_finite():
    with pytest.raises(ParameterError, match='j_beta'):
        FullCarParams(j_beta=0.0).check()
    with pytest.raises(ParameterError, match='m'):
        OneDofParams(m=float('inf')).check()
    with pytest.raises(ParameterError, match='c_corner'):
        FullCarParams(c_corner=(1.0, 2.0)).check()
    with pytest.raises(ParameterError, match='integrator'):
        FullCarParams(integrator='euler').check()


def test_flat_roundtrip_and_preset_defaults():
    specs = flat_specs('full_car', 'orion_wheelbase')
    names = {s.name for s in specs}
    assert 'full_car.wheelbase_for_delay' in names and 'full_car.c_corner' in names
    flat = {s.name: s.default for s in specs}
    flat['model'] = 'full_car'            # names outside the prefix are ignored
    flat['full_car.k1'] = 25000
    p = params_from_flat('full_car', flat)
    assert p.k1 == 25000.0 and p.b == pytest.approx(1.475)
    assert params_from_flat('full_car', {}, preset='orion_wheelbase') == \
        PRESETS['orion_wheelbase']
    with pytest.raises(ParameterError, match='full_car.k9'):
        params_from_flat('full_car', {'full_car.k9': 1.0})
    with pytest.raises(ParameterError, match='full_car.c_corner'):
        params_from_flat('full_car', {'full_car.c_corner': [1.0, 2.0, 3.0]})


@pytest.mark.parametrize('fname', sorted(p.name for p in CONFIG.glob('plant_*.yaml')))
def test_example_yaml_files_load(fname):
    doc = yaml.safe_load((CONFIG / fname).read_text())
    flat = flatten_nested(doc['plant']['ros__parameters'])
    model = flat['model']
    params = params_from_flat(model, flat)
    assert params == type(params)()       # the examples show the defaults
    params_from_flat('sensor', flat).check()
    make_plant(model, params)


def test_required_example_files_exist():
    assert (CONFIG / 'plant_full_car.yaml').is_file()
    assert (CONFIG / 'plant_quarter_car.yaml').is_file()
