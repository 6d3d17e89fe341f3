"""Viscous contact (M8–M10), the viscous step limit, Stokes' first problem and the correction (M18)."""

import numpy as np
import pytest
import warp as wp

from warp_csph import Simulation, SolverConfig, scenes
from warp_csph.calibration import measure_viscosity
from warp_csph.viscosity import viscous_contact


@wp.kernel
def _contact_kernel(eta: wp.array(dtype=wp.float64), rho: wp.array(dtype=wp.float64), v: wp.array(dtype=wp.vec3d),
                    e_r: wp.vec3d, r: wp.float64, a: wp.float64, b: wp.float64, out: wp.array(dtype=wp.vec3d)):
    t, u = viscous_contact(eta[0], eta[1], rho[0], rho[1], v[0], v[1], e_r, r, a, b)
    out[0] = t
    out[1] = u
    t2, u2 = viscous_contact(eta[1], eta[0], rho[1], rho[0], v[1], v[0], -e_r, r, a, b)
    out[2] = t2
    out[3] = u2


def _contact(eta, rho, v, e_r, r):
    out = wp.zeros(4, dtype=wp.vec3d)
    wp.launch(_contact_kernel, 1, [wp.array(eta, dtype=wp.float64), wp.array(rho, dtype=wp.float64),
                                   wp.array(np.array(v), dtype=wp.vec3d), wp.vec3d(*e_r), r, 1.0, 1.0 / 3.0, out])
    return out.numpy()


def test_viscous_contact_formulas_and_symmetry():
    # (a, b) = (1, 1/3) is M8–M9 as written
    e = np.array([0.6, 0.8, 0.0])
    v = [[0.1, -0.3, 0.2], [0.5, 0.4, -0.1]]
    eta, rho, r = [0.95, 2.7e-3], [1259.0, 10673.0], 1e-6
    t, u, t2, u2 = _contact(eta, rho, v, e, r)
    # M8–M10 written out in the pair frame, independently of viscosity.py
    q = np.sqrt((eta[0] / rho[0]) / (eta[1] / rho[1]))
    eta_bar = eta[0] * eta[1] * (1 + q) / (eta[0] + eta[1] * q)
    dv = np.array(v[1]) - np.array(v[0])
    s = np.cross([0, 0, 1.0], e)
    tau_rr = 4.0 / 3.0 * eta_bar * dv @ e / r
    tau_sr = eta_bar * dv @ s / r
    tau_tr = eta_bar * dv[2] / r
    np.testing.assert_allclose(t, tau_rr * e + tau_sr * s + tau_tr * np.array([0, 0, 1.0]), rtol=1e-12)
    np.testing.assert_allclose(u, (eta[0] * np.array(v[0]) + eta[1] * q * np.array(v[1])) / (eta[0] + eta[1] * q), rtol=1e-12)
    # seen from the other particle: the same contact velocity, the opposite traction (conservation)
    np.testing.assert_allclose(u2, u, rtol=1e-12)
    np.testing.assert_allclose(t2, -t, rtol=1e-12)
    # one material: eta_bar = eta; an inviscid partner transmits nothing
    t, _, _, _ = _contact([2.0, 2.0], [1.0, 1.0], v, e, 1.0)
    np.testing.assert_allclose(t, 2.0 * (dv + (dv @ e) / 3 * e), rtol=1e-12)
    t, u, _, _ = _contact([2.0, 0.0], [1.0, 1.0], v, e, 1.0)
    assert np.all(t == 0.0)
    np.testing.assert_allclose(u, 0.5 * (np.array(v[0]) + np.array(v[1])))


def test_viscous_two_material_box_conserves():
    # Given a 2D periodic shear layer of glycerin against lead with a random velocity perturbation
    entry = scenes.get("shear_layer")
    p = entry.params(material_left="glycerin", material_right="lead_liquid", D=1e-8, nx=24, ny=8, t_end=1e-12)
    sim = Simulation(entry.build(p), SolverConfig(zeta=0.5, eta_num_k=0.2), device="cpu")
    assert sim.model.features.viscous and sim.model.features.correction
    before = sim.totals()
    sim.run(steps=100)
    after = sim.totals()
    scale = float(np.sum(sim.field("m") * np.linalg.norm(sim.field("v"), axis=1)))
    # Then momentum and total energy are conserved to round-off
    assert np.all(np.abs(after["momentum"] - before["momentum"]) < 1e-12 * scale)
    assert abs(after["energy"] - before["energy"]) < 1e-12 * float(np.sum(sim.field("m") * sim.field("E").clip(min=0) + 1.0))


def test_stiff_glycerin_shear_layer_matches_erf():
    # Given glycerin at D = 12 nm: the viscous step limit 0.1 rho D^2 / eta is ~100x below the acoustic
    # 0.3 D / c, so the run picks its own small step; the scheme viscosity is ~1e-2 of the physical one
    entry = scenes.get("shear_layer")
    p = entry.params(material_left="glycerin", material_right="glycerin", D=1.2e-8, nx=64, ny=8, t_end=5e-12)
    sim_dt = Simulation(entry.build(p), SolverConfig(), device="cpu")
    acoustic = 0.3 * p.D / 1900.0
    assert sim_dt.solver.stable_dt(sim_dt.state) < 0.02 * acoustic
    r = measure_viscosity(p, SolverConfig(), "cpu")
    # Then it runs stable and the fitted viscosity is the physical one within 2 % (measured -0.4 %)
    assert r["sides"]["left"]["eta_eff"] == pytest.approx(0.95, rel=0.02)
    assert entry.errors(sim_dt.run(), p)["vy_L1"] < 0.02
    # and M8–M9 as written over-estimate the shear viscosity: by 1/(3 (d + 2)) = 8.3 % for isotropic
    # kernel moments (viscosity.py), measured +11.8 % on this square lattice
    method = measure_viscosity(p, SolverConfig(viscous_form="method"), "cpu")
    assert method["sides"]["left"]["eta_eff"] > 1.06 * r["sides"]["left"]["eta_eff"]


def test_muscl_scheme_viscosity_far_below_csph_and_correction():
    # Given liquid lead at D = 8 nm, physical viscosity off: only the Riemann solver diffuses the layer
    entry = scenes.get("shear_layer")
    p = entry.params(D=8e-9, nx=64, ny=8, t_end=2e-9, eta_left=0.0, eta_right=0.0)
    en = {s: measure_viscosity(p, SolverConfig(scheme=s), "cpu")["sides"]["left"]["eta_eff"] for s in ("csph", "muscl")}
    # Then MUSCL's scheme viscosity is at least 6x lower than CSPH's (the talk's result; measured ~20x)
    assert en["muscl"] * 6 < en["csph"]
    # and eta_num grows with Z D: k = eta_num / (rho c D) is of order 0.1 for CSPH (shared/references.md)
    k_csph = en["csph"] / (10673.0 * 1805.0 * 8e-9)
    assert 0.05 < k_csph < 0.5
