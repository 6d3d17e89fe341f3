"""MUSCL-SPH (M15–M16): limiters, conservation, Sod accuracy against first-order CSPH, and the verify suite."""

import json

import numpy as np
import pytest
import warp as wp

from warp_csph import Simulation, SolverConfig, scenes, verify
from warp_csph.reconstruct import limiter_mc, limiter_minmod, limiter_vanleer, make_reconstruct


@wp.kernel
def _limit_kernel(a: wp.array(dtype=wp.float64), b: wp.array(dtype=wp.float64), out: wp.array2d(dtype=wp.float64)):
    i = wp.tid()
    out[i, 0] = limiter_minmod(a[i], b[i])
    out[i, 1] = limiter_vanleer(a[i], b[i])
    out[i, 2] = limiter_mc(a[i], b[i])


def _limiters(a, b):
    out = wp.zeros((len(a), 3), dtype=wp.float64)
    wp.launch(_limit_kernel, len(a), [wp.array(a, dtype=wp.float64), wp.array(b, dtype=wp.float64), out])
    return out.numpy()


def test_limiters_against_their_definitions():
    rng = np.random.default_rng(3)
    a, b = rng.normal(size=200), rng.normal(size=200)
    got = _limiters(a, b)
    same = a * b > 0
    mm = np.where(same, np.where(np.abs(a) < np.abs(b), a, b), 0.0)
    vl = np.where(same, 2 * a * b / np.where(same, a + b, 1.0), 0.0)
    mc = np.where(same, np.sign(a) * np.minimum(np.minimum(2 * np.abs(a), 2 * np.abs(b)), np.abs(0.5 * (a + b))), 0.0)
    np.testing.assert_allclose(got[:, 0], mm, rtol=1e-15)
    np.testing.assert_allclose(got[:, 1], vl, rtol=1e-14)
    np.testing.assert_allclose(got[:, 2], mc, rtol=1e-15)
    # symmetric and odd (what keeps the scheme conservative), bounded by 2|a| (what keeps states between i and j)
    np.testing.assert_allclose(_limiters(b, a), got, rtol=1e-15)
    np.testing.assert_allclose(_limiters(-a, -b), -got, rtol=1e-15)
    assert np.all(np.abs(got) <= 2 * np.abs(a)[:, None] + 1e-15)


def test_unknown_limiter_is_named():
    with pytest.raises(ValueError, match="limiter must be one of .* got 'superbee'"):
        make_reconstruct("superbee")
    with pytest.raises(ValueError, match="limiter must be one of"):
        SolverConfig(scheme="muscl", limiter="superbee")


@pytest.mark.parametrize("limiter", ["minmod", "mc"])
def test_muscl_conserves_in_closed_box(limiter):
    entry = scenes.get("periodic_box")
    p = entry.params(dim=2, n=12, amplitude=0.2)
    sim = Simulation(entry.build(p), SolverConfig(scheme="muscl", limiter=limiter), device="cpu")
    assert sim.solver.passes == ["eos", "neighbors", "gradient", "contact", "integrate"]
    assert "grad_p" in sim.solver.scratch_names() and "grad_v" in sim.solver.scratch_names()
    before = sim.totals()
    sim.run(steps=300)
    after = sim.totals()
    scale = float(np.sum(sim.field("m") * np.linalg.norm(sim.field("v"), axis=1)))
    assert after["mass"] == before["mass"]
    assert np.all(np.abs(after["momentum"] - before["momentum"]) < 1e-13 * scale)
    assert abs(after["energy"] - before["energy"]) < 1e-12 * abs(before["energy"])


def _sod(scheme, n=396):
    entry = scenes.get("shock_tube")
    p = entry.params(n=n)
    sim = Simulation(entry.build(p), SolverConfig(scheme=scheme), device="cpu")
    sim.run()
    return entry.errors(sim, p)


def test_sod_muscl_beats_first_order_csph():
    # Given Sod with 396 equal-mass particles in [0, 1] (PySPH's example setup), t = 0.2, default solver
    csph, muscl = _sod("csph"), _sod("muscl")
    # Then MUSCL's density L1 meets PySPH GSPH's 7.9e-3 on this machine kind (measured 4.64e-3) and is
    # at most 0.6 of first-order CSPH's (measured 1.11e-2: ratio 0.42)
    assert muscl["rho_L1"] <= 7.9e-3
    assert muscl["rho_L1"] <= 0.6 * csph["rho_L1"]


def _acoustic_errors(scheme, limiter="minmod", sizes=(64, 128)):
    entry = scenes.get("acoustic_wave")
    errs = []
    for n in sizes:
        p = entry.params(n=n)
        sim = Simulation(entry.build(p), SolverConfig(scheme=scheme, limiter=limiter), device="cpu")
        sim.run()
        errs.append(entry.errors(sim, p)["rho_L1"])
    return sizes, errs


def test_acoustic_wave_orders_of_accuracy():
    # Given a 1D sound wave (A = 1e-4) after one period at 64 and 128 particles
    # Then MUSCL converges at second order (measured 1.85 minmod, 2.01 van Leer) and CSPH at first
    # order (measured 0.91): the dissipation of the first-order contact is O(h)
    assert verify.fitted_order(*_acoustic_errors("muscl")) >= 1.8
    assert verify.fitted_order(*_acoustic_errors("muscl", "vanleer")) >= 1.9
    assert 0.8 <= verify.fitted_order(*_acoustic_errors("csph")) <= 1.2


def test_verify_suite_writes_rows_report_and_plots(tmp_path):
    rows = verify.run_suite(["sod"], ["csph", "muscl"], "cpu", resolutions=[40, 80], report=tmp_path, log=lambda s: None)
    assert len(rows) == 4
    for r in rows:
        assert {"case", "scheme", "n_particles", "steps", "wall_s", "device", "precision", "errors"} <= set(r)
        assert r["status"] == "ok" and r["errors"]["rho_L1"] > 0
    data = json.loads((tmp_path / "results.json").read_text())
    assert data == rows
    assert (tmp_path / "sod_error.png").stat().st_size > 1000 and (tmp_path / "sod_profile.png").stat().st_size > 1000
    assert "fitted order" in (tmp_path / "report.md").read_text()
    assert verify.fitted_order([10, 20, 40], [1.0, 0.25, 0.0625]) == pytest.approx(2.0)
    with pytest.raises(ValueError, match="unknown verification case 'tube'"):
        verify.run_suite(["tube"], ["csph"], "cpu")
