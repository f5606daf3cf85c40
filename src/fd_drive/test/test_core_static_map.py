"""Static map (N40-N42) and its inverse, against closed forms and flow balances."""

import dataclasses
import math

import numpy as np
import pytest
from fd_drive.core import (
    DriveParams,
    current_for_normal_force,
    linear_gains,
    min_pressure_closed_form,
    normal_force_for_current,
    pressure_range,
    spool_for_pressure,
    static_pressure,
    static_supply_pressure,
)
from fd_drive.core.hydraulics import flow_areas

P = DriveParams()
U = P.underlap


def n40(z, ps, u):
    return ps * (u * u + z * z + 2 * u * z) / (2 * (u * u + z * z))


def test_n40_closed_form():
    z = np.linspace(-U, U, 41)
    np.testing.assert_allclose(static_pressure(z, P, leakage=False, ps=6e6), n40(z, 6e6, U),
                               rtol=1e-12, atol=1e-6)


def test_n42_minimum_and_maximum():
    ps = 6e6
    lo, hi = pressure_range(P, leakage=True, ps=ps)
    assert lo == pytest.approx(ps / (1 + 4 * (1 + P.leakage_coefficient) ** 2), rel=1e-12)
    assert lo == pytest.approx(min_pressure_closed_form(P, ps), rel=1e-12)
    # symmetry of the leakage law: PA(+u) = Ps - PA(-u)
    assert hi == pytest.approx(ps - lo, rel=1e-12)
    assert lo == pytest.approx(2.3e5, rel=0.02)     # the ~2 bar back-pressure (§6.1.3)


@pytest.mark.parametrize('leak', [False, True])
@pytest.mark.parametrize('ideal', [False, True])
def test_static_map_monotone(leak, ideal):
    p = dataclasses.replace(P, ideal_supply=ideal)
    z = np.linspace(-U, U, 2001)
    pa = static_pressure(z, p, leakage=leak)
    assert np.all(np.diff(pa) > 0.0)


def test_static_supply_flow_balance():
    """Physical supply: Qp = Q1 + max(Ps-Pc, 0)/krv with Q1 = Q3 from the orifice law."""
    p = dataclasses.replace(P, ideal_supply=False)
    for z in np.linspace(-U, U, 15):
        for leak in (False, True):
            ps = static_supply_pressure(z, p, leakage=leak)
            pa = static_pressure(z, p, leakage=leak)
            a1, a3 = flow_areas(z, p, leak)
            q1 = a1 * math.sqrt(2 * max(ps - pa, 0.0) / p.oil_density)
            q3 = a3 * math.sqrt(2 * max(pa - p.tank_pressure, 0.0) / p.oil_density)
            qrv = max(ps - p.cracking_pressure, 0.0) / p.relief_gain
            assert q1 == pytest.approx(q3, rel=1e-9, abs=1e-15)
            assert q1 + qrv == pytest.approx(p.pump_flow, rel=1e-9)


def test_kp_is_slope_of_n40_at_centre():
    p = dataclasses.replace(P, ideal_supply=True)
    g = linear_gains(p, 0.0)
    assert g.kp == pytest.approx(p.cracking_pressure / U, rel=1e-12)
    for z0 in (-0.5 * U, 0.3 * U):
        g = linear_gains(p, z0)
        dz = 1e-6 * U
        slope = (n40(z0 + dz, g.ps, U) - n40(z0 - dz, g.ps, U)) / (2 * dz)
        assert g.kp == pytest.approx(slope, rel=1e-6)


@pytest.mark.parametrize('leak', [False, True])
@pytest.mark.parametrize('ps', [None, 6e6])
def test_spool_inverse_roundtrip(leak, ps):
    z = np.linspace(-0.999 * U, 0.999 * U, 101)
    pa = static_pressure(z, P, leakage=leak, ps=ps)
    z2 = spool_for_pressure(pa, P, leakage=leak, ps=ps)
    pa2 = static_pressure(z2, P, leakage=leak, ps=ps)
    np.testing.assert_allclose(pa2, pa, rtol=1e-4)


@pytest.mark.parametrize('leak', [False, True])
@pytest.mark.parametrize('ps', [None, 6e6])
def test_force_roundtrip_within_one_percent(leak, ps):
    lo, hi = pressure_range(P, leakage=leak, ps=ps)
    fn = np.linspace(lo * P.pad_area, hi * P.pad_area, 200)[1:-1]
    i, z, pa_d = current_for_normal_force(fn, P, leakage=leak, ps=ps)
    assert np.all(np.abs(i) <= P.rated_current)
    np.testing.assert_allclose(pa_d, fn / P.pad_area, rtol=1e-12)
    fn2 = normal_force_for_current(i, P, leakage=leak, ps=ps)
    np.testing.assert_allclose(fn2, fn, rtol=1e-2)


def test_demand_clipping_and_scalars():
    i0, z0, pa0 = current_for_normal_force(0.0, P)
    assert isinstance(i0, float) and isinstance(z0, float)
    assert i0 == pytest.approx(-P.rated_current) and z0 == pytest.approx(-U)
    assert pa0 == pytest.approx(pressure_range(P)[0])
    i1, z1, _ = current_for_normal_force(1e9, P)
    assert i1 == pytest.approx(P.rated_current)
    # vectorised equals scalar
    fn = np.array([100.0, 1000.0, 3000.0])
    iv, _, _ = current_for_normal_force(fn, P)
    for k in range(3):
        assert iv[k] == pytest.approx(current_for_normal_force(float(fn[k]), P)[0], rel=1e-12)
    # without leakage the floor is the tank pressure: zero force is reachable
    assert normal_force_for_current(-P.rated_current, P, leakage=False) == pytest.approx(0.0)


def test_array_supply_pressure_without_leakage():
    ps = np.array([1e6, 6e6])
    z = spool_for_pressure(np.array([5e5, 3e6]), P, leakage=False, ps=ps)
    np.testing.assert_allclose(z, [0.0, 0.0], atol=1e-15)


@pytest.mark.parametrize('leak', [False, True])
@pytest.mark.parametrize('ps', [None, 5e6])
def test_scalar_fast_path_equals_vector_path(leak, ps):
    z = np.linspace(-U, U, 9)
    pa = static_pressure(z, P, leakage=leak, ps=ps)
    i = np.linspace(-1.2, 1.2, 9)
    fn = normal_force_for_current(i, P, leakage=leak, ps=ps)
    zi = spool_for_pressure(pa, P, leakage=leak, ps=ps)
    cur, zc, pad = current_for_normal_force(fn, P, leakage=leak, ps=ps)
    for k in range(9):
        assert static_pressure(float(z[k]), P, leakage=leak, ps=ps) == pytest.approx(
            pa[k], rel=1e-12)
        assert normal_force_for_current(float(i[k]), P, leakage=leak, ps=ps) == pytest.approx(
            fn[k], rel=1e-12, abs=1e-9)
        assert spool_for_pressure(float(pa[k]), P, leakage=leak, ps=ps) == pytest.approx(
            zi[k], rel=1e-9, abs=1e-15)
        c = current_for_normal_force(float(fn[k]), P, leakage=leak, ps=ps)
        assert c == pytest.approx((cur[k], zc[k], pad[k]), rel=1e-9, abs=1e-12)
    if ps is None:
        assert static_supply_pressure(float(z[3]), P, leakage=leak) == pytest.approx(
            static_supply_pressure(z, P, leakage=leak)[3], rel=1e-12)
