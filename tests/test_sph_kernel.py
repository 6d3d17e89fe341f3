"""Tests for warp_csph.sph_kernel: normalisation, derivative, support and continuity of the kernels (method.md §1, M1).

The shape functions are evaluated through Warp (one small test kernel per (kernel, dim) specialisation, all in
one module so it compiles once); the checks themselves are numpy.
"""

import math

import numpy as np
import pytest
import warp as wp

from warp_csph import sph_kernel
from warp_csph.sph_kernel import KERNEL_NAMES, SUPPORT, kernel_spec

wp.config.quiet = True

CASES = [(name, dim) for name in ("cubic", "wendland") for dim in (1, 2, 3)]
_MODULE = wp.get_module("test_sph_kernel_eval")


def _make_eval(spec):
    shape = spec.shape
    dshape = spec.dshape

    @wp.kernel(module=_MODULE)
    def evaluate(q: wp.array(dtype=wp.float64), f: wp.array(dtype=wp.float64), df: wp.array(dtype=wp.float64)):
        i = wp.tid()
        f[i] = shape(q[i])
        df[i] = dshape(q[i])

    return evaluate


# All kernels are defined before the first launch, so the module is built once.
SPECS = {case: kernel_spec(*case) for case in CASES}
EVAL = {case: _make_eval(spec) for case, spec in SPECS.items()}


def shape_values(case, q):
    """(f(q), f'(q)) of the Warp shape functions of ``case`` at the float64 points q."""
    q = np.ascontiguousarray(q, dtype=np.float64)
    qa = wp.array(q, dtype=wp.float64, device="cpu")
    f = wp.empty(len(q), dtype=wp.float64, device="cpu")
    df = wp.empty(len(q), dtype=wp.float64, device="cpu")
    wp.launch(EVAL[case], len(q), [qa, f, df], device="cpu")
    return f.numpy(), df.numpy()


def shell_measure(dim, r):
    """Surface measure of the sphere of radius r in d dimensions: 2, 2 pi r, 4 pi r^2."""
    return {1: 2.0 * np.ones_like(r), 2: 2.0 * math.pi * r, 3: 4.0 * math.pi * r * r}[dim]


@pytest.mark.parametrize("case", CASES, ids=[f"{n}-{d}d" for n, d in CASES])
@pytest.mark.parametrize("h", [1.0, 0.37, 2.5e-9])
def test_kernel_integrates_to_one(case, h):
    # Given the kernel W(r) = sigma_d f(r/h) / h^d of support 2h
    name, dim = case
    spec = SPECS[case]
    # When W is integrated over its support with the d-dimensional shell measure, using Gauss-Legendre
    # on [0, h] and [h, 2h] separately (the shapes are polynomials on each piece, of degree <= 5, times r^(d-1),
    # so 12 nodes per piece are exact)
    nodes, weights = np.polynomial.legendre.leggauss(12)
    total = 0.0
    for a, b in ((0.0, h), (h, SUPPORT * h)):
        r = 0.5 * (b - a) * nodes + 0.5 * (b + a)
        f, _ = shape_values(case, r / h)
        w = spec.sigma * f / h**dim
        total += 0.5 * (b - a) * np.sum(weights * w * shell_measure(dim, r))
    # Then the integral is 1 (the quadrature is exact, so only round-off remains: 1e-12 is well inside the
    # required 1e-6 and would catch any wrong sigma_d)
    assert spec.name == name and spec.dim == dim
    assert abs(total - 1.0) < 1e-12, f"{name} {dim}D: integral of W = {total!r}"


@pytest.mark.parametrize("case", CASES, ids=[f"{n}-{d}d" for n, d in CASES])
def test_dshape_is_derivative_of_shape(case):
    # Given 400 points spread over (0, 2), kept 1e-4 away from the breakpoints 0, 1 and 2
    q = np.linspace(1e-4, 2.0 - 1e-4, 400)
    q = q[np.abs(q - 1.0) > 1e-4]
    step = 1e-6
    # When f' from dshape is compared with the central difference (f(q + s) - f(q - s)) / (2 s), s = 1e-6
    _, df = shape_values(case, q)
    fp, _ = shape_values(case, q + step)
    fm, _ = shape_values(case, q - step)
    fd = (fp - fm) / (2.0 * step)
    # Then they agree: truncation s^2 |f'''| / 6 < 1e-11 (|f'''| <= 20), round-off 1e-16 / 1e-6 = 1e-10
    np.testing.assert_allclose(df, fd, rtol=0.0, atol=1e-8)


@pytest.mark.parametrize("case", CASES, ids=[f"{n}-{d}d" for n, d in CASES])
def test_zero_outside_support(case):
    # Given q at and beyond the support radius 2
    q = np.array([2.0, 2.0 + 1e-12, 2.001, 2.5, 3.0, 10.0, 1e6])
    # When the shape and its derivative are evaluated
    f, df = shape_values(case, q)
    # Then both are exactly zero
    assert np.all(f == 0.0) and np.all(df == 0.0), (f, df)


@pytest.mark.parametrize("case", CASES, ids=[f"{n}-{d}d" for n, d in CASES])
@pytest.mark.parametrize("q0", [1.0, 2.0])
def test_continuous_at_breakpoints(case, q0):
    # Given points just below and just above a breakpoint (q = 1 of the cubic spline, q = 2 the support edge)
    eps = 1e-10
    # When f and f' are evaluated on both sides
    f, df = shape_values(case, np.array([q0 - eps, q0, q0 + eps]))
    # Then the jumps are of the order of the slope times 2 eps (|f'| <= 1, |f''| <= 3.75): no step at the breakpoint
    assert abs(f[2] - f[0]) < 1e-8 and abs(f[1] - f[0]) < 1e-8, f
    assert abs(df[2] - df[0]) < 1e-8 and abs(df[1] - df[0]) < 1e-8, df
    if q0 == 2.0:
        # and at the support edge they reach zero continuously
        assert abs(f[0]) < 1e-12 and abs(df[0]) < 1e-12


@pytest.mark.parametrize("case", CASES, ids=[f"{n}-{d}d" for n, d in CASES])
def test_maximum_at_origin_and_monotone(case):
    # Given a dense grid on [0, 2.5]
    q = np.linspace(0.0, 2.5, 2001)
    # When the shape is evaluated
    f, df = shape_values(case, q)
    # Then f(0) = 1 is the maximum, f' (0) = 0, and f never increases (f' <= 0, so e_R . grad_i W >= 0, method.md §1)
    assert f[0] == 1.0
    assert np.all(f[1:] < f[0])
    assert df[0] == 0.0
    assert np.all(df <= 0.0)
    assert np.all(np.diff(f) <= 0.0)


def test_kernel_spec_selects_the_right_shapes():
    # Given the kernel names and dims
    # When specs are built
    # Then the cubic uses one shape for all dims, Wendland C2 the 1D form in 1D and the 2D/3D form otherwise
    assert KERNEL_NAMES == ("cubic", "wendland")
    assert all(SPECS[("cubic", d)].shape is sph_kernel.cubic_shape for d in (1, 2, 3))
    assert SPECS[("wendland", 1)].shape is sph_kernel.wendland1_shape
    assert SPECS[("wendland", 2)].dshape is sph_kernel.wendland23_dshape
    assert SPECS[("wendland", 3)].shape is sph_kernel.wendland23_shape


@pytest.mark.parametrize("name", ["gauss", "Cubic", ""])
def test_kernel_spec_unknown_name(name):
    # Given an unknown kernel name / When a spec is requested / Then ValueError names the value
    with pytest.raises(ValueError, match=repr(name).replace("(", r"\(")):
        kernel_spec(name, 2)


@pytest.mark.parametrize("dim", [0, 4, -1, 2.5, 2.0, True])
def test_kernel_spec_bad_dim(dim):
    # Given a dimension outside {1, 2, 3} / When a spec is requested / Then ValueError names the value
    with pytest.raises(ValueError, match=rf"dim must be 1, 2 or 3, got {dim!r}"):
        kernel_spec("cubic", dim)
