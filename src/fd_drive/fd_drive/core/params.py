"""Parameters of the electrohydraulic friction-damper drive (thesis §4.1-4.3, Appendix D).

One frozen dataclass, :class:`DriveParams`, holds every parameter of one drive: pump and
relief valve, supply hose, 3-way underlapped valve with its spool, actuator chamber, effective
bulk modulus (optionally with entrained air, thesis eq. 6.1) and the friction pad.
Defaults are the Appendix D values (model-notes §8); doubtful values say so in their
description. All values are SI; pressures are gauge pressures (Pa above atmosphere).

Pressure-dependent bulk modulus
-------------------------------
``bulk_model`` selects the effective bulk modulus B used in both pressure ODEs:

``constant``
    B = ``bulk_modulus`` (Appendix D: 5e2 bar, already "air-laden").
``entrained_air``
    thesis eq. 6.1 / model-notes N43 with a fixed free-air fraction:
    ``1/B = 1/oil_bulk_modulus + 1/hose_bulk_modulus + air_fraction/air_bulk_modulus``.
    The defaults (2e-2, 11 bar) give B ≈ 5e2 bar, the Appendix D value.
``dissolving_air``
    free air that goes into solution as the pressure rises (thesis §6.1.3, Henry's law).
    The free-air volume fraction at absolute pressure ``p`` is
    ``x(p) = air_fraction_atm * (p_atm/p) * max(0, (p_d - p)/(p_d - p_atm))``:
    the factor ``p_atm/p`` is isothermal compression of the bubbles and the second factor
    is a linear (Henry) loss of free air to solution, complete at the absolute pressure
    ``p_d = p_atm + air_dissolve_pressure``. The bubbles are compressed isothermally, so
    their bulk modulus is ``B_air = p`` and ``1/B(p) = 1/B_oil + 1/B_hose + x(p)/p``. The
    dissolution is taken as the equilibrium free-air content at the present pressure; its
    own (slow) contribution to the compliance is not added. B is evaluated at the pressure
    of each volume (supply line at Ps, chamber at PA).

Drive signal and kz
-------------------
The thesis does not give the spool gain kz. It is derived here so that the rated drive
signal spans the underlap: ``kz = underlap / rated_current`` (default ±1 A ↔ ±0.1 mm);
see :attr:`DriveParams.kz`. For a voltage-driven valve read "A" as "V".
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

from fd_common.schema import FdError, ParameterError, pfield

__all__ = [
    'DriveError', 'DriveParams', 'BULK_MODELS', 'FRICTION_MODELS', 'FRICTION_MEMORIES',
    'SPOOL_MODELS', 'SIGN_MEMORIES', 'split_supply',
]

BULK_MODELS = ('constant', 'entrained_air', 'dissolving_air')
FRICTION_MODELS = ('coulomb', 'stribeck', 'seven_parameter')
FRICTION_MEMORIES = ('normal_force', 'velocity_sign', 'both')
SPOOL_MODELS = ('second_order', 'static')
SIGN_MEMORIES = ('lag', 'delay')


class DriveError(FdError):
    """An error of the drive package (bad step size, bad array shape, ...)."""


@dataclass(frozen=True)
class DriveParams:
    """Parameters of one friction-damper drive (valve, supply, actuator and pad).

    Every field is a ROS parameter of the drive node; units in the field descriptions.
    """

    # --- supply: fixed-flow pump, relief valve, supply hose (N27-N29) ---
    pump_flow: float = pfield(
        9e-5, 'Pump delivery Qp (App. D). In a shared supply it is the flow of the one pump',
        unit='m^3/s', lo=0.0, hi=1e-2)
    cracking_pressure: float = pfield(
        6.0e6, 'Relief-valve cracking pressure Pc; 60 bar in App. D and the car tests, '
        '64 bar in §6.2, 10 bar in the first bench tests', unit='Pa', lo=1e4, hi=5e7)
    relief_gain: float = pfield(
        1e9, 'Relief-valve override krv, Ps = Pc + krv*Qrv; App. D "1e4 bar/(m^3/s)" '
        '(0.9 bar override at Qp); 1e10 is the alternative reading', unit='Pa*s/m^3',
        lo=1e3, hi=1e14)
    hose_volume: float = pfield(
        1e-3, 'Supply line volume Vhose; App. D exponent doubtful (1e-5 alternative)',
        unit='m^3', lo=1e-9, hi=1.0)
    ideal_supply: bool = pfield(
        True, 'Hold Ps at the cracking pressure Pc: the thesis model\'s assumption (§4.2.2: '
        '"the pump is supposed to supply enough flow so as to keep the relief valve always '
        'open", so eq 4.30 holds with Ps = Pc at every spool position). false integrates the '
        'physical pump/relief/hose circuit (N27-N32); with the App. D pump flow the relief '
        'valve then closes near mid-stroke (Ps about 19 bar at z = 0) and the drive warns '
        'once')
    # --- actuator chamber and bulk modulus (N31-N32, N43) ---
    actuator_volume: float = pfield(
        1e-4, 'Actuator chamber volume Vt incl. damper pipe and hose (App. D); 1e-5 '
        'alternative, 2e-6 for the valve alone on the bench', unit='m^3', lo=1e-9, hi=1.0)
    bulk_model: str = pfield(
        'constant', 'Effective bulk modulus: constant (bulk_modulus), entrained_air '
        '(eq. 6.1, fixed air fraction) or dissolving_air (isothermal air going into '
        'solution as pressure rises)', choices=BULK_MODELS)
    bulk_modulus: float = pfield(
        5e7, 'Effective (air-laden) bulk modulus B for bulk_model=constant (App. D 5e2 bar)',
        unit='Pa', lo=1e3, hi=1e11)
    oil_bulk_modulus: float = pfield(
        1.6e9, 'Bulk modulus of air-free oil (§6.2: 1.6e4 bar)', unit='Pa', lo=1e6, hi=1e11)
    hose_bulk_modulus: float = pfield(
        8e8, 'Effective modulus of the hose walls (eq. 6.1: 8e3 bar)', unit='Pa',
        lo=1e6, hi=1e12)
    air_fraction: float = pfield(
        2e-2, 'Free-air volume fraction Vair/Vtot for entrained_air (eq. 6.1 prints 2e-?; '
        '2e-2 with 11 bar air gives B = 5e2 bar)', unit='1', lo=0.0, hi=0.9)
    air_bulk_modulus: float = pfield(
        1.1e6, 'Bulk modulus of the free air for entrained_air (not printed in the thesis; '
        'isothermal air near 10 bar)', unit='Pa', lo=1e3, hi=1e9)
    air_fraction_atm: float = pfield(
        0.20, 'Free-air volume fraction at atmospheric pressure for dissolving_air '
        '(team choice, tuned to the 4 Hz bench bandwidth at 10 bar)', unit='1',
        lo=0.0, hi=0.9)
    air_dissolve_pressure: float = pfield(
        5e6, 'Gauge pressure at which all free air is in solution for dissolving_air '
        '(team choice)', unit='Pa', lo=1e3, hi=1e8)
    atmospheric_pressure: float = pfield(
        101325.0, 'Ambient pressure (gauge -> absolute for the air model)', unit='Pa',
        lo=1e3, hi=2e5)
    # --- valve (N33-N35) ---
    discharge_coefficient: float = pfield(
        0.62, 'Orifice discharge coefficient Cq (App. D prints a wrong unit)', unit='1',
        lo=0.01, hi=1.0)
    valve_bore: float = pfield(
        1e-2, 'Spool bore D; the metering width is the full perimeter pi*D', unit='m',
        lo=1e-4, hi=0.1)
    underlap: float = pfield(
        1e-4, 'Valve underlap u (App. D and §6.2 fit, 0.1 mm); spool travel is +-u',
        unit='m', lo=1e-7, hi=1e-2)
    leakage: bool = pfield(
        True, 'Use the Eryilmaz-Wilson leakage law for the closing land (N33-N34); false: '
        'linear openings u+-z that close completely at |z| = u')
    leakage_coefficient: float = pfield(
        1.5, 'Leakage coefficient kls (th. 4.20 illegible; §6.2 fit 1.5, range 0.5-2.5)',
        unit='1', lo=0.0, hi=100.0)
    oil_density: float = pfield(870.0, 'Oil density rho', unit='kg/m^3', lo=100.0, hi=2000.0)
    tank_pressure: float = pfield(
        0.0, 'Tank (return) pressure PT. The ~2 bar back-pressure of §6.1.3 already comes '
        'from the leakage law; set 2e5 only with leakage=false, or it is counted twice',
        unit='Pa', lo=-1e5, hi=1e7)
    laminar_pressure: float = pfield(
        1e3, 'Pressure drop below which the square-root orifice law is replaced by a smooth '
        'odd cubic (finite Jacobian at dP = 0; numerical choice)', unit='Pa', lo=1.0, hi=1e6)
    spool_model: str = pfield(
        'second_order', 'Spool dynamics: second_order (N35) or static (z = kz*i at once)',
        choices=SPOOL_MODELS)
    spool_frequency: float = pfield(
        105.0, 'Spool natural frequency f_v (App. D; §6.1 measured ~80 Hz with flow)',
        unit='Hz', lo=1.0, hi=1e4)
    spool_damping: float = pfield(0.6, 'Spool damping ratio zeta_v (App. D)', unit='1',
                                  lo=0.01, hi=10.0)
    rated_current: float = pfield(
        1.0, 'Rated drive signal; kz = underlap/rated_current so that +-rated spans +-u '
        '(kz is not in the thesis)', unit='A', lo=1e-6, hi=1e3)
    # --- friction pad (N22-N26) ---
    pad_area: float = pfield(6.28e-4, 'Total effective pad (actuator) area A', unit='m^2',
                             lo=1e-6, hi=1.0)
    mu: float = pfield(
        0.4, 'Friction coefficient (Coulomb level); 0.4 nominal dry, 0.15 lubricated (§6.4)',
        unit='1', lo=0.0, hi=2.0)
    tau_l: float = pfield(0.04, 'Frictional memory tauL (th. 4.3, §5.6)', unit='s',
                          lo=0.0, hi=1.0)
    friction_memory: str = pfield(
        'normal_force', 'Where tauL acts: normal_force (reading (a), Fn(t-tauL)*sgn(v(t)), '
        'eq 4.3 as OCR\'d, strictly dissipative), velocity_sign (reading (b), the lag of the '
        'friction force behind the velocity of §2.8.2, §5.6 and §6.4: Fn(t) with the velocity '
        'memory of sign_memory) or both (Fn(t-tauL) with the velocity memory). Default (a): '
        'of the controlled-vs-passive findings the thesis states for its simulations (§5.3, '
        '§5.4, §7.4) it reproduces more than (b), consistent with the thesis having '
        'simulated eq 4.3 as printed; (b) fits the pilot rig off resonance and the full '
        'car\'s random-road acceleration better (src/fd_bringup/STUDIES.md)',
        choices=FRICTION_MEMORIES)
    sign_memory: str = pfield(
        'lag', 'Form of the velocity memory of friction_memory velocity_sign / both: lag '
        '(the friction coefficient relaxes toward its steady value, tauL*dw/dt = '
        'mu*sgn(v) - w, Fd = -Fn*w; §5.6: "the pure delay from a dynamic viewpoint behaves '
        'approximately as a first order lag"; |Fd| <= mu*Fn, Fd*v > 0 for at most '
        'tauL*ln2 after a reversal, dissipative over every sinusoidal cycle) or delay '
        '(the transport delay sgn(v(t-tauL)) as printed; it feeds energy into modes near '
        '1/(2*tauL) = 12.5 Hz, the wheel hop, and the full car with little residual '
        'damping diverges)', choices=SIGN_MEMORIES)
    friction_model: str = pfield(
        'coulomb', 'Friction law: coulomb (N23), stribeck (th. 2.44 scaled by Fn) or '
        'seven_parameter (N24-N26 scaled by Fn; tauL acts on the Stribeck term only)',
        choices=FRICTION_MODELS)
    mu_static: float = pfield(
        0.5, 'Static (breakaway) friction coefficient for stribeck / seven_parameter '
        '(not in the thesis)', unit='1', lo=0.0, hi=3.0)
    stribeck_velocity: float = pfield(
        0.01, 'Stribeck velocity v_s (not in the thesis)', unit='m/s', lo=1e-6, hi=10.0)
    stribeck_exponent: float = pfield(2.0, 'Stribeck exponent delta (stribeck model)', unit='1',
                                      lo=0.1, hi=10.0)
    viscous_coefficient: float = pfield(
        0.0, 'Viscous friction k_v for stribeck / seven_parameter', unit='N*s/m',
        lo=0.0, hi=1e5)
    tangential_stiffness: float = pfield(
        2e5, 'Pre-sliding (tangential) stiffness k_tang of seven_parameter (not in the '
        'thesis)', unit='N/m', lo=1.0, hi=1e9)
    dwell_time_constant: float = pfield(
        0.1, 'Rising-static-friction time constant gamma of seven_parameter', unit='s',
        lo=1e-6, hi=100.0)
    v_eps: float = pfield(
        0.0, 'Sign smoothing: sgn(v) -> tanh(v/v_eps); 0 = exact sgn with sgn(0) = 0',
        unit='m/s', lo=0.0, hi=1.0)
    # --- numerics ---
    max_substep: float = pfield(
        1e-4, 'Largest internal integration step; advance(dt) uses ceil(dt/max_substep) '
        'equal substeps (the pressure step is linearly implicit, so any value is stable)',
        unit='s', lo=1e-7, hi=1.0)

    @property
    def kz(self) -> float:
        """Spool gain kz = underlap / rated_current [m/A]."""
        return self.underlap / self.rated_current

    @property
    def spool_wn(self) -> float:
        """Spool natural frequency [rad/s]."""
        return 2.0 * math.pi * self.spool_frequency

    def check(self) -> None:
        """Cross-field checks; raise :class:`~fd_common.schema.ParameterError`."""
        if self.tank_pressure >= self.cracking_pressure:
            raise ParameterError(f'tank_pressure: {self.tank_pressure!r} Pa must be below '
                                 f'cracking_pressure {self.cracking_pressure!r} Pa')
        if self.friction_model != 'coulomb' and self.mu_static < self.mu:
            raise ParameterError(f'mu_static: {self.mu_static!r} must be >= mu {self.mu!r} '
                                 f'for friction_model {self.friction_model}')
        for name in ('cracking_pressure', 'relief_gain', 'hose_volume', 'actuator_volume',
                     'bulk_modulus', 'underlap', 'max_substep', 'rated_current'):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0.0):
                raise ParameterError(f'{name}: {v!r} must be a finite number > 0')
        if self.bulk_model not in BULK_MODELS:
            raise ParameterError(f'bulk_model: {self.bulk_model!r} is not one of '
                                 f'{", ".join(BULK_MODELS)}')
        if self.friction_model not in FRICTION_MODELS:
            raise ParameterError(f'friction_model: {self.friction_model!r} is not one of '
                                 f'{", ".join(FRICTION_MODELS)}')
        if self.friction_memory not in FRICTION_MEMORIES:
            raise ParameterError(f'friction_memory: {self.friction_memory!r} is not one of '
                                 f'{", ".join(FRICTION_MEMORIES)}')
        if self.sign_memory not in SIGN_MEMORIES:
            raise ParameterError(f'sign_memory: {self.sign_memory!r} is not one of '
                                 f'{", ".join(SIGN_MEMORIES)}')
        if self.spool_model not in SPOOL_MODELS:
            raise ParameterError(f'spool_model: {self.spool_model!r} is not one of '
                                 f'{", ".join(SPOOL_MODELS)}')


def split_supply(p: DriveParams, n: int = 4) -> DriveParams:
    """Per-node share of a supply common to ``n`` valves.

    A graph in which every drive node integrates its own supply can approximate one pump
    feeding ``n`` valves by giving each node ``pump_flow/n``, ``hose_volume/n`` and
    ``relief_gain*n`` (so that the ``n`` relief flows ``(Ps-Pc)/(n*krv)`` add up to the one
    relief flow). This is exact when the ``n`` valves draw alike; otherwise use
    :class:`~fd_drive.core.drive.SharedSupplyDrives`.
    """

    if n < 1:
        raise DriveError(f'n: {n!r} valves on a supply must be >= 1')
    return dataclasses.replace(p, pump_flow=p.pump_flow / n, hose_volume=p.hose_volume / n,
                               relief_gain=p.relief_gain * n)
