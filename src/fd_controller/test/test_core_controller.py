"""The sampled controller: demand -> current map, safety of bad inputs, bumpless switching."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from fd_common.schema import ParameterError, replace_validated
from fd_controller.core import LAWS, Controller, ControllerExtras, ControllerParams
from fd_controller.core.params import FULL_CAR, preset
from fd_drive.core.params import DriveParams
from fd_drive.core.static_map import normal_force_for_current, pressure_range, static_pressure

DRIVE = DriveParams()
RATE = 100.0
T = 1.0 / RATE


def sine_inputs(n: int, amp: float = 0.02, f: float = 1.3) -> np.ndarray:
    """Working spaces of four corners, phase-shifted sines [m] sampled at RATE."""
    t = np.arange(n) * T
    ph = np.array([0.0, 0.7, 1.9, 2.6])
    return t, amp * np.sin(2.0 * math.pi * f * t[:, None] + ph[None, :])


def run(ctrl: Controller, t: np.ndarray, xs: np.ndarray, extras=None) -> list:
    return [ctrl.update(float(tk), xk, np.ones(4, bool), extras) for tk, xk in zip(t, xs)]


def force_of_current(i: float, p: DriveParams = DRIVE) -> float:
    """Steady normal force [N] at current i: A*PA(kz*i) from the drive's static map."""
    return p.pad_area * max(static_pressure(p.kz * i, p), 0.0)


# --- demand -> current ---------------------------------------------------------------
@pytest.mark.parametrize('drive', [DRIVE, dataclasses.replace(DRIVE, leakage=False,
                                                               tank_pressure=2e5),
                                   dataclasses.replace(DRIVE, ideal_supply=True)])
def test_inverse_map_round_trip_within_one_percent(drive):
    ctrl = Controller(ControllerParams(law='passive'), drive)
    lo, hi = pressure_range(drive)
    m = ctrl._maps[0]
    for fn in np.linspace(1.01 * lo * drive.pad_area, 0.99 * hi * drive.pad_area, 60):
        i = m.current(float(fn))
        assert abs(i) <= drive.rated_current
        assert force_of_current(i, drive) == pytest.approx(fn, rel=0.01)
    # the vectorised path agrees with the scalar one
    fns = [0.0, 300.0, 1500.0, 3000.0]
    assert m.currents(fns) == pytest.approx([m.current(f) for f in fns])


def test_controller_current_reproduces_its_demand():
    """Through update(): the commanded current's static force equals fn_demand (within 1 %)."""
    ctrl = Controller(ControllerParams(law='balance_logic', b=2.5), DRIVE)
    t, xs = sine_inputs(300, amp=0.05)
    lo = pressure_range(DRIVE)[0] * DRIVE.pad_area
    n_checked = 0
    for out in run(ctrl, t, xs):
        for j in range(4):
            fn = out.fn_demand[j]
            if fn > 1.02 * lo:
                assert force_of_current(out.current[j]) == pytest.approx(fn, rel=0.01)
                n_checked += 1
    assert n_checked > 100


def test_zero_demand_is_back_pressure_floor():
    ctrl = Controller(ControllerParams(law='passive'), DRIVE)
    out = ctrl.stale()
    assert out.stale and not out.active.any()
    assert np.all(out.fn_demand == 0.0)
    lo = pressure_range(DRIVE)[0]
    for i in out.current:
        assert static_pressure(DRIVE.kz * i, DRIVE) == pytest.approx(lo, rel=1e-6)
    # update() of the passive law commands the same current
    out2 = ctrl.update(0.0, np.zeros(4), np.ones(4, bool))
    np.testing.assert_allclose(out2.current, out.current)


def test_linear_map_matches_local_slope():
    """use_inverse_map=false: i = i_bias + Fn/(A*Kp*kz) passes through PA(0) at z = 0."""
    p = ControllerParams(law='passive', use_inverse_map=False)
    m = Controller(p, DRIVE)._maps[0]
    pa0 = static_pressure(0.0, DRIVE)
    assert m.current(DRIVE.pad_area * pa0) == pytest.approx(0.0, abs=1e-12)
    dfn = 20.0
    di = m.current(DRIVE.pad_area * pa0 + dfn)
    dz = 0.01 * DRIVE.underlap
    kp = (static_pressure(dz, DRIVE) - static_pressure(-dz, DRIVE)) / (2 * dz)
    assert di == pytest.approx(dfn / (DRIVE.pad_area * kp * DRIVE.kz), rel=1e-9)
    assert m.current(1e6) == DRIVE.rated_current        # saturation


def test_current_saturation_and_fn_max_from_drive():
    p = ControllerParams(law='relay_smc', current_saturation=0.5)
    ctrl = Controller(p, DRIVE)
    out = ctrl.update(0.0, np.full(4, 0.05), np.ones(4, bool))
    assert np.all(np.abs(out.current) <= 0.5)
    ctrl = Controller(ControllerParams(law='relay_smc'), DRIVE)
    out = ctrl.update(0.0, np.full(4, 0.05), np.ones(4, bool))
    assert out.fn_demand[0] == pytest.approx(normal_force_for_current(1.0, DRIVE))
    assert out.current[0] == pytest.approx(DRIVE.rated_current)


# --- bad inputs ----------------------------------------------------------------------
@pytest.mark.parametrize('law', LAWS)
def test_nan_and_invalid_inputs_give_zero_demand(law):
    p = ControllerParams(law=law)
    good = Controller(p, DRIVE)
    bad = Controller(p, DRIVE)
    t, xs = sine_inputs(120, amp=0.03)
    ex_good = ControllerExtras(pressure=[1e5] * 4, body_acc=[0.5] * 4, body_vel=[0.1] * 4,
                               wheel_vel=[-0.1] * 4)
    ex_bad = ControllerExtras(pressure=[1e5, 1e5, 1e5, math.nan],
                              body_acc=[0.5, 0.5, 0.5, math.inf],
                              body_vel=[0.1, 0.1, 0.1, math.nan],
                              wheel_vel=[-0.1, -0.1, -0.1, math.nan])
    i_zero = good.stale().current
    for k, (tk, xk) in enumerate(zip(t, xs)):
        xb = xk.copy()
        xb[0] = math.nan if k % 2 else math.inf
        valid = np.array([True, False, True, True])
        ob = bad.update(float(tk), xb, valid, ex_bad)
        og = good.update(float(tk), xk, np.ones(4, bool), ex_good)
        for arr in (ob.current, ob.fn_demand, ob.surface, ob.x, ob.x_dot):
            assert np.all(np.isfinite(arr))
        assert ob.fn_demand[0] == 0.0 and ob.fn_demand[1] == 0.0
        assert ob.current[0] == i_zero[0] and ob.current[1] == i_zero[1]
        assert not ob.active[0] and not ob.active[1]
        if law not in ('passive', 'anti_roll_pitch', 'relay_smc', 'balance_logic',
                       'switched_state_feedback', 'multivariable'):
            assert ob.fn_demand[3] == 0.0           # its extra signal was not finite
        if law != 'anti_roll_pitch':                # per-corner laws: corner 2 unaffected
            assert ob.fn_demand[2] == og.fn_demand[2]
    # recovery: good data again -> the restarted corners need one sample for a backward
    # difference, then the output is that of a controller that never saw bad data
    t2 = t + t[-1] + T
    for k, (tk, xk) in enumerate(zip(t2, xs)):
        ob = bad.update(float(tk), xk, np.ones(4, bool), ex_good)
        og = good.update(float(tk), xk, np.ones(4, bool), ex_good)
        if k >= 1:
            np.testing.assert_allclose(ob.current, og.current, rtol=1e-12, atol=1e-12)


def test_missing_extras_give_zero_demand():
    ctrl = Controller(ControllerParams(law='force_tracking_smc'), DRIVE)
    out = ctrl.update(0.0, np.full(4, 0.05), np.ones(4, bool), None)
    assert np.all(out.fn_demand == 0.0)
    out = ctrl.update(0.01, np.full(4, 0.05), np.ones(4, bool),
                      ControllerExtras(pressure=np.zeros(4)))
    assert np.all(out.fn_demand > 0.0)


def test_wrong_shape_is_refused():
    ctrl = Controller(ControllerParams(), DRIVE)
    with pytest.raises(ValueError):
        ctrl.update(0.0, np.zeros(3), np.ones(3, bool))


# --- mask, dead-band, dither ---------------------------------------------------------
def test_corner_mask_selects_controlled_corner():
    """Quarter car: only the rear-right corner is controlled; the others stay at zero."""
    p = ControllerParams(law='balance_logic', corners=(0.0, 0.0, 0.0, 1.0))
    ctrl = Controller(p, DRIVE)
    t, xs = sine_inputs(200, amp=0.03)
    outs = run(ctrl, t, xs)
    fn = np.array([o.fn_demand for o in outs])
    assert np.all(fn[:, :3] == 0.0)
    assert np.count_nonzero(fn[:, 3]) > 50


@pytest.mark.parametrize('logic', ['and', 'or'])
def test_dead_band(logic):
    dbx, dbv = 0.01, 0.05
    p = ControllerParams(law='balance_logic', dead_band_x=dbx, dead_band_v=dbv,
                         dead_band_logic=logic)
    ref = Controller(ControllerParams(law='balance_logic'), DRIVE)
    ctrl = Controller(p, DRIVE)
    t, xs = sine_inputs(400, amp=0.03, f=0.7)
    for tk, xk in zip(t, xs):
        o = ctrl.update(float(tk), xk, np.ones(4, bool))
        r = ref.update(float(tk), xk, np.ones(4, bool))
        in_x, in_v = np.abs(o.x) < dbx, np.abs(o.x_dot) < dbv
        inside = (in_x & in_v) if logic == 'and' else (in_x | in_v)
        assert np.all(o.fn_demand[inside] == 0.0)
        np.testing.assert_array_equal(o.fn_demand[~inside], r.fn_demand[~inside])


def test_dither_is_added_to_the_current():
    amp, f = 0.05, 25.0
    p = ControllerParams(law='passive', dither_amplitude=amp, dither_frequency=f,
                         corners=(1.0, 1.0, 1.0, 0.0))
    ctrl = Controller(p, DRIVE)
    i0 = ctrl.stale().current
    # zero demand sits at -i_rated: only the positive half of the dither passes
    tk = 0.01
    out = ctrl.update(tk, np.zeros(4), np.ones(4, bool))
    d = amp * math.sin(2 * math.pi * f * tk)
    np.testing.assert_allclose(out.current[:3], np.clip(i0[:3] + d, -1.0, 1.0))
    assert out.current[3] == i0[3]


# --- runtime changes -----------------------------------------------------------------
def test_bumpless_law_and_gain_switch():
    """After set_params the output equals that of a controller run with the new settings
    from the start: the switch adds nothing beyond the new law's own jump."""
    common = dict(velocity_filter='butterworth2', filter_cutoff=15.0)
    pa = ControllerParams(law='balance_logic', b=2.0, **common)
    pb = ControllerParams(law='switched_state_feedback', b=2.5, z1=0.2, z2=0.1, **common)
    a, b = Controller(pa, DRIVE), Controller(pb, DRIVE)
    t, xs = sine_inputs(300, amp=0.03)
    k_sw = 150
    for k, (tk, xk) in enumerate(zip(t, xs)):
        if k == k_sw:
            a.set_params(pb)
        oa = a.update(float(tk), xk, np.ones(4, bool))
        ob = b.update(float(tk), xk, np.ones(4, bool))
        np.testing.assert_array_equal(oa.x_dot, ob.x_dot)      # shared estimator state
        if k >= k_sw:
            np.testing.assert_array_equal(oa.fn_demand, ob.fn_demand)
            np.testing.assert_array_equal(oa.current, ob.current)


def test_bumpless_filter_change():
    """Changing the velocity filter at run time does not make the rate estimate jump."""
    p1 = ControllerParams(law='balance_logic', velocity_filter='none')
    ctrl = Controller(p1, DRIVE)
    t, xs = sine_inputs(300, amp=0.03)
    v = []
    for k, (tk, xk) in enumerate(zip(t, xs)):
        if k == 150:
            ctrl.set_params(replace_validated(p1, velocity_filter='butterworth2',
                                              filter_cutoff=5.0))
        v.append(ctrl.update(float(tk), xk, np.ones(4, bool)).x_dot)
    dv = np.abs(np.diff(np.array(v), axis=0))
    assert np.all(dv[149] <= 1.05 * dv[100:149].max(axis=0))


def test_params_check_and_presets():
    with pytest.raises(ParameterError):
        ControllerParams(velocity_filter='first_order', filter_cutoff=60.0).check()
    with pytest.raises(ParameterError):
        replace_validated(ControllerParams(), law='nonsense')
    assert preset('full_car') is FULL_CAR
    with pytest.raises(ParameterError):
        preset('bus')


def test_config_files_validate_against_the_schema():
    """Every config/*.yaml of the package is accepted by the parameter schema."""
    import pathlib

    import yaml
    from fd_common.schema import build, specs_of, validate_mapping

    files = sorted((pathlib.Path(__file__).parents[1] / 'config').glob('controller_*.yaml'))
    assert len(files) >= 2
    for path in files:
        values = yaml.safe_load(path.read_text())['controller']['ros__parameters']
        params = build(ControllerParams, validate_mapping(specs_of(ControllerParams), values))
        Controller(params, DRIVE).update(0.0, np.zeros(4), np.ones(4, bool))


# --- the thesis's signal chain (signal_chain: thesis) ------------------------------------
def test_thesis_chain_takes_the_ideal_rate_and_the_span_map():
    """§4.2.3: velocity as an algebraic signal (the plant's rate, not the differentiator);
    §8.2.2: no inverse model, the demand maps linearly onto the rated drive: zero demand is
    the vent current, fn_max the saturation current and fn_max/2 the spool centre
    (eq 4.30: PA = Ps/2 there)."""
    p = ControllerParams(law='balance_logic', b=2.5, signal_chain='thesis')
    ctrl = Controller(p, DRIVE)
    m = ctrl._maps[0]
    i_sat = DRIVE.rated_current
    assert m.current(0.0) == pytest.approx(-i_sat)
    assert m.current(m.fn_max) == pytest.approx(i_sat)
    assert m.current(0.5 * m.fn_max) == pytest.approx(0.0, abs=1e-12)
    assert m.current(0.25 * m.fn_max) == pytest.approx(-0.5 * i_sat)
    # the rate comes from the extras, whatever the displacement samples say: x = 1 cm held,
    # so the differentiator would give 0, and x*v < 0 with the ideal rate -> structure on
    x = np.full(4, 0.01)
    wsr = np.array([-0.2, 0.1, -0.3, 0.0])
    for k in range(3):
        out = ctrl.update(k * T, x, None, ControllerExtras(ws_rate=wsr))
    np.testing.assert_array_equal(out.x_dot, wsr)
    on = x * wsr < 0.0
    np.testing.assert_array_equal(out.active, on)
    np.testing.assert_allclose(out.fn_demand[on], 2.5 * p.ks * 0.01)
    np.testing.assert_allclose(out.current[on], -i_sat + 2 * i_sat * out.fn_demand[on] / m.fn_max)
    # the project chain on the same samples: the differentiator's zero rate, no demand
    proj = Controller(ControllerParams(law='balance_logic', b=2.5), DRIVE)
    for k in range(3):
        o2 = proj.update(k * T, x, None, ControllerExtras(ws_rate=wsr))
    assert not o2.active.any() and np.all(o2.x_dot == 0.0)


def test_thesis_chain_without_the_ideal_rate_gives_zero_demand():
    ctrl = Controller(ControllerParams(law='balance_logic', signal_chain='thesis'), DRIVE)
    x = np.full(4, 0.01)
    out = ctrl.update(0.0, x, None, None)
    assert not out.active.any() and not out.valid.any()
    out = ctrl.update(T, x, None, ControllerExtras(ws_rate=[-0.1, math.nan, -0.1, -0.1]))
    np.testing.assert_array_equal(out.active, [True, False, True, True])
    assert out.current[1] == pytest.approx(ctrl._maps[1].i_min)


# --- the velocity source (velocity_source: auto | differentiator | plant) ----------------
def _noisy_history(n: int = 200, seed: int = 5):
    """Working spaces with sensor noise and a 2 mm step (the differentiator sees both) and a
    plant rate that differs from the backward difference of them."""
    rng = np.random.default_rng(seed)
    t, x = sine_inputs(n, amp=0.015, f=1.7)
    x = x + rng.normal(0.0, 5e-4, x.shape)
    x[n // 2:] += 0.002
    wsr = 0.015 * 2.0 * math.pi * 1.7 * np.cos(2.0 * math.pi * 1.7 * t[:, None]
                                               + np.array([0.0, 0.7, 1.9, 2.6])[None, :])
    return t, x, wsr


def _outputs(p: ControllerParams, t, x, wsr) -> list:
    ctrl = Controller(p, DRIVE)
    return [ctrl.update(float(tk), xk, np.ones(4, bool), ControllerExtras(ws_rate=wk))
            for tk, xk, wk in zip(t, x, wsr)]


def _same(a: list, b: list) -> None:
    for oa, ob in zip(a, b, strict=True):
        for f in ('current', 'fn_demand', 'active', 'surface', 'x', 'x_dot', 'valid'):
            assert np.asarray(getattr(oa, f)).tobytes() == np.asarray(getattr(ob, f)).tobytes(), f


def test_velocity_source_auto_is_the_chains_own_velocity_bit_for_bit():
    """auto (the default) = differentiator with signal_chain project, plant with thesis."""
    assert ControllerParams().velocity_source == 'auto'
    t, x, wsr = _noisy_history()
    for chain, same_as in (('project', 'differentiator'), ('thesis', 'plant')):
        auto = _outputs(ControllerParams(signal_chain=chain), t, x, wsr)
        _same(auto, _outputs(ControllerParams(signal_chain=chain, velocity_source=same_as),
                             t, x, wsr))
        assert ControllerParams(signal_chain=chain).ideal_velocity == (chain == 'thesis')


def test_velocity_source_plant_takes_the_plant_rate_and_keeps_the_project_map():
    """velocity_source plant (the pilot rig's velocity transducer, §5.4): the law acts on the
    plant rate, not on the differentiated noisy, stepped samples, and the demand still goes
    through the project's inverse static map."""
    t, x, wsr = _noisy_history()
    p = ControllerParams(law='balance_logic', velocity_source='plant')
    assert p.ideal_velocity and p.inverse_map
    plant = _outputs(p, t, x, wsr)
    diff = _outputs(ControllerParams(law='balance_logic'), t, x, wsr)
    for o, w in zip(plant, wsr):
        np.testing.assert_array_equal(o.x_dot, w)
    # the differentiator's rate differs from it (noise, the step), and so do the decisions
    assert max(float(np.max(np.abs(d.x_dot - w))) for d, w in zip(diff, wsr)) > 0.05
    assert any(not np.array_equal(a.active, b.active) for a, b in zip(plant, diff))
    # balance logic on the plant rate, demand -> current through the inverse map
    ctrl = Controller(p, DRIVE)
    m = ctrl._maps[0]
    assert m.use_inverse_map
    for o, xk, w in zip(plant, x, wsr):
        on = xk * w < 0.0
        np.testing.assert_array_equal(o.active, on)
        np.testing.assert_allclose(o.fn_demand[on], np.minimum(2.5 * p.ks * np.abs(xk[on]),
                                                               m.fn_max))
        if on.any():
            np.testing.assert_allclose(o.current, m.currents(o.fn_demand))
    # the thesis chain with the differentiator: the differentiator's rate, the span map
    td = _outputs(ControllerParams(law='balance_logic', signal_chain='thesis',
                                   velocity_source='differentiator'), t, x, wsr)
    for a, b in zip(td, diff):
        np.testing.assert_array_equal(a.x_dot, b.x_dot)
        np.testing.assert_array_equal(a.fn_demand, b.fn_demand)


def test_velocity_source_plant_without_the_plant_rate_gives_zero_demand():
    ctrl = Controller(ControllerParams(law='balance_logic', velocity_source='plant'), DRIVE)
    x = np.full(4, 0.01)
    out = ctrl.update(0.0, x, None, None)
    assert not out.active.any() and not out.valid.any()
    np.testing.assert_array_equal(out.current, ctrl._i_zero)
    out = ctrl.update(T, x, None, ControllerExtras(ws_rate=[-0.1, math.nan, -0.1, -0.1]))
    np.testing.assert_array_equal(out.active, [True, False, True, True])


def test_velocity_source_needs_the_plant_state_and_refuses_unknown_values():
    from fd_controller.core.params import needs_state
    from fd_controller.params import needs_plant_state
    assert not needs_state('balance_logic')
    assert needs_state('balance_logic', 'project', 'plant')
    assert needs_state('balance_logic', 'thesis')
    assert needs_state('balance_logic', 'thesis', 'auto')
    assert not needs_state('balance_logic', 'thesis', 'differentiator')
    assert not needs_state('passive', 'project', 'plant')
    assert needs_state('skyhook_on_off', 'thesis', 'differentiator')
    assert needs_plant_state('relay_smc', 'project', 'plant')
    with pytest.raises(ParameterError, match='velocity_source'):
        replace_validated(ControllerParams(), velocity_source='transducer')
