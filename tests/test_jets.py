"""Jet diagnostics (warp_csph.jets), the tin_jets / shaped_charge scenes' physics helpers, and the
apps/tin_jets.py pipeline at tiny size (run, recorder into the VTKHDF field data, renders, JSON)."""

import json
import math
import runpy
import sys

import numpy as np
import pytest

from warp_csph import jets
from warp_csph.materials import load_material


def test_impedance_match_and_free_surface_velocity():
    tin = {"rho0": 7287.0, "c0": 2590.0, "s": 1.49}
    st = jets.impedance_match(tin, tin, 2000.0)
    assert st["up"] == pytest.approx(1000.0) and st["p"] == pytest.approx(7287.0 * 4080.0 * 1000.0)
    cu = {"rho0": 8930.0, "c0": 3940.0, "s": 1.489}
    hard = jets.impedance_match(cu, tin, 2000.0)  # a stiffer flyer drives a faster, stronger shock
    assert 1000.0 < hard["up"] < 2000.0 and hard["up"] + hard["up_flyer"] == pytest.approx(2000.0)
    # pressures match across the impact plane
    assert hard["p"] == pytest.approx(cu["rho0"] * (cu["c0"] + cu["s"] * hard["up_flyer"]) * hard["up_flyer"])
    fs = jets.free_surface_velocity(load_material("tin"), 1000.0)
    # the release isentrope adds a little to 2 up (shock heating): 1-3 % at 30 GPa
    assert 1.005 < fs["ratio_2up"] < 1.03 and fs["rho_released"] < 7287.0
    weak = jets.free_surface_velocity(load_material("tin"), 50.0)
    assert weak["ratio_2up"] == pytest.approx(1.0, abs=1e-3)  # acoustic limit: u_fs = 2 up


def test_sample_finds_spike_bubble_and_mass():
    """A synthetic inverted surface: columns at the trough stand higher (spike) than at the crest."""
    lam, n = 1.0, 40
    dx = lam / n
    g = jets.JetGeometry(dim=2, wavelength=lam, n_waves=1, a0=0.05, target=slice(None), dx=dx, rho0=1.0,
                         t_breakout=0.0, u_fs=0.0)
    xs = (np.arange(n) + 0.5) * dx
    tops = -0.3 * np.cos(2 * np.pi * xs)  # inverted: high at x = 1/2
    pts = np.array([[x, -k * dx + t] for x, t in zip(xs, tops) for k in range(10)])
    m = np.full(len(pts), dx * dx)
    s = jets.sample(g, pts, m, t=1.0)
    # surface = outermost centres + dx / 2
    assert s["spike_y"] == pytest.approx(0.3 * np.cos(np.pi * dx) + 0.5 * dx)
    assert s["bubble_y"] == pytest.approx(-0.3 * np.cos(np.pi * dx) + 0.5 * dx) and s["amplitude"] > 0.29
    above = pts[:, 1] > s["bubble_y"]
    assert s["m_above_bubble"] == pytest.approx(m[above].sum() / lam)
    assert jets.linear_spike_velocity(2 * np.pi, 0.05, 2.0) == pytest.approx(2 * np.pi * 0.1)


def test_egg_crate_geometry():
    g = jets.JetGeometry(dim=3, wavelength=2.0, n_waves=1, a0=0.1, target=slice(None), dx=0.1, rho0=1.0,
                         t_breakout=0.0, u_fs=1.0)
    assert np.allclose(g.phase(np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0]])), [1.0, -1.0, 1.0])
    assert g.area == pytest.approx(4.0)


def test_shaped_charge_bmpt():
    from warp_csph.scenes import shaped_charge as sc

    est = sc.bmpt(1000.0, math.radians(30.0))
    assert est["v_jet"] == pytest.approx(1000.0 / math.tan(math.radians(15.0)))
    assert est["jet_fraction"] == pytest.approx(math.sin(math.radians(15.0)) ** 2)
    p = sc.ShapedChargeParams(n_thick=2, arm=0.008)
    s = sc.build(p)
    names = [ps.material for ps in s.particles]
    assert names == ["liner", "products", "casing"]
    with pytest.raises(ValueError, match="half_angle"):
        sc.ShapedChargeParams(half_angle=90.0)


def test_muscl_shaped_charge_products_keep_their_internal_energy():
    """MUSCL's vacuum switch (passes.contact): the tiny shaped charge under MUSCL and the leapfrog runs to its end
    time. Before the switch a detonation-product particle, its neighbours separating from it at 4–8x its sound
    speed, lost internal energy at ~8x its p dV rate through the reconstructed P* and went negative at step 264
    of 264 (docs/verification.md, "Jets"). Its end state: every product particle keeps e > 0, and the total
    energy is conserved to the scheme's round-off (the switch is symmetric in the pair)."""
    from warp_csph import Simulation, SolverConfig, scenes

    entry = scenes.get("shaped_charge")
    p = entry.params(n_thick=2, arm=0.008)
    sim = Simulation(entry.build(p), SolverConfig(scheme="muscl", integrator="leapfrog"), device="cpu")
    sim.run()
    assert sim.t >= sim.scene.end_time * (1.0 - 1e-12)
    v, E, mat = sim.field("v"), sim.field("E"), sim.field("mat")
    e = E - 0.5 * np.sum(v * v, axis=1)
    products = mat == [m.eos for m in sim.model.materials].index("ideal")
    assert products.sum() > 100 and e[products].min() > 0.0
    assert abs(sim.conservation()["drift"]["energy"]) < 1e-10


def test_tin_jets_params_refused():
    from warp_csph.scenes import tin_jets as tj

    for bad in ({"ka0": 3.0}, {"n_lambda": 4}, {"strength": "glass"}, {"p_min": 1e9}, {"dim": 1}, {"ka0": 1.9}):
        with pytest.raises(ValueError):
            tj.TinJetsParams(**bad)
    p = tj.TinJetsParams(strength="elastoplastic")
    assert p.tin().is_solid and p.tin().yield_stress == pytest.approx(2e8)
    assert not tj.TinJetsParams().tin().is_solid


def test_verify_cases_registered():
    from warp_csph import verify

    names = verify.cases()
    for ka0 in ("025", "1"):
        assert f"tin_jets_ka{ka0}" in names


def test_app_tiny(tmp_path, monkeypatch):
    """apps/tin_jets.py at tiny size: jets form (the spike outruns the bubble), mass is conserved, the
    recorder's numbers are in the HDF5 frames' field data and in results.json, renders are written."""
    from warp_csph.io_vtkhdf import VTKHDFReader

    argv = ["--schemes", "csph", "--ka0", "1.0", "--n-lambda", "12", "--travel", "0.8", "--frames", "2",
            "--hdf5", "--shaped-charge", "--n-thick", "2", "--samples", "3", "--out", str(tmp_path)]
    monkeypatch.setattr(sys, "argv", ["apps/tin_jets.py", *argv])
    with pytest.raises(SystemExit) as done:
        runpy.run_path("apps/tin_jets.py", run_name="__main__")
    assert done.value.code == 0
    data = json.loads((tmp_path / "results.json").read_text())
    tin, shaped = data["rows"]
    assert tin["status"] == "ok" and shaped["status"] == "ok"
    s = tin["summary"]
    assert s["inverted"] and s["spike_y"] > s["bubble_y"] and s["v_spike"] > s["v_bubble"]
    assert 0.0 < s["spike_over_linear"] < 2.0 and s["m_above_bubble"] > 0.0
    assert abs(tin["flat_reference"]["u_fs"] / tin["flat_reference"]["u_fs_isentrope"] - 1.0) < 0.05
    with VTKHDFReader(tmp_path / "tin_csph_ka1.vtkhdf") as r:
        fd = r.field_data_series()
        for key in jets.FRAME_KEYS:
            assert key in fd and np.all(np.isfinite(fd[key]))
        assert abs(fd["drift_mass"]).max() < 1e-12
        assert fd["jet_amplitude"][-1] > 0.0 > fd["jet_amplitude"][0]
    assert shaped["compare"]["v_tip"] > 0.0
    for png in ("tin_csph_ka1.png", "history.png", "shaped_charge_csph.png"):
        assert (tmp_path / png).stat().st_size > 5000
