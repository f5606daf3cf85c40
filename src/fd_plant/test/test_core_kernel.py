"""The plant's explicit-loop kernels: the product sums in order, ``Plant.step`` and the
outputs are those kernels, and the shared buffers step the plant exactly as ``step``."""

import dataclasses

import numpy as np
import pytest
from fd_plant.core import PRESETS, PlantError, kernel, make_plant


def test_matvec_sums_in_order():
    rng = np.random.default_rng(0)
    a = rng.normal(size=(9, 23)) * 10.0 ** rng.integers(-6, 6, size=(9, 23))
    x = rng.normal(size=23)
    out = np.empty(9)
    kernel.matvec(a, x, out)
    for i in range(9):
        s = 0.0
        for j in range(23):
            s += float(a[i, j]) * float(x[j])
        assert out[i] == s
    np.testing.assert_allclose(out, a @ x, rtol=1e-12, atol=1e-12 * np.abs(a).max())


@pytest.mark.parametrize('substeps', [1, 3])
def test_kernel_buffers_step_the_plant_exactly_as_step(substeps):
    p = dataclasses.replace(PRESETS['orion_literal'], substeps=substeps)
    a, b = make_plant('full_car', p), make_plant('full_car', p)
    dt = 0.002
    f, cd, v, tmp, sub = b.kernel_buffers(dt)
    assert sub == substeps
    nx = v.shape[0] - 12
    rng = np.random.default_rng(1)
    y = np.empty(cd.shape[0])
    for _ in range(200):
        z0, zd, fd = rng.normal(scale=0.01, size=4), rng.normal(scale=0.1, size=4), \
            rng.normal(scale=300.0, size=4)
        a.step(z0, zd, fd, dt)
        v[nx:nx + 4], v[nx + 4:nx + 8], v[nx + 8:] = z0, zd, fd
        kernel.advance(f, v, tmp, sub)
        b.time += dt
        kernel.matvec(cd, v, y)
        assert np.array_equal(a.output_vector(), y)
    assert np.array_equal(a.state, b.state) and a.time == b.time
    out = a.outputs()
    sl = a.model.slices
    assert np.array_equal(out.working_space, y[sl['working_space']])
    assert out.cg_acc == y[sl['cg_acc'].start]


def test_kernel_buffers_refuse_rk4():
    p = dataclasses.replace(PRESETS['orion_literal'], integrator='rk4')
    with pytest.raises(PlantError):
        make_plant('full_car', p).kernel_buffers(0.002)
