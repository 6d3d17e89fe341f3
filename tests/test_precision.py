"""float32 vs float64 at micrometre and nanosecond scales in SI units.

Positions are stored relative to the domain origin (model.py), and pair sums multiply dimensionless
pieces first (passes.py), so a 1 µm tube 1 cm from the coordinate origin runs in float32 as in float64.
"""

import numpy as np
import pytest

from warp_csph import Simulation, SolverConfig, scenes

L = 1e-6  # m
P = 1e5  # Pa
U = np.sqrt(P)  # m/s for rho = 1 kg/m^3
X0 = 1e-2  # m: float32 spacing at 1 cm is 1e-9 m, a tenth of the particle spacing


def _micro_sod(precision):
    entry = scenes.get("shock_tube")
    p = entry.params(p_l=P, p_r=0.1 * P, n=200, x_min=X0, x0=X0 + 0.5 * L, x_max=X0 + L, t_end=0.2 * L / U,
                     setup="equal_spacing")
    sim = Simulation(entry.build(p), SolverConfig(precision=precision), device="cpu")
    sim.run()
    return sim, p, entry.errors(sim, p)


def test_micrometre_shock_tube_same_in_f32_and_f64():
    # Given Sod scaled to a 1 µm tube at x = 1 cm (t_end = 0.63 ns)
    s32, p, e32 = _micro_sod("f32")
    s64, _, e64 = _micro_sod("f64")
    # Then both runs take the same steps and give the same density profile to float32 round-off
    # amplified through shocks (L1 difference below 1e-4 of the density scale 1 kg/m^3)
    assert s32.step_count == s64.step_count or abs(s32.step_count - s64.step_count) <= 2
    diff = np.sum(np.abs(s32.field("rho") - s64.field("rho")) * s64.field("m") / s64.field("rho")) / L
    assert diff < 1e-4, diff
    # and the error against the exact solution is the same number in both precisions
    assert e32["rho_L1"] == pytest.approx(e64["rho_L1"], rel=0.01)
    # and is the unit-scale Sod error at the same resolution (the scheme is scale-invariant)
    entry = scenes.get("shock_tube")
    unit = entry.params(n=200, setup="equal_spacing")
    sim = Simulation(entry.build(unit), SolverConfig(precision="f64"), device="cpu")
    sim.run()
    assert e64["rho_L1"] == pytest.approx(entry.errors(sim, unit)["rho_L1"], rel=1e-6)
    # and positions moved by the flow in f32 match f64 to a small fraction of the spacing
    dx = np.abs(s32.field("x")[:, 0] - s64.field("x")[:, 0]).max()
    assert dx < 0.01 * L / 200


def test_micrometre_2d_box_f32_matches_f64():
    # Given a 2D periodic 10 µm box of Tait water with 1 µm spacing, perturbed 0.2 %, for 100 steps
    # (~20 ns; 2D pair sums carry 1/h^3 ~ 1e18, far inside float32 range when multiplied in order)
    entry = scenes.get("periodic_box")
    p = entry.params(dim=2, n=10, dx=1e-6, material="water", rho=1000.0, p=1e5, amplitude=0.002)
    runs = {}
    for prec in ("f32", "f64"):
        sim = Simulation(entry.build(p), SolverConfig(precision=prec), device="cpu")
        sim.run(steps=100)
        runs[prec] = sim
    # Then time, density and velocity agree to float32 precision (relative 1e-5 of their scales)
    assert runs["f32"].t == pytest.approx(runs["f64"].t, rel=1e-5)
    assert runs["f64"].t < 1e-7
    np.testing.assert_allclose(runs["f32"].field("rho"), runs["f64"].field("rho"), rtol=1e-5)
    vscale = np.abs(runs["f64"].field("v")).max()
    np.testing.assert_allclose(runs["f32"].field("v"), runs["f64"].field("v"), atol=1e-4 * vscale)
