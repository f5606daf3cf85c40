"""The shared supply (SharedSupplyDrives) through the compiled kernel: the same bits as the
reference semantics, the plain-Python step of the circuit it replaced."""

import dataclasses
import math

import numpy as np
import pytest
from fd_drive.core import DriveParams, SharedSupplyDrives
from fd_drive.core.hydraulics import bulk_modulus_at, conductance, flow_areas, spool_transition

P = DriveParams()


def ref_advance(sh, currents, dt):
    """The former Python ``SharedSupplyDrives.advance`` on plain floats: returns the new
    ``(ps, t, qrv_mean, [(pa, z, zd, q1m, q3m)], ts, fns)`` without touching ``sh``."""
    sp = sh.sp
    hmax = min(q.max_substep for q in sh.params)
    n = max(1, math.ceil(dt / hmax - 1e-9))
    h = dt / n
    vs = [[v.p, v.pa, v.z, v.zd, 0.0, 0.0, float(i)] for v, i in zip(sh.valves, currents)]
    ps, t = sh.ps, sh.t
    pc, qp, ikrv = sp.cracking_pressure, sp.pump_flow, 1.0 / sp.relief_gain
    if sp.ideal_supply:
        ps = pc
    sqrv = 0.0
    ts, fns = [], [[] for _ in vs]
    for _ in range(n):
        sum_g1 = corr = rhs = 0.0
        parts = []
        for v in vs:
            p, pa, z, zd = v[0], v[1], v[2], v[3]
            u = p.underlap
            if p.spool_model == 'second_order':
                p11, p12, p21, p22 = spool_transition(p.spool_wn, p.spool_damping, h)
                zt = p.kz * v[6]
                e = z - zt
                z, zd = zt + p11 * e + p12 * zd, p21 * e + p22 * zd
                if z > u:
                    z, zd = u, min(zd, 0.0)
                elif z < -u:
                    z, zd = -u, max(zd, 0.0)
            else:
                z = max(-u, min(u, p.kz * v[6]))
            v[2], v[3] = z, zd
            a1, a3 = flow_areas(z, p, p.leakage)
            g1 = conductance(a1, ps - pa, p)
            g3 = conductance(a3, pa - p.tank_pressure, p)
            aa = h * bulk_modulus_at(pa, p) / p.actuator_volume
            m = 1.0 + aa * (g1 + g3)
            ra = pa + aa * g3 * p.tank_pressure
            parts.append((g1, g3, aa, m, ra))
            sum_g1 += g1
            corr += g1 * aa * g1 / m
            rhs += g1 * ra / m
        if sp.ideal_supply:
            psn, qrv = pc, 0.0
        else:
            a_s = h * bulk_modulus_at(ps, sp) / sp.hose_volume
            base = 1.0 + a_s * (sum_g1 - corr)
            rhs = ps + a_s * (qp + rhs)
            psn = rhs / base
            qrv = 0.0
            if psn > pc:
                psn = (rhs + a_s * ikrv * pc) / (base + a_s * ikrv)
                qrv = (psn - pc) * ikrv
        for v, (g1, g3, aa, m, ra), f in zip(vs, parts, fns):
            pan = (ra + aa * g1 * psn) / m
            v[4] += g1 * (psn - pan)
            v[5] += g3 * (pan - v[0].tank_pressure)
            v[1] = pan
            f.append(v[0].pad_area * pan if pan > 0.0 else 0.0)
        sqrv += qrv
        ps = psn
        t += h
        ts.append(t)
    return (ps, t, sqrv / n, [(v[1], v[2], v[3], v[4] / n, v[5] / n) for v in vs], ts, fns)


CASES = {
    'ideal': [P] * 4,
    'physical': [dataclasses.replace(P, ideal_supply=False)] * 4,
    'physical_dissolving_air': [dataclasses.replace(P, ideal_supply=False,
                                                    bulk_model='dissolving_air')] * 3,
    'mixed': [dataclasses.replace(P, ideal_supply=False, bulk_model='entrained_air'),
              dataclasses.replace(P, leakage=False, spool_model='static',
                                  actuator_volume=2e-5),
              dataclasses.replace(P, tau_l=0.003, max_substep=5e-5, bulk_model='dissolving_air')],
    'one_valve': [dataclasses.replace(P, ideal_supply=False)],
}


@pytest.mark.parametrize('case', sorted(CASES))
def test_shared_kernel_equals_the_reference_semantics(case):
    params = CASES[case]
    sh = SharedSupplyDrives(params)
    rng = np.random.default_rng(7)
    for k in range(150):
        cur = [float(rng.uniform(-1.2, 1.2) * q.rated_current) for q in params]
        dt = 2e-3 if k % 5 else 2.5e-3
        ps, t, qrvm, valves, ts, fns = ref_advance(sh, cur, dt)
        hist = [(v.pad.fn_t, v.pad.fn_v) for v in sh.valves]
        sh.advance(cur, [0.0] * len(params), dt)
        assert (sh.ps, sh.t, sh._qrvm) == (ps, t, qrvm)
        for v, ref, (ht, hv), f in zip(sh.valves, valves, hist, fns):
            assert (v.pa, v.z, v.zd, v.q1m, v.q3m) == ref
            # the substep samples are appended to the pad's history, then trimmed
            full_t, full_v = ht + ts, hv + f
            i0 = len(full_t) - len(v.pad.fn_t)
            assert v.pad.fn_t == full_t[i0:] and v.pad.fn_v == full_v[i0:]
    assert all(isinstance(x, float) for x in (sh.ps, sh.t, sh.valves[0].pa))
