"""§5.2 power estimate (eqs 5.10-5.11) and the valve's dissipated power (eq. 4.30): analytic
checks of :mod:`fd_drive.core.power` and of the drive core against them."""

import dataclasses
import math

import pytest
from fd_drive.core import Drive, DriveParams
from fd_drive.core import power as pw


def test_efficiency_is_the_product_of_the_two():
    assert pw.pump_efficiency() == pytest.approx(0.90 * 0.95)
    assert pw.pump_efficiency(1.0, 1.0) == 1.0
    with pytest.raises(ValueError):
        pw.pump_efficiency(1.2, 0.9)
    with pytest.raises(ValueError):
        pw.pump_efficiency(0.0, 0.9)


def test_pump_power_is_pressure_times_flow_over_efficiency():
    ps, qp = 1.5e6, 9e-5
    w = pw.pump_power(ps, qp)
    assert w == pytest.approx(ps * qp / (0.90 * 0.95))
    # a lossless pump delivers exactly the hydraulic power Ps*Qp
    assert pw.pump_power(ps, qp, eta=1.0) == pytest.approx(ps * qp)
    # linear in pressure and flow, zero at zero flow
    assert pw.pump_power(2 * ps, qp) == pytest.approx(2 * w)
    assert pw.pump_power(ps, 3 * qp) == pytest.approx(3 * w)
    assert pw.pump_power(ps, 0.0) == 0.0
    # the motor draws more than the pump needs (eq. 5.10: W = eta_el * W_el)
    assert pw.electrical_power(w) == pytest.approx(w / 0.90)
    assert pw.electrical_power(w) > w
    with pytest.raises(ValueError):
        pw.pump_power(-1.0, qp)
    with pytest.raises(ValueError):
        pw.pump_power(ps, math.nan)


def test_flow_for_power_inverts_the_estimate():
    for ps in (1e6, 1.5e6, 6e6):
        for qp in (1e-5, 9e-5, 3e-4):
            assert pw.pump_flow_for_power(pw.pump_power(ps, qp), ps) == pytest.approx(qp)
    with pytest.raises(ValueError):
        pw.pump_flow_for_power(100.0, 0.0)


def test_appendix_d_pump_at_15_bar_is_about_150_w():
    """§5.2: "with an operating pressure of 15 bar the power required is about 150 W per
    damper": the Appendix D pump flow gives it (mechanical power; within 'about', 20 %)."""
    qp = DriveParams().pump_flow
    w = pw.pump_power(pw.THESIS_PRESSURE, qp)
    assert abs(w / pw.THESIS_POWER - 1.0) < 0.2
    # the flow the 150 W implies lies between the mechanical and the electrical reading
    q_mech = pw.pump_flow_for_power(pw.THESIS_POWER, pw.THESIS_PRESSURE)
    q_el = pw.pump_flow_for_power(pw.THESIS_POWER * pw.MOTOR_EFFICIENCY, pw.THESIS_PRESSURE)
    assert q_el < q_mech
    assert q_mech == pytest.approx(150.0 * 0.855 / 1.5e6)


def test_valve_dissipation_is_the_land_flows_times_their_drops():
    assert pw.valve_dissipation(1e-4, 1e-4, 6e6, 3e6) == pytest.approx(1e-4 * 6e6)
    assert pw.valve_dissipation(0.0, 0.0, 6e6, 3e6) == 0.0
    # a closed supply land: only the tank land dissipates
    assert pw.valve_dissipation(0.0, 2e-5, 6e6, 1e6, 2e5) == pytest.approx(2e-5 * 8e5)


def test_centre_bridge_flow_is_linear_in_the_underlap():
    q1 = pw.centre_bridge_flow(1e-4, 6e6)
    assert q1 == pytest.approx(0.62 * math.pi * 1e-2 * 1e-4 * math.sqrt(6e6 / 870.0))
    assert pw.centre_bridge_flow(2e-4, 6e6) == pytest.approx(2 * q1)
    # square-root law in the pressure drop
    assert pw.centre_bridge_flow(1e-4, 6e6 * 4) == pytest.approx(2 * q1)
    assert pw.centre_bridge_flow(0.0, 6e6) == 0.0


@pytest.mark.parametrize('leakage', [True, False])
def test_drive_at_centre_dissipates_the_analytic_bridge_power(leakage):
    """The drive core at z = 0 in equilibrium: PA = Ps/2, Q1 = Q3 = the analytic bridge flow,
    and the dissipated power Q*Ps grows in proportion to the underlap (eq. 4.30)."""
    powers = []
    for u in (5e-5, 1e-4, 2e-4):
        p = dataclasses.replace(DriveParams(), underlap=u, leakage=leakage)
        d = Drive(p, current=0.0)
        for _ in range(50):
            d.advance(0.0, 0.0, 2e-3)
        s = d.state()
        assert s.pa == pytest.approx(p.cracking_pressure / 2, rel=1e-6)
        q = pw.centre_bridge_flow(u, s.ps)
        assert s.q1 == pytest.approx(q, rel=1e-6)
        assert s.q3 == pytest.approx(q, rel=1e-6)
        w = pw.valve_dissipation(s.q1, s.q3, s.ps, s.pa, p.tank_pressure)
        assert w == pytest.approx(q * s.ps, rel=1e-6)
        powers.append(w)
    assert powers[1] == pytest.approx(2 * powers[0], rel=1e-6)
    assert powers[2] == pytest.approx(2 * powers[1], rel=1e-6)
