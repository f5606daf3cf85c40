"""``fdsim study thesis``: every thesis study, and ``thesis-report.md`` checking the findings.

The report lists every table and figure of chapters 3-7 (:data:`CATALOGUE`): what the thesis
says about it (a short quote with its section), the project's figure or table, and whether
the finding holds, computed from the results by the entry's check. A finding that does not
hold is reported as such with the modelling choice it depends on. The thesis's controlled
numbers are withheld: only qualitative findings (orderings, better/worse than passive) are
compared. The ambiguity table of ``src/fd_bringup/STUDIES.md`` closes the report.

No rclpy here.
"""

from __future__ import annotations

import csv
import json
import math
import os
import re
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from fd_bringup.analysis.report import _jsonable
from fd_bringup.studies.car_tests import OSC_CUTOFF_HZ, OSC_FRACTION
from fd_bringup.studies.catalog import STUDIES
from fd_bringup.studies.four_poster import local_maxima
from fd_bringup.studies.full_car import TABLE_7_2_PASSIVE
from fd_bringup.studies.pilot_rig import LOCK_MIN

#: The studies ``thesis`` runs, in order (sub-folder = study name).
SUBSTUDIES = ('thesis-four-poster', 'thesis-sliding-mode', 'thesis-car-tests',
              'thesis-quarter-car', 'thesis-transmissibility', 'pilot-rig', 'pilot-rig-lockup',
              'pilot-rig-transient', 'thesis-power', 'thesis-full-car', 'drive-response',
              'thesis-time-histories')

HOLDS, FAILS, UNCHECKED, NONE = ('holds', 'does not hold', 'not checkable',
                                 'no simulation counterpart')

R = Mapping[str, Any]


@dataclass
class Finding:
    """One catalogue entry: thesis items, the section and quote, the project's files, a
    check returning (holds?, detail) or None when the finding cannot be checked."""

    items: tuple[str, ...]
    section: str
    quote: str
    files: tuple[str, ...] = ()
    check: Callable[[R], tuple[bool, str]] | None = None
    depends: str = ''
    status: str = UNCHECKED
    reason: str = ''
    detail: str = field(default='', repr=False)


def expand(spec: str) -> tuple[str, ...]:
    """``'Figure 3.4-3.6'`` -> ('Figure 3.4', 'Figure 3.5', 'Figure 3.6'); ``'Table 5.1'``."""
    kind, num = spec.split(' ', 1)
    if '-' in num:
        a, b = num.split('-')
        ch, lo = a.split('.')
        hi = b.split('.')[-1]
        return tuple(f'{kind} {ch}.{i}' for i in range(int(lo), int(hi) + 1))
    return (f'{kind} {num}',)


def thesis_items(text: str, chapters: Sequence[int] = (3, 4, 5, 6, 7)) -> set[str]:
    """Every table and figure of the given chapters the thesis text names: references
    (``figure 6.22``, ``figures 6.31 to 6.38``, ``Figures 5.1, 5.2 and 5.3``) and captions."""
    out: set[str] = set()
    chs = '|'.join(str(c) for c in chapters)
    pat = re.compile(r'\b(Tables?|Fig(?:ures?|s?\.))\s*((?:(?:' + chs + r')\s?\.\s?\d+'
                     r'(?:\s*(?:,|and|to|-)\s*)?)+)', re.IGNORECASE)
    for m in pat.finditer(text):
        kind = 'Table' if m.group(1).lower().startswith('tab') else 'Figure'
        body = m.group(2)
        nums = [(int(a), int(b)) for a, b in re.findall(r'(\d)\s?\.\s?(\d+)', body)]
        for n, (ch, k) in enumerate(nums):
            out.add(f'{kind} {ch}.{k}')
            if n + 1 < len(nums) and re.search(rf'{ch}\s?\.\s?{k}\s*to\s*', body):
                ch2, k2 = nums[n + 1]
                if ch2 == ch:
                    out.update(f'{kind} {ch}.{i}' for i in range(k, k2 + 1))
    return {i for i in out if int(i.split(' ')[1].split('.')[0]) in chapters}


# ============================================================================ check helpers
def _arr(x: Sequence[float]) -> np.ndarray:
    return np.asarray(x, dtype=float)


def _at(freqs: Sequence[float], y: Sequence[float], f: float) -> float:
    i = int(np.argmin(np.abs(_arr(freqs) - f)))
    return float(y[i])


def _peaks_in(freqs: Sequence[float], y: Sequence[float], lo: float, hi: float) -> list[float]:
    return [f for f in local_maxima(freqs, y) if lo <= f <= hi]


def _num(v: Any) -> float:
    """JSON null (a NaN before serialisation) as NaN."""
    return math.nan if v is None else float(v)


def _fmt(v: float) -> str:
    return 'n/a' if v is None or not math.isfinite(v) else f'{v:.3g}'


def _fp(r: R) -> R:
    return r['thesis-four-poster']


def _ct(r: R) -> R:
    return r['thesis-car-tests']


def _sm(r: R) -> R:
    return r['thesis-sliding-mode']


def _frac_better(a: Sequence[float], b: Sequence[float]) -> float:
    """Fraction of points where a < b."""
    return float(np.mean(_arr(a) < _arr(b)))


# --- chapter 3 ---------------------------------------------------------------------------------
def _rear_hop_modes(r: R) -> list[float]:
    """Undamped frequencies of the modes dominated by the rear axle (bounce or roll): the
    wheel-hop modes the rear-right wheel takes part in."""
    mm = _fp(r)['model_modes']
    return [f for f, d in zip(mm['freq_hz'], mm['dominant']) if d.startswith('axle')]


#: Fig 3.4 (§3.6.4): the chassis resonance "at about 3 Hz; this is fairly high: typically
#: this resonance occurs at about 1.5 Hz". "About 3 Hz" as against the usual 1.5 Hz: nearer 3
#: than 1.5 Hz, i.e. above their midpoint. (The check used to accept any grid peak in 2-4 Hz:
#: on the 1 Hz grid, a peak at 2, 3 or 4 Hz.)
CHASSIS_TYPICAL_HZ, CHASSIS_THESIS_HZ = 1.5, 3.0


def _refined_peak(f: np.ndarray, y: np.ndarray, i: int) -> float:
    """Frequency of the vertex of the parabola through the grid peak ``i`` and its two
    neighbours (the grid frequency itself at an end of the grid or without a maximum)."""
    if 0 < i < len(f) - 1:
        a, b, _ = np.polyfit(f[i - 1:i + 2], y[i - 1:i + 2], 2)
        if a < 0.0:
            return float(-b / (2.0 * a))
    return float(f[i])


def c34_body(r: R) -> tuple[bool, str]:
    s = _fp(r)['single_3mm']
    f, y = _arr(s['freq_hz']), _arr(s['rr_body_wheel'])
    lo = np.flatnonzero(f <= 6.0)
    i = int(lo[np.argmax(y[lo])])
    fpk = _refined_peak(f, y, i)
    mid = 0.5 * (CHASSIS_TYPICAL_HZ + CHASSIS_THESIS_HZ)
    return fpk > mid, (f'chassis peak of the RR body/wheel ratio at {fpk:.2f} Hz (grid peak '
                       f'{f[i]:g} Hz, refined by a parabola through its neighbours); thesis: '
                       f'about {CHASSIS_THESIS_HZ:g} Hz, "fairly high" against the usual '
                       f'{CHASSIS_TYPICAL_HZ:g} Hz (check: nearer {CHASSIS_THESIS_HZ:g} than '
                       f'{CHASSIS_TYPICAL_HZ:g} Hz, above {mid:g} Hz)')


def c34_no85(r: R) -> tuple[bool, str]:
    s = _fp(r)['single_3mm']
    pk = _peaks_in(s['freq_hz'], s['rr_body_wheel'], 7.0, 10.0)
    return not pk, f'local maxima of the RR body/wheel ratio in 7-10 Hz: {pk or "none"}'


def c35_hop(r: R) -> tuple[bool, str]:
    s = _fp(r)['single_3mm']
    pk = _peaks_in(s['freq_hz'], s['rr_wheel_road'], 10.0, 22.0)
    fw = _rear_hop_modes(r)
    ok = bool(pk) and any(abs(pk[0] - f) <= 0.15 * f for f in fw)
    return ok, (f'RR wheel/road acceleration peak at {pk or "none"} Hz; the model\'s rear-axle '
                'modes (undamped, from M and K) ' + '/'.join(f'{f:.1f}' for f in fw)
                + ' Hz; thesis measured 18 Hz')


#: Notes for the passive four-poster/car-test rows whose "holds" follows from the model's
#: linearity (linear springs, viscous dampers, bilateral tyre) rather than from a result
_BY_LINEARITY = (' (true by construction: the passive model is linear, so its response ratios '
                 'cannot depend on the input amplitude; the thesis tests the measured car)')
_BY_LINEARITY_SINE = (' (true by construction: a sine into the linear passive model comes out a '
                      'sine; the thesis tests the measured car)')


def _spread(curves: Sequence[Sequence[float]]) -> float:
    c = np.vstack([_arr(x) for x in curves])
    return float(np.max((c.max(0) - c.min(0)) / c.mean(0)))


def c36_lin(r: R) -> tuple[bool, str]:
    fp = _fp(r)
    lin = fp['single_5mm']['freq_hz']
    s3 = [_at(fp['single_3mm']['freq_hz'], fp['single_3mm']['rr_body_wheel'], f) for f in lin]
    sp = _spread([s3, fp['single_5mm']['rr_body_wheel'], fp['single_7mm']['rr_body_wheel']])
    return sp < 0.05, (f'largest relative spread of the 3/5/7 mm ratios: {sp:.2%} (< 5 %)'
                       + _BY_LINEARITY)


def c37_sine(r: R) -> tuple[bool, str]:
    s = _fp(r)['single_3mm']
    hb = _at(s['freq_hz'], s['thd_body'], 3.3)
    hw = _at(s['freq_hz'], s['thd_ws'], 3.3)
    fr = s['freq_hz'][int(np.argmin(np.abs(_arr(s['freq_hz']) - 3.3)))]
    return max(hb, hw) < 0.05, (f'harmonic content at {fr:g} Hz: body acc {hb:.2%}, working '
                                f'space {hw:.2%} (< 5 %: "nearly sinusoidal")'
                                + _BY_LINEARITY_SINE)


#: Frequency range of the bounce, pitch and roll tests (figs 3.9-3.12) [Hz]: "For subsequent
#: studies, the frequency range was limited to 6 Hz" (§3.6.4), from the 1 Hz of fig 3.4. (The
#: check used to start at 1.5 Hz, which cut the model's bounce resonance at 1.1 Hz out.)
FP_RANGE_HZ = (1.0, 6.0)


def _nearest_mode(r: R, f: float) -> tuple[str, float]:
    """(dominant coordinate, frequency [Hz]) of the model's undamped mode nearest ``f``."""
    mm = _fp(r)['model_modes']
    i = int(np.argmin(np.abs(_arr(mm['freq_hz']) - f)))
    return str(mm['dominant'][i]), float(mm['freq_hz'][i])


def _two_res(key: str, corner: str, need: Sequence[str], thesis: str):
    """Figs 3.9-3.11, "two resonances": at least two local maxima of the ``corner``
    body/wheel acceleration ratio (eq 3.21; fig 3.10's caption) in :data:`FP_RANGE_HZ`, the
    model modes ``need`` (dominant coordinates) among the modes nearest to them. The
    frequencies (``thesis``, measured on the car) are reported, not tested: see the rows."""
    def chk(r: R) -> tuple[bool, str]:
        g = _fp(r)[key]
        lo, hi = FP_RANGE_HZ
        pk = _peaks_in(g['freq_hz'], g[f'{corner}_body_wheel'], lo, hi)
        modes = [_nearest_mode(r, f) for f in pk]
        ok = len(pk) >= 2 and all(m in [d for d, _ in modes] for m in need)
        found = ', '.join(f'{f:g} Hz (nearest mode: {d} {fm:.2f} Hz)'
                          for f, (d, fm) in zip(pk, modes)) or 'none'
        return ok, (f'local maxima of the {corner.upper()} body/wheel ratio in {lo:g}-{hi:g} Hz '
                    f'(§3.6.4): {found}; thesis (measured on the car): two, {thesis}; needed '
                    f'among them: {", ".join(need)}; {FP_FREQ_NOTE}')
    return chk


#: Why the four-poster resonance frequencies differ from the measured ones (figs 3.9-3.11).
FP_FREQ_NOTE = ('the frequencies are the model\'s body modes (literal a/b, App. D inertias), '
                'not the measured car\'s: the thesis\'s own 7-DOF simulation puts the first two '
                'resonances at "about 1.2 Hz and 2.6 Hz" (§7.5) as this model does, and it was '
                'validated on the single-wheel test only (§3.7.2), so the gap lies between the '
                'thesis\'s model and the car')


def c39_lr(r: R) -> tuple[bool, str]:
    g = _fp(r)['bounce']
    d = float(np.max(np.abs(_arr(g['rr_body_wheel']) - _arr(g['rl_body_wheel']))
                     / _arr(g['rr_body_wheel'])))
    return d > 0.05, f'largest RR/RL difference {d:.2%} (the model car is symmetric)'


def c311_lin(r: R) -> tuple[bool, str]:
    fp = _fp(r)
    ks = [k for k in fp if k.startswith('roll_')]
    sp = _spread([fp[k]['rr_body_wheel'] for k in ks])
    return sp < 0.05, (f'largest relative spread of the three roll amplitudes: {sp:.2%}'
                       + _BY_LINEARITY)


def c312(r: R) -> tuple[bool, str]:
    g = _fp(r)['roll_2.74mm']
    f = g['freq_hz']
    a = f[int(np.argmax(g['rr_ws_road']))]
    b = f[int(np.argmax(g['roll']))]
    return abs(a - b) <= 0.5, (f'peak of the RR working space {a:g} Hz, of the roll angle '
                               f'{b:g} Hz')


def c314(r: R) -> tuple[bool, str]:
    ob = _ct(r)['offset_bump']
    k = sorted(ob, key=float)[len(ob) // 2]
    p = ob[k]['passive']
    ratio = p['max_acc'] / -p['min_acc']
    return 0.67 <= ratio <= 1.5, (f'passive RR overshoot/undershoot ratio {ratio:.2f} for the '
                                  f'{float(k) * 1e3:g} ms bump ("symmetrical": 0.67-1.5)')


def c315(r: R) -> tuple[bool, str]:
    g = _fp(r)['c_400']
    h = _at(g['freq_hz'], g['thd_body'], 2.5)
    return h < 0.05, (f'harmonic content of the RR body acceleration at 2.5 Hz, 7 mm: {h:.2%}'
                      + _BY_LINEARITY_SINE)


def c316(r: R) -> tuple[bool, str]:
    fp = _fp(r)
    pk = {c: max(fp[f'c_{c:g}']['rr_body_wheel']) for c in (350.0, 375.0, 400.0, 425.0)}
    return True, ('peak RR body/wheel ratio against c: '
                  + ', '.join(f'{c:g}: {v:.3f}' for c, v in pk.items())
                  + ' (choosing 400 needs the measured curve)')


# --- chapter 4 ---------------------------------------------------------------------------------
#: Prefix of the chapter-4 rows: the study's set-up (sliding_mode.CH4_DRIVE, CH4_CONTROLLER).
_CH4 = 'chapter-4 set-up (no pressure when off, ideal velocity: §4.2.3-4.6)'


def c413(r: R) -> tuple[bool, str]:
    """§4.4: the decay from C "resembles an overdamped second order transient (in the sense
    that the response has no oscillation)". The thesis's own trajectory crosses x = 0 once,
    between B and C (B in the fourth quadrant, C in the second), so the SMC may change sign
    once and then not again; the passive one oscillates. Sign changes count where |x| exceeds
    the phase plane's x tolerance (chatter at the origin is not an oscillation)."""
    s, pp = _sm(r), _pp(r)
    cs = pp['cases']
    p, c, d = cs['free_1dof_passive'], cs['free_1dof_smc'], cs['free_1dof_smc_default_drive']
    ok = c['x_sign_changes'] <= 1 and c['x_sign_changes_after'] == 0 and \
        p['x_sign_changes'] >= 2
    return ok, (f'{_CH4}: sign changes of x (|x| > {1e3 * pp["x_tol"]:.3g} mm) passive '
                f'{p["x_sign_changes"]}, SMC {c["x_sign_changes"]} (after C '
                f'{c["x_sign_changes_after"]}; no oscillation: <= 1, the one of the reaching '
                f'phase B-C, and none after C); undershoot passive '
                f'{s["free_1dof_passive"]["overshoot"]:.1%}, SMC '
                f'{s["free_1dof_smc"]["overshoot"]:.1%} (not a thesis claim). Project defaults: '
                f'SMC {d["x_sign_changes"]} sign changes, {d["x_sign_changes_after"]} after C')


def c416(r: R) -> tuple[bool, str]:
    """§4.4, fig 4.16: "from C onwards sliding mode is promoted and the acceleration begins to
    chatter (with a frequency of around 100-150 Hz) with mean level decreasing
    exponentially" (between B' and C the acceleration "evolves following line B'-C"). The
    signal is the body acceleration: its chatter (what is left above a 10 Hz zero-phase
    low-pass, sliding_mode.acc_chatter) must be visible from C on (RMS at least that of the
    mean level) and begin at C (at least twice its RMS between B and C)."""
    cs = _pp(r)['cases']
    c, d = cs['free_1dof_smc'], cs['free_1dof_smc_default_drive']
    a, b, lv = (_num(c[k]) for k in ('acc_chatter_rms_after', 'acc_chatter_rms_before',
                                     'acc_level_rms_after'))
    ok = math.isfinite(a) and a >= lv and a >= 2.0 * b
    return ok, (f'{_CH4}: body-acceleration chatter (above 10 Hz) from C {_fmt(a)} m/s2 RMS '
                f'at {_fmt(_num(c["acc_chatter_hz_after"]))} Hz (thesis 100-150 Hz), mean level '
                f'{_fmt(lv)} m/s2 RMS; between B and C {_fmt(b)} m/s2 (begins at C: after >= '
                f'2x before, visible: after >= mean level). Project defaults: from C '
                f'{_fmt(_num(d["acc_chatter_rms_after"]))} at '
                f'{_fmt(_num(d["acc_chatter_hz_after"]))} Hz, B-C '
                f'{_fmt(_num(d["acc_chatter_rms_before"]))} m/s2. The on/off reversals of the '
                f'demand (100 Hz controller: at most 100/s) are '
                f'{_sm(r)["free_1dof_smc"]["switch_rate"]:.0f}/s')


def c418(r: R) -> tuple[bool, str]:
    c = _sm(r)['forced_1dof_smc']
    return abs(c['ws_mean']) > 0.1 * c['ws_rms'] and abs(c['acc_mean']) < 0.1 * c['acc_rms'], (
        f'mean x {c["ws_mean"] * 100:.2f} cm (rms {c["ws_rms"] * 100:.2f} cm); mean acceleration '
        f'{c["acc_mean"]:.3f} m/s2 (rms {c["acc_rms"]:.3f})')


def c419(r: R) -> tuple[bool, str]:
    s = _sm(r)
    p, c = s['forced_1dof_passive'], s['forced_1dof_smc']
    return c['jerk_peak'] > p['jerk_peak'], (f'peak jerk passive {p["jerk_peak"]:.1f}, SMC '
                                             f'{c["jerk_peak"]:.1f} m/s3')


def c420(r: R) -> tuple[bool, str]:
    """§4.4, fig 4.20: "the control force has a square wave-like trend with the
    above-mentioned three-state characteristic" (§4.3, fig 4.10: the friction force at the
    plant, 0 or +-U). Time with the friction force within 10 % of max|Fd| of 0, +U or -U."""
    c, d = _sm(r)['forced_1dof_smc'], _sm(r)['forced_1dof_smc_default_drive']
    return c['fd_three_state'] > 0.8, (
        f'{_CH4}: time with the friction force Fd near 0, +U or -U (three-state square wave: '
        f'> 80 %): {c["fd_three_state"]:.0%}; normal force near 0 or its maximum '
        f'{c["fn_two_state"]:.0%}. Project defaults: Fd {d["fd_three_state"]:.0%}')


def _default_note(s: R) -> str:
    a = s['ft_2dof_lyapunov_default_drive']['on_fraction']
    return (f' (project defaults, with the back-pressure floor: the law is on {a:.0%} of the '
            'time, the floor\'s normal force exceeding ks|x| at 1 cm)')


def c412(r: R) -> tuple[bool, str]:
    """§4.3, fig 4.12: with condition (4.42) "the control must work only in the second and the
    fourth quadrant of the phase plane". Share of the "on" time of law (4.44) in quadrants 2/4
    of the true (x, dx/dt), an "on" record within one controller period of a sign change of
    x dx/dt counting as in them (the demand is held between the 100 Hz samples)."""
    s = _sm(r)
    c = s['ft_2dof_lyapunov']
    v = _num(c['on_q24'])
    return v > 0.99, (f'{_CH4}: share of the "on" time in quadrants 2/4 (up to one controller '
                      f'period of hold): {_fmt(v)}; without that allowance '
                      f'{_fmt(_num(c["on_with_xv_neg"]))} (true by construction: law (4.44) '
                      'switches on only where x dx/dt < 0 at its samples, the allowance covering '
                      'the hold between them)' + _default_note(s))


def c423(r: R) -> tuple[bool, str]:
    """§4.5, figs 4.23, 4.24, 4.28: "Body acceleration is tending to zero with an overdamped
    trend, while wheel acceleration is underdamped". Half-oscillations (10 % of the peak) of
    the body acceleration's mean level (10 Hz zero-phase low-pass: the chatter removed) and of
    the dynamic tyre force (30 Hz low-pass; the wheel): an overdamped decay from rest has two
    (the pull towards the origin and the braking), an underdamped one more."""
    s = _sm(r)
    c, p = s['free_2dof_smc'], s['free_2dof_passive']
    ok = c['acc_half_cycles'] <= 2 and c['tyre_half_cycles'] >= 3
    return ok, (f'{_CH4}: 2-DOF SMC half-oscillations of the body acceleration\'s mean level '
                f'{c["acc_half_cycles"]} (overdamped: <= 2; passive {p["acc_half_cycles"]}), of '
                f'the dynamic tyre force {c["tyre_half_cycles"]} (underdamped wheel: >= 3; '
                f'passive {p["tyre_half_cycles"]}); the state leaves the sliding band '
                f'{_pp(r)["cases"]["free_2dof_smc"]["band_exits"]} times')


def c422(r: R) -> tuple[bool, str]:
    """§4.5: "the boundary layer is greater compared to the 1 DOF system, hence the
    chattering amplitude is greater" ("The higher level of chattering is shown off in the time
    histories of body and wheel accelerations", figs 4.23-4.24). The demand reversal rate is
    the chatter's frequency; the amplitude is the RMS of the body-acceleration chatter (above
    the 10 Hz split of :func:`sliding_mode.acc_chatter`) on the line: 1-DOF from C; 2-DOF from
    C, or, where the state settles on the line too late for that window (fewer than 16
    samples), from its first reach of the line to it. Both must be larger for the 2-DOF
    system (the check used to compare the reversal rates only)."""
    s, pp = _sm(r), _pp(r)
    a, b = s['free_1dof_smc']['switch_rate'], s['free_2dof_smc']['switch_rate']
    c1, c2 = pp['cases']['free_1dof_smc'], pp['cases']['free_2dof_smc']
    ch1 = _num(c1['acc_chatter_rms_after'])
    ch2, w2 = _num(c2['acc_chatter_rms_after']), 'from C'
    if not math.isfinite(ch2):
        ch2, w2 = _num(c2['acc_chatter_rms_before']), 'from its first reach of the line to C'
    ok = b > a and math.isfinite(ch1) and math.isfinite(ch2) and ch2 > ch1
    return ok, (f'{_CH4}: demand reversals per second: 1-DOF {a:.0f}, 2-DOF {b:.0f}; body-'
                f'acceleration chatter (above 10 Hz, RMS) on the line: 1-DOF from C {_fmt(ch1)}, '
                f'2-DOF {w2} {_fmt(ch2)} m/s2 (greater chattering amplitude: both larger for '
                'the 2-DOF system)')


def c429(r: R) -> tuple[bool, str]:
    """§4.6, fig 4.29: (4.44) "produces a more attentive tracking of the spring force from the
    normal force ... The control force is set to zero when it cannot physically track the
    spring force reference"; with (4.38) alone the friction force has the right sign "only in
    some intervals". Share of the friction impulse delivered against the spring force
    (Fd x > 0), (4.44) against (4.38)."""
    s = _sm(r)
    a, b = (_num(s[k]['fd_right_sign']) for k in ('ft_2dof_force_tracking',
                                                  'ft_2dof_lyapunov'))
    ca, cb = (_num(s[k]['fn_fs_corr']) for k in ('ft_2dof_force_tracking', 'ft_2dof_lyapunov'))
    return (math.isfinite(b) and (not math.isfinite(a) or b > a)), (
        f'{_CH4}: share of the friction impulse opposing the spring force: surface (4.38) '
        f'{_fmt(a)}, with the tracking condition (4.44) {_fmt(b)}; correlation of Fn with '
        f'ks|x| while on {_fmt(ca)} / {_fmt(cb)}' + _default_note(s))


def c430(r: R) -> tuple[bool, str]:
    s = _sm(r)
    p, c = s['ft_2dof_passive'], s['ft_2dof_lyapunov']
    return c['jerk_peak'] > 2.0 * p['jerk_peak'], (
        f'{_CH4}: peak jerk passive {p["jerk_peak"]:.1f}, force tracking (4.44) '
        f'{c["jerk_peak"]:.1f} m/s3' + _default_note(s))


# --- chapter 4 phase planes (thesis-sliding-mode phase_plane) --------------------------------
def _pp(r: R) -> R:
    return _sm(r)['phase_plane']


def _regime(p: R) -> str:
    return (f'B {_fmt(_num(p["first_reach_s"]))} s, C {_fmt(_num(p["slide_start_s"]))} s '
            f'({p["reaches_before_slide"]} sign changes of sigma before C), x(C) '
            f'{_fmt(1e3 * _num(p["x_slide"]))} mm, largest rise of |x| after C '
            f'{_fmt(1e3 * _num(p["x_rise_after"]))} mm, sign changes of x after C '
            f'{p["x_sign_changes_after"]}, |x(end)|/|x(C)| {_fmt(_num(p["decay"]))}')


def c413_phase(r: R) -> tuple[bool, str]:
    pp = _pp(r)
    p = pp['cases']['free_1dof_passive']
    ratios = _arr(p['extrema_ratios'][:6])
    if len(ratios) < 2:
        raise ValueError(f'{len(ratios) + 1} extrema of x: the run is too short (--quick)')
    zeta = 0.25
    theory = math.exp(-math.pi * zeta / math.sqrt(1.0 - zeta * zeta))
    ok = float(np.max(np.abs(ratios / theory - 1.0))) < 0.02 and not p['holds']
    return ok, ('passive 1-DOF: successive |x| extrema ratios '
                + ', '.join(f'{v:.3f}' for v in ratios)
                + f' (logarithmic decay, zeta 0.25: {theory:.3f}); it crosses the line '
                f'{p["reaches_before_slide"]} times and never slides along it (true by '
                'construction: the passive 1-DOF model is a linear oscillator with zeta 0.25)')


def c414_phase(r: R) -> tuple[bool, str]:
    pp = _pp(r)
    a, b = pp['cases']['free_1dof_smc'], pp['cases']['free_1dof_smc_default_drive']
    ok = bool(a['holds']) and bool(b['holds'])
    return ok, (f'sliding band |sigma| <= {pp["band"]:.3g} ({pp["surface"]} surface, c1 '
                f'{pp["c1"]:g}), x tolerance {1e3 * pp["x_tol"]:.3g} mm. {_CH4}: {_regime(a)}. '
                f'Project defaults (back-pressure floor, 100 Hz backward-difference velocity): '
                f'{_regime(b)} (the friction of the floor holds the mass a few mm from the '
                'origin)')


def c415_phase(r: R) -> tuple[bool, str]:
    pp = _pp(r)
    b = pp['cases']['free_1dof_smc']
    tau_line = -1.0 / pp['line_slope']
    tau = _num(b['tau_s'])
    ok = math.isfinite(tau) and 0.5 * tau_line <= tau <= 2.0 * tau_line
    return ok, (f'{_CH4}: time constant of |x| from C {_fmt(tau)} s against the line\'s '
                f'{tau_line:.3g} s (x ~ exp(-t/tau) on sigma = 0; check: within a factor 2); '
                f'project defaults '
                f'{_fmt(_num(pp["cases"]["free_1dof_smc_default_drive"]["tau_s"]))} s')


def c418_phase(r: R) -> tuple[bool, str]:
    pp = _pp(r)
    c, p = pp['cases']['forced_1dof_smc'], pp['cases']['forced_1dof_passive']
    ok = c['slide_stretches'] == 0
    return ok, (f'{_CH4}: steady state (window after the settling time): SMC stretches '
                f'sliding along '
                f'the line (>= {_fmt(_num(pp.get("t_slide", math.nan)))} s in the band, |x| '
                f'falling >= {1e3 * pp["x_tol"]:.3g} mm): {c["slide_stretches"]}, longest '
                f'{_fmt(_num(c["longest_slide_s"]))} s, {_fmt(_num(c["slide_time_fraction"]))} '
                f'of the time; mass held by the pad (|v| < '
                f'{_fmt(_num(pp.get("v_clamp", math.nan)))} m/s, demand on) '
                f'{_fmt(_num(c["clamp_fraction"]))} of the time; sigma sign changes per period '
                f'{_fmt(_num(c["sigma_crossings_per_period"]))} (passive '
                f'{_fmt(_num(p["sigma_crossings_per_period"]))}), in the first second '
                f'{c["sigma_crossings_first_s"]}')


def c421_phase(r: R) -> tuple[bool, str]:
    p = _pp(r)['cases']['free_2dof_passive']
    ratios = _arr(p['extrema_ratios'])
    if len(ratios) < 5:
        raise ValueError(f'{len(ratios) + 1} extrema of x: the run is too short (--quick)')
    tail = ratios[-3:]
    ok = (p['v_reversals_first'] >= 2
          and float(np.max(np.abs(tail / tail.mean() - 1.0))) < 0.05)
    return ok, (f'passive 2-DOF: reversals of dx/dt in the first 0.15 s (the wheel-hop loop) '
                f'{p["v_reversals_first"]}; successive |x| extrema ratios '
                + ', '.join(f'{v:.3g}' for v in ratios)
                + ' (the last ones constant: logarithmic decay of the body mode)')


def c422_loop(r: R) -> tuple[bool, str]:
    cs = _pp(r)['cases']
    p, c = cs['free_2dof_passive'], cs['free_2dof_smc']
    ok = c['v_reversals_first'] < p['v_reversals_first']
    return ok, (f'reversals of dx/dt in the first 0.15 s: passive {p["v_reversals_first"]}, SMC '
                f'{c["v_reversals_first"]} (an angular point instead of the loop: fewer)')


def c422_jumps(r: R) -> tuple[bool, str]:
    cs = _pp(r)['cases']
    one, two = cs['free_1dof_smc'], cs['free_2dof_smc']
    one_d, two_d = cs['free_1dof_smc_default_drive'], cs['free_2dof_smc_default_drive']
    ok = (two['band_exits'] > one['band_exits'] and two_d['band_exits'] > one_d['band_exits']
          and not two['holds'])
    return ok, (f'{_CH4}: exits from the band after first entering it: 1-DOF '
                f'{one["band_exits"]} (project defaults {one_d["band_exits"]}), 2-DOF '
                f'{two["band_exits"]} (project defaults {two_d["band_exits"]}); the 2-DOF state '
                f'settles on the line at {_fmt(_num(two["slide_start_s"]))} s (x there '
                f'{_fmt(1e3 * _num(two["x_slide"]))} mm; project defaults '
                f'{_fmt(_num(two_d["slide_start_s"]))} s), the 1-DOF at '
                f'{_fmt(_num(one["slide_start_s"]))} s')


def c48(r: R) -> tuple[bool, str]:
    st = r['drive-response']['static']
    cur = _arr(st['current_a'])
    i0 = int(np.argmin(np.abs(cur)))
    d = st['appendix_d_60bar']
    pa, ps = d['pressure_pa'][i0], d['supply_pa'][i0]
    return abs(pa - ps / 2) <= 0.01 * ps / 2, (
        f'PA(0) = {pa / 1e5:.2f} bar, half the supply {ps / 2e5:.2f} bar (true by construction: '
        'the drive implements eq 4.30 with Ps = Pc and a valve symmetric at zero current)')


# --- chapter 5 ---------------------------------------------------------------------------------
def _tr(r: R) -> R:
    return r['thesis-transmissibility']


def c51(r: R) -> tuple[bool, str]:
    t = _tr(r)
    c = t['controllers']
    fr = _frac_better(c['b=2.5,z1=0,z2=0']['acc'], c['passive']['acc'])
    f = t['freq_hz']
    ip = int(np.argmax(c['passive']['acc']))
    m3, m5 = t['mu']['0.3']['acc'], t['mu']['0.5']['acc']
    ok = fr > 0.5 and m5[ip] < m3[ip] and m3[-1] < m5[-1]
    return ok, (f'controlled below passive at {fr:.0%} of the frequencies; at the passive peak '
                f'({f[ip]:g} Hz) mu 0.5 {m5[ip]:.3f} vs 0.3 {m3[ip]:.3f}; at {f[-1]:g} Hz '
                f'mu 0.3 {m3[-1]:.3f} vs 0.5 {m5[-1]:.3f}')


def c52(r: R) -> tuple[bool, str]:
    c = _tr(r)['controllers']
    ip = int(np.argmax(c['passive']['ws']))
    a, b = c['b=2.5,z1=0,z2=0']['ws'][ip], c['passive']['ws'][ip]
    return a < b, f'working space ratio at the passive peak: controlled {a:.3f}, passive {b:.3f}'


def c53(r: R) -> tuple[bool, str]:
    c = _tr(r)['controllers']
    ip = int(np.argmax(c['passive']['tyre_force']))
    a, b = c['b=2.5,z1=0,z2=0']['tyre_force'][ip], c['passive']['tyre_force'][ip]
    return a < b, f'tyre force ratio at the passive peak: controlled {a:.3f}, passive {b:.3f}'


def c54(r: R) -> tuple[bool, str]:
    c = _tr(r)['controllers']
    ctrl = [k for k in c if k != 'passive']
    acc = {k: float(np.mean(c[k]['acc'])) for k in ctrl}
    ws = {k: float(np.mean(c[k]['ws'])) for k in ctrl}
    ty = {k: float(np.mean(c[k]['tyre_force'])) for k in ctrl}
    best, worst = min(acc, key=acc.get), max(acc, key=acc.get)
    ok = (best == 'b=2.5,z1=0,z2=0.2' and worst == 'b=2.5,z1=0.2,z2=0'
          and min(ws, key=ws.get) == 'b=2.5,z1=0.2,z2=0'
          and min(ty, key=ty.get) == 'b=2.5,z1=0.2,z2=0')
    return ok, ('mean acceleration ratio 1-5 Hz: ' + ', '.join(f'{k} {v:.3f}' for k, v in
                                                                acc.items())
                + f'; least working space {min(ws, key=ws.get)}, least tyre force '
                  f'{min(ty, key=ty.get)}')


def t51(r: R) -> tuple[bool, str]:
    q = r['thesis-quarter-car']['pseudo_random']
    ctrl = [k for k in q if k not in ('input', 'passive')]
    n = sum(q[k]['rms_acc'] < q['passive']['rms_acc'] for k in ctrl)
    return n == 2, f'controllers with a smaller RMS acceleration than passive: {n} of 4 (thesis 2)'


def t52(r: R) -> tuple[bool, str]:
    q = r['thesis-quarter-car']['pseudo_random']
    ctrl = [k for k in q if k not in ('input', 'passive')]
    n = sum(q[k]['rms_ws'] < q['passive']['rms_ws'] for k in ctrl)
    return n == 3, f'controllers with a smaller RMS working space than passive: {n} of 4 (thesis 3)'


#: "much smaller" / "much reduced" (Table 5.3, fig 5.23): the passive value at least this
#: factor above the controlled one, the report's reading of "by far" (JERKIER, figs 7.9-7.12);
#: these checks used to need only "smaller"
MUCH = 1.5


def t53(r: R) -> tuple[bool, str]:
    q = r['thesis-quarter-car']['bump']
    ctrl = [k for k in q if k not in ('input', 'passive')]
    ok = all(q[k]['max_acc'] * MUCH <= q['passive']['max_acc'] and q[k]['min_acc'] * MUCH
             >= q['passive']['min_acc'] for k in ctrl)
    return ok, (f'passive peaks {q["passive"]["max_acc"]:.2f}/{q["passive"]["min_acc"]:.2f}; '
                'controlled ' + ', '.join(f'{q[k]["max_acc"]:.2f}/{q[k]["min_acc"]:.2f}'
                                          for k in ctrl) + ' m/s2 ("much smaller": passive '
                f'overshoot and undershoot each >= {MUCH:g} x every controlled one)')


def c521(r: R) -> tuple[bool, str]:
    p = r['pilot-rig']
    ps, bl, f = p['passive'], p['balance_logic'], p['freq_hz']
    ip = int(np.argmax(ps))
    far = abs(bl[-1] / ps[-1] - 1.0)
    return bl[ip] < ps[ip] and far < 0.15, (
        f'at the passive peak ({f[ip]:g} Hz) balance logic {bl[ip]:.3f} vs passive {ps[ip]:.3f};'
        f' at {f[-1]:g} Hz they differ by {far:.0%} ("the same": < 15 %)')


def c523(r: R) -> tuple[bool, str]:
    p = r['pilot-rig']
    a, b = _at(p['freq_hz'], p['balance_logic'], 1.5), _at(p['freq_hz'], p['passive'], 1.5)
    return a * MUCH <= b, (f'1.5 Hz: balance logic {a:.3f}, passive {b:.3f} ("much reduced": '
                           f'passive >= {MUCH:g} x controlled)')


def c524(r: R) -> tuple[bool, str]:
    s = r['pilot-rig']['b_sweep']
    y = _arr(s['ratio_at_1p5hz'])
    ok = bool(np.all(np.diff(y) <= 0.02 * y[:-1]))
    return ok, 'ratio at 1.5 Hz against b: ' + ', '.join(f'{b:g}: {v:.3f}' for b, v in
                                                       zip(s['b'], y))


def c524_lockup(r: R) -> tuple[bool, str]:
    """§5.4 lock-up: with stiction, lock-up near full cancellation (0.8 <= b*mu <= 1.25) at
    some frequency, where the same law without the static excess locks less than half as
    often; no lock-up of either at low gains (b*mu <= 0.5)."""
    d = r['pilot-rig-lockup']
    mu, bs, freqs = float(d['mu']), list(d['b']), list(d['stiction'])

    def fr(case: str, f: str) -> list[float]:
        return [float(v) for v in d[case][f]['lockup_fraction']]
    near = [j for j, b in enumerate(bs) if 0.8 <= b * mu <= 1.25 + 1e-9]
    low = [j for j, b in enumerate(bs) if b * mu <= 0.5 + 1e-9]
    stick = [(f, j) for f in freqs for j in near if fr('stiction', f)[j] >= LOCK_MIN]
    caused = [(f, j) for f, j in stick if fr('no_stiction', f)[j] < 0.5 * fr('stiction', f)[j]]
    low_ok = all(fr(c, f)[j] < LOCK_MIN for c in ('stiction', 'no_stiction') for f in freqs
                 for j in low)

    def onset(case: str) -> str:
        out = []
        for f in freqs:
            js = [j for j, v in enumerate(fr(case, f)) if v >= LOCK_MIN]
            out.append(f'{f} Hz: ' + (f'b {bs[js[0]]:g} ({100 * fr(case, f)[js[0]]:.1f} %)'
                                      if js else 'none'))
        return '; '.join(out)

    def at(pairs: Sequence[tuple[str, int]], case: str = 'stiction') -> str:
        return ', '.join(f'{f} Hz b {bs[j]:g} ({100 * fr(case, f)[j]:.1f} % vs '
                         f'{100 * fr("no_stiction", f)[j]:.1f} % without)'
                         for f, j in pairs) or 'none'
    ms = d['mu_static']
    fast = ''
    if 'stiction_fast' in d:
        sf = [(f, j) for f in freqs for j in near if fr('stiction_fast', f)[j] >= LOCK_MIN
              and fr('no_stiction', f)[j] < 0.5 * fr('stiction_fast', f)[j]]
        fast = (f'. Sensitivity, stiction rising in {d["fast_dwell_s"]:g} s instead of 0.1 s: '
                f'caused by stiction near full cancellation at {at(sf, "stiction_fast")}; first '
                f'b with lock-up {onset("stiction_fast")}')
    def stuck(case: str) -> str:
        vals = [float(v) for f in freqs for j in near
                for v in [d[case][f].get('stuck_fraction', [math.nan] * len(bs))[j]]]
        vals = [v for v in vals if math.isfinite(v)]
        return f'{100 * max(vals):.1f} %' if vals else 'n/a'
    high = [(f, j) for f in freqs for j, b in enumerate(bs) if b * mu >= 1.5 - 1e-9]
    if high:
        f, j = max(high, key=lambda p: fr('stiction', p[0])[p[1]])
        fast += (f'. Beyond full cancellation (b*mu >= 1.5) the largest lock-up with stiction is '
                 f'{at([(f, j)])}')
    rv = [(float(d['stiction'][f]['fn_at_reversal'][j]), float(d['stiction'][f]['fn_max'][j]))
          for f in freqs for j in near if 'fn_at_reversal' in d['stiction'][f]]
    rv = [p for p in rv if math.isfinite(p[0])]
    if rv:
        fast += (f'. Pad normal force at the reversals of the relative velocity near full '
                 f'cancellation (stiction runs): mean {np.mean([p[0] for p in rv]):.2g} N, '
                 f'against peaks of {np.mean([p[1] for p in rv]):.3g} N while on')
    fast += (f'. Friction-law state (loaded pad stuck in pre-sliding), largest share near full '
             f'cancellation: stiction {stuck("stiction")}, no stiction {stuck("no_stiction")}')
    return bool(caused) and low_ok, (
        f'time locked to the table (relative speed < {d["v_threshold"] * 1e3:g} mm/s for '
        f'>= max({d["t_min"] * 1e3:g} ms, {d.get("period_fraction", 0.0):.0%} of the period) '
        f'while the table moves; >= {100 * LOCK_MIN:g} % counts) with '
        f'the seven-parameter law, mu {mu:g}, mu_static {ms["stiction"]:g} (stiction, team '
        f'choice) or {ms["no_stiction"]:g} (none), near full cancellation (b*mu 0.8-1.25): '
        f'with stiction at {at(stick)}; caused by stiction at {at(caused)}; at low gains '
        f'(b*mu <= 0.5) {"none" if low_ok else "some"}. First b with lock-up: stiction '
        f'{onset("stiction")}; no stiction {onset("no_stiction")}{fast}. Note: the stretch '
        'rule was set after a first run, in which a fixed 20 ms also counted the slow sliding '
        'reversals at 0.75 Hz with an unloaded pad (5 % "lock-up" at b = 0.5 without '
        'stiction, none in the friction-law state)')


def c522(r: R) -> tuple[bool, str]:
    d = r['pilot-rig-transient']
    p, c = d['passive'], d['balance_logic']
    asym = abs(c['ratio'] / p['ratio'] - 1.0)
    ok = asym > 0.1 and c['structure_changes'] >= 2 and bool(c['ends_off'])
    return ok, (f'negative/positive overshoot ratio: balance logic (b = {d["b"]:g}) '
                f'{c["ratio"]:.3f} ({c["positive_overshoot"] * 1e3:.2f} / '
                f'{c["negative_overshoot"] * 1e3:.2f} mm), passive {p["ratio"]:.3f} (linear '
                f'theory {d["passive_ratio_theory"]:.3f}), {asym:.0%} apart; the demand switched '
                f'{c["structure_changes"]} times (off, on, off) and '
                + ('stays off in the dead-band' if c['ends_off'] else 'does not end off'))


# --- §5.2 power ----------------------------------------------------------------------------------
def c52_power(r: R) -> tuple[bool, str]:
    d = r['thesis-power']
    e, q = d['estimate']['thesis_15bar'], d['implied_pump_flow']
    w, wel, ref = e['mechanical_w'], e['electrical_w'], float(d['thesis_w'])
    prj = d['estimate']['project_supply']
    v = d['valve'].get('15bar', {})
    bridge = ''
    if v and 1e-4 in [round(u, 9) for u in v['underlap']]:
        j = [round(u, 9) for u in v['underlap']].index(1e-4)
        bridge = (f'; at 15 bar the u = 0.1 mm valve passes {v["centre_bridge_flow"][j]:.3g} '
                  'm3/s at its centre (mean leakage over a sine of the spool '
                  f'{v["leakage_flow"][j]:.3g} m3/s)')
    err = min(abs(w / ref - 1.0), abs(wel / ref - 1.0))
    return err < 0.2, (
        f'App. D pump flow {e["pump_flow"]:.3g} m3/s at 15 bar, eta {d["efficiency"]["pump"]:.3f}:'
        f' W = {w:.0f} W mechanical, W_el = {wel:.0f} W electrical (thesis "about '
        f'{ref:g} W": {abs(w / ref - 1):.0%} / {abs(wel / ref - 1):.0%} off; "about" taken as '
        f'20 %); {ref:g} W implies Qp = {q["mechanical"]:.3g} m3/s (as W) or '
        f'{q["electrical"]:.3g} m3/s (as W_el); at the project supply '
        f'{prj["ps_pa"] / 1e5:g} bar the same pump needs {prj["mechanical_w"]:.0f} W '
        f'({prj["electrical_w"]:.0f} W electrical){bridge}')


def c52_underlap(r: R) -> tuple[bool, str]:
    d = r['thesis-power']['valve']
    ok, parts = True, []
    for k, s in d.items():
        w = _arr(s['dissipation_w'])
        ok = ok and bool(np.all(np.diff(w) > 0.0))
        parts.append(f'{k}: ' + ', '.join(f'u {u * 1e3:g} mm {x:.0f} W' for u, x in
                                          zip(s['underlap'], w)))
    return ok, ('mean power dissipated in the valve lands, drive core with a sine current over '
                '+-u at 2 Hz: ' + '; '.join(parts) + ' (true by construction: the openings of '
                'the underlapped lands, eq 4.30, and so their flow grow with u, as the thesis '
                'reads from the equation)')


# --- chapter 6 ---------------------------------------------------------------------------------
def _cases(r: R) -> R:
    return _ct(r)['cases']


#: Two plotted ratios differ visibly when they differ by more than this share [-]: "The
#: passive system response is marginally better only up to 1.8 Hz" (§6.3.1) names where the
#: passive curve lies below, not where the two curves coincide (at 5 Hz both tend to the
#: same asymptote; a 0.1 % difference is no "better").
VISIBLE = 0.01


def c622(r: R) -> tuple[bool, str]:
    c, f = _cases(r), _ct(r)['freq_hz']
    p, x = _arr(c['passive']['body_wheel']), _arr(c['X']['body_wheel'])
    better = x < p
    frac = float(np.mean(better))
    low = [fi for fi, b, pv, xv in zip(f, better, p, x) if not b and xv > pv * (1 + VISIBLE)]
    fp, xp = _resonance(f, p)
    fx, xx = _resonance(f, x)
    ok = frac > 0.5 and all(fi <= 2.0 for fi in low) and fx <= fp and xx < xp
    return ok, (f'controlled better at {frac:.0%} of 1-5 Hz; passive better (by more than '
                f'{VISIBLE:.0%}) at {low or "none"} Hz (thesis: only up to 1.8 Hz); '
                f'resonance peak at {fx:g} Hz (passive {fp:g} '
                f'Hz), {xx:.3f} vs {xp:.3f}; at {f[0]:g} Hz {x[0]:.3f} vs {p[0]:.3f}')


def _resonance(f: Sequence[float], y: np.ndarray) -> tuple[float, float]:
    """(frequency, value) of the largest interior local maximum (a resonance peak, not the
    end of the range), or of the largest value when the curve has none."""
    pk = local_maxima(f, y)
    if not pk:
        i = int(np.argmax(y))
        return float(f[i]), float(y[i])
    vals = {fi: float(y[list(f).index(fi)]) for fi in pk}
    fm = max(vals, key=vals.get)
    return fm, vals[fm]


def c623(r: R) -> tuple[bool, str]:
    c = _cases(r)
    fr = _frac_better(c['passive']['ws_road'], c['X']['ws_road'])
    return fr > 0.5, f'passive working space smaller at {fr:.0%} of the frequencies'


def _no_floor(r: R) -> R:
    """The car-test cases rerun without the back-pressure floor (car_tests.NO_FLOOR_CASES;
    empty for older results)."""
    return _ct(r).get('no_floor') or {}


def c624(r: R) -> tuple[bool, str]:
    c = _cases(r)
    amps = ('X_3mm', 'X_5mm', 'X')
    sp = _spread([c[k]['body_wheel'] for k in amps])
    out = (f'largest relative spread of the 3/5/7 mm ratios {sp:.0%} ("fairly similar": '
           '< 25 %)')
    nf = _no_floor(r)
    if all(k in nf for k in amps):
        out += (f'; without the back-pressure floor (drive.leakage false, coarse grid) '
                f'{_spread([nf[k]["body_wheel"] for k in amps]):.0%}')
    return sp < 0.25, out


def _mean(c: R, k: str, q: str = 'body_wheel') -> float:
    return float(np.mean(c[k][q]))


def c625(r: R) -> tuple[bool, str]:
    c = _cases(r)
    a, b = _mean(c, 'b=2'), _mean(c, 'b=3.33')
    return a < b, f'mean body/wheel ratio 1-5 Hz: b=2 {a:.3f}, b=3.33 {b:.3f}'


def c626(r: R) -> tuple[bool, str]:
    c = _cases(r)
    laws = ('X', 'XV', 'XVV')
    m = {k: _mean(c, k) for k in laws}
    same = bool(np.array_equal(c['X']['body_wheel'], c['XV']['body_wheel']))
    out = 'mean body/wheel ratio: ' + ', '.join(f'{k} {v:.3f}' for k, v in m.items())
    if same:
        out += ' (XV identical to X at every frequency)'
    nf = _no_floor(r)
    if all(k in nf for k in laws):
        out += ('; without the back-pressure floor (coarse grid): ' + ', '.join(
            f'{k} {_mean(nf, k):.3f}' for k in laws))
    return m['X'] < m['XV'] < m['XVV'], out


def c627(r: R) -> tuple[bool, str]:
    c = _cases(r)
    m = {k: _mean(c, k, 'wheel_road') for k in ('passive', 'X', 'XV', 'XVV')}
    # "always superior": no controller visibly (VISIBLE) below the passive curve; at 1 Hz
    # the wheel follows the road (ratio ~1) whatever the suspension, a tie, not a reversal
    p = _arr(c['passive']['wheel_road'])
    worse = all(bool(np.all(p <= _arr(c[k]['wheel_road']) * (1 + VISIBLE)))
                for k in ('X', 'XV', 'XVV'))
    ok = worse and m['XVV'] == max(m[k] for k in ('X', 'XV', 'XVV')) and m['X'] <= m['XVV']
    return ok, ('mean wheel/road acceleration ratio: ' + ', '.join(f'{k} {v:.3f}' for k, v in
                                                                    m.items())
                + f'; passive below (or within {VISIBLE:.0%} of) every controller at every '
                  f'frequency: {worse}')


def c628(r: R) -> tuple[bool, str]:
    c, f = _cases(r), _ct(r)['freq_hz']
    p, x, lb = (_arr(c[k]['body_wheel']) for k in ('passive', 'X', 'lubricated'))
    ok_low = x[0] < lb[0] and x[0] > p[0] and lb[0] > p[0]
    ok_mean = x.mean() < p.mean() and lb.mean() < p.mean()
    return ok_low and ok_mean, (
        f'{f[0]:g} Hz: passive {p[0]:.3f}, dry {x[0]:.3f}, lubricated {lb[0]:.3f}; mean 1-5 Hz: '
        f'passive {p.mean():.3f}, dry {x.mean():.3f}, lubricated {lb.mean():.3f}')


def c629(r: R) -> tuple[bool, str]:
    c, f = _cases(r), _ct(r)['freq_hz']
    out = []
    ok = True
    for fr in (2.2, 4.5):
        a, b = _at(f, c['passive']['jerk_peak'], fr), _at(f, c['X']['jerk_peak'], fr)
        ok &= b > a
        out.append(f'{fr:g} Hz: passive {a:.1f}, controlled {b:.1f} m/s3')
    return ok, 'peak jerk ' + '; '.join(out)


def c631(r: R) -> tuple[bool, str]:
    c, f = _cases(r), _ct(r)['freq_hz']
    h = [_at(f, c['passive']['thd_body'], fr) for fr in (2.2, 4.5)]
    return max(h) < 0.1, (f'passive harmonic content at 2.2/4.5 Hz: {h[0]:.1%}/{h[1]:.1%}'
                          + _BY_LINEARITY_SINE)


def c635(r: R) -> tuple[bool, str]:
    c, f = _cases(r), _ct(r)['freq_hz']
    x = [_at(f, c['X']['thd_body'], fr) for fr in (2.2, 4.5)]
    p = [_at(f, c['passive']['thd_body'], fr) for fr in (2.2, 4.5)]
    return x[1] > x[0] and x[0] > p[0] and x[1] > p[1], (
        f'controlled harmonic content at 2.2/4.5 Hz: {x[0]:.1%}/{x[1]:.1%} (passive '
        f'{p[0]:.1%}/{p[1]:.1%})')


def c639(r: R) -> tuple[bool, str]:
    w = _ct(r)['white_noise']
    a, b = w['X']['rms_acc'], w['passive']['rms_acc']
    return a < b, f'RMS RR body acceleration: controlled {a:.3f}, passive {b:.3f} m/s2'


def c640(r: R) -> tuple[bool, str]:
    """§6.3.2, fig 6.40: "The number of oscillations is the same for both. Thus the controlled
    system is slightly worse in response to a bump". The number of oscillations as a reader
    counts them on the plot (car_tests.count_oscillations: swings past +-10 % of the peak
    after a 30 Hz zero-phase low-pass, so that the chatter and the switching spikes do not
    count, as §5.3 tells "oscillations" from "spikes"); "the same": within one
    half-oscillation; "slightly worse": the controlled peak not below the passive one."""
    ob = _ct(r)['offset_bump']
    out, ok = [], True
    for k in sorted(ob, key=float):
        p, x = ob[k]['passive'], ob[k]['X']
        pk_p = max(p['max_acc'], -p['min_acc'])
        pk_x = max(x['max_acc'], -x['min_acc'])
        ok &= pk_x >= pk_p and abs(x['oscillations'] - p['oscillations']) <= 1
        out.append(f'{float(k) * 1e3:g} ms: peak passive {pk_p:.2f}, controlled {pk_x:.2f} m/s2, '
                   f'half-oscillations {p["oscillations"]}/{x["oscillations"]}')
    return ok, ('; '.join(out) + f' (half-oscillations: swings past +-{OSC_FRACTION:.0%} of the '
                f'peak after a {OSC_CUTOFF_HZ:g} Hz zero-phase low-pass; "the same": within 1)')


def _sens(r: R) -> tuple[list[float], R]:
    return _ct(r)['sensitivity_freq_hz'], _ct(r)['sensitivity']


def c642(r: R) -> tuple[bool, str]:
    f, s = _sens(r)
    mus = [k for k in ('mu=0.1', 'mu=0.2', 'mu=0.3') if k in s]
    c = np.vstack([_arr(s[k]['body_wheel']) for k in mus])
    spread = (c.max(0) - c.min(0)) / c.mean(0)
    hi = [i for i, fi in enumerate(f) if fi >= 3.0] or [len(f) - 1]
    ok = spread[0] < spread[hi].max() and c[0].max() > c[-1].max()
    return ok, (f'relative spread over mu: {spread[0]:.0%} at {f[0]:g} Hz, up to '
                f'{spread[hi].max():.0%} above 3 Hz; peak mu 0.1 {c[0].max():.3f}, mu '
                f'{mus[-1][3:]} {c[-1].max():.3f}')


#: Baseline of the §6.4 sensitivities of figs 6.43-6.45: the validation model with the
#: friction coefficient §6.4 chose after fig 6.42 ("a trade-off value of 0.15 has been
#: chosen"; car_tests.VALIDATION_MU); older results without it fall back to ``nominal``.
VALIDATION = 'validation mu=0.15'


def _rel(s: R, k: str, base: str = 'nominal') -> np.ndarray:
    return _arr(s[k]['body_wheel']) / _arr(s[base]['body_wheel']) - 1.0


def _vbase(s: R) -> str:
    return VALIDATION if VALIDATION in s else 'nominal'


def c643(r: R) -> tuple[bool, str]:
    f, s = _sens(r)
    v = _vbase(s)
    d = np.maximum(np.abs(_rel(s, 'tauL-50%', v)), np.abs(_rel(s, 'tauL+50%', v)))
    hi = [i for i, fi in enumerate(f) if fi >= 2.0]
    return float(d[hi].max()) < 0.10, (f'around {v}: largest change from 2 Hz up '
                                       f'{d[hi].max():.0%} (no remarkable effect: < 10 %); '
                                       f'at {f[0]:g} Hz {d[0]:.0%}')


def c644(r: R) -> tuple[bool, str]:
    f, s = _sens(r)
    v = _vbase(s)
    d = _rel(s, 'volume x10', v)
    hi = [i for i, fi in enumerate(f) if fi > 2.5]
    lo = [i for i, fi in enumerate(f) if fi <= 2.5]
    if not hi or not lo:
        raise ValueError('needs frequencies on both sides of 2.5 Hz')
    ok = d[hi].mean() > 0.10 and d[hi].mean() > np.abs(d[lo]).mean()
    return ok, (f'volume x10 around {v}: mean change above 2.5 Hz {d[hi].mean():+.0%}, '
                f'below {d[lo].mean():+.0%}')


def c645(r: R) -> tuple[bool, str]:
    f, s = _sens(r)
    v = _vbase(s)
    hi = [i for i, fi in enumerate(f) if fi > 2.5]
    if not hi:
        raise ValueError('needs frequencies above 2.5 Hz')
    a = float(np.abs(_rel(s, 'back-pressure +2 bar', v))[hi].mean())
    b = float(np.abs(_rel(s, 'volume x10', v))[hi].mean())
    return a < b, (f'around {v}: mean |change| above 2.5 Hz: back-pressure {a:.0%}, volume '
                   f'x10 {b:.0%}')


def c613(r: R) -> tuple[bool, str]:
    f, s = _sens(r)
    parts = [f'{k}: {float(np.abs(_rel(s, k)).mean()):.0%}' for k in
             ('underlap x0.5', 'underlap x2', 'kls=0.5', 'kls=2.5')]
    return True, ('mean |change| of the car response: ' + ', '.join(parts)
                  + ' (the fitted values 0.1 mm and 1.5 need the measured gain curves)')


# --- chapter 7 ---------------------------------------------------------------------------------
def _fc_sweeps(r: R) -> dict[str, dict[str, dict[str, list[float]]]]:
    return r['_full_car_sweeps']


def _fc(r: R, inp: str, q: str) -> tuple[list[float], np.ndarray, np.ndarray]:
    s = _fc_sweeps(r)[inp]
    return s['freq_hz'], _arr(s['passive'][q]), _arr(s['semi_active'][q])


def c71(r: R) -> tuple[bool, str]:
    f, p, s = _fc(r, 'road_following', 'cg_acc')
    low = [i for i, fi in enumerate(f) if fi <= 2.6]
    high = [i for i, fi in enumerate(f) if fi > 3.5]
    ok = bool(np.all(s[low] < p[low]) and np.all(s[high] > p[high]))
    return ok, ('semi-active/passive CG acceleration: ' + ', '.join(
        f'{fi:g} Hz {a / b:.2f}' for fi, a, b in zip(f, s, p)))


def _all_below(inp: str, q: str, what: str):
    def chk(r: R) -> tuple[bool, str]:
        f, p, s = _fc(r, inp, q)
        return bool(np.all(s < p)), f'semi-active/passive {what}: ' + ', '.join(
            f'{fi:g} Hz {a / b:.2f}' for fi, a, b in zip(f, s, p))
    return chk


def c74(r: R) -> tuple[bool, str]:
    f, p, s = _fc(r, 'road_following', 'rr_tyre_force')
    lo = [i for i, fi in enumerate(f) if fi <= 4.3]
    hi = [i for i, fi in enumerate(f) if fi > 4.3]
    ok = bool(np.all(s[lo] < p[lo]) and np.all(s[hi] >= p[hi]))
    return ok, 'semi-active/passive RR tyre force: ' + ', '.join(
        f'{fi:g} Hz {a / b:.2f}' for fi, a, b in zip(f, s, p))


def _roll_split(q: str, what: str):
    def chk(r: R) -> tuple[bool, str]:
        f, p, s = _fc(r, 'roll', q)
        lo = [i for i, fi in enumerate(f) if fi <= 1.4]
        hi = [i for i, fi in enumerate(f) if fi >= 2.0]
        ok = bool(np.all(s[lo] >= p[lo]) and np.all(s[hi] < p[hi]))
        return ok, f'semi-active/passive {what}: ' + ', '.join(
            f'{fi:g} Hz {a / b:.2f}' for fi, a, b in zip(f, s, p))
    return chk


#: Figs 7.7-7.8 "show an increase": the controlled curve above the passive one at more than
#: this share of the sweep frequencies (the sentence names no band) [-].
INCREASE_SHARE = 0.5


def c77_78(r: R) -> tuple[bool, str]:
    """Figs 7.7 and 7.8 (§7.5): with the roll input, RMS RR working space AND RR dynamic tyre
    force larger than passive, frequency by frequency. (The check used to compare the sweep
    means of working space alone: a mean of RMS values is the resonance point's value, and
    fig 7.8's tyre force was not looked at.)"""
    ok, parts = True, []
    for q, what in (('rr_ws', 'RR working space'), ('rr_tyre_force', 'RR tyre force')):
        f, p, s = _fc(r, 'roll', q)
        share = _frac_better(p, s)
        ok = ok and share > INCREASE_SHARE
        parts.append(f'{what}: larger at {share:.0%} of the frequencies (' + ', '.join(
            f'{fi:g} Hz {a / b:.2f}' for fi, a, b in zip(f, s, p)) + ')')
    return ok, ('semi-active/passive, roll input: ' + '; '.join(parts)
                + f' ("an increase": > {INCREASE_SHARE:.0%} of the sweep, each)')


def t71(r: R) -> tuple[bool, str]:
    d = r['thesis-full-car']['random']
    p, s = d['passive'], d['semi_active']
    ok = s['rms_cg_disp'] < p['rms_cg_disp'] and s['rms_cg_acc'] >= p['rms_cg_acc']
    return ok, (f'RMS CG displacement semi-active {s["rms_cg_disp"] * 100:.2f} vs passive '
                f'{p["rms_cg_disp"] * 100:.2f} cm; RMS CG acceleration {s["rms_cg_acc"]:.3f} vs '
                f'{p["rms_cg_acc"]:.3f} m/s2')


def t72_passive(r: R) -> tuple[bool, str]:
    p = r['thesis-full-car']['bump']['passive']
    err = {k: p[k] / v - 1.0 for k, v in TABLE_7_2_PASSIVE.items()}
    ok = all(abs(e) <= 0.10 for e in err.values())
    return ok, ('passive peaks against Table 7.2 (within 10 %): '
                + ', '.join(f'{k[:2].upper()} {k[3:6]} {p[k]:.2f} vs {TABLE_7_2_PASSIVE[k]:g} '
                            f'({e:+.0%})' for k, e in err.items())
                + '. No reading the thesis text supports closes the rear-right gap: J_beta_ax '
                'm2*E^2/12 = 8.9 kg m^2 gives 13.17/-13.89 (RR) and 10.43/-15.35 (RL), reading A '
                'of a/b 5.3/-4.0, the geometric bump 10.6/-12.2, the unilateral tyre '
                '12.3/-12.7, the bump on the right wheels in line 12.2/-14.2, rear springs inboard '
                'of the tyres 11.5-12.0/-14.0 to -14.3; an independent 7-DOF model gives the '
                'shipped peaks within 1 %; the 30 kg axle for '
                'which the printed J_beta_ax is m2*E^2/12 (App. D prints 50 kg) gives '
                '14.39/-16.42 and 11.51/-15.91, a hypothesis, not a reading (src/fd_bringup/'
                'STUDIES.md, Table 7.2)' + _axle_map_note(r['thesis-full-car']))


def _axle_map_note(fc: R) -> str:
    """Where the rear-axle map of the passive bump (thesis-full-car ``axle_map``) puts all
    four peaks within 10 % of Table 7.2."""
    am = fc.get('axle_map')
    if not am:
        return ''
    by_m: dict[float, list[float]] = {}
    for m2, jax in am['within_10_percent']:
        by_m.setdefault(float(m2), []).append(float(jax))
    where = '; '.join(f'{m:g} kg with J_beta_ax ' + ', '.join(f'{j:g}' for j in sorted(js))
                      for m, js in sorted(by_m.items()))
    inside = [float(v) for v in am['printed']] in [[float(a), float(b)]
                                                    for a, b in am['within_10_percent']]
    return (f'. Axle map (m2 {min(am["m2"]):g}-{max(am["m2"]):g} kg x J_beta_ax '
            f'{min(am["j_beta_ax"]):g}-{max(am["j_beta_ax"]):g} kg m^2, fig7_15_axle_map.png): '
            f'all four peaks within 10 % at ' + (where or 'no grid point')
            + f'; the printed pair ({am["printed"][0]:g} kg, {am["printed"][1]:g} kg m^2) is '
            + ('inside' if inside else 'outside'))


def t72(r: R) -> tuple[bool, str]:
    """§7.7: "the overshoot is only slightly smaller than the passive one and the undershoot
    higher and furthermore the number of oscillations is the same", at the bumped rear-right
    corner (its overshoot within 20 % below passive, its undershoot deeper, the same count of
    half-oscillations, car_tests.count_oscillations); the rear-left corner is reported."""
    d = r['thesis-full-car']['bump']
    p, s = d['passive'], d['semi_active']
    same_osc = s['rr_osc'] == p['rr_osc']
    ok = (s['rr_max_acc'] < p['rr_max_acc'] and s['rr_max_acc'] > 0.8 * p['rr_max_acc']
          and s['rr_min_acc'] < p['rr_min_acc'] and same_osc)
    return ok, (f'RR overshoot semi-active {s["rr_max_acc"]:.2f} vs passive {p["rr_max_acc"]:.2f}'
                f', undershoot {s["rr_min_acc"]:.2f} vs {p["rr_min_acc"]:.2f} m/s2, '
                f'half-oscillations {s["rr_osc"]} vs {p["rr_osc"]}; RL overshoot '
                f'{s["rl_max_acc"]:.2f} vs {p["rl_max_acc"]:.2f}, undershoot {s["rl_min_acc"]:.2f} '
                f'vs {p["rl_min_acc"]:.2f} m/s2, half-oscillations {s["rl_osc"]} vs {p["rl_osc"]}')


# --- time histories (thesis-time-histories) -------------------------------------------------------
#: Thresholds of the time-history checks (stated in STUDIES.md, not fitted to the thesis):
#: a trace is "smooth" when less than 10 % of its RMS lies above 5 Hz; "by far much jerkier"
#: is a jerk index (rms(x')/(2 pi f rms(x)), 1 for a sine) at least 1.5 times as large;
#: "somewhat spiky" at least 1.25 times; Fn is "never set to zero" when it sits at its off
#: level (within 2 % of its range above the minimum) less than 5 % of the time.
SMOOTH_HF, JERKIER, SPIKIER, NEVER_OFF = 0.10, 1.5, 1.25, 0.05


def _th(r: R) -> R:
    return r['thesis-time-histories']


def c57_10(r: R) -> tuple[bool, str]:
    nf = _th(r)['normal_force']
    p, v2 = nf['b=2.5,z1=0,z2=0']['fn'], nf['b=2.5,z1=0,z2=0.2']['fn']
    v1, v12 = nf['b=2.5,z1=0.2,z2=0']['fn'], nf['b=2.5,z1=0.2,z2=0.2']
    others = [k for k in nf if k != 'b=2.5,z1=0.2,z2=0']
    # §5.3: z2's "viscous action in the first and third quadrants smoothes the control force
    # trend" (a fall index visibly, > VISIBLE, below X's); fig 5.9 "is probably the worst ...
    # The additional viscous damping in the second and fourth quadrants sharpens both the on
    # and off transitions": both indices above those of X (fig 5.7, the law without it), and
    # the sharpest of the four in rise + fall (z1=z2=0.2 shares its on transition, not its
    # off one, so it need not rise more slowly)
    smooth_off = v2['fall_index'] < p['fall_index'] * (1.0 - VISIBLE)

    def both(e: R) -> float:
        return float(e['rise_index'] + e['fall_index'])
    worst = (v1['rise_index'] > p['rise_index'] and v1['fall_index'] > p['fall_index']
             and all(both(v1) > both(nf[k]['fn']) for k in others))
    never_off = v12['fn_off_share'] < NEVER_OFF
    ok = smooth_off and worst and never_off
    return ok, ('Fn rise/fall index (max rate over that of a sine of the same peak, 1.5 Hz 2 cm '
                'sine): ' + ', '.join(f'{k} {e["fn"]["rise_index"]:.2f}/{e["fn"]["fall_index"]:.2f}'
                                      for k, e in nf.items())
                + f'; z2=0.2 smooths the off transition (fall index more than {VISIBLE:.0%} '
                  f'below X\'s): {smooth_off} (Fn jerk index X {p["jerk_index"]:.2f}, z2=0.2 '
                  f'{v2["jerk_index"]:.2f}); z1=0.2,z2=0 sharpens on and off against X and is '
                  f'the sharpest in rise + fall: {worst}; z1=z2=0.2 at its off level '
                  f'{v12["fn_off_share"]:.0%} of the time (never off below {NEVER_OFF:.0%}): '
                  f'{never_off}')


def c513_16(r: R) -> tuple[bool, str]:
    rq = _th(r)['random']
    p, c = rq['passive'], rq['b=2.5,z1=0,z2=0']
    ra = c['cg_acc']['rms'] / p['cg_acc']['rms']
    rw = c['rr_ws']['rms'] / p['rr_ws']['rms']
    tc = _tr(r)['controllers']
    sa = float(np.mean(_arr(tc['b=2.5,z1=0,z2=0']['acc']) / _arr(tc['passive']['acc'])))
    sw = float(np.mean(_arr(tc['b=2.5,z1=0,z2=0']['ws']) / _arr(tc['passive']['ws'])))
    ok = ra > sa and rw > sw
    # for information: the sine ratio at the passive resonance peak of each quantity
    pk = {q: int(np.argmax(tc['passive'][q])) for q in ('acc', 'ws')}
    at_pk = {q: tc['b=2.5,z1=0,z2=0'][q][i] / tc['passive'][q][i] for q, i in pk.items()}
    return ok, (f'b=2.5,z1=z2=0 over passive, pseudo-random 50 km/h: RMS acc {ra:.3f}, RMS ws '
                f'{rw:.3f}; mean over the 1-5 Hz sines: acc {sa:.3f}, ws {sw:.3f} (the random '
                f'test "more severe", the controller "less outstanding"; at the passive '
                f'resonance peaks the sines give acc {at_pk["acc"]:.3f}, ws {at_pk["ws"]:.3f}, '
                f'for information); RMS jerk controlled '
                f'{c["cg_acc"]["jerk_rms"]:.0f} vs passive {p["cg_acc"]["jerk_rms"]:.0f} m/s3')


def c79_12(r: R) -> tuple[bool, str]:
    fc = _th(r)['full_car']
    rd, rl = fc['road']['semi_active'], fc['roll']['semi_active']
    cg, disp, rr = rd['cg_acc'], rd['cg_disp'], rd['rr_acc']
    ro, rra = rl['roll'], rl['rr_acc']
    k1 = rr['jerk_index'] / cg['jerk_index']
    k2 = rra['jerk_index'] / ro['jerk_index']
    ok = (cg['hf_share'] < SMOOTH_HF and disp['hf_share'] < SMOOTH_HF and k1 >= JERKIER
          and ro['hf_share'] < SMOOTH_HF and k2 >= SPIKIER)
    pa = fc['road']['passive']
    return ok, (f'1.5 Hz, semi-active, >5 Hz share / jerk index: CG acc {cg["hf_share"]:.3f}/'
                f'{cg["jerk_index"]:.2f}, CG disp {disp["hf_share"]:.3f}/{disp["jerk_index"]:.2f}'
                f', RR acc {rr["hf_share"]:.3f}/{rr["jerk_index"]:.2f} (RR/CG jerk {k1:.2f}, '
                f'"by far" >= {JERKIER:g}); roll input: roll {ro["hf_share"]:.3f}/'
                f'{ro["jerk_index"]:.2f}, RR acc {rra["hf_share"]:.3f}/{rra["jerk_index"]:.2f} '
                f'(ratio {k2:.2f}, "spiky" >= {SPIKIER:g}); smooth = >5 Hz share < '
                f'{SMOOTH_HF:g}; passive RR acc jerk index {pa["rr_acc"]["jerk_index"]:.2f}')


# ============================================================================ catalogue
_DIAG = 'diagram, photo or hardware description'
_BENCH = 'bench measurement of the hardware (no simulated counterpart in the thesis)'
_TIME = 'time history; the project reports its summary numbers, not the trace'
_MEMO = 'frictional memory reading (drive.sign_memory), residual damping, drive model'

# Chapter 7 "Depends on": what the thesis-full-car rows give under the readings the study runs,
# measured once (src/fd_bringup/STUDIES.md, thesis-full-car): (a) the default frictional
# memory, (b) --set drive.friction_memory=velocity_sign, the thesis signal chain
# (--set controller.signal_chain=thesis), b_mv = 1 (--set controller.b_mv=1.0, th. 7.5
# literal), and the residual damping at the friction corners raised to the passive 400 N s/m.
_PAD_HF = ('the pad force above the body resonances (Fn = b_mv k abs(x) is largest where the '
           'working space follows the road input)')   # no '|' here: it splits the table cell
_FC72 = (_PAD_HF + ': the controlled CG displacement exceeds passive above ~3 Hz under every '
         'reading ((a) up to 1.37 at 3-5 Hz, (b) 1.03 at 3-4 Hz, thesis chain 1.11 at 3.5-4.5 '
         'Hz, b_mv = 1 1.06 at 2.5-3.5 Hz, residual damping 400 N s/m 1.92); at 3-4.5 Hz the CG '
         'displacement and acceleration ratios agree within 3 % in every reading (the '
         'controlled response stays near-sinusoidal), so the model cannot give the pair '
         '"acceleration worse above 3.5 Hz" (fig 7.1) and "displacement reduced over the whole '
         'range", which needs a smaller fundamental with the acceleration raised by harmonics; '
         'the 40 ms frictional memory (drive.tau_l): without it the CG displacement is 0.45-1.00 '
         'of passive up to 4 Hz (1.08 at 4.5 Hz, 0.81 at 5 Hz), but then the acceleration is '
         'not worse above 3.5 Hz either (0.95-1.00, against fig 7.1) and Table 7.1\'s RMS CG '
         'displacement is larger than passive (1.02 against 0.97 cm); '
         'the sweep speed, 50 km/h (§7.4 gives none for the sine; T = (a+b)/V makes the input '
         'pure pitch at 1.64 and 4.93 Hz)')
_FC73 = ('larger than passive at 1.5 Hz in every reading ((a) 1.50, (b) 1.38, thesis chain '
         '1.38, b_mv = 1 1.21), where at 50 km/h the road-following input is nearly pure pitch '
         '(rear in antiphase at 1.64 Hz; §7.4 gives no speed for the sine), and 1-26 % larger '
         'at 3.5-4.5 Hz in every reading; ' + _PAD_HF + '; literal a/b (sets T = (a+b)/V and '
         'the 2.38 Hz pitch mode)')
_FC74 = ('the controlled RR tyre force is larger from 3 Hz on under (a) (1.16-1.60) and the '
         'thesis chain (1.03-1.43), from 2.5 Hz under b_mv = 1, and at 3-4 Hz under (b), which '
         'is better again at 4.5-5 Hz; (b), the chain and b_mv = 1 are also worse at 1 Hz '
         '(1.04-1.08): the crossing sits near 3 Hz, not 4.3 Hz, in every reading; ' + _PAD_HF
         + ', drive bandwidth')
_FC75 = ('the opposite shape in every reading: smaller at 1 Hz ((a) 0.82, (b) 0.86, thesis '
         'chain 0.90, b_mv = 1 0.93) and at the 1.44 Hz roll mode (0.35-0.63 at 1.5 Hz), '
         'larger at 2.5-4.5 Hz (1.01-1.21; residual damping 400 N s/m: 0.77 at 1 Hz, 1.23-1.35 '
         'above); the thesis\'s shape (worse below the resonance, better above) is a '
         'resonance moved down by the spring-force cancellation, here the pad adds dissipation '
         'at the resonance and ' + _PAD_HF)
_FC76 = ('as figure 7.5 (the RR acceleration follows the roll): smaller at 1 Hz ((a) 0.86, (b) '
         '0.91, thesis chain 0.92, b_mv = 1 0.94) and at 1.5 Hz (0.36-0.63), larger at 2.5-4.5 '
         'Hz (1.01-1.21); ' + _PAD_HF)
_FC77 = ('the working space cannot rise above the roll resonance: there the wheel follows the '
         'road and the body hardly moves, so the RR working space equals the 2 cm input (ratio '
         '0.98-1.01 at 2.5-5 Hz in every reading), and the controlled car reduces it at the '
         'resonance (0.35-0.65 at 1.5 Hz); the tyre force (fig 7.8) does increase at 2-5 Hz '
         'under (a) (78 % of the sweep) and the thesis chain (67 %), not under (b) or b_mv = 1 '
         '(44 %); ' + _MEMO)
_FC72B = ('the residual viscous damping at the friction corners (0.4 x 400 N s/m, the §4.4 '
          'ratio; model-notes §10): the overshoot is set before the pad force builds up (RR '
          '10.12 m/s2 under (a), the thesis chain and b_mv = 1 alike, 9.63 under (b)); with 160 '
          'N s/m it is 18 % below passive and the undershoot smaller (-11.95 to -12.19 against '
          '-14.05 in every reading), with 400 N s/m the overshoot is 5 % above passive, the '
          'undershoot deeper (-14.64) and the half-oscillations equal (7/7); with 160 N s/m the '
          'controlled count is 8 (thesis chain) to 13 ((b)) against 7; the literal bump (Table '
          '5.3)')


def catalogue() -> list[Finding]:
    """Every table and figure of chapters 3-7 with the thesis's finding and its check."""
    F = Finding
    fp, ct, sm = 'thesis-four-poster/', 'thesis-car-tests/', 'thesis-sliding-mode/'
    return [
        # ------------------------------------------------------------------ chapter 3
        F(expand('Figure 3.1-3.3') + ('Table 3.1',), '§3.3-3.6',
          'model diagrams (2-DOF, 7-DOF), the car on the four-poster, Ford Orion parameters',
          reason=_DIAG + '; the parameters are the plant defaults (Appendix D)'),
        F(('Figure 3.4',), '§3.6.4', '"the first one is the chassis resonance at about 3 Hz; '
          'this is fairly high: typically this resonance occurs at about 1.5 Hz"',
          (fp + 'fig3_4-5_single_wheel.png',), c34_body, 'car geometry (literal a/b of App. D)'
          ' and the App. D masses and stiffnesses: the model\'s body modes (bounce 1.17 Hz) are '
          'those of the thesis\'s own 7-DOF simulation ("about 1.2 Hz", §7.5), not the measured '
          'car\'s'),
        F(('Figure 3.4',), '§3.7.2', '"At 8.5 Hz a resonance is present ... such a resonance is '
          'not predicted by the model"', (fp + 'fig3_4-5_single_wheel.png',), c34_no85,
          '7-DOF model'),
        F(('Figure 3.5',), '§3.6.4', '"the wheel-hop resonance occurs at 18 Hz ... if wheel '
          'acceleration response is plotted (figure 3.5) it becomes clearer"',
          (fp + 'fig3_4-5_single_wheel.png',), c35_hop, 'unsprung mass and tyre stiffness'),
        F(('Figure 3.6',), '§3.6.4', '"the differences among the three graphs [3, 5, 7 mm] are '
          'reasonably small; hence ... the hypothesis of linearity is realistic"',
          (fp + 'fig3_6_linearity.png',), c36_lin, 'linear tyre (plant tyre_model)'),
        F(('Figure 3.7', 'Figure 3.8'), '§3.6.4', '"relative body-wheel displacement and body '
          'acceleration ... 3-mm ... 3.3 Hz. The traces are nearly sinusoidal"',
          (fp + 'four_poster.csv',), c37_sine, 'linear model'),
        F(('Figure 3.9',), '§3.6.4', '"Two resonances are evident ... (around 2.3 Hz) is the '
          'bounce resonance while the second (around 3.8 Hz) is due to the pitch-bounce '
          'coupled motion" (bounce "applied to all four wheels", in phase; body/wheel ratio)',
          (fp + 'fig3_9-10_bounce_pitch.png',),
          _two_res('bounce', 'rr', ('bounce', 'pitch'), '2.3 and 3.8 Hz'),
          'the model\'s body modes (literal a/b, App. D inertias) and the single damping '
          'value'),
        F(('Figure 3.9',), '§3.6.4', '"The right and left corner trends exhibit some '
          'differences" (a replaced rear-left damper, CG off the symmetry plane)',
          (fp + 'fig3_9-10_bounce_pitch.png',), c39_lr,
          'the model car is left-right symmetric (one damper value, CG on the plane)'),
        F(('Figure 3.10',), '§3.6.4', '"Two resonances again are present as before, the pitch '
          'resonance at around 2.3 Hz, plus another one at around 3.8 Hz" (caption: "Body to '
          'wheel acceleration ratio of the rear-left corner ... pitch input to all wheels; '
          'amplitude: 3 mm"; front and rear in antiphase)', (fp + 'fig3_9-10_bounce_pitch.png',),
          _two_res('pitch', 'rl', ('pitch',), '2.3 and 3.8 Hz'),
          'the model\'s body modes (literal a/b, App. D inertias)'),
        F(('Figure 3.11',), '§3.6.4', '"the roll resonance at around 2.3 Hz and another spurious '
          'cross-coupling resonance at about 6 Hz"', (fp + 'fig3_11-12_roll.png',),
          _two_res('roll_2.74mm', 'rr', ('roll',), '2.3 and 6 Hz'),
          'the left-right symmetric model (one damper value, CG on the symmetry plane): a pure '
          'roll input (left/right in antiphase) excites the roll mode alone (RMS pitch ~1e-19 '
          'rad) and the model has no mode between its pitch mode (2.38 Hz) and the '
          'rear wheel hop (13 Hz), so no input reading gives the second, "spurious '
          'cross-coupling" resonance; the thesis ascribes the car\'s asymmetry to the '
          'replaced rear-left damper and the CG off the symmetry plane (§3.6.4), and the 6 Hz '
          'peak sits at the end of the range; the roll resonance itself is the model\'s 1.44 '
          'Hz roll mode against the measured 2.3 Hz (model limitation, §3.7.2)'),
        F(('Figure 3.11',), '§3.6.4', '"The closeness of the three responses confirms once again '
          'the hypothesis of linearity"', (fp + 'fig3_11-12_roll.png',), c311_lin,
          'linear model'),
        F(('Figure 3.12',), '§3.6.4', '"As expected the resonance occurs at the same frequency '
          'as that of figure 3.11"', (fp + 'fig3_11-12_roll.png',), c312, 'linear model'),
        F(('Figure 3.13',), '§3.6.4', '"a 25-Hz filtered white noise ... applied to the rear '
          'right wheel ... its RMS is [withheld]"', (ct + 'white_noise_25hz.csv',),
          reason='the value is withheld and the input level lost: the project runs a 3 mm RMS '
          'noise (thesis-car-tests white_noise)'),
        F(('Figure 3.14',), '§3.6.4', '"the max overshoot and undershoot are symmetrical"',
          (ct + 'car_tests.csv',), c314, 'offset-bump shape and height (team reading)'),
        F(('Figure 3.15',), '§3.7.2', '"The experimental trend is almost sinusoidal; this '
          'confirms the hypothesis ... approximately linear"', (fp + 'four_poster.csv',), c315,
          'linear model'),
        F(('Figure 3.16',), '§3.7.2', '"changing the viscous coefficient in the range 350 ... to '
          '425 ... An acceptable value was found to be 400"',
          (fp + 'fig3_16_c_sensitivity.png',), c316,
          reason='a fit to the measured response, which the project does not have'),
        # ------------------------------------------------------------------ chapter 4
        F(expand('Figure 4.1-4.7'), '§4.1-4.3', 'block diagram, damper, valve and drive model '
          'figures', reason=_DIAG + '; the models are fd_drive and fd_plant'),
        F(('Figure 4.8',), '§4.3', '"Trend of the pressure gain as defined by equation (4.30)" '
          '(the relief valve always open, Ps = Pc)', ('drive-response/fig4_8_static_gain.png',),
          c48, 'supply reading (drive.ideal_supply)'),
        F(('Figure 4.9', 'Figure 4.10'), '§4.3-4.4', 'drive and SMC block diagrams',
          reason=_DIAG),
        F(('Figure 4.11', 'Figure 4.13', 'Figure 4.14', 'Figure 4.15'), '§4.4',
          '"starting from point C ... the original second order system has been transformed '
          'into a first order system"; the decay "resembles an overdamped second order '
          'transient" ("in the sense that the response has no oscillation")',
          (sm + 'fig4_13-28_free_response.png', sm + 'fig4_phase_plane.csv'), c413,
          'relay surface coefficient c1 (not in the thesis), the residual damping when '
          'controlled (zeta 0.1, §4.4) and the chapter-4 set-up (no pressure when off)'),
        F(('Figure 4.16', 'Figure 4.17'), '§4.4', '"from C onwards sliding mode is promoted and '
          'the acceleration begins to chatter (with a frequency of around 100-150 Hz)"',
          (sm + 'fig4_phase_plane.csv',), c416,
          'the relay force (mu*A*Pc = 1.5 kN at 60 bar; chapter 4 gives no supply) against the '
          'spring force: at the second reach of the line (0.48 s) the pad stops the mass '
          'instead of sliding (held 0.48-0.64 s, C only at 0.74 s), so the chatter starts '
          'before C; and the Coulomb sgn of the velocity held over the 2 ms plant-drive '
          'exchange: while the pad holds the mass the friction force alternates at the 250 Hz '
          'exchange Nyquist, which sets the chatter frequency (the 100 Hz controller switches '
          'at most at 50 Hz; the 40 ms frictional memory on Fn lengthens each hold)'),
        F(('Figure 4.12',), '§4.3', 'switching condition (4.42), x dx/dt < 0, "which allows '
          'spring force cancellation": "the control must work only in the second and the '
          'fourth quadrant of the phase plane"', (sm + 'sliding_mode.csv',), c412,
          'signal chain (controller.signal_chain thesis: the ideal rate of §4.2.3; the project '
          'chain\'s 100 Hz backward difference lags it) and the 100 Hz hold of the demand'),
        F(('Figure 4.13',), '§4.4', '"it evolves following second order underdamped dynamics, '
          'displaying the well-known logarithmic decay" (passive phase plane)',
          (sm + 'fig4_13-14_phase_plane_free_1dof.png', sm + 'fig4_phase_plane.csv'),
          c413_phase, 'linear passive 1-DOF plant (zeta 0.25)'),
        F(('Figure 4.14',), '§4.4', '"at B (figure 4.14) the state reaches the sliding surface '
          'for the first time, however it does not start sliding onto it ... At C the state '
          'reaches the sliding surface for the second time and subsequently starts sliding '
          'onto it, heading towards the origin O"',
          (sm + 'fig4_13-14_phase_plane_free_1dof.png', sm + 'fig4_phase_plane.csv'),
          c414_phase, 'sliding band and x tolerance (sliding_mode.PHASE_BAND, PHASE_X_TOL: team '
          'choice), c1 = 0.2 s (not in the thesis), drive dynamics and the back-pressure floor'),
        F(('Figure 4.15',), '§4.4', '"starting from point C, the response has an exponential '
          'first order decay ... the decay being dependent on the sliding surface coefficient"',
          (sm + 'fig4_13-14_phase_plane_free_1dof.png', sm + 'fig4_phase_plane.csv'),
          c415_phase, 'drive dynamics and the 100 Hz relay (the chatter slows the decay), c1'),
        F(('Figure 4.18',), '§4.4', '"the steady-state response does not present any sliding '
          'mode behaviour" (1-DOF, 3 cm / 1 Hz; the project\'s forced phase plane)',
          (sm + 'fig4_18_phase_plane_forced_1dof.png', sm + 'fig4_phase_plane.csv'),
          c418_phase, 'what counts as sliding (band, sliding_mode.T_SLIDE: team choice), the '
          'supply level (chapter 4 gives none; the relay\'s A*Pc at 60 bar is 3.8 kN, ten times '
          'ks*3 cm: "a higher control action ... the clamping of the mass"), c1 and drive '
          'dynamics'),
        F(('Figure 4.21',), '§4.5', '"the first part of the trajectory (A-B) is governed by the '
          'high-frequency pole of the wheel-hop resonance ... making a loop in the phase plane. '
          'The second part ... starts to decay logarithmically"',
          (sm + 'fig4_21-22_phase_plane_free_2dof.png', sm + 'fig4_phase_plane.csv'),
          c421_phase, 'the wheel-hop window of the count (sliding_mode.WHEEL_HOP_WINDOW, '
          '0.15 s: team choice); the initial condition is the thesis\'s (§4.5: body 0.2 m '
          'from its equilibrium, wheel at equilibrium, at rest; plant '
          'initial_body_displacement)'),
        F(('Figure 4.22',), '§4.5', '"the loop in the trajectory present in the passive case '
          'between A and B is now degenerated into an angular point"',
          (sm + 'fig4_21-22_phase_plane_free_2dof.png',), c422_loop,
          'the 40 ms frictional memory (eq 4.3, reading (a)) and the pressure rise of the '
          'drive: from the §4.5 start (body 0.2 m from its equilibrium, wheel at equilibrium, '
          'plant initial_body_displacement) the friction force stays about 0 for the first '
          '40 ms although the demand is on at once, longer than the first half-period of the '
          '14 Hz wheel hop, so the loop is there with the pad as without it; and the relay\'s '
          'c1 (not in the thesis), with which the wheel-hop velocity switches the demand off '
          'after about 10 ms'),
        F(('Figure 4.22',), '§4.5', '"the sliding phase is less stable than the corresponding '
          'one in the 1 DOF system ... between C and D the state abandons the sliding surface '
          'twice, making small jumps"',
          (sm + 'fig4_21-22_phase_plane_free_2dof.png', sm + 'fig4_phase_plane.csv'),
          c422_jumps, 'sliding band (team choice)'),
        F(('Figure 4.18',), '§4.4', '"the presence of a negative offset of 0.01 m ... due to '
          'the mean value different from null of the control force ... The acceleration ... '
          'does not present any offset"', (sm + 'sliding_mode.csv',), c418,
          'relay surface and supply level'),
        F(('Figure 4.19',), '§4.4', '"the curve is less smooth than the corresponding one in '
          'the passive case because of the presence of spikes"', (sm + 'sliding_mode.csv',),
          c419, 'drive dynamics'),
        F(('Figure 4.20',), '§4.4', '"the control force has a square wave-like trend with the '
          'above-mentioned three-state characteristic"',
          (sm + 'sliding_mode.csv',), c420,
          'hydraulic lag of the drive (Vt 1e-4 m3, B 5e2 bar: the pressure takes tens of ms to '
          'rise across the 3.8 kN range) and the 40 ms frictional memory on Fn, which make the '
          'friction force ramp between its three levels'),
        F(('Figure 4.21', 'Figure 4.23', 'Figure 4.24', 'Figure 4.25', 'Figure 4.26',
           'Figure 4.28'), '§4.5',
          '"Body acceleration is tending to zero with an overdamped trend, while wheel '
          'acceleration is underdamped"', (sm + 'sliding_mode.csv',), c423,
          'sliding is not attained in the 2-DOF case (the state leaves the band hundreds of '
          'times: the 100 Hz relay, its c1, not in the thesis, and the 40 ms frictional memory '
          'of eq 4.3, reading (a)), and only a state held on the line decays without '
          'oscillating; the initial condition is the thesis\'s (§4.5: body 0.2 m from its '
          'equilibrium, wheel at equilibrium; plant initial_body_displacement)'),
        F(('Figure 4.22', 'Figure 4.27'), '§4.5', '"the boundary layer is greater compared to '
          'the 1 DOF system, hence the chattering amplitude is greater"',
          (sm + 'sliding_mode.csv',), c422, 'the relay\'s c1 and the 100 Hz controller (at '
          'most 100 demand reversals per second)'),
        F(('Figure 4.29',), '§4.6', '"The resulting sliding motion now produces a more '
          'attentive tracking of the spring force from the normal force"',
          (sm + 'sliding_mode.csv',), c429, 'force-tracking reference (controller.ft_reference), '
          'the chapter-4 set-up (with the back-pressure floor the laws never switch on at 1 cm) '
          'and the 40 ms frictional memory (the force outlasts the quadrant)'),
        F(('Figure 4.30',), '§4.6', '"Chattering however is fairly large and ... results in a '
          'jerky acceleration time trend"', (sm + 'sliding_mode.csv',), c430, 'drive dynamics'),
        # ------------------------------------------------------------------ chapter 5
        F(('Figure 5.1',), '§5.2', '"semi-active RMS acceleration is generally smaller than the '
          'passive ... close to the resonance ... (mu=0.5) performs better; ... above the '
          'resonance ... (mu=0.3) behaves better"',
          ('thesis-transmissibility/fig5_1_acc.png',), c51, _MEMO),
        F(('Figure 5.2',), '§5.2', '"The RMS semi-active working space ... is smaller than the '
          'corresponding passive one in the vicinity of the resonance"',
          ('thesis-transmissibility/fig5_2_ws.png',), c52, _MEMO),
        F(('Figure 5.3',), '§5.2', '"The controlled RMS dynamic tyre force ... is reduced with '
          'respect to the passive case only in the neighbourhood of the resonance"',
          ('thesis-transmissibility/fig5_3_tyre_force.png',), c53, _MEMO),
        F(('Figure 5.4', 'Figure 5.5', 'Figure 5.6'), '§5.2', '"b=2.5, z1=0, z2=0.2 achieves the '
          'best results in terms of acceleration ... b=2.5, z1=0.2, z2=0 produces the least '
          'acceleration reduction ... but it better performs with respect to working space and '
          'tyre force"', ('thesis-transmissibility/fig5_4_acc.png',
                          'thesis-transmissibility/fig5_5_ws.png',
                          'thesis-transmissibility/fig5_6_tyre_force.png'), c54,
          'the sign of the z2 term\'s effect: in quadrants 1 and 3 (x dx/dt > 0) the spring '
          'already decelerates the body and the z2 friction adds to it, so in the model z2 '
          'raises the body acceleration (at the 1.25 Hz resonance 1.79 against 1.72 without '
          'it) under both z scalings (controller.z_scaling friction, 1-5 Hz in 0.5 Hz steps: '
          'mean acc X 0.724, z1 0.728, z2 0.794, z1z2 0.790), and under the thesis signal chain '
          '(controller.signal_chain thesis: X/z1/z2/z1z2 0.669/0.662/0.670/0.664, within 1 %); '
          'chapter-5 set-up quarter_car.CH5_DRIVE (no back-pressure floor, §5.3), '
          + _MEMO),
        F(('Eq. 5.10', 'Eq. 5.11'), '§5.2', '"with an operating pressure of 15 bar the power '
          'required is about 150 W per damper" (W = Ps*Qp/eta, eta = 0.90*0.95; W = 0.90*W_el)',
          ('thesis-power/power_estimate.csv',), c52_power, 'App. D pump flow (the thesis does '
          'not give the flow of the estimate), which of W and W_el the 150 W is'),
        F(('Eq. 5.10', 'Eq. 5.11'), '§5.2', '"The power dissipated is an increasing function of '
          'the underlap (see equation (4.30))"',
          ('thesis-power/fig5_power_underlap.png', 'thesis-power/valve_dissipation.csv'),
          c52_underlap, 'valve model (leakage law kls 1.5, ideal supply), the current sweep'),
        F(expand('Figure 5.7-5.10'), '§5.2', '"Sharp transitions in the normal force are a first '
          'indirect ... measure of the ride quality"; z2=0.2 smooths the off transition, '
          'z1=0.2 z2=0 "probably the worst", z1=z2=0.2 "never set to zero"',
          ('thesis-time-histories/fig5_7-10_normal_force.png',
           'thesis-time-histories/time_histories.csv'), c57_10,
          'the shape of the z2 force: eq 5.7 switches it on at the off switch (x = 0), where '
          '|dx/dt| is largest, so the z2 trace falls as fast as the pure position law\'s and '
          'is jerkier (the drive\'s pressure dynamics are the only smoothing: '
          'drive.actuator_volume, spool bandwidth); z scaling (controller.z_scaling); the '
          '1.5 Hz 2 cm sine (caption lost); chapter-5 set-up quarter_car.CH5_DRIVE (no '
          'back-pressure floor, §5.3: with the floor no law reaches zero, so z1=z2=0.2 was '
          'not the only one "never set to zero")'),
        F(('Figure 5.11', 'Figure 5.12'), '§5.3', 'the pseudo-random road model (spectrum, '
          'phases)', reason='road input; calibrated to the passive results (STUDIES.md)'),
        F(expand('Figure 5.13-5.16'), '§5.3', 'working space and acceleration time responses '
          'to the pseudo-random input; "The pseudo-random test is a much more severe test than '
          'the sinusoidal one"', ('thesis-time-histories/fig5_13-16_random.png',
                                  'thesis-time-histories/time_histories.csv'), c513_16,
          'what the random result is compared with: the mean of the sine ratios over 1-5 Hz '
          '(working space ratio near 1 above 2 Hz); against the sine ratio at the passive '
          'resonance (figs 5.1-5.3 speak of the reduction "in the vicinity of the resonance") '
          'the random road is less outstanding in both; road calibration (§10), ' + _MEMO),
        F(('Table 5.1',), '§5.3', '"RMS acceleration is only slightly better in two cases out '
          'of the four benchmark controllers"', ('thesis-quarter-car/quarter_car_tables.csv',),
          t51, 'residual damping of the controlled quarter car (quarter_car.zeta 0.1, §4.4, '
          'against the passive 0.25): with 0.25 in the controlled runs too none of the four is '
          'better (RMS acc 1.63-1.75 against 1.59 m/s2), with 0.1 all four (1.42-1.52); '
          'neither reading gives two; the thesis signal chain (controller.signal_chain '
          'thesis) also gives four; chapter-5 set-up quarter_car.CH5_DRIVE, road calibration '
          '(§10), ' + _MEMO),
        F(('Table 5.2',), '§5.3', '"RMS working space response is instead always slightly '
          'smaller than the corresponding passive one, all but in one case"',
          ('thesis-quarter-car/quarter_car_tables.csv',), t52,
          'residual damping of the controlled quarter car (quarter_car.zeta 0.1 against the '
          'passive 0.25: four of four smaller; with 0.25 in the controlled runs also four, '
          '1.31-1.37 against 1.70 cm); the signal chain (controller.signal_chain thesis: none '
          'of the four smaller, its linear map gives little force at small demands); '
          'chapter-5 set-up quarter_car.CH5_DRIVE, road calibration, ' + _MEMO),
        F(('Figure 5.17', 'Figure 5.18', 'Table 5.3'), '§5.3', '"The controlled system '
          'acceleration overshoot and undershoot are much smaller"',
          ('thesis-quarter-car/quarter_car_tables.csv',), t53, 'bump reading, ' + _MEMO),
        F(('Figure 5.19', 'Figure 5.20'), '§5.4', 'the pilot rig', reason=_DIAG),
        F(('Figure 5.21',), '§5.4', '"The algorithm is effective in the neighbourhood of the '
          'resonance ... Far from the resonance frequency the behaviour is the same as in case '
          'without control"', ('pilot-rig/fig5_21_pilot_rig.png',), c521,
          'the demand map and the friction memory, not the velocity signal: the runs take the '
          'rig\'s velocity transducer (§5.4: controller.velocity_source plant, the ideal plant '
          'rate) with the project\'s inverse static map; the 100 Hz differentiator instead '
          '(velocity_source differentiator) gives 1.31 at 1.35 Hz and 0.579/0.387 at 2.5/3.2 Hz '
          '(the same verdict); the thesis chain\'s linear demand map (signal_chain thesis: '
          'little force at small demands) 2.40 and 0.503/0.304 against the passive 0.502/0.300 '
          '(holds, weaker at resonance), 2.40 and 0.503/0.303 with the differentiator; friction '
          'memory reading (b) (drive.friction_memory velocity_sign) 1.59 and 0.515/0.312 '
          '(holds); rig supply and back-pressure (team choice)'),
        F(('Figure 5.22',), '§5.4', 'controlled transient: "the positive overshoot is different '
          'from the negative one" (control off, on, off, then the dead zone)',
          ('pilot-rig-transient/fig5_22_transient.png', 'pilot-rig-transient/'
           'fig5_22_transient.csv'), c522, 'table input (half-sine lift, not in the thesis), '
          'b = 2 (b*mu 0.8), drive lag, dead-band reading (3 % of 5 cm)'),
        F(('Figure 5.23',), '§5.4', '"The acceleration at that frequency [1.5 Hz] in the '
          'semi-active case is much reduced"', ('pilot-rig/pilot_rig.csv',), c523,
          'rig supply (team choice)'),
        F(('Figure 5.24',), '§5.4', '"If b is increased the acceleration ratio at that '
          'frequency decreases tending to an asymptotic value"',
          ('pilot-rig/fig5_24_b_sweep.png',), c524, 'the sweep\'s end and the velocity '
          'source: the ratio falls to b = 4 with shrinking steps and rises at b = 5 (b*mu = 2, '
          'twice full cancellation), where the pad starts to lock the mass to the table with '
          'the rig\'s transducer velocity (controller.velocity_source plant, §5.4); with the '
          'differentiated velocity the rise comes from b = 6. §5.4 itself reports lock-up '
          'near full cancellation and measured away from it (the next item); friction law: '
          'Coulomb without stiction here'),
        F(('Figure 5.24',), '§5.4', '"an undesired lockup of the mass from time to time; such a '
          'behaviour occurs when the stiction force is higher than inertial forces. Care had to '
          'be taken in choosing values of the control force not to lie extremely close to the '
          'maximum theoretical value that produces full cancellation"',
          ('pilot-rig-lockup/fig5_24_lockup.png', 'pilot-rig-lockup/pilot_rig_lockup.csv'),
          c524_lockup, 'stiction parameters (not in the thesis: seven-parameter law with '
          'mu_static 0.6, pre-sliding stiffness 2e5 N/m, dwell time constant 0.1 s, Stribeck '
          'velocity 0.01 m/s), lock-up threshold (1 mm/s for 20 ms or 5 % of the period), '
          'shaker amplitude 5 mm, no '
          'residual pad load when off (pilot-rig drive: 10 bar, no back-pressure floor), and '
          'the switching: balance logic turns the pad on only after the relative velocity has '
          'reversed (x*dx/dt < 0) and the drive builds the pressure over tens of ms, so the pad '
          'is unloaded at the reversals (the normal force there is in the result) and the '
          'static excess never acts at them; the pad sticks only where friction itself stops '
          'the relative motion within an "on" phase, which needs b*mu well above 1, and a '
          'stuck mass has x*dx/dt = 0, which turns the demand off'),
        F(expand('Figure 5.25-5.33'), '§5.5-5.6', 'damper design, bench rig and friction tests '
          '(the 40 ms delay of fig 5.31-5.32)', reason=_BENCH + '; the 40 ms is drive.tau_l'),
        # ------------------------------------------------------------------ chapter 6
        F(expand('Figure 6.1-6.12'), '§6.1', 'drive hardware and valve bench tests',
          reason=_BENCH),
        F(('Figure 6.13', 'Figure 6.14'), '§6.2', '"the best agreement is obtained" with an '
          'underlap of 0.1 mm; leakage coefficient "varied between 0.5 and 2.5 ... the best '
          'fit is" 1.5', (ct + 'fig6_13-14_underlap_leakage.png',), c613,
          reason='a fit to the measured pressure gain; the project shows the car-level '
          'sensitivity'),
        F(expand('Figure 6.15-6.17'), '§6.2', 'spool and pressure frequency responses: "The '
          'measured response is close to second order"',
          ('drive-response/fig6_13-17_bode.png',),
          reason='compared with measurements the project does not have; Bode plots shown'),
        F(expand('Figure 6.18-6.21'), '§6.2-6.3', 'air in the oil, installation in the car',
          reason=_BENCH),
        F(('Figure 6.22',), '§6.3.1', '"The controlled system is superior over most of frequency '
          'range ... The passive system response is marginally better only up to 1.8 Hz ... '
          '[the semi-active chassis resonance] frequency is lower ... and its amplitude is '
          'smaller"', (ct + 'fig6_22-23_passive_vs_X.png',), c622,
          'the back-pressure floor (leakage law: about 58 N of friction when off): it makes '
          'the low end a tie (1 Hz 1.082 against 1.078), not the clear passive advantage '
          'up to 1.8 Hz; without it the controlled car is better at 1 Hz (0.954) and worse '
          'at 5 Hz (0.267 against 0.235); the 5 Hz deficit (the floor friction and the '
          'residual 160 N s/m against the passive 400 N s/m above the resonance), '
          + _MEMO + '; accelerations through the 40 Hz conditioning of §3.6.3'),
        F(('Figure 6.23',), '§6.3.1', '"the passive response is generally better in particular '
          'close to the resonance"', (ct + 'fig6_22-23_passive_vs_X.png',), c623,
          'the friction holding the corner: with mu b = 1 the pad cancels the spring in '
          'quadrants 2 and 4 and the floor friction acts in 1 and 3, so the controlled '
          'working space is smaller up to 3.5 Hz (2 Hz: 0.135 against 0.604 of the input); '
          'without the floor still smaller at 2 and 3 Hz (0.489, 1.457 against 0.604, '
          '1.554); the thesis\'s "force tracking ... inherently promotes higher '
          'displacements" needs a softer corner than the model\'s pad and residual '
          '160 N s/m give'),
        F(('Figure 6.24',), '§6.3.1', '"the acceleration response with three different input '
          'amplitudes. Within reasonable approximations they are fairly similar"',
          (ct + 'fig6_24_amplitudes.png',), c624,
          'the drive\'s back-pressure floor (leakage law): a constant friction of about 58 N '
          'weighs most on the 3 mm input (spread largest at 1.5-2.2 Hz); without the floor '
          'the spread is the one in the result (balance logic then piecewise linear, as '
          'the thesis argues)'),
        F(('Figure 6.25',), '§6.3.1', '"The performance with the \'lower\' gain [b=2] are overall '
          'slightly better"', (ct + 'fig6_25_b.png',), c625,
          'the cancellation ratio mu/mu_assumed: with the pad at the rated mu 0.4, b = 2 '
          'cancels 80 % of the spring force and b = 3.33 133 %, and in the model the larger '
          'force wins at all but one of the frequencies from 1.5 to 4.5 Hz; the thesis '
          'explains its result through b as the reciprocal of an assumed friction '
          'coefficient, whereas in the model a larger b is simply a larger pad force; '
          + _MEMO),
        F(('Figure 6.26',), '§6.3.1', '"The pure position feedback control logic achieves the '
          'best results in terms of chassis acceleration ... (b=2.5, z1=0.1, z2=0.1) produces '
          'the least chassis acceleration reduction"', (ct + 'fig6_26-27_laws.png',), c626,
          'the back-pressure floor and the inverse demand map: XV\'s z2 force (2 z2 w1 M1 '
          '|dx/dt| = 440 N s/m x |dx/dt|, a few tens of N) lies below the floor (about '
          '145 N) and the inverse map clips a demand below the floor to it, so XV is X at '
          'every frequency; without the floor XV is the best of the three (the result), so '
          'the order also depends on the size of the z terms (z scaling, '
          'controller.z_scaling), ' + _MEMO),
        F(('Figure 6.27',), '§6.3.1', '"the passive system is always superior" in wheel '
          'acceleration; XVV gives "the worst wheel acceleration"',
          (ct + 'fig6_26-27_laws.png',), c627, 'tyre damping, ' + _MEMO),
        F(('Figure 6.28',), '§6.3.1', '"At low frequencies dry friction system response is '
          'better than the lubricated ... although both worse than the passive ... in any case '
          'better than the passive response"', (ct + 'fig6_28_lubricated.png',), c628,
          'lubricated read as mu 0.15 only (no viscous term), and the floor: at 1 Hz the dry '
          'pad\'s floor friction (about 58 N) makes the dry car a tie with the passive one, '
          'the lubricated pad\'s (about 22 N) leaves it better than passive (0.931), so '
          'neither is visibly worse than passive at the low end'),
        F(('Figure 6.29', 'Figure 6.30'), '§6.3.2', '"The latter [semi-active] trend presents '
          'slightly higher peak values" of jerk', (ct + 'car_tests.csv',), c629,
          'drive dynamics'),
        F(expand('Figure 6.31-6.34'), '§6.3.2', 'passive "At 2.2 Hz ... fairly linear (only a '
          'negligible third harmonic ...). The same is true at 4.5 Hz"',
          (ct + 'car_tests.csv',), c631, 'linear passive model'),
        F(expand('Figure 6.35-6.38'), '§6.3.2', 'controlled: "The harmonic content is not very '
          'large at 2.2 Hz, but is certainly larger at 4.5 Hz"', (ct + 'car_tests.csv',), c635,
          _MEMO),
        F(('Figure 6.39',), '§6.3.2', '"the semi-active random response, the RMS is ... smaller '
          'than the passive one"', (ct + 'white_noise_25hz.csv',), c639,
          'white-noise level (3 mm RMS, lost in the thesis) and band (25 Hz: much of the '
          'input lies above the 1.5-3.5 Hz band where balance logic helps; at 5 Hz the '
          'controlled corner is worse, fig 6.22), ' + _MEMO
          + '; acceleration through the 40 Hz conditioning of §3.6.3'),
        F(('Figure 6.40',), '§6.3.2', '"The number of oscillations is the same for both. Thus '
          'the controlled system is slightly worse in response to a bump"',
          (ct + 'car_tests.csv',), c640, 'the controlled corner\'s late swings die out sooner '
          '(balance-logic friction on top of the residual 160 N s/m, against the passive 400 N '
          's/m; without the back-pressure floor 6/5/6, with friction memory reading (b) 9/5/6 '
          'half-oscillations), offset-bump shape, height and periods (lost: team choice), '
          'valve bandwidth'),
        F(('Figure 6.41',), '§6.4', '"Globally the simulation follows the overall trend of the '
          'measured acceleration well"', reason='needs the measured trace'),
        F(('Figure 6.42',), '§6.4', '"At low frequency the trend is virtually independent of the '
          'friction coefficient but after the resonance the dependency gets stronger. A '
          'smaller friction coefficient produces a larger resonance peak"',
          (ct + 'fig6_42_mu.png',), c642, _MEMO),
        F(('Figure 6.43',), '§6.4', '"A change of +-50% [of the frictional memory delay] does '
          'not produce any remarkable effect, except at the lowest frequencies"',
          (ct + 'fig6_43_tauL.png',), c643, 'frictional memory reading (drive.sign_memory)'),
        F(('Figure 6.44',), '§6.4', '"A change of an order of magnitude in the volume produces a '
          'noticeable effect ... starting from frequencies higher than 2.5 Hz ... a higher '
          'acceleration"', (ct + 'fig6_44-45_volume_backpressure.png',), c644,
          'the hydraulic lag the volume sets: at 60 bar and B = 5e7 Pa the model\'s drive '
          'keeps up with a 1e-3 m3 actuator at 1-5 Hz (the body/wheel ratio changes by a few '
          '%), whereas the thesis saw a decade of bandwidth lost (fig 6.19); bulk modulus '
          'model (dissolving air), supply (ideal_supply), actuator volume; baseline the §6.4 '
          'validation model (mu 0.15)'),
        F(('Figure 6.45',), '§6.4', '"[back-pressure] is not that crucial and it is not as '
          'critical as the presence of a larger volume"',
          (ct + 'fig6_44-45_volume_backpressure.png',), c645,
          'fig 6.44\'s volume effect, which stays small in the model (the comparison is with '
          'it); back-pressure read as tank_pressure +2 bar on top of the leakage law; baseline '
          'the §6.4 validation model (mu 0.15)'),
        # ------------------------------------------------------------------ chapter 7
        F(('Figure 7.1',), '§7.5', '"a RMS reduction is obtained close to the first two '
          'resonances (at about 1.2 Hz and 2.6 Hz) and a worsening for frequencies higher than '
          '3.5 Hz"', ('thesis-full-car/fig7_1-4_road_following.png',), c71,
          'residual damping at the friction corners, ' + _MEMO),
        F(('Figure 7.2',), '§7.5', '"The CG chassis displacement is reduced over the whole range '
          'of frequencies investigated"', ('thesis-full-car/fig7_1-4_road_following.png',),
          _all_below('road_following', 'cg_disp', 'CG displacement'), _FC72),
        F(('Figure 7.3',), '§7.5', '"a RMS pitch angle smaller than the passive one, over all '
          'the frequency range"', ('thesis-full-car/fig7_1-4_road_following.png',),
          _all_below('road_following', 'pitch', 'pitch'), _FC73),
        F(('Figure 7.4',), '§7.5', '"a reduction of the force up to 4.3 Hz. At higher '
          'frequencies instead the passive system behaves better"',
          ('thesis-full-car/fig7_1-4_road_following.png',), c74, _FC74),
        F(('Figure 7.5',), '§7.5', '"roll is slightly larger up to 1.4 Hz, but for higher '
          'frequencies is reduced"', ('thesis-full-car/fig7_5-8_roll.png',),
          _roll_split('roll', 'roll'), _FC75),
        F(('Figure 7.6',), '§7.5', '"Analogous conclusions can be drawn for rear-right '
          'acceleration"', ('thesis-full-car/fig7_5-8_roll.png',),
          _roll_split('rr_acc', 'RR acceleration'), _FC76),
        F(('Figure 7.7', 'Figure 7.8'), '§7.5', '"working space and dynamic tyre force ... show '
          'an increase when a roll input is applied"', ('thesis-full-car/fig7_5-8_roll.png',),
          c77_78, _FC77),
        F(expand('Figure 7.9-7.12'), '§7.5', '"The local accelerations at each corner are by far '
          'much jerkier ... than the CG acceleration"; CG acceleration and displacement smooth; '
          'roll "fairly smooth whereas acceleration is somewhat spiky"',
          ('thesis-time-histories/fig7_9-12_time_histories.png',
           'thesis-time-histories/time_histories.csv'), c79_12,
          'the smoothness thresholds (SMOOTH_HF, JERKIER, SPIKIER), ' + _MEMO),
        F(('Figure 7.13', 'Figure 7.14', 'Table 7.1'), '§7.6', '"Controlled response is better '
          'in terms of CG displacement but not of CG acceleration"',
          ('thesis-full-car/full_car_tables.csv',), t71, 'road level (ch. 7), ' + _MEMO),
        F(('Figure 7.15', 'Table 7.2'), '§7.7', 'passive rear-right and rear-left corner '
          'acceleration peaks under the rear-right bump (model-notes §10: RR 14.36 / -15.61, '
          'RL 10.87 / -15.18 m/s2)', ('thesis-full-car/full_car_tables.csv',
                                       'thesis-full-car/fig7_15_axle_map.png'), t72_passive,
          'the rear-axle model: a rigid axle with J_beta_ax = 5.343 kg m^2 as printed '
          '(Appendix D; = a 30 kg rod of length E, not the 50 kg axle), the body corner at '
          'E/2 above the axle end (P of eq. A.5, lost in the OCR), literal a/b; the bump '
          'reading is settled by Table 5.3'),
        F(('Figure 7.15', 'Figure 7.16', 'Table 7.2'), '§7.7', '"the overshoot is only slightly '
          'smaller than the passive one and the undershoot higher and furthermore the number '
          'of oscillations is the same"', ('thesis-full-car/full_car_tables.csv',), t72,
          _FC72B),
    ]


def evaluate(results: R) -> list[Finding]:
    """The catalogue with each check run against ``results`` (study name -> JSON)."""
    out = []
    for f in catalogue():
        f = replace(f)
        if f.check is None:
            f.status = UNCHECKED if 'needs' in f.reason or 'measured' in f.reason or \
                'withheld' in f.reason or 'compared' in f.reason else NONE
            f.detail = f.reason
        else:
            try:
                ok, f.detail = f.check(results)
            except (KeyError, IndexError, ValueError, TypeError, ZeroDivisionError) as exc:
                ok, f.detail = False, f'check failed: {type(exc).__name__}: {exc}'
                f.status = UNCHECKED
            else:
                if f.reason:   # computed for information, not a thesis finding we can test
                    f.status = UNCHECKED
                    f.detail = f'{f.detail}; {f.reason}'
                else:
                    f.status = HOLDS if ok else FAILS
        out.append(f)
    return out


# ============================================================================ report
def _read_sweeps(path: str) -> dict[str, dict[str, Any]]:
    """``full_car_sine_sweeps.csv`` -> {input: {'freq_hz': [...], controller: {q: [...]}}}."""
    out: dict[str, dict[str, Any]] = {}
    with open(path, newline='') as fh:
        for row in csv.DictReader(fh):
            s = out.setdefault(row['input'], {'freq_hz': []})
            c = s.setdefault(row['controller'], {})
            f = float(row['freq_hz'])
            if f not in s['freq_hz']:
                s['freq_hz'].append(f)
            for k, v in row.items():
                if k.startswith('rms_'):
                    c.setdefault(k[4:], []).append(float(v))
    return out


def studies_md_path() -> str | None:
    """``src/fd_bringup/STUDIES.md`` beside the (symlinked) package sources, if present."""
    here = os.path.dirname(os.path.realpath(__file__))
    for cand in (os.path.join(os.path.dirname(os.path.dirname(here)), 'STUDIES.md'),
                 os.path.join(os.getcwd(), 'src', 'fd_bringup', 'STUDIES.md')):
        if os.path.exists(cand):
            return cand
    return None


def ambiguity_table(studies_md: str | None = None) -> str:
    """The rows of the ambiguity table of STUDIES.md ("Ambiguities each study depends on"),
    verbatim."""
    path = studies_md or studies_md_path()
    if path is None:
        return '(STUDIES.md not found)\n'
    with open(path, encoding='utf-8') as fh:
        lines = fh.read().splitlines()
    start = next((i for i, ln in enumerate(lines) if ln.lower().startswith('## ambigu')), None)
    if start is None:
        return '(no ambiguity section in STUDIES.md)\n'
    rows = []
    for ln in lines[start + 1:]:
        if ln.startswith('## '):
            break
        if ln.startswith('|'):
            rows.append(ln)
    return '\n'.join(rows) + '\n'


def write_report(path: str, findings: Sequence[Finding], timing: Mapping[str, float],
                 quick: bool) -> str:
    counts = {s: sum(f.status == s for f in findings) for s in (HOLDS, FAILS, UNCHECKED, NONE)}
    items = sorted({i for f in findings for i in f.items},
                   key=lambda s: (s.split()[0], *map(int, s.split()[1].split('.'))))
    lines = ['# Thesis findings against the project (chapters 3-7)', '',
             'Generated by `ros2_ws/fdsim study thesis`' + (' --quick (short runs: findings '
                                                            'are not meaningful)' if quick else '')
             + '. Each row: the thesis item(s), what the thesis says (its section), the '
             'project\'s figure or table, and whether the finding holds, computed from the '
             'results. The thesis\'s controlled numbers are withheld: only qualitative findings '
             'are compared. A finding that does not hold names the modelling choice it depends '
             'on.', '',
             f'Summary: {counts[HOLDS]} hold, {counts[FAILS]} do not hold, {counts[UNCHECKED]} '
             f'not checkable, {counts[NONE]} without a simulation counterpart; {len(items)} '
             'tables and figures listed.', '',
             'Study wall times [s]: ' + ', '.join(f'{k} {v:.0f}' for k, v in timing.items()), '']
    chapter = None
    for f in findings:
        ch = f.items[0].split()[1].split('.')[0]
        if ch != chapter:
            chapter = ch
            lines += ['', f'## Chapter {ch}', '',
                      '| item | section | thesis | project | finding | result |',
                      '|---|---|---|---|---|---|']
        files = ', '.join(f'[{os.path.basename(p)}]({p})' for p in f.files) or '-'
        result = f.detail
        if f.status == FAILS and f.depends:
            result += f'. Depends on: {f.depends}'
        cell = [', '.join(f.items), f.section, f.quote, files, f'**{f.status}**', result]
        lines.append('| ' + ' | '.join(c.replace('|', '/').replace('\n', ' ') for c in cell)
                     + ' |')
    lines += ['', '## Every table and figure of chapters 3-7', '', ', '.join(items), '',
              '## Ambiguities and the readings used (STUDIES.md)', '', ambiguity_table()]
    with open(path, 'w', encoding='utf-8') as fh:
        fh.write('\n'.join(lines) + '\n')
    return path


def rebuild(out: str, timing: Mapping[str, float] | None = None, quick: bool = False) -> str:
    """Write ``thesis-report.md`` again from the sub-study JSON files of a ``thesis`` run in
    ``out`` (e.g. after a change of the catalogue), without running anything."""
    results: dict[str, Any] = {}
    for name in SUBSTUDIES:
        path = os.path.join(out, name, f'{name}.json')
        if not os.path.exists(path):   # a run from before the study existed: its checks
            continue                   # report "check failed" (not checkable)
        with open(path) as fh:
            results[name] = json.load(fh)
    results['_full_car_sweeps'] = _read_sweeps(os.path.join(out, 'thesis-full-car',
                                                            'full_car_sine_sweeps.csv'))
    if timing is None and os.path.exists(os.path.join(out, 'thesis.json')):
        with open(os.path.join(out, 'thesis.json')) as fh:
            timing = json.load(fh).get('wall_time_s')
    return write_report(os.path.join(out, 'thesis-report.md'), evaluate(results),
                        timing or {}, quick)


def study_thesis(ctx: Any) -> dict[str, Any]:
    """Run every thesis study (each in parallel) into sub-folders and write the report."""
    results: dict[str, Any] = {}
    timing: dict[str, float] = {}
    for name in SUBSTUDIES:
        sub = os.path.join(ctx.out, name)
        os.makedirs(sub, exist_ok=True)
        t0 = time.perf_counter()
        res = _jsonable(STUDIES[name][0](replace(ctx, out=sub)))
        timing[name] = time.perf_counter() - t0
        with open(os.path.join(sub, f'{name}.json'), 'w') as fh:
            json.dump(res, fh, indent=1, allow_nan=False)
        results[name] = res
        ctx.text.write('\n')
    results['_full_car_sweeps'] = _read_sweeps(os.path.join(ctx.out, 'thesis-full-car',
                                                            'full_car_sine_sweeps.csv'))
    findings = evaluate(results)
    path = write_report(os.path.join(ctx.out, 'thesis-report.md'), findings, timing, ctx.quick)
    ctx.text.write(f'thesis report: {path}\n')
    return {'report': os.path.basename(path), 'wall_time_s': timing,
            'summary': {s: sum(f.status == s for f in findings)
                        for s in (HOLDS, FAILS, UNCHECKED, NONE)},
            'findings': [{'items': list(f.items), 'section': f.section, 'status': f.status,
                          'detail': f.detail} for f in findings],
            'items': sorted({i for f in findings for i in f.items})}
