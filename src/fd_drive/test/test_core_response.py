"""Frequency-response tool: nonlinear small-signal response against the linear model N37."""

import dataclasses
import math

import numpy as np
import pytest
from fd_drive.core import linear_gains, pressure_transfer
from fd_drive.response import bandwidth, bench_params, frequency_response, main


def test_small_signal_response_matches_linear_model():
    p = dataclasses.replace(bench_params(6e6, 'constant'), leakage=False)
    z0 = 0.2 * p.underlap
    freqs = [1.0, 8.0, 40.0]
    r = frequency_response(p, freqs, bias_current=z0 / p.kz, amplitude=0.005, cycles=3)
    h = pressure_transfer(p, z0, 2j * math.pi * np.array(freqs))
    np.testing.assert_allclose(r['gain'], np.abs(h), rtol=0.03)
    np.testing.assert_allclose(r['phase'], np.degrees(np.angle(h)), atol=3.0)


def test_air_makes_low_pressure_slow():
    """Dissolving air: the hydraulic pole at 60 bar is much faster than at 10 bar (ch. 6);
    with a constant bulk modulus it is slower, kc ~ 1/sqrt(Ps)."""
    pole = {}
    for model in ('dissolving_air', 'constant'):
        for bar in (10.0, 60.0):
            g = linear_gains(bench_params(bar * 1e5, model), 0.0)
            pole[model, bar] = 1.0 / g.tau_h
    assert pole['dissolving_air', 60.0] > 3.0 * pole['dissolving_air', 10.0]
    assert pole['constant', 60.0] == pytest.approx(pole['constant', 10.0] / math.sqrt(6.0),
                                                   rel=1e-9)


def test_bandwidth_interpolation():
    f = np.array([1.0, 10.0, 100.0])
    assert bandwidth(f, np.array([0.0, -1.0, -5.0])) == pytest.approx(10 ** 1.5)
    assert math.isnan(bandwidth(f, np.zeros(3)))


def test_cli_writes_csv_and_png(tmp_path, capsys):
    assert main(['--quick', '--fmin', '1', '--fmax', '60', '--out', str(tmp_path)]) == 0
    assert (tmp_path / 'drive_response.png').stat().st_size > 0
    rows = (tmp_path / 'drive_response.csv').read_text().splitlines()
    assert rows[0].startswith('supply_bar,freq_hz')
    assert len(rows) == 1 + 2 * 10
    out = capsys.readouterr().out
    bw = [float(line.split('bandwidth = ')[1].split()[0]) for line in out.splitlines()
          if 'bandwidth' in line]
    assert bw[1] > 3.0 * bw[0]
