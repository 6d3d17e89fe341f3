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


def test_verify_continuity_override_reaches_the_solver():
    # Given Sod at N = 80 with M3 as written and with the L^-1-normalised continuity (--continuity)
    plain, norm = (verify.run_suite(["sod"], ["csph"], "cpu", resolutions=[80], log=lambda s: None, continuity=c)[0]
                   for c in (None, "normalised"))
    # Then the row names the form, the run differs and stays a first-order capture of the same solution
    # (0.028 with the contact form: docs/verification.md; measured 0.0257 normalised, 2026-12-24)
    assert plain["config"] == {} and norm["config"] == {"continuity": "normalised"} and norm["status"] == "ok"
    assert abs(norm["errors"]["rho_L1"] - plain["errors"]["rho_L1"]) > 1e-4
    assert norm["errors"]["rho_L1"] < plain["errors"]["rho_L1"] * 1.1


def _rhs_with_floor(floor):
    entry = scenes.get("periodic_box")
    p = entry.params(dim=2, n=10, amplitude=0.2, jitter=0.2, seed=4)
    sim = Simulation(entry.build(p), SolverConfig(scheme="muscl", muscl_floor=floor), device="cpu")
    sim.solver.rhs(sim.state)
    return sim.solver.dv.numpy().copy(), sim.solver.drho.numpy().copy()


def test_muscl_floor_keeps_that_fraction_of_the_first_order_velocity_jump():
    """SolverConfig.muscl_floor moves M16's contact velocities back towards (U_i^R, U_j^R) by the floor f.
    The acoustic Riemann solution (M6–M7, impedance slope 0) is linear in (u_l, u_r) at fixed pressures, so
    dv and drho (linear in P* and U*) are linear in f: f = 0.5 gives the mean of f = 0 and f = 1 to
    round-off (the same float64 sums, 1e-12 of their size), and f = 1 differs from f = 0 (the floor acts)."""
    (dv0, dr0), (dvh, drh), (dv1, dr1) = (_rhs_with_floor(f) for f in (0.0, 0.5, 1.0))
    for a, h, b in ((dv0, dvh, dv1), (dr0, drh, dr1)):
        scale = np.abs(a).max()
        np.testing.assert_allclose(h, 0.5 * (a + b), rtol=0.0, atol=1e-12 * scale)
        assert np.abs(b - a).max() > 1e-3 * scale


def test_muscl_floor_outside_zero_one_is_refused():
    for bad in (-0.1, 1.5, float("nan")):
        with pytest.raises(ValueError, match="muscl_floor"):
            SolverConfig(scheme="muscl", muscl_floor=bad)
    with pytest.raises(ValueError, match="muscl_floor applies to scheme='muscl' only"):
        SolverConfig(scheme="csph", muscl_floor=0.05)


def test_muscl_floor_adds_that_fraction_of_csph_scheme_viscosity():
    """Stokes' first problem in liquid lead (D = 4 nm, smooth start at r = delta / D = 4, physical viscosity off):
    the floor f = 0.05 raises MUSCL's measured k = eta_eff / (Z D) by f times CSPH's calibrated k (the floor
    dissipates f of CSPH's first-order jump), which is what the correction adds to its k (solver). Measured
    0.93 of f k_CSPH at r = 4 (0.98 at r = 8, 2026-12-18): held to [0.85, 1.05], as the floor acts on the jumps
    of the reconstructed profile, whose share of the first-order jump depends on r (CSPH's own k varies by < 1 %
    over r = 2–16). The solver's k with the correction is the table's plus the same."""
    from warp_csph.calibration import layer_run, lookup_k

    k = [layer_run("lead_liquid", 4e-9, 4.0, scheme="muscl", config=SolverConfig(scheme="muscl", muscl_floor=f))
         for f in (0.0, 0.05)]
    added = (k[1]["eta_eff"] - k[0]["eta_eff"]) / (k[0]["Z"] * k[0]["D"])
    k_csph = lookup_k("csph", "cubic", 0.6, 2, True)
    assert 0.85 < added / (0.05 * k_csph) < 1.05
    entry = scenes.get("periodic_box")
    sim = Simulation(entry.build(entry.params(dim=2, n=6, material="water")),
                     SolverConfig(scheme="muscl", zeta=1.0, muscl_floor=0.05), device="cpu")
    assert sim.solver.k_num == pytest.approx(lookup_k("muscl", "cubic", 0.6, 2, True) + 0.05 * k_csph)


def _jittered_square(rng, n, dx, jitter):
    """An n x n square lattice of spacing dx [m], each point moved by a uniform offset in [-jitter dx, jitter dx]."""
    k = (np.arange(n) + 0.5) * dx
    x = np.stack(np.meshgrid(k, k, indexing="ij"), -1).reshape(-1, 2)
    return x + rng.uniform(-jitter, jitter, x.shape) * dx


def _muscl_velocity_gradient(muscl_gradient, seed=5):
    """MUSCL's gradient pass (M15) for U = B x on a 2D water block jittered by +-0.25 dx, free surfaces all round:
    (grad_v in particle order, B, interior mask)."""
    from warp_csph.materials import load_material
    from warp_csph.scene import Domain, ParticleSet, Scene

    rng = np.random.default_rng(seed)
    n, dx = 12, 1e-3
    x = _jittered_square(rng, n, dx, 0.25)
    b = rng.normal(size=(2, 2))  # rotation plus shear plus stretch [1/s]
    water = load_material("water")
    scene = Scene("linear_flow", 2, Domain(lo=(0.0, 0.0), hi=(n * dx, n * dx)), {"water": water})
    scene.add(ParticleSet("water", x=x, v=x @ b.T, rho=water.rho0, m=water.rho0 * dx**2, p=0.0))
    sim = Simulation(scene, SolverConfig(scheme="muscl", muscl_gradient=muscl_gradient), device="cpu")
    sim.solver.rhs(sim.state)
    gv = sim.solver.grad_v.numpy()[np.argsort(sim.state.pid.numpy())][:, :2, :2]
    edge = np.min(np.minimum(x, n * dx - x), axis=1)
    return gv, b, edge > 2.5 * dx


def test_linear_muscl_gradient_is_exact_for_a_linear_flow_on_a_disordered_set():
    """muscl_gradient='linear' (M15 times L^-1 of M19): grad_v = B to round-off on a jittered set with free
    surfaces, so MUSCL's reconstructed jump of a linear flow vanishes there; the default 'moment' (M15 over the
    kernel moment, exact on the regular lattice only) is off by more than 1 % inside and by order one at the
    surface."""
    gv, b, interior = _muscl_velocity_gradient("linear")
    assert np.abs(gv - b).max() < 1e-9 * np.abs(b).max()
    raw, _, _ = _muscl_velocity_gradient("moment")
    err = np.abs(raw - b).max(axis=(1, 2)) / np.abs(b).max()
    assert err[interior].max() > 1e-2 and err[~interior].max() > 0.2
    with pytest.raises(ValueError, match="muscl_gradient"):
        SolverConfig(muscl_gradient="exact")


def _jittered_stream(shifting, steps=300, u=50.0, n=16):
    """A 2D periodic water box jittered by +-0.2 dx in a uniform stream u [m/s] (leapfrog, MUSCL): the spread of the
    nearest-neighbour distance / dx before and after, the largest velocity change, and the totals before / after."""
    from warp_csph.materials import load_material
    from warp_csph.scene import Domain, ParticleSet, Scene

    dx, size = 1e-3, n * 1e-3
    x = _jittered_square(np.random.default_rng(2), n, dx, 0.2) % size
    water = load_material("water")
    scene = Scene("stream", 2, Domain(lo=(0.0, 0.0), hi=(size, size), periodic=(True, True)), {"water": water})
    scene.add(ParticleSet("water", x=x, v=np.tile([u, 0.0], (len(x), 1)), rho=water.rho0, m=water.rho0 * dx**2, p=0.0))
    sim = Simulation(scene, SolverConfig(scheme="muscl", integrator="leapfrog", shifting=shifting), device="cpu")

    def spread():
        xy = sim.field("x")[:, :2]
        d = xy[:, None, :] - xy[None, :, :]
        d -= size * np.round(d / size)  # periodic images
        r = np.hypot(d[..., 0], d[..., 1]) + np.eye(len(xy)) * size
        return r.min(axis=1).std() / dx

    before, totals = spread(), sim.totals()
    sim.run(steps=steps)
    dv = np.abs(sim.field("v")[:, :2] - [u, 0.0]).max()
    return before, spread(), dv, totals, sim.totals()


def test_shifting_regularises_a_drifting_disordered_set_and_keeps_a_uniform_stream():
    """SolverConfig.shifting: a jittered set carried by a uniform stream keeps its disorder without shifting (a pure
    translation) and loses about half of it over 300 steps (~1.5 dx of travel) with A = 2 (measured 0.098 ->
    0.052 dx); the stream itself is a linear field, so the shift's Taylor transfer leaves v, mass and momentum
    exactly as they were."""
    before, after, dv, t0, t1 = _jittered_stream(0.0)
    assert after == pytest.approx(before, rel=1e-9) and dv == 0.0
    before, after, dv, t0, t1 = _jittered_stream(2.0)
    assert after < 0.7 * before
    assert dv < 1e-9 * 50.0
    assert t1["mass"] == pytest.approx(t0["mass"], rel=1e-14)
    np.testing.assert_allclose(t1["momentum"], t0["momentum"], rtol=1e-12, atol=1e-12)


def test_shifting_is_for_muscl_fluids_with_the_leapfrog():
    for bad in ({"scheme": "csph", "integrator": "leapfrog"}, {"scheme": "muscl", "integrator": "heun"}):
        with pytest.raises(ValueError, match="shifting applies to scheme='muscl' with integrator='leapfrog'"):
            SolverConfig(shifting=1.0, **bad)
    with pytest.raises(ValueError, match="shifting"):
        SolverConfig(scheme="muscl", integrator="leapfrog", shifting=-1.0)
    entry = scenes.get("elastic_pulse")
    with pytest.raises(ValueError, match="shifting=1.0 is for fluids"):
        Simulation(entry.build(entry.params(n=50)), SolverConfig(scheme="muscl", integrator="leapfrog", shifting=1.0),
                   device="cpu")


def test_linear_gradient_in_an_elastic_scene_needs_strain_normalisation():
    entry = scenes.get("elastic_pulse")
    scene = entry.build(entry.params(n=50))
    with pytest.raises(ValueError, match="muscl_gradient='linear' in scene 'elastic_pulse'.*strain_normalisation=False"):
        Simulation(scene, SolverConfig(scheme="muscl", muscl_gradient="linear", strain_normalisation=False),
                   device="cpu")
    sim = Simulation(scene, SolverConfig(scheme="muscl", muscl_gradient="linear"), device="cpu")
    assert sim.model.features.strain_normalisation and not sim.model.features.linear_gradient
    # CSPH ignores MUSCL's options (as muscl_k): no refusal there
    sim = Simulation(scene, SolverConfig(scheme="csph", muscl_gradient="linear", strain_normalisation=False),
                     device="cpu")
    assert not sim.model.features.strain_normalisation and not sim.model.features.linear_gradient
