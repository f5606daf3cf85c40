"""Power of the friction-damper supply (thesis §5.2, eqs 5.10-5.11) and of the valve.

No ROS. The thesis's rough estimate: the pump, driven by an asynchronous motor of electrical
efficiency ``eta_el`` (about 0.90), needs the mechanical power

    W = Ps * Qp / eta,   eta = eta_v * eta_m   (eq. 5.11; volumetric 0.90, mechanical 0.95)

and the motor draws ``W_el = W / eta_el`` (eq. 5.10: ``W = eta_el * W_el``). "With an
operating pressure of 15 bar the power required is about 150 W per damper"; the thesis does
not say which of W and W_el the 150 W is, nor the pump flow it used:
:func:`pump_flow_for_power` inverts the estimate.

The hydraulic power the underlapped 3-way valve dissipates is the power of the flows through
its two metering lands, ``Q1*(Ps - PA) + Q3*(PA - PT)`` (supply -> actuator and actuator ->
tank): in steady state ``Q1 = Q3`` (the bridge flow through the underlap), so it is
``Q*(Ps - PT)``, and at the centre position ``z = 0`` both lands open by the underlap ``u``,
``PA = (Ps + PT)/2`` and ``Q = Cq*pi*D*u*sqrt((Ps - PT)/rho)`` (eq. 4.30 with 4.17-4.19):
the loss grows linearly with ``u`` ("The power dissipated is an increasing function of the
underlap", §5.2). With the thesis's ideal supply (relief valve always open, §4.2.2) the pump
delivers ``Qp*Ps`` whatever the valve does; the rest goes through the relief valve, so the
bridge flow is the least pump flow that keeps the relief valve open.
"""

from __future__ import annotations

import math

__all__ = [
    'PUMP_VOLUMETRIC_EFFICIENCY', 'PUMP_MECHANICAL_EFFICIENCY', 'MOTOR_EFFICIENCY',
    'THESIS_PRESSURE', 'THESIS_POWER', 'pump_efficiency', 'pump_power', 'electrical_power',
    'pump_flow_for_power', 'valve_dissipation', 'centre_bridge_flow',
]

#: §5.2: pump volumetric efficiency [1]
PUMP_VOLUMETRIC_EFFICIENCY = 0.90
#: §5.2: pump mechanical efficiency [1]
PUMP_MECHANICAL_EFFICIENCY = 0.95
#: §5.2: electrical efficiency of the asynchronous motor [1]
MOTOR_EFFICIENCY = 0.90
#: §5.2: operating pressure of the estimate, 15 bar [Pa]
THESIS_PRESSURE = 1.5e6
#: §5.2: "about 150 W per damper" [W]
THESIS_POWER = 150.0


def _check(name: str, v: float, positive: bool = False) -> float:
    v = float(v)
    if not math.isfinite(v) or v < 0.0 or (positive and v == 0.0):
        raise ValueError(f'{name}: {v!r} must be a finite number >= 0'
                         + (' and > 0' if positive else ''))
    return v


def pump_efficiency(eta_v: float = PUMP_VOLUMETRIC_EFFICIENCY,
                    eta_m: float = PUMP_MECHANICAL_EFFICIENCY) -> float:
    """Overall pump efficiency ``eta = eta_v * eta_m`` [1] (§5.2)."""
    ev, em = _check('eta_v', eta_v, True), _check('eta_m', eta_m, True)
    if ev > 1.0 or em > 1.0:
        raise ValueError(f'efficiencies must be <= 1 (eta_v {ev!r}, eta_m {em!r})')
    return ev * em


def pump_power(ps: float, qp: float, eta: float | None = None) -> float:
    """Mechanical pump power ``W = Ps*Qp/eta`` [W] (eq. 5.11) at supply pressure ``ps`` [Pa]
    and pump flow ``qp`` [m^3/s]; ``eta`` defaults to :func:`pump_efficiency`."""
    e = pump_efficiency() if eta is None else _check('eta', eta, True)
    return _check('ps', ps) * _check('qp', qp) / e


def electrical_power(w: float, eta_el: float = MOTOR_EFFICIENCY) -> float:
    """Electrical motor power ``W_el = W/eta_el`` [W] (eq. 5.10, ``W = eta_el*W_el``)."""
    return _check('w', w) / _check('eta_el', eta_el, True)


def pump_flow_for_power(w: float, ps: float, eta: float | None = None) -> float:
    """Pump flow ``Qp = W*eta/Ps`` [m^3/s] that needs the mechanical power ``w`` [W] at
    ``ps`` [Pa] (the inverse of :func:`pump_power`)."""
    e = pump_efficiency() if eta is None else _check('eta', eta, True)
    return _check('w', w) * e / _check('ps', ps, True)


def valve_dissipation(q1: float, q3: float, ps: float, pa: float, pt: float = 0.0) -> float:
    """Hydraulic power [W] dissipated in the two metering lands of the 3-way valve:
    ``Q1*(Ps - PA) + Q3*(PA - PT)`` (flows [m^3/s], pressures [Pa]; >= 0 for flows in the
    direction of the pressure drops)."""
    return float(q1) * (float(ps) - float(pa)) + float(q3) * (float(pa) - float(pt))


def centre_bridge_flow(underlap: float, ps: float, pt: float = 0.0, *,
                       cq: float = 0.62, bore: float = 1e-2, rho: float = 870.0) -> float:
    """Steady bridge flow [m^3/s] of the valve at the centre position z = 0 (both lands open
    by the underlap [m], so ``PA = (Ps + PT)/2``): ``Cq*pi*D*u*sqrt((Ps - PT)/rho)``
    (turbulent orifice law, eqs 4.17-4.19; the default Cq, D, rho are Appendix D's)."""
    dp = _check('ps - pt', float(ps) - float(pt))
    return _check('cq', cq) * math.pi * _check('bore', bore) * _check('underlap', underlap) \
        * math.sqrt(dp / _check('rho', rho, True))
