"""``fdsim bench``'s bookkeeping (``fd_bringup.perf.bench.run_bench``) with every measurement
stubbed: each floor is measured just before the per-node 1 kHz run of its round, the shares
are same-round ratios, the figure is their median and every round is kept. Nothing is run
or timed."""

from __future__ import annotations

import sys
import types

import pytest
from fd_bringup.perf import bench

#: what the stubs return, per round
FLOOR = [1.4, 1.2, 1.0]            # motion/force floor
GFLOOR = [0.8, 0.9, 0.5]           # whole-exchange floor
PER_NODE_1K = [0.6, 0.8, 0.45]


@pytest.fixture
def stubbed(monkeypatch):
    calls: list[str] = []
    r = {'floor': 0, 'gfloor': 0, 'pn1k': 0}

    def ipc_floor(realtime=False, steps=3000, graph=False):
        if realtime:
            calls.append('skeleton')
            return {'realtime_floor_cpu_cores': 1.0}
        if graph:
            calls.append('gfloor')
            v = GFLOOR[r['gfloor']]
            r['gfloor'] += 1
            return {'lockstep_floor_graph_exchange_1khz': v,
                    'lockstep_floor_graph_exchange_cpu_ms_per_step': 1.5}
        calls.append('floor')
        v = FLOOR[r['floor']]
        r['floor'] += 1
        return {'lockstep_floor_per_node_1khz': v, 'lockstep_floor_cpu_ms_per_step': 1.0}

    def lockstep_rtf(pm, rate, duration, out, *, record=False, recording='auto', stats=None):
        calls.append(f'{pm} {rate:g}{" rec" if record else ""}'
                     f'{" " + recording if recording != "auto" else ""}')
        if pm == 'per-node' and rate == 1000.0:
            v = PER_NODE_1K[r['pn1k']]
            r['pn1k'] += 1
            return v
        if stats is not None:
            stats['stop_s'] = 2.0
        return (0.4 if recording == 'subscribe' else 0.5) if record else 1.0

    monkeypatch.setattr(bench, 'ipc_floor', ipc_floor)
    monkeypatch.setattr(bench, 'lockstep_rtf', lockstep_rtf)
    monkeypatch.setattr(bench, 'realtime_figures',
                        lambda *a, **k: {'realtime_cpu_cores': 1.0})
    fake = types.ModuleType('fd_bringup.batch.engine')
    fake.bench_batch = lambda *a, **k: {'batch_speedup_full_car': 3.0}
    monkeypatch.setitem(sys.modules, 'fd_bringup.batch.engine', fake)
    return calls


def test_both_floors_run_just_before_each_per_node_1khz_run_and_the_shares_are_same_round(
        stubbed, tmp_path):
    fig = bench.run_bench(tmp_path, repeat=3, log=lambda s: None)
    lock = [c for c in stubbed if c not in ('skeleton',)]
    for i, c in enumerate(lock):
        if c == 'per-node 1000':
            assert lock[i - 2:i] == ['floor', 'gfloor'], lock
    assert lock.count('per-node 1000') == 3
    want = [v / f for v, f in zip(PER_NODE_1K, FLOOR)]
    gwant = [v / g for v, g in zip(PER_NODE_1K, GFLOOR)]
    assert fig['lockstep_per_node_1khz_of_floor_rounds'] == pytest.approx(want)
    assert fig['lockstep_per_node_1khz_of_graph_exchange_floor_rounds'] == pytest.approx(gwant)
    assert fig['lockstep_per_node_1khz_of_floor'] == pytest.approx(sorted(want)[1])
    assert fig['lockstep_per_node_1khz_of_graph_exchange_floor'] == pytest.approx(
        sorted(gwant)[1])
    # the floors' own figures: median and rounds
    assert fig['lockstep_floor_graph_exchange_1khz'] == pytest.approx(0.8)
    assert fig['lockstep_floor_graph_exchange_1khz_rounds'] == GFLOOR
    assert fig['lockstep_floor_per_node_1khz_rounds'] == FLOOR
    assert fig['lockstep_per_node_500hz_recorded_of_unrecorded'] == pytest.approx(0.5)
    # each round: unrecorded, then recorded (captured), then through a subscribing recorder
    for i, c in enumerate(lock):
        if c == 'per-node 500':
            assert lock[i + 1:i + 3] == ['per-node 500 rec', 'per-node 500 rec subscribe']
    assert fig['lockstep_per_node_500hz_recorded_subscribed_of_unrecorded'] == pytest.approx(0.4)
    assert fig['lockstep_rtf_per_node_500hz_recorded_stop_s_rounds'] == [2.0] * 3


def test_a_floor_that_failed_is_reported_and_leaves_no_share(stubbed, tmp_path, monkeypatch):
    plain = bench.ipc_floor

    def failing(realtime=False, steps=3000, graph=False):
        if graph:
            return {'lockstep_floor_graph_exchange_error': 'no progress'}
        return plain(realtime=realtime, steps=steps, graph=graph)
    monkeypatch.setattr(bench, 'ipc_floor', failing)
    fig = bench.run_bench(tmp_path, repeat=2, log=lambda s: None)
    assert fig['lockstep_floor_graph_exchange_error'] == 'no progress'
    assert 'lockstep_per_node_1khz_of_graph_exchange_floor' not in fig
    assert len(fig['lockstep_per_node_1khz_of_floor_rounds']) == 2
