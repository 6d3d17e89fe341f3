"""The scheme-viscosity correction (M18) next to bodies under MUSCL (features.first_order_near_bodies).

A MUSCL fluid particle with a body particle within its support gets a zero velocity gradient (the stability fix
of test_bodies.test_muscl_liquid_at_rest_around_a_curved_body_stays_quiet), so its side of every pair is first
order in velocity: M6 then dissipates with CSPH's half-jump on that side. The correction gives such a pair
k = (k_i + k_j) / 2, k_i = CSPH's calibrated k on a flagged side and MUSCL's on the other
(docs/verification.md, walls and bodies)."""

import numpy as np
import pytest

from warp_csph import geometry, scenes
from warp_csph.calibration import lookup_k
from warp_csph.config import SolverConfig
from warp_csph.materials import Material
from warp_csph.scene import Body, Domain, ParticleSet, Scene
from warp_csph.simulation import Simulation

BOX, RADIUS, DX, ALPHA = 0.014, 4e-3, 1e-3, 0.6


def _disk_scene(seed=3):
    """Glycerin-like liquid with a random velocity field (|v| ~ 1 cm/s) around a fixed no-slip disk in a
    periodic box, at a slightly non-uniform density (so Z and D differ between particles)."""
    water = Material(name="liquid", eos="tait", rho0=1000.0, c0=20.0, gamma=7.0, eta=0.05)
    x = geometry.lattice((0.0, 0.0), (BOX, BOX), DX)
    x = x[np.hypot(x[:, 0] - BOX / 2, x[:, 1] - BOX / 2) > RADIUS]
    rng = np.random.default_rng(seed)
    v = 0.01 * rng.standard_normal((len(x), 2))
    rho = 1000.0 * (1.0 + 0.002 * rng.standard_normal(len(x)))
    sc = Scene("disk", 2, Domain(lo=(0.0, 0.0), hi=(BOX, BOX), periodic=(True, True)), {"liquid": water})
    sc.add(ParticleSet("liquid", x=x, v=v, rho=rho, m=1000.0 * DX * DX, p=0.0))
    xc, nc, dc = geometry.cylinder((BOX / 2, BOX / 2), RADIUS, DX)
    return sc.add_body(Body("disk", "liquid", xc, nc, dc, rho=1000.0, m=1000.0 * DX * DX))


def _dv(zeta, **config):
    sim = Simulation(_disk_scene(), SolverConfig(scheme="muscl", zeta=zeta, alpha=ALPHA, **config), device="cpu")
    sim.solver.rhs(sim.state)
    st = sim.state
    fields = {k: getattr(st, k).numpy().astype(np.float64) for k in ("x", "v", "rho", "m", "c", "D")}
    fields["body"] = st.body.numpy()
    return sim, sim.solver.dv.numpy().astype(np.float64), fields


def _cubic_g(q, h):
    """-dW/dr of the 2D cubic spline [1/m^3] (sph_kernel.cubic_dshape, sigma = 10 / (7 pi))."""
    d = np.where(q < 1.0, -3.0 * q + 2.25 * q * q, np.where(q < 2.0, -0.75 * (2.0 - q) ** 2, 0.0))
    return -(10.0 / (7.0 * np.pi)) * d / h**3


def _correction_by_hand(f, k_fluid, k_first, pair_k, gain=1.0):
    """-Σ_j (2 V_j G_ij / ((ell_i + ell_j) / 2) / rho_i) tau_n(ij), the correction's acceleration of every fluid
    particle, written out from method.md (M1, M8–M10 in the consistent form divided by ``gain``, M18) with numpy:
    minimum-image pairs within 2 h_ij, the kernel moment ell over all neighbours (bodies included, as MUSCL's
    gradient pass), eta_n = k Z D per side with Z = rho c, the harmonic mean of the two sides (0 where k is),
    fluid-fluid pairs only."""
    x, v, rho, m, c, D, body = (f[k] for k in ("x", "v", "rho", "m", "c", "D", "body"))
    dx = x[None, :, :] - x[:, None, :]
    dx[..., :2] -= BOX * np.round(dx[..., :2] / BOX)
    r = np.linalg.norm(dx, axis=2)
    h = ALPHA * (D[:, None] + D[None, :])
    inside = (r > 0.0) & (r < 2.0 * h)
    g = np.where(inside, _cubic_g(np.where(inside, r, 0.0) / h, h), 0.0)
    vol = m / rho
    ell = np.sum(vol[None, :] * g * r, axis=1) / 2.0
    fluid = body < 0
    flagged = fluid & np.any(inside & (body[None, :] >= 0), axis=1)
    k_side = np.where(flagged, k_first, k_fluid)
    k_p = pair_k(k_side[:, None], k_side[None, :])
    zd = rho * c * D
    eta_i, eta_j = k_p * zd[:, None], k_p * zd[None, :]
    eta_bar = np.divide(2.0 * eta_i * eta_j, eta_i + eta_j, out=np.zeros_like(eta_i), where=eta_i + eta_j > 0.0)
    e = np.divide(dx, r[..., None], out=np.zeros_like(dx), where=r[..., None] > 0.0)
    du = v[None, :, :] - v[:, None, :]
    trac = (eta_bar / np.where(inside, r, 1.0) / gain)[..., None] * (5.0 / 6.0 * du + (4.0 / 6.0) * np.sum(du * e, axis=2)[..., None] * e)
    w = 2.0 * vol[None, :] * g * 2.0 / (ell[:, None] + ell[None, :]) / rho[:, None]
    use = inside & fluid[:, None] & fluid[None, :]
    acc = -np.sum(np.where(use[..., None], w[..., None] * trac, 0.0), axis=1)
    return acc[fluid], flagged


def test_near_body_pairs_take_the_mean_of_the_sides_first_order_k():
    """The correction's acceleration dv(zeta = 1) - dv(zeta = 0) of every fluid particle around a disk equals the
    numpy pair sum with k = (k_i + k_j) / 2 to round-off (1e-9 of its largest value: the same float64 terms
    summed in another order), and the flagged particles (a body particle within 2 h) are the ring of fluid
    next to the disk. The uniform MUSCL k (the code before) is far off (>= 30 % of the largest value here),
    so the comparison tells the two apart."""
    sim1, dv1, f = _dv(1.0)
    _, dv0, f0 = _dv(0.0)
    np.testing.assert_array_equal(f["x"], f0["x"])
    fluid = f["body"] < 0
    measured = (dv1 - dv0)[fluid]
    k_fluid, k_first = sim1.solver.k_num, sim1.solver.k_first
    assert k_fluid == pytest.approx(lookup_k("muscl", "cubic", ALPHA, 2, True))
    assert k_first == pytest.approx(lookup_k("csph", "cubic", ALPHA, 2, True)) and k_first > 20 * k_fluid
    expected, flagged = _correction_by_hand(f, k_fluid, k_first, lambda a, b: 0.5 * (a + b), sim1.solver.visc_norm)
    scale = np.abs(expected).max()
    assert scale > 0.0
    np.testing.assert_allclose(measured, expected, rtol=0.0, atol=1e-9 * scale)
    # the flags: every fluid particle within ~1.9 DX of the surface, none beyond 2.5 DX
    dist = np.hypot(f["x"][:, 0] - BOX / 2, f["x"][:, 1] - BOX / 2) - RADIUS
    assert np.all(flagged[fluid & (dist < 1.8 * DX)]) and not np.any(flagged[fluid & (dist > 2.5 * DX)])
    assert 0 < np.count_nonzero(flagged) < np.count_nonzero(fluid) / 2
    uniform, _ = _correction_by_hand(f, k_fluid, k_fluid, lambda a, b: 0.5 * (a + b), sim1.solver.visc_norm)
    assert np.abs(measured - uniform).max() > 0.3 * scale


@pytest.mark.parametrize("floor", [0.05, 0.0])
def test_floor_k_removes_only_the_floor_share_in_the_bulk(floor):
    """muscl_k='floor': the same pair sum with MUSCL's side k = muscl_floor x CSPH's k (0 without a floor: only the
    near-body pairs are corrected), the flagged side still CSPH's k; the table k's MUSCL part (0.0043, whose pairs
    would differ by > 1e-3 of the largest value) is left out, and a given eta_num_k is ignored."""
    sim1, dv1, f = _dv(1.0, muscl_k="floor", muscl_floor=floor, eta_num_k=0.5)
    _, dv0, _ = _dv(0.0, muscl_floor=floor)
    k_csph = lookup_k("csph", "cubic", ALPHA, 2, True)
    assert sim1.solver.k_num == pytest.approx(floor * k_csph) and sim1.solver.k_first == pytest.approx(k_csph)
    expected, _ = _correction_by_hand(f, floor * k_csph, k_csph, lambda a, b: 0.5 * (a + b), sim1.solver.visc_norm)
    scale = np.abs(expected).max()
    np.testing.assert_allclose((dv1 - dv0)[f["body"] < 0], expected, rtol=0.0, atol=1e-9 * scale)
    table, _ = _correction_by_hand(f, lookup_k("muscl", "cubic", ALPHA, 2, True) + floor * k_csph, k_csph,
                                   lambda a, b: 0.5 * (a + b), sim1.solver.visc_norm)
    assert np.abs(table - expected).max() > 1e-3 * scale


def test_steady_poiseuille_with_muscl_and_the_correction_at_a_raised_sound_speed():
    """Steady Poiseuille flow (t = 0.8 H^2 / nu), MUSCL, zeta = 1, 20 across the gap, c0 = 13.6 m/s (CSPH's
    nominal k Z D = eta there): eta_eff = rho g H^2 / (12 u_mean) against the exact eta. The default viscous pair
    is divided by its lattice gain, so eta_eff / eta is 1 plus what the correction leaves near the walls: held to
    within 3 % (measured 1.016, 2026-12-23; with the consistent pair, shear gain 0.966, 0.984 = 0.966 x 1.019; with
    MUSCL's k in the near-wall pairs, the code before: 1.197, MUSCL's first-order wall layer unremoved)."""
    entry = scenes.get("channel_flow")
    p = entry.params(ny=20, mode="poiseuille", c0=13.6, t_visc=0.8)
    sim = Simulation(entry.build(p), SolverConfig(scheme="muscl", zeta=1.0), device="cpu")
    sim.run()
    fluid = sim.field("body") < 0
    eta_eff = p.rho * p.g * p.gap**2 / (12.0 * float(np.mean(sim.field("u")[fluid])))
    assert abs(eta_eff / p.eta - 1.0) < 0.03
