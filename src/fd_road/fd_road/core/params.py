"""Parameters of the road / four-poster emulator (ROS node ``road``).

Every field of :class:`RoadParams` becomes a ROS parameter of the node. Values are SI:
displacements in m, frequencies in Hz, speeds in m/s, times in s.

Corner order everywhere is FL, FR, RL, RR (indices 0..3).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from fd_common.corners import CORNERS
from fd_common.schema import FdError, ParameterError, pfield, specs_of

MODES: tuple[str, ...] = ('zero', 'four_poster', 'sine_sweep', 'road_sine', 'pseudo_random',
                          'iso8608', 'bump', 'csv')
PATTERNS: tuple[str, ...] = ('single', 'bounce', 'pitch', 'roll', 'warp')
ISO_CLASSES: tuple[str, ...] = ('A', 'B', 'C', 'D', 'E', 'F', 'G', 'H')

WHEELBASE_LITERAL = 1.025 + 3.204
"""Effective wheelbase of the literal reading a + b of Appendix D [m] (model-notes §2.5)."""

SPEED_50KMH = 50.0 / 3.6
"""The thesis pseudo-random road speed, 50 km/h [m/s]."""

SPEED_20KMH = 20.0 / 3.6
"""The thesis bump speed, 20 km/h [m/s]."""

BUMP_READINGS: tuple[str, ...] = ('literal', 'geometric')

# Pseudo-random roads of the thesis (th. 5.12), calibrated to its passive results (see
# RoadParams). Same exponent and line spacing for both chapters; level and band differ.
PSEUDO_RANDOM_EXPONENT = 1.3
"""Exponent n of S(f) = C V^(n-1) f^-n fitted to the thesis's passive responses [-]."""

THESIS_CH5_ROAD: dict[str, float | int] = {
    'roughness_c': 4.0666e-5, 'roughness_n': PSEUDO_RANDOM_EXPONENT, 'harmonics': 21}
"""Chapter 5 (Tables 5.1-5.2): 21 lines x 0.25 Hz (0.25-5.25 Hz), RMS 1.88 cm at 50 km/h."""

THESIS_CH7_ROAD: dict[str, float | int] = {
    'roughness_c': 4.8788e-6, 'roughness_n': PSEUDO_RANDOM_EXPONENT, 'harmonics': 100}
"""Chapter 7 (Table 7.1): 100 lines x 0.25 Hz (0.25-25 Hz), RMS 0.71 cm at 50 km/h."""

# Corner sign vectors of the four-poster patterns, order FL, FR, RL, RR.
PATTERN_SIGNS: dict[str, tuple[float, float, float, float]] = {
    'bounce': (1.0, 1.0, 1.0, 1.0),
    'pitch': (1.0, 1.0, -1.0, -1.0),
    'roll': (1.0, -1.0, 1.0, -1.0),
    'warp': (1.0, -1.0, -1.0, 1.0),
}

# Modes in which the forward speed enters the signal.
SPEED_MODES: frozenset[str] = frozenset({'road_sine', 'pseudo_random', 'iso8608', 'bump'})


class RoadError(FdError):
    """The road input cannot be built (bad profile file, refused combination)."""


def pattern_signs(pattern: str, single_corner: str = 'rr') -> tuple[float, float, float, float]:
    """Corner signs of a four-poster pattern.

    Parameters
    ----------
    pattern : str
        One of ``single``, ``bounce``, ``pitch``, ``roll``, ``warp``.
    single_corner : str
        Corner driven by the ``single`` pattern (``fl``, ``fr``, ``rl``, ``rr``).

    Returns
    -------
    tuple of 4 float
        Sign (+1, -1 or 0) applied to the common signal at FL, FR, RL, RR [-].
    """
    if pattern == 'single':
        if single_corner not in CORNERS:
            raise ParameterError(f'single_corner: {single_corner!r} is not one of fl, fr, rl, rr')
        return tuple(1.0 if c == single_corner else 0.0 for c in CORNERS)  # type: ignore[return-value]
    try:
        return PATTERN_SIGNS[pattern]
    except KeyError:
        raise ParameterError(f'pattern: {pattern!r} is not one of {", ".join(PATTERNS)}') from None


def parse_corners(text: str) -> tuple[int, ...]:
    """Corner indices of a list such as ``"rr"`` or ``"fl,fr"`` (commas or spaces).

    Raises
    ------
    ParameterError
        If the list is empty or names an unknown corner.
    """
    names = [p for p in text.replace(',', ' ').lower().split() if p]
    if not names:
        raise ParameterError(f'bump_corners: {text!r} names no corner (use e.g. "rr" or "fl,fr")')
    out = []
    for n in names:
        if n not in CORNERS:
            raise ParameterError(f'bump_corners: {n!r} is not one of fl, fr, rl, rr')
        idx = CORNERS.index(n)
        if idx not in out:
            out.append(idx)
    return tuple(sorted(out))


@dataclass(frozen=True)
class RoadParams:
    """Parameters of the road / four-poster emulator.

    Pseudo-random road (th. 5.12, model-notes N18-N20): calibrated, not read
    ------------------------------------------------------------------------
    The OCR lost the amplitude law of th. 5.12 and figures 5.11-5.12; only df = 0.25 Hz, the
    random phases and "amplitude a decreasing function of the frequency" are legible. The
    spectrum S(f) = C V^(n-1) f^-n (lines f_i = i df, i = 1..N) was therefore **calibrated to
    the thesis's own passive results** (model-notes §10): the passive systems are linear and
    fully specified, so the RMS response to the road is exactly
    ``sqrt(sum_i |H(f_i)|^2 a_i^2 / 2)`` with H the frequency response of the model's
    matrices. For each chapter, n and N were fitted on a grid (n in steps of 0.05, N = 4..400)
    to the two passive RMS ratios, and C then set by the stated input RMS:

    * chapter 5, quarter car (Tables 5.1-5.2; input 1.88 cm; passive body acceleration
      1.59 m/s^2, working space 1.67 cm): n = 1.35 with N = 23 fits best (0.5 %);
    * chapter 7, 7-DOF car with the rear delayed by 4.229 m / V (Table 7.1; input 0.71 cm;
      CG acceleration 0.78 m/s^2, CG displacement 0.96 cm): n = 1.2-1.25 with N = 66-76 (2.3 %).

    One shape for both chapters does not fit (best common n, N: 10 % and 22 % off), but one
    exponent does: **n = 1.3**, with chapter 5's band 21 lines (to 5.25 Hz, analytic misfit
    1.5 %) and chapter 7's 100 lines (to the 25 Hz rig limit, misfit 3.5 %). The defaults
    are chapter 5's (:data:`THESIS_CH5_ROAD`: C = 4.0666e-5, RMS 18.80 mm at 50 km/h); the
    full-car scenarios set :data:`THESIS_CH7_ROAD` (C = 4.8788e-6, RMS 7.10 mm). Peaks
    depend on the seed and were not fitted. The calibration is reproduced by
    ``fd_bringup/test/test_thesis_inputs.py`` on the batch engine.
    """

    mode: str = pfield('zero', 'Road input: zero (rig at rest), four_poster (sinusoid per '
                       'pattern), sine_sweep, road_sine (th. 7.9-7.10), pseudo_random (th. 5.12), '
                       'iso8608, bump (th. 5.3), csv (profile playback)', choices=MODES)
    # --- four-poster sinusoids (th. 3.6.3) -------------------------------------------------
    pattern: str = pfield('single', 'Corner pattern of four_poster, sine_sweep and 2-column '
                          'time-based csv: single, bounce (all +), pitch (front +, rear -), '
                          'roll (left +, right -), warp (FL+, FR-, RL-, RR+)', choices=PATTERNS)
    single_corner: str = pfield('rr', 'Corner driven by pattern single (the thesis car tests '
                                'used the rear-right wheel)', choices=CORNERS)
    amplitude: float = pfield(0.007, 'Sinusoid amplitude of four_poster, sine_sweep and '
                              'road_sine (thesis car tests 7 mm; ch. 7 road sine 2 cm)',
                              unit='m', lo=0.0, hi=1.0)
    frequency: float = pfield(2.0, 'Sinusoid frequency of four_poster and road_sine',
                              unit='Hz', lo=0.0, hi=1000.0)
    phase: float = pfield(0.0, 'Sinusoid phase at t = 0 (four_poster, sine_sweep, road_sine)',
                          unit='rad', lo=-100.0, hi=100.0)
    ramp_time: float = pfield(0.0, 'Cosine fade-in time of the four_poster and sine_sweep '
                              'sinusoids, w = (1 - cos(pi t / ramp_time)) / 2; 0 = none',
                              unit='s', lo=0.0, hi=1000.0)
    # --- sine sweep -------------------------------------------------------------------------
    sweep_kind: str = pfield('stepped', 'Sweep kind: stepped (dwell at each of sweep_steps, '
                             'phase-continuous), linear or log chirp from sweep_f0 to sweep_f1 '
                             'over sweep_duration; after the end the last frequency continues',
                             choices=('stepped', 'linear', 'log'))
    sweep_f0: float = pfield(1.0, 'Chirp start frequency (thesis transmissibility 1-5 Hz)',
                             unit='Hz', lo=0.0, hi=1000.0)
    sweep_f1: float = pfield(5.0, 'Chirp end frequency', unit='Hz', lo=0.0, hi=1000.0)
    sweep_duration: float = pfield(40.0, 'Chirp duration (linear / log)', unit='s',
                                   lo=1e-3, hi=1e6)
    sweep_dwell: float = pfield(8.0, 'Dwell per step of the stepped sweep', unit='s',
                                lo=1e-3, hi=1e6)
    sweep_steps: tuple[float, ...] = pfield((1.0, 1.5, 2.0, 2.5, 3.0, 3.5, 4.0, 4.5, 5.0),
                                            'Frequencies of the stepped sweep', unit='Hz',
                                            lo=0.0, hi=1000.0)
    # --- road-following inputs (th. 7.9-7.10) ------------------------------------------------
    speed: float = pfield(SPEED_50KMH, 'Forward speed V; must be > 0 in road_sine, '
                          'pseudo_random, iso8608, bump and distance-based csv (50 km/h = '
                          '13.889 m/s; the thesis bump case uses 20 km/h = 5.556 m/s)',
                          unit='m/s', lo=0.0, hi=100.0)
    wheelbase: float = pfield(WHEELBASE_LITERAL, 'Wheelbase for the front-rear delay '
                              'T = wheelbase / V. Default 4.229 m is the literal a + b of '
                              'Appendix D (model-notes 2.5); a real Orion is about 2.5 m',
                              unit='m', lo=0.0, hi=20.0)
    rear_before_arrival: str = pfield('steady', 'Rear wheels for t < T in delayed modes: '
                                      'steady (the road extends behind the start, rear = '
                                      'front(t - T)) or zero (rear held at 0 until t = T)',
                                      choices=('steady', 'zero'))
    # --- pseudo-random multiharmonic road (th. 3.16, 5.12; model-notes N18-N20) ---------------
    roughness_c: float = pfield(THESIS_CH5_ROAD['roughness_c'], 'Roughness coefficient C '
                                'of S(f) = C V^(n-1) f^-n. Calibrated, not thesis data (the '
                                'OCR lost th. 5.12\'s amplitudes): 4.0666e-5 gives the '
                                'chapter 5 input RMS 1.88 cm at 50 km/h with n = 1.3, N = 21 '
                                '(Tables 5.1-5.2); chapter 7\'s 0.71 cm (Table 7.1) is '
                                '4.8788e-6 with N = 100', unit='m^(3-n)', lo=0.0, hi=1.0)
    roughness_n: float = pfield(PSEUDO_RANDOM_EXPONENT, 'Exponent n of the road PSD; 1.3 is '
                                'calibrated to the thesis\'s passive RMS responses (quarter '
                                'car Tables 5.1-5.2 and 7-DOF car Table 7.1, model-notes §10), '
                                'not read from the thesis', unit='-', lo=0.5, hi=5.0)
    harmonic_df: float = pfield(0.25, 'Spacing of the pseudo-random harmonics f_i = i df '
                                '(th. 5.12); the signal period is 1 / df', unit='Hz',
                                lo=1e-3, hi=10.0)
    harmonics: int = pfield(THESIS_CH5_ROAD['harmonics'], 'Number N of pseudo-random '
                            'harmonics, top line N df. Calibrated to the passive results: 21 '
                            '(to 5.25 Hz) for chapter 5\'s quarter car, 100 (to the 25 Hz '
                            'rig limit) for chapter 7\'s car; not thesis data', unit='-',
                            lo=1, hi=100000)
    seed: int = pfield(0, 'Seed of the random phases U[-pi, pi] (numpy PCG64)', unit='-',
                       lo=0, hi=2**62)
    # --- ISO 8608 random road ----------------------------------------------------------------
    iso_class: str = pfield('C', 'ISO 8608 road class; Gd(n0) = geometric mean of the class, '
                            'n0 = 0.1 cycles/m', choices=ISO_CLASSES)
    iso_waviness: float = pfield(2.0, 'Waviness w of Gd(n) = Gd(n0) (n / n0)^-w', unit='-',
                                 lo=0.5, hi=5.0)
    iso_n_min: float = pfield(0.011, 'Lowest spatial frequency of the ISO road (ISO 8608 '
                              'band 0.011-2.83)', unit='cycles/m', lo=1e-4, hi=100.0)
    iso_n_max: float = pfield(2.83, 'Highest spatial frequency of the ISO road (lines above '
                              'limit_frequency / V are dropped when enforce_limits)',
                              unit='cycles/m', lo=1e-4, hi=100.0)
    iso_harmonics: int = pfield(800, 'Number of spatial lines n_k = k dn, dn = iso_n_max / '
                                'iso_harmonics; the profile repeats every 1 / dn metres',
                                unit='-', lo=1, hi=100000)
    coherence: str = pfield('identical', 'Left/right ISO tracks: identical, independent, or '
                            'exponential (line coherence gamma(n) = exp(-n / coherence_n))',
                            choices=('identical', 'independent', 'exponential'))
    coherence_n: float = pfield(0.2, 'Spatial-frequency scale of the exponential coherence '
                                'model', unit='cycles/m', lo=1e-6, hi=1e9)
    # --- bump (th. 5.3, 7.4; model-notes N21) ---------------------------------------------------
    bump_height: float = pfield(0.05, 'Half-sine bump height h (thesis 5 cm)', unit='m',
                                lo=0.0, hi=1.0)
    bump_length: float = pfield(0.5, 'Bump length L_b (thesis 0.5 m); its duration follows '
                                'bump_reading', unit='m', lo=1e-4, hi=100.0)
    bump_reading: str = pfield('literal', 'Duration of the half-sine bump. literal: "half a '
                               'sinusoid having a frequency of 11.11 Hz" (§5.3, frequency = '
                               'V / L_b), Tb = L_b / (2 V) = 0.045 s at 20 km/h; geometric: '
                               'the half-sine spans the bump length, Tb = L_b / V = 0.09 s. '
                               'literal is the default because the passive bump peaks match '
                               'it (quarter car 13.84/-17.53 against Table 5.3\'s '
                               '13.77/-17.39 m/s^2; geometric gives 10.4/-9.7)',
                               choices=BUMP_READINGS)
    bump_start: float = pfield(1.0, 'Time at which the listed corners meet the bump', unit='s',
                               lo=0.0, hi=1e6)
    bump_corners: str = pfield('rr', 'Corners that meet the bump at bump_start, e.g. "rr" '
                               '(thesis ch. 7) or "fl,fr"')
    bump_follow: bool = pfield(False, 'If true, the rear wheel behind each listed front '
                               'corner meets the bump T = wheelbase / V later')
    # --- csv playback -------------------------------------------------------------------------
    csv_path: str = pfield('', 'CSV profile: time-based rows "t, z" (per pattern) or '
                           '"t, z_fl, z_fr, z_rl, z_rr"; distance-based rows "s, z" (both '
                           'tracks, rear delayed), "s, z_left, z_right" or 5 columns (per '
                           'wheel, no delay); linear interpolation, ends held')
    csv_kind: str = pfield('time', 'First CSV column: time [s] or distance [m] (sampled at '
                           's = V t)', choices=('time', 'distance'))
    # --- rig limits (th. 3.6.3: 0-25 Hz, +-125 mm) -------------------------------------------
    limit_displacement: float = pfield(0.125, 'Rig actuator displacement limit (+-)', unit='m',
                                       lo=0.0, hi=10.0)
    limit_frequency: float = pfield(25.0, 'Rig frequency limit', unit='Hz', lo=0.0, hi=1e4)
    enforce_limits: bool = pfield(True, 'If true, displacements are clipped to '
                                  '+-limit_displacement (warning once), sinusoids above '
                                  'limit_frequency are refused and random-road lines above it '
                                  'dropped; if false the same cases only warn')

    # ------------------------------------------------------------------------------------------
    def check(self) -> None:
        """Validate every field against its schema and the cross-field constraints.

        Raises
        ------
        ParameterError
            One-line message naming the parameter and the bad value.
        """
        for spec in specs_of(self):
            spec.validate(getattr(self, spec.name))
        mode = self.mode
        needs_speed = mode in SPEED_MODES or (mode == 'csv' and self.csv_kind == 'distance')
        if needs_speed and not self.speed > 0.0:
            raise ParameterError(f'speed: {self.speed!r} m/s must be > 0 in mode {mode}')
        delayed = mode in ('pseudo_random', 'iso8608', 'road_sine') or (
            mode == 'bump' and self.bump_follow)
        if delayed and not self.wheelbase > 0.0:
            raise ParameterError(f'wheelbase: {self.wheelbase!r} m must be > 0')
        if mode in ('four_poster', 'sine_sweep') or (mode == 'csv' and self.csv_kind == 'time'):
            pattern_signs(self.pattern, self.single_corner)
        if mode == 'sine_sweep':
            if self.sweep_kind == 'stepped' and not self.sweep_steps:
                raise ParameterError('sweep_steps: the list is empty')
            if self.sweep_kind == 'log' and not (self.sweep_f0 > 0.0 and self.sweep_f1 > 0.0):
                raise ParameterError(f'sweep_f0/sweep_f1: {self.sweep_f0!r}/{self.sweep_f1!r} '
                                     f'Hz must both be > 0 for a log sweep')
        if mode == 'iso8608' and not self.iso_n_min < self.iso_n_max:
            raise ParameterError(f'iso_n_min: {self.iso_n_min!r} cycles/m must be below '
                                 f'iso_n_max {self.iso_n_max!r}')
        if mode == 'bump':
            parse_corners(self.bump_corners)
        if mode == 'csv' and not self.csv_path.strip():
            raise ParameterError("csv_path: '' - mode csv needs a profile file")
        if self.enforce_limits:
            f = self.sinusoid_max_frequency()
            if f is not None and f > self.limit_frequency:
                raise ParameterError(f'frequency: {f!r} Hz is above the rig limit '
                                     f'limit_frequency {self.limit_frequency!r} Hz (set '
                                     f'enforce_limits false to allow it)')

    def sinusoid_max_frequency(self) -> float | None:
        """Highest frequency of the deterministic sinusoid modes [Hz], None in other modes."""
        if self.mode in ('four_poster', 'road_sine'):
            return float(self.frequency)
        if self.mode == 'sine_sweep':
            if self.sweep_kind == 'stepped':
                return float(max(self.sweep_steps)) if self.sweep_steps else None
            return float(max(self.sweep_f0, self.sweep_f1))
        return None

    @property
    def bump_duration(self) -> float:
        """Duration Tb of the half-sine bump [s] under ``bump_reading`` (inf at V = 0)."""
        if not self.speed > 0.0:
            return math.inf
        tb = self.bump_length / self.speed
        return 0.5 * tb if self.bump_reading == 'literal' else tb

    @property
    def rear_delay(self) -> float:
        """Front-rear delay T = wheelbase / V [s] (inf when the speed is 0)."""
        return self.wheelbase / self.speed if self.speed > 0.0 else math.inf
