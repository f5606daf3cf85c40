"""Supply pressure: the thesis's assumption by default, the physical circuit as an option.

§4.2.2: "in the model the pump is supposed to supply enough flow so as to keep the relief
valve always open", so Ps = Pc at every operating point and the static pressure gain is
eq 4.30 with Ps = Pc (model-notes §5 and §10).
"""

import dataclasses
import math

import numpy as np
import pytest
from fd_drive.core import Drive, DriveParams, SharedSupplyDrives, static_pressure

P = DriveParams()
U = P.underlap
BAR = 1e5
SETTLE = dataclasses.replace(P, max_substep=1e-2)   # implicit step: settle in few substeps


def eq_4_30(z, ps, u):
    """Static pressure gain of th. 4.30 (no leakage, PT = 0)."""
    return ps * (u * u + z * z + 2 * u * z) / (2 * (u * u + z * z))


def settle(drive, current, steps=400, dt=1e-2):
    for _ in range(steps):
        drive.advance(current, 0.0, dt)


def test_default_supply_is_the_thesis_assumption():
    assert P.ideal_supply is True


@pytest.mark.parametrize('frac', np.linspace(-1.0, 1.0, 9))
def test_default_supply_stays_at_the_cracking_pressure(frac):
    """At every spool position, in the dynamic drive and in the static map."""
    d = Drive(SETTLE, current=-1.0)
    settle(d, frac * SETTLE.rated_current)
    assert d.z == pytest.approx(frac * U, abs=1e-12 * U)
    assert abs(d.ps - P.cracking_pressure) <= 1.0 * BAR
    assert not d.warnings


def test_shared_default_supply_stays_at_the_cracking_pressure():
    """One pump for four valves (§7.2): the four draws do not pull the supply down."""
    cur = [-1.0, -0.3, 0.0, 0.8]
    sh = SharedSupplyDrives([SETTLE] * 4, currents=[-1.0] * 4)
    rng = np.random.default_rng(2)
    for _ in range(300):
        sh.advance(rng.uniform(-1.0, 1.0, 4), [0.0] * 4, 1e-2)
        assert abs(sh.ps - P.cracking_pressure) <= 1.0 * BAR
    for _ in range(400):
        sh.advance(cur, [0.0] * 4, 1e-2)
    assert abs(sh.ps - P.cracking_pressure) <= 1.0 * BAR
    for v, i in zip(sh.state(), cur):
        assert v.pa == pytest.approx(float(static_pressure(i * U, P)), rel=1e-6)
    assert not sh.warnings


@pytest.mark.parametrize('leakage', [True, False])
def test_pressure_at_zero_current_is_half_the_supply(leakage):
    """At z = 0 both lands open by u, so eq 4.30 gives PA = Ps/2 (with or without the
    leakage law, which only changes the closing land)."""
    p = dataclasses.replace(SETTLE, leakage=leakage)
    d = Drive(p, current=-1.0)
    settle(d, 0.0)
    half = eq_4_30(0.0, P.cracking_pressure, U)
    assert half == pytest.approx(0.5 * P.cracking_pressure, rel=1e-12)
    assert d.pa == pytest.approx(half, rel=0.01)
    sh = SharedSupplyDrives([p] * 4, currents=[0.0] * 4)
    for v in sh.state():
        assert v.pa == pytest.approx(half, rel=0.01)


def test_pressure_gain_without_leakage_is_eq_4_30():
    p = dataclasses.replace(SETTLE, leakage=False)
    z = np.linspace(-0.95 * U, 0.95 * U, 21)
    pa = static_pressure(z, p)
    assert np.allclose(pa, eq_4_30(z, p.cracking_pressure, U), rtol=1e-6)


def test_appendix_d_pump_cannot_hold_the_relief_open_at_mid_stroke():
    """Why the physical circuit is only an option: at z = 0 with Ps = Pc and PA = Pc/2 the
    valve would pass Q1 = Cq pi D u sqrt(2 (Pc/2) / rho) > Qp, so the relief valve must close
    and the drive says so, once."""
    p = dataclasses.replace(SETTLE, ideal_supply=False)
    q1 = p.discharge_coefficient * math.pi * p.valve_bore * U * math.sqrt(
        p.cracking_pressure / p.oil_density)
    assert q1 > p.pump_flow
    d = Drive(p, current=-1.0)
    assert d.ps > p.cracking_pressure          # vented: the pump keeps the relief open
    assert d.warnings == []
    settle(d, 0.0)
    assert d.ps < p.cracking_pressure
    assert len(d.warnings) == 1 and 'relief valve closed' in d.warnings[0]
    assert d.take_new_warnings() == d.warnings
    settle(d, -1.0, steps=50)
    settle(d, 0.0, steps=50)
    assert len(d.warnings) == 1                 # once only
    assert d.take_new_warnings() == []


def test_shared_physical_supply_warns_once():
    """One Appendix D pump for four valves: even with every valve vented (z = -u) the four
    supply lands pass more than Qp at Pc, so the shared relief valve closes at once."""
    p = dataclasses.replace(SETTLE, ideal_supply=False)
    a1_vented = p.discharge_coefficient * math.pi * p.valve_bore * U / (1 + p.leakage_coefficient)
    pa_vented = float(static_pressure(-U, P))
    q1 = 4 * a1_vented * math.sqrt(2 * (p.cracking_pressure - pa_vented) / p.oil_density)
    assert q1 > p.pump_flow
    sh = SharedSupplyDrives([p] * 4, currents=[-1.0] * 4)
    assert sh.ps < p.cracking_pressure
    assert len(sh.warnings) == 1
    for _ in range(200):
        sh.advance([0.0] * 4, [0.0] * 4, 1e-2)
    assert sh.ps < p.cracking_pressure
    assert len(sh.warnings) == 1
