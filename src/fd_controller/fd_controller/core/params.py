"""Parameters of the per-corner semi-active controller (thesis ch. 4, 5, 7, App. C).

Every field becomes a ROS parameter of the controller node. Defaults are the quarter-car
values of Appendix D (model-notes §8) where the thesis gives one; values the thesis does not
give are marked "design value" in their description.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

from fd_common.schema import FdError, ParameterError, pfield

#: Control laws, see :mod:`fd_controller.core.laws`.
LAWS = (
    'passive',                  # Fn* = 0
    'relay_smc',                # (N44-N47)
    'force_tracking_smc',       # (N48-N49), needs pressure feedback
    'lyapunov_force_tracking',  # (N50-N52), needs pressure feedback
    'balance_logic',            # (N53)
    'switched_state_feedback',  # (N58/N59)
    'spring_friction_switching',  # (N57), needs body acceleration
    'multivariable',            # (N60-N62), per-corner k_j
    'skyhook_on_off',           # baseline, needs absolute body velocity
    'skyhook_continuous',       # baseline (clipped), needs absolute body velocity
    'groundhook_on_off',        # baseline, needs absolute wheel velocity
    'groundhook_continuous',    # baseline (clipped), needs absolute wheel velocity
    'anti_roll_pitch',          # §8.3 future work; team design
)

#: Laws that use the actuator pressure of ``ControllerExtras.pressure``.
NEEDS_PRESSURE = frozenset({'force_tracking_smc', 'lyapunov_force_tracking'})
#: Laws that use ``ControllerExtras.body_acc``.
NEEDS_BODY_ACC = frozenset({'spring_friction_switching'})
#: Laws that use ``ControllerExtras.body_vel``.
NEEDS_BODY_VEL = frozenset({'skyhook_on_off', 'skyhook_continuous'})
#: Laws that use ``ControllerExtras.wheel_vel``.
NEEDS_WHEEL_VEL = frozenset({'groundhook_on_off', 'groundhook_continuous'})


#: Sources of the working-space rate the laws act on (``ControllerParams.velocity_source``).
VELOCITY_SOURCES = ('auto', 'differentiator', 'plant')


def ideal_rate(signal_chain: str = 'project', velocity_source: str = 'auto') -> bool:
    """True when the laws take the ideal working-space rate from the plant state instead of
    the differentiator: ``velocity_source`` plant, or auto with ``signal_chain`` thesis."""
    if velocity_source == 'auto':
        return signal_chain == 'thesis'
    return velocity_source == 'plant'


def needs_state(law: str, signal_chain: str = 'project', velocity_source: str = 'auto') -> bool:
    """True when a controller with ``law``, ``signal_chain`` and ``velocity_source`` reads the
    plant state (absolute velocities, body acceleration, or the ideal working-space rate,
    :func:`ideal_rate`)."""
    return (law in NEEDS_BODY_ACC or law in NEEDS_BODY_VEL or law in NEEDS_WHEEL_VEL
            or (law != 'passive' and ideal_rate(signal_chain, velocity_source)))


class ControllerError(FdError):
    """Error of the controller core (bad input shape, missing drive model, ...)."""


@dataclass(frozen=True)
class ControllerParams:
    """Gains, law selection and signal-chain settings of the corner controller.

    All per-corner laws act on the working space ``x = x_body - x_wheel`` [m] (extension
    positive) and its rate estimate [m/s], and return a normal-force demand ``Fn* >= 0`` [N].
    """

    # --- law selection --------------------------------------------------------------
    law: str = pfield('balance_logic', 'control law producing the normal-force demand',
                      choices=LAWS)
    corners: tuple = pfield(
        (1.0, 1.0, 1.0, 1.0),
        'controlled-corner mask FL, FR, RL, RR (1 controlled, 0 held at zero demand); the '
        'quarter car / 1-DOF plant uses one corner and reads 0 at the others',
        unit='-', lo=0.0, hi=1.0, length=4)

    # --- sliding-mode laws (N44-N52) ---------------------------------------------------
    smc_surface: str = pfield(
        'thesis',
        'relay surface: thesis = x + c1*x_dot (th. 4.31, c1 in s); conventional = '
        'x_dot + c1*x (c1 in 1/s; the same line as thesis with c1 -> 1/c1)',
        choices=('thesis', 'conventional'))
    c1: float = pfield(0.2, 'relay-surface coefficient (s for the thesis surface, 1/s for the '
                       'conventional one); not given in the thesis, design value',
                       unit='s or 1/s', lo=1e-4, hi=100.0)
    fn_max: float = pfield(
        0.0, 'normal force A*PAmax of the relay laws and cap of every demand; 0 = take it from '
             'the drive model (force at the saturation current, i.e. spool at +u)',
        unit='N', lo=0.0, hi=1e5)
    ft_reference: str = pfield(
        'magnitude',
        'spring-force reference of the force-tracking laws (N48): magnitude = ks*|x| '
        '(Fn >= 0 can only track |Fs|; reconstruction) or signed = ks*x (literal th. 4.38)',
        choices=('magnitude', 'signed'))

    # --- switched state feedback (N53-N59) ------------------------------------------
    b: float = pfield(2.5, 'spring-cancellation gain b of balance logic / switched state '
                      'feedback (b*mu = 1 cancels the spring force); thesis benchmark 2.5',
                      unit='-', lo=0.0, hi=100.0)
    z1: float = pfield(0.0, 'pseudo-viscous ratio z1 applied when x*x_dot < 0 (N58)',
                       unit='-', lo=0.0, hi=10.0)
    z2: float = pfield(0.0, 'pseudo-viscous ratio z2 applied when x*x_dot > 0 (N58)',
                       unit='-', lo=0.0, hi=10.0)
    z_scaling: str = pfield(
        'normal_force',
        'meaning of z1, z2, c_sky, c_ground: normal_force = literal normal-force gain '
        '(Fn term 2*z*w1*M1*|x_dot|, friction damping ratio mu*z); friction = divided by '
        'mu_assumed so that z is a friction-level damping ratio (model-notes 6.2)',
        choices=('normal_force', 'friction'))
    ks: float = pfield(12000.0, 'suspension spring stiffness used by the scalar laws',
                       unit='N/m', lo=1.0, hi=1e7)
    m1: float = pfield(165.0, 'sprung mass per corner for w1 = sqrt(ks/m1) and (N48)',
                       unit='kg', lo=0.1, hi=1e5)
    zeta_res: float = pfield(
        0.1, 'residual viscous damping ratio used to infer Fd in (N57), c_v = 2*zeta*w1*m1 '
             '(th. 4.41; 0.1 as in th. 4.4)', unit='-', lo=0.0, hi=10.0)
    mu_assumed: float = pfield(0.4, 'friction coefficient assumed by the controller (N56)',
                               unit='-', lo=0.01, hi=2.0)

    # --- multivariable (N60-N62) ------------------------------------------------------
    b_mv: float = pfield(
        1.0, 'gain on a_jj = b_mv*k_j*|x_j| (N62): 1 = literal th. 7.5 (cancels mu of the '
             'spring force), 1/mu = balance-logic reading', unit='-', lo=0.0, hi=100.0)
    k_corner: tuple = pfield((22000.0, 22000.0, 19000.0, 19000.0),
                             'per-corner spring stiffness k_j [k1, k1, k2, k2] (App. D)',
                             unit='N/m', lo=0.0, hi=1e7, length=4)

    # --- skyhook / groundhook baselines ---------------------------------------------
    c_sky: float = pfield(2000.0, 'skyhook gain on |v_body| (see z_scaling); design value',
                          unit='N*s/m', lo=0.0, hi=1e6)
    c_ground: float = pfield(1000.0, 'groundhook gain on |v_wheel| (see z_scaling); design '
                             'value', unit='N*s/m', lo=0.0, hi=1e6)

    # --- anti-roll / anti-pitch (team design, th. 8.3 future work) -----------------
    k_roll: float = pfield(20000.0, 'demanded roll stiffening moment per rad of estimated '
                           'roll; design value', unit='N*m/rad', lo=0.0, hi=1e8)
    c_roll: float = pfield(2500.0, 'demanded roll damping moment per rad/s; design value',
                           unit='N*m*s/rad', lo=0.0, hi=1e8)
    k_pitch: float = pfield(200000.0, 'demanded pitch stiffening moment per rad; design value',
                            unit='N*m/rad', lo=0.0, hi=1e9)
    c_pitch: float = pfield(17000.0, 'demanded pitch damping moment per rad/s; design value',
                            unit='N*m*s/rad', lo=0.0, hi=1e9)
    lever_front: float = pfield(1.025, 'CG to front corners a (App. D literal; see '
                                'model-notes 2.5)', unit='m', lo=0.01, hi=10.0)
    lever_rear: float = pfield(3.204, 'CG to rear corners b (App. D literal; see model-notes '
                               '2.5)', unit='m', lo=0.01, hi=10.0)
    track: float = pfield(1.462, 'lateral corner spacing E (rear axle length, used at both '
                          'axles)', unit='m', lo=0.01, hi=10.0)

    # --- signal chain (App. C, §5.4) ---------------------------------------------------
    rate: float = pfield(100.0, 'controller sampling rate (App. C)', unit='Hz', lo=1.0,
                         hi=100000.0, read_only=True)
    velocity_filter: str = pfield(
        'none',
        'low-pass after the backward difference: none | first_order (1st-order Butterworth, '
        'bilinear with prewarping) | butterworth2 (2nd-order Butterworth, bilinear)',
        choices=('none', 'first_order', 'butterworth2'))
    filter_cutoff: float = pfield(20.0, 'velocity filter cut-off frequency', unit='Hz',
                                  lo=0.01, hi=1e5)
    max_gap: float = pfield(0.05, 'longest gap between valid samples of a corner bridged by '
                            'the differentiator; after a longer one it restarts', unit='s',
                            lo=0.0, hi=10.0)
    dead_band_x: float = pfield(0.0, 'working-space dead-band (§5.4); 0 = off', unit='m',
                                lo=0.0, hi=1.0)
    dead_band_v: float = pfield(0.0, 'working-space rate dead-band (§5.4); 0 = off',
                                unit='m/s', lo=0.0, hi=10.0)
    dead_band_logic: str = pfield(
        'and', 'zero demand when |x| < dead_band_x AND|OR |x_dot| < dead_band_v (a zero '
               'threshold never triggers)', choices=('and', 'or'))
    dither_amplitude: float = pfield(0.0, 'sinusoidal dither added to the valve current; 0 = '
                                     'off', unit='A', lo=0.0, hi=10.0)
    dither_frequency: float = pfield(50.0, 'dither frequency', unit='Hz', lo=0.0, hi=1e5)
    current_saturation: float = pfield(
        0.0, 'valve current limit |i| <= i_sat; 0 = the drive rated current', unit='A',
        lo=0.0, hi=100.0)
    signal_chain: str = pfield(
        'project',
        "demand and velocity chain: project = the project's improvements (velocity from the "
        '100 Hz backward difference + velocity_filter, demand -> current through the inverse '
        'static map when use_inverse_map); thesis = the chain of the thesis simulations: '
        'velocity as an ideal algebraic signal (§4.2.3: "the velocity signal is modelled as '
        'a pure algebraic block", taken from the plant state) and a linear demand -> '
        'current map across the rated drive, i* = -i_sat + 2*i_sat*Fn*/fn_max (zero demand '
        '= vent, fn_max = full drive; no inverse model of the drive, §8.2.2). Default project '
        '(the improvements; the car tests also differentiated at 100 Hz, §4.2.3); the thesis '
        'chain reproduces one more of the thesis\'s stated findings (pilot rig off resonance) '
        'but weakens the effect at resonance (src/fd_bringup/STUDIES.md); velocity_source '
        'other than auto sets the velocity independently of the chain',
        choices=('project', 'thesis'))
    velocity_source: str = pfield(
        'auto',
        'working-space rate the laws act on, independently of the demand map of '
        'signal_chain: auto = as signal_chain (plant with thesis, differentiator with '
        'project); differentiator = the 100 Hz backward difference of the measured working '
        'space + velocity_filter; plant = the ideal rate from plant/state, i.e. a velocity '
        'transducer (the pilot rig "measured with a velocity transducer", §5.4; the ideal '
        'algebraic signal of the simulations, §4.2.3). With plant the controller subscribes '
        'plant/state (a corner without a finite rate there gets zero demand); the '
        'differentiator keeps running, so a switch at run time is bumpless',
        choices=VELOCITY_SOURCES)
    use_inverse_map: bool = pfield(
        True, 'true: inverse static pressure map of the drive; false: thesis-like linear map '
              'i* = i_bias + Fn*/(A*Kp*kz) (model-notes 6.4)')
    linear_kp: float = pfield(0.0, 'pressure gain Kp of the linear map; 0 = local slope of the '
                              "drive's static map at z = 0 (Ps/u for N40 with a stiff supply)",
                              unit='Pa/m', lo=0.0, hi=1e14)

    @property
    def ideal_velocity(self) -> bool:
        """True when the law takes the working-space rate from the plant state
        (``velocity_source`` plant, or auto with ``signal_chain`` thesis) instead of the
        differentiator."""
        return ideal_rate(self.signal_chain, self.velocity_source)

    @property
    def inverse_map(self) -> bool:
        """True when demands go through the inverse static map (``signal_chain`` project
        and ``use_inverse_map``)."""
        return self.signal_chain == 'project' and self.use_inverse_map

    def check(self) -> None:
        """Cross-field checks; raise :class:`ParameterError` naming the bad value."""
        nyq = 0.5 * self.rate
        if self.velocity_filter != 'none' and self.filter_cutoff >= nyq:
            raise ParameterError(f'filter_cutoff: {self.filter_cutoff} Hz is not below the '
                                 f'Nyquist frequency {nyq} Hz')
        if self.dither_amplitude > 0.0 and self.dither_frequency > nyq:
            raise ParameterError(f'dither_frequency: {self.dither_frequency} Hz is above the '
                                 f'Nyquist frequency {nyq} Hz')
        if self.lever_front + self.lever_rear <= 0.0:
            raise ParameterError(f'lever_front + lever_rear: {self.lever_front} + '
                                 f'{self.lever_rear} must be positive')

    def replace(self, **changes: Any) -> ControllerParams:
        """Copy with ``changes`` (unvalidated ranges; use ``replace_validated`` for that)."""
        new = dataclasses.replace(self, **changes)
        new.check()
        return new


#: Quarter-car values (App. D): ks = 12000 N/m, M1 = 165 kg (the dataclass defaults).
QUARTER_CAR = ControllerParams()

#: Full-car preset: mean corner stiffness and a quarter of the body mass for w1
#: (k1 = 22000, k2 = 19000 N/m, m = 1020 kg); multivariable balance-logic reading b_mv = 1/mu.
FULL_CAR = ControllerParams(law='multivariable', ks=20500.0, m1=255.0, b_mv=2.5)


def preset(name: str) -> ControllerParams:
    """Named parameter preset: ``quarter_car`` or ``full_car``."""
    presets = {'quarter_car': QUARTER_CAR, 'full_car': FULL_CAR}
    if name not in presets:
        raise ParameterError(f'preset: {name!r} is not one of {", ".join(presets)}')
    return presets[name]
