"""CSPH's scheme viscosity against the particle arrangement (issue 6, docs/verification.md "k against the
particle arrangement"): the shear_layer scene's 'diagonal' / 'hex' / jittered starts, and the Stokes-layer
measurement on the lattice turned 45 degrees against its exact linear theory."""

import numpy as np
import pytest

from warp_csph import calibration, scenes
from warp_csph.scenes.shear_layer import positions


@pytest.mark.parametrize("arrangement,jitter", [("square", 0.0), ("diagonal", 0.0), ("hex", 0.0), ("square", 0.3)])
def test_arrangements_fill_the_box_at_one_particle_per_D2(arrangement, jitter):
    p = scenes.get("shear_layer").params(nx=20, ny=8, D=1.0, arrangement=arrangement, jitter=jitter, seed=3)
    x, H, area = positions(p)
    lo, hi = p.x_range
    assert abs(area - 1.0) < 1e-12  # the number density 1 / D^2 of the square lattice
    assert abs(len(x) * area - (hi - lo) * H) < 1e-9 * (hi - lo) * H  # the periodic box is filled exactly
    assert H >= p.ny * p.D and x[:, 0].min() >= lo and x[:, 0].max() < hi and 0 <= x[:, 1].min() and x[:, 1].max() < H
    d = np.abs(x[:, None, :] - x[None, :, :])
    d = np.minimum(d, np.array([hi - lo, H]) - d)
    r = np.hypot(d[..., 0], d[..., 1]) + np.eye(len(x)) * 1e9
    if jitter == 0.0:  # nearest neighbour: D (square, diagonal), sqrt(2 / sqrt 3) D (hex), to the <= 1 % stretch
        want = np.sqrt(2.0 / np.sqrt(3.0)) if arrangement == "hex" else 1.0
        assert np.allclose(r.min(axis=1), want, rtol=0.015)
    else:
        assert r.min() > 1.0 - 2 * np.sqrt(2) * jitter


def test_bad_arrangement_is_refused():
    entry = scenes.get("shear_layer")
    with pytest.raises(ValueError, match="arrangement"):
        entry.params(arrangement="glass")
    with pytest.raises(ValueError, match="jitter"):
        entry.params(jitter=0.7)
    with pytest.raises(ValueError, match="seed"):
        entry.params(seed=-1)


def test_csph_k_on_the_turned_lattice_matches_linear_theory():
    """Stokes' first problem on the lattice turned 45 degrees against the shear, physical viscosity off
    (lead, D = 4 nm, smooth start delta = 8 D, ~180 steps): eta_num / (Z D) against
    ``lattice_prediction(angle=45)`` = 0.1755, 20 % above the axis-aligned lattice's 0.1463 (the Riemann
    dissipation acts on the normal velocity jump, so nearest neighbours along the gradient of an aligned
    lattice add nothing). Measured 0.17528 (0.1 % off). Tolerance 1 %: the theory's long-wave limit is
    0.3 % above k at this layer width, the staggered columns are stretched by 1 % to fill the box, and the
    aligned lattice meets its prediction to 0.1 % (docs/verification.md)."""
    run = calibration.layer_run("lead_liquid", 4e-9, 8.0, "csph", 0.6, eta=0.0, arrangement="diagonal")
    k = run["eta_eff"] / (run["Z"] * run["D"])
    theory = calibration.lattice_prediction(0.6, angle=45.0)["k"]
    aligned = calibration.lattice_prediction(0.6)["k"]
    assert theory > 1.15 * aligned
    assert abs(k / theory - 1.0) < 0.01, (k, theory)
    assert run["eta_err"] / run["eta_eff"] < 1e-3


def _arrangement_k(gamma: float, n: int = 16):
    """k_local of ``SolverConfig(csph_k='arrangement')`` on an n x n periodic square lattice (D = 1 um, liquid
    lead, consistent viscous pair) sheared by y -> y + gamma x (gamma n a whole number of rows, so the box stays
    periodic), under the simple shear U_y = 1e3 x [m/s] (its jump at the periodic wrap is more than a kernel
    support away from the columns 4 ... n - 5 that the test reads): there the L^-1-normalised velocity gradient is
    exactly G[y, x], so the planes of largest shear are x and y. Returns (k_local, column index)."""
    from warp_csph import Domain, ParticleSet, Scene, Simulation, SolverConfig, load_material

    i, j = (q.ravel().astype(float) for q in np.meshgrid(np.arange(n), np.arange(n), indexing="ij"))
    x = np.stack([i + 0.5, np.mod(j + 0.5 + gamma * i, n)], axis=1) * 1e-6
    v = np.stack([np.zeros(n * n), 1e3 * x[:, 0]], axis=1)
    lead = load_material("lead_liquid")
    scene = Scene("sheared_lattice", 2, Domain(lo=(0.0, 0.0), hi=(n * 1e-6, n * 1e-6), periodic=(True, True)),
                  {"lead": lead}).add(ParticleSet("lead", x=x, v=v, rho=lead.rho0, m=lead.rho0 * 1e-12, p=0.0))
    sim = Simulation(scene, SolverConfig(zeta=1.0, csph_k="arrangement", viscous_form="consistent"), device="cpu")
    sim.solver.rhs(sim.state)
    return sim.solver.k_local.numpy()[np.argsort(sim.state.pid.numpy())], i


def _strained_lattice_k(gamma: float) -> float:
    """The same ratio summed in numpy over one particle's neighbours in the infinite sheared lattice (cubic
    spline, h = 2 alpha D, alpha 0.6) for the mode n = x, t = y and the consistent pair: ``lattice_prediction``'s
    long-wave sums over the sheared offsets."""
    from warp_csph.calibration import _dshape_np
    from warp_csph.sph_kernel import _SIGMA
    from warp_csph.viscosity import viscous_coefficients

    a, b = viscous_coefficients("consistent", 2)
    i, j = (q.ravel().astype(float) for q in np.meshgrid(np.arange(-6, 7), np.arange(-6, 7), indexing="ij"))
    x, y = i, j + gamma * i
    r = np.hypot(x, y)
    sel = (r > 0) & (r < 2.4)
    x, y, r = x[sel], y[sel], r[sel]
    w = -_SIGMA["cubic"][1] * _dshape_np("cubic", r / 1.2)
    ey2 = (y / r) ** 2
    return 0.5 * np.sum(w * ey2 * x * x) / np.sum(w / r * (a + b * ey2) * x * x)


def test_arrangement_k_is_the_lattice_theory_on_the_lattice_and_follows_its_shear():
    """On the unstrained lattice every particle's k is ``lattice_prediction``'s k / g (0.15131 at alpha 0.6, the
    table's CSPH k) to round-off; on the lattice sheared by 0.25 it is the same sums over the sheared neighbours
    (an independent numpy sum, to round-off), 3.9 % higher: what the flow's strain does to M6's dissipation
    (docs/verification.md: the table's k then leaves ~2.4x paraffin's viscosity at D = 1 um)."""
    k0, col = _arrangement_k(0.0)
    inner = (col >= 4) & (col <= 11)
    want0 = calibration.lattice_prediction(0.6, form="consistent")["k_correction"]
    assert want0 == pytest.approx(0.15131, abs=5e-5)
    assert np.allclose(k0[inner], want0, rtol=1e-9)
    k1, _ = _arrangement_k(0.25)
    want1 = _strained_lattice_k(0.25)
    assert _strained_lattice_k(0.0) == pytest.approx(want0, rel=1e-12)
    assert np.allclose(k1[inner], want1, rtol=1e-9)
    assert 1.035 < want1 / want0 < 1.045


def _lattice_k_np(n_vec, t_vec) -> float:
    """The arrangement k's ratio summed in numpy over one particle's neighbours in the infinite square (simple cubic)
    lattice for the shear mode velocity along t varying along n (cubic spline, h = 2 alpha D, alpha 0.6, the
    consistent pair): an independent calculation of what the pass should give on the lattice for any axes."""
    from warp_csph.calibration import _dshape_np
    from warp_csph.sph_kernel import _SIGMA
    from warp_csph.viscosity import viscous_coefficients

    dim = len(n_vec)
    a, b = viscous_coefficients("consistent", dim)
    off = np.stack([q.ravel() for q in np.meshgrid(*[np.arange(-3, 4)] * dim, indexing="ij")], axis=1).astype(float)
    r = np.linalg.norm(off, axis=1)
    sel = (r > 0) & (r < 2.4)
    off, r = off[sel], r[sel]
    w = -_SIGMA["cubic"][dim - 1] * _dshape_np("cubic", r / 1.2)
    rn, et2 = off @ np.asarray(n_vec), (off @ np.asarray(t_vec) / r) ** 2
    return 0.5 * np.sum(w * et2 * rn * rn) / np.sum(w / r * (a + b * et2) * rn * rn)


@pytest.mark.parametrize("dim", [2, 3])
def test_arrangement_k_for_a_shear_oblique_to_the_lattice_is_its_lattice_sum(dim):
    """On a periodic 16^2 / 12^3 lattice (D = 1 um, lead) under the oblique simple shear v = 1e3 (x . n) t (n, t
    unit, normal, along no lattice axis) every particle two kernel supports from the field's jumps at the wraps
    gets the lattice sum of ``_lattice_k_np`` for that n, t to round-off: the pass finds the axes from the
    L^-1-normalised gradient (exact for a linear field) and contracts the fourth moments with them (in Voigt form,
    whose off-diagonal terms only an oblique mode uses). On the axes (n = x, t = y) it is lattice_prediction's k / g."""
    from warp_csph import Domain, ParticleSet, Scene, Simulation, SolverConfig, load_material

    n_side = 16 if dim == 2 else 12
    if dim == 2:
        n_vec, t_vec = np.array([np.cos(0.5), np.sin(0.5)]), np.array([-np.sin(0.5), np.cos(0.5)])
    else:
        n_vec = np.array([1.0, 2.0, 3.0]) / np.sqrt(14.0)
        t_vec = np.cross(n_vec, [0.0, 0.0, 1.0])
        t_vec /= np.linalg.norm(t_vec)
    idx = np.stack([q.ravel() for q in np.meshgrid(*[np.arange(n_side)] * dim, indexing="ij")], axis=1).astype(float)
    x = (idx + 0.5) * 1e-6
    v = 1e3 * (x @ n_vec)[:, None] * t_vec[None, :]
    lead = load_material("lead_liquid")
    scene = Scene("oblique_shear", dim, Domain(lo=(0.0,) * dim, hi=(n_side * 1e-6,) * dim, periodic=(True,) * dim),
                  {"lead": lead}).add(ParticleSet("lead", x=x, v=v, rho=lead.rho0, m=lead.rho0 * 1e-6 ** dim, p=0.0))
    sim = Simulation(scene, SolverConfig(zeta=1.0, csph_k="arrangement", viscous_form="consistent"), device="cpu")
    sim.solver.rhs(sim.state)
    k_local = sim.solver.k_local.numpy()[np.argsort(sim.state.pid.numpy())]
    inner = np.all((idx >= 3) & (idx <= n_side - 4), axis=1)
    want = _lattice_k_np(n_vec, t_vec)
    assert np.allclose(k_local[inner], want, rtol=1e-9), (k_local[inner].min(), k_local[inner].max(), want)
    on_axes = _lattice_k_np(np.eye(dim)[0], np.eye(dim)[1])
    assert on_axes == pytest.approx(calibration.lattice_prediction(0.6, form="consistent", dim=dim)["k_correction"],
                                    rel=1e-9)
    assert abs(want / on_axes - 1.0) > 0.01  # the oblique mode is not the axis-aligned one


def test_arrangement_k_is_csph_or_reconstructed_muscl_only_and_compiled_only_with_the_correction():
    from warp_csph import SolverConfig
    from warp_csph.features import Features

    with pytest.raises(ValueError, match="csph_k"):
        SolverConfig(csph_k="lattice")
    assert not Features(dim=2, viscous=True, arrangement_k=True).arrangement_k  # no correction: nothing to pick k for
    assert not Features(dim=2, scheme="muscl", viscous=True, correction=True, arrangement_k=True).arrangement_k
    # MUSCL takes it with its reconstruction-weighted pairs (muscl_k='arrangement')
    assert Features(dim=2, scheme="muscl", viscous=True, correction=True, reconstructed_k=True,
                    arrangement_k=True).arrangement_k
    assert Features(dim=2, viscous=True, correction=True, arrangement_k=True).key.endswith("_ak")
