"""Elastic and elastoplastic media: stress storage, Jaumann rate (M14), radial return (M2), elastic
contacts (M11–M13), the normalised velocity gradient (M19–M20), conservation, and the aluminium scenes."""

import numpy as np
import pytest
import warp as wp

from warp_csph import scenes
from warp_csph.config import SolverConfig
from warp_csph.features import Features
from warp_csph.materials import Material, load_material
from warp_csph.passes import make_passes
from warp_csph.riemann import riemann_acoustic, riemann_elastic, riemann_transverse
from warp_csph.scene import Domain, ParticleSet, Scene
from warp_csph.simulation import Simulation
from warp_csph.stress import N_COMPONENTS, full_tensor

vec3d = wp.types.vector(3, wp.float64)
AL = load_material("aluminium")
G = AL.shear_g


def _full(s, dim):
    """Full tensors from stored components: stress.full_tensor (numpy; the Warp to_mat is what is tested)."""
    assert s.shape[1] == N_COMPONENTS[dim]
    return full_tensor(s)


def _stage(dim, s0, grad_u, dt, material=AL):
    """One stress_predict launch (Euler stage + radial return) on n particles; returns S1 [n, ncomp]."""
    k = make_passes(Features(dim=dim, eos_families={material.family}, elastic=True))
    n = len(s0)
    table = wp.array(material.row()[None, :], dtype=wp.float64, device="cpu")
    mat = wp.zeros(n, dtype=wp.int32, device="cpu")
    S = wp.array(s0, dtype=k.svec, device="cpu")
    S0 = wp.zeros_like(S)
    gu = wp.array(grad_u, dtype=k.mat33, device="cpu")
    dt_dev = wp.array([dt], dtype=wp.float64, device="cpu")  # dt and the step's halt flag live on the device
    ctrl = wp.zeros(4, dtype=wp.int32, device="cpu")
    wp.launch(k.stress_predict, n, [dt_dev, ctrl, table, mat, gu, S, S0], device="cpu")
    assert np.array_equal(S0.numpy(), s0)
    return S.numpy()


@pytest.mark.parametrize("dim", [1, 2, 3])
def test_jaumann_rate_matches_numpy(dim):
    """dS = dt [2G dev(eps_dot) + Omega S + S Omega^T], stored components only (M14)."""
    rng = np.random.default_rng(dim)
    n = 5
    s0 = rng.normal(size=(n, N_COMPONENTS[dim])) * 1e7
    if dim == 3:
        s0[:, 2] = -(s0[:, 0] + s0[:, 1])  # a deviator: trace-free
    gu = np.zeros((n, 3, 3))
    gu[:, :dim, :dim] = rng.normal(size=(n, dim, dim)) * 10.0
    dt = 1e-7
    s1 = _stage(dim, s0, gu, dt, load_material("aluminium", yield_stress=None))
    full = _full(s0, dim)
    eps = 0.5 * (gu + gu.transpose(0, 2, 1))
    om = 0.5 * (gu - gu.transpose(0, 2, 1))
    dev = eps - np.trace(eps, axis1=1, axis2=2)[:, None, None] * np.eye(3) / 3.0
    expect = full + dt * (2 * G * dev + om @ full + full @ om.transpose(0, 2, 1))
    np.testing.assert_allclose(_full(s1, dim), expect, rtol=0, atol=1e-9 * np.abs(expect).max())
    assert np.abs(np.trace(expect, axis1=1, axis2=2)).max() < 1e-6  # the update keeps S trace-free


@pytest.mark.parametrize("dim", [1, 2, 3])
def test_kept_stress_rate_matches_numpy(dim):
    """passes.stress_rate (the leapfrog's kept dS/dt after a stand-alone evaluation): 2G dev(eps_dot) + Omega S +
    S Omega^T (M14) in the stored components, trace-free in the full tensor."""
    k = make_passes(Features(dim=dim, eos_families={AL.family}, elastic=True))
    rng = np.random.default_rng(10 + dim)
    n = 5
    s0 = rng.normal(size=(n, N_COMPONENTS[dim])) * 1e7
    if dim == 3:
        s0[:, 2] = -(s0[:, 0] + s0[:, 1])
    gu = np.zeros((n, 3, 3))
    gu[:, :dim, :dim] = rng.normal(size=(n, dim, dim)) * 10.0
    table = wp.array(AL.row()[None, :], dtype=wp.float64, device="cpu")
    dS = wp.zeros(n, dtype=k.svec, device="cpu")
    wp.launch(k.stress_rate, n, [table, wp.zeros(n, dtype=wp.int32, device="cpu"), wp.array(gu, dtype=k.mat33, device="cpu"),
                                 wp.array(s0, dtype=k.svec, device="cpu"), dS], device="cpu")
    full = _full(s0, dim)
    eps = 0.5 * (gu + gu.transpose(0, 2, 1))
    om = 0.5 * (gu - gu.transpose(0, 2, 1))
    dev = eps - np.trace(eps, axis1=1, axis2=2)[:, None, None] * np.eye(3) / 3.0
    expect = 2 * G * dev + om @ full + full @ om.transpose(0, 2, 1)
    np.testing.assert_allclose(_full(dS.numpy(), dim), expect, rtol=0, atol=1e-9 * np.abs(expect).max())


@pytest.mark.parametrize("dim", [2, 3])
def test_rigid_rotation_rotates_stress_without_growing_it(dim):
    """A pure spin (antisymmetric grad_u) leaves S:S unchanged to O(dt^2) and turns S like R S R^T."""
    w = 30.0
    gu = np.zeros((1, 3, 3))
    gu[0, 0, 1], gu[0, 1, 0] = -w, w
    s0 = np.zeros((1, N_COMPONENTS[dim]))
    s0[0, 0], s0[0, 1] = 2e8, -1e8  # S_xx, S_yy
    dt = 1e-6
    s1 = _full(_stage(dim, s0, gu, dt, load_material("aluminium", yield_stress=None)), dim)[0]
    full0 = _full(s0, dim)[0]
    rot = np.array([[np.cos(w * dt), -np.sin(w * dt), 0], [np.sin(w * dt), np.cos(w * dt), 0], [0, 0, 1]])
    exact = rot @ full0 @ rot.T
    scale = np.abs(full0).max()
    assert np.abs(s1 - exact).max() < 2 * (w * dt) ** 2 * scale  # first-order stage: O(dt^2) error
    # S:S grows only by the second-order term dt^2 |Omega S - S Omega|^2: the first-order term S:(Omega S - S Omega) is 0
    om = gu[0]
    comm = om @ full0 - full0 @ om
    growth = np.sum(s1 * s1) - np.sum(full0 * full0)
    assert abs(growth - dt**2 * np.sum(comm * comm)) < 1e-12 * np.sum(full0 * full0)


@pytest.mark.parametrize("dim", [1, 2, 3])
def test_radial_return_lands_on_the_yield_surface(dim):
    """M2 with the square root: sqrt(1.5 S:S) = Y0 after the return, direction unchanged."""
    rng = np.random.default_rng(7)
    s0 = rng.choice([-1.0, 1.0], size=(4, N_COMPONENTS[dim])) * rng.uniform(1e9, 2e9, (4, N_COMPONENTS[dim]))  # >> Y0
    if dim == 3:
        s0[:, 2] = -(s0[:, 0] + s0[:, 1])
    s1 = _stage(dim, s0, np.zeros((4, 3, 3)), 0.0)
    full0, full1 = _full(s0, dim), _full(s1, dim)
    vm = np.sqrt(1.5 * np.einsum("nij,nij->n", full1, full1))
    np.testing.assert_allclose(vm, AL.yield_stress, rtol=1e-12)
    vm0 = np.sqrt(1.5 * np.einsum("nij,nij->n", full0, full0))
    np.testing.assert_allclose(full1, (AL.yield_stress / vm0)[:, None, None] * full0, rtol=1e-12, atol=1e-3)
    inside = s0 * 1e-3  # well inside: untouched
    np.testing.assert_array_equal(_stage(dim, inside, np.zeros((4, 3, 3)), 0.0), inside)


@wp.kernel
def _riemann_kernel(a: wp.array(dtype=wp.float64, ndim=2), t: wp.array(dtype=vec3d, ndim=2),
                    out: wp.array(dtype=wp.float64, ndim=2), tout: wp.array(dtype=vec3d, ndim=2)):
    i = wp.tid()
    s_star, u_star = riemann_elastic(a[i, 0], a[i, 1], a[i, 2], a[i, 3], a[i, 4], a[i, 5])
    p_star, u_ac = riemann_acoustic(-a[i, 0], a[i, 1], a[i, 2], -a[i, 3], a[i, 4], a[i, 5])
    out[i, 0] = s_star
    out[i, 1] = u_star
    out[i, 2] = p_star
    out[i, 3] = u_ac
    t_star, ut_star = riemann_transverse(t[i, 0], t[i, 1], a[i, 2], t[i, 2], t[i, 3], a[i, 5])
    tout[i, 0] = t_star
    tout[i, 1] = ut_star


def test_elastic_contacts_satisfy_the_characteristic_relations():
    """M11–M13: sigma* - sigma_l = Z_l (u* - u_l) and sigma_r - sigma* = Z_r (u* - u_r) (the jump
    conditions of the two acoustic waves), for the normal pair and both transverse components; with
    sigma = -p the normal contact is M6–M7 (a fluid sees the same contact)."""
    rng = np.random.default_rng(3)
    n = 64
    a = np.stack([rng.normal(size=n) * 1e9, rng.normal(size=n) * 100, rng.uniform(1e6, 2e7, n),
                  rng.normal(size=n) * 1e9, rng.normal(size=n) * 100, rng.uniform(1e6, 2e7, n)], 1)
    t = rng.normal(size=(n, 4, 3)) * np.array([1e9, 100, 1e9, 100])[None, :, None]
    out = wp.zeros((n, 4), dtype=wp.float64, device="cpu")
    tout = wp.zeros((n, 2), dtype=vec3d, device="cpu")
    wp.launch(_riemann_kernel, n, [wp.array(a, dtype=wp.float64, device="cpu"), wp.array(t, dtype=vec3d, device="cpu"), out, tout],
              device="cpu")
    o, to = out.numpy(), tout.numpy()
    sl, ul, zl, sr, ur, zr = a.T
    np.testing.assert_allclose(o[:, 0] - sl, zl * (o[:, 1] - ul), rtol=1e-9, atol=1e-3)
    np.testing.assert_allclose(sr - o[:, 0], zr * (o[:, 1] - ur), rtol=1e-9, atol=1e-3)
    np.testing.assert_allclose(o[:, 0], -o[:, 2], rtol=1e-15)
    np.testing.assert_allclose(o[:, 1], o[:, 3], rtol=1e-15)
    tstar, ustar = to[:, 0], to[:, 1]
    np.testing.assert_allclose(tstar - t[:, 0], zl[:, None] * (ustar - t[:, 1]), rtol=1e-9, atol=1e-3)
    np.testing.assert_allclose(t[:, 2] - tstar, zr[:, None] * (ustar - t[:, 3]), rtol=1e-9, atol=1e-3)


def _linear_field_gradient(dim, normalise, seed=0):
    """grad_u of the contact pass (M20) for U = B x on a jittered block with free surfaces all round;
    returns (computed, B, interior mask). p and rho uniform, so U* is the pair mean exactly (CSPH)."""
    rng = np.random.default_rng(seed)
    n = {2: 12, 3: 6}[dim]
    dx = 1e-3
    k = (np.arange(n) + 0.5) * dx
    x = np.stack(np.meshgrid(*([k] * dim), indexing="ij"), -1).reshape(-1, dim)
    x = x + rng.uniform(-0.25, 0.25, x.shape) * dx
    b = rng.normal(size=(dim, dim)) * 10.0  # rotation plus shear plus stretch [1/s]
    v = x @ b.T
    mat = load_material("aluminium", yield_stress=None)
    lo, hi = (0.0,) * dim, (n * dx,) * dim
    scene = Scene("linear_field", dim, Domain(lo=lo, hi=hi), {"al": mat})
    scene.add(ParticleSet("al", x=x, v=v, rho=mat.rho0, m=mat.rho0 * dx**dim, p=1e5))
    sim = Simulation(scene, SolverConfig(scheme="csph", strain_normalisation=normalise, moment_correction=False),
                     device="cpu")
    sim.solver.rhs(sim.state)
    gu = sim.solver.grad_u.numpy()[np.argsort(sim.state.pid.numpy())][:, :dim, :dim]
    edge = np.min(np.minimum(x, n * dx - x), axis=1)
    return gu, b, edge > 2.5 * dx


@pytest.mark.parametrize("dim", [2, 3])
def test_normalised_velocity_gradient_is_exact_for_a_linear_field(dim):
    """M19–M20 with L^{-1}: exact (to round-off) for U = B x on a disordered set, at the free surface
    too; without it the error is of order one at the surface and clearly non-zero inside."""
    gu, b, interior = _linear_field_gradient(dim, True)
    assert np.abs(gu - b).max() < 1e-9 * np.abs(b).max()
    raw, _, _ = _linear_field_gradient(dim, False)
    err = np.abs(raw - b).max(axis=(1, 2)) / np.abs(b).max()
    assert err[~interior].max() > 0.2
    assert err[interior].max() > 1e-3


def _closed_box(dim, scheme, shuffle=False, **config):
    rng = np.random.default_rng(11)
    n = {1: 40, 2: 12}[dim]
    dx = 1e-3
    k = (np.arange(n) + 0.5) * dx
    x = np.stack(np.meshgrid(*([k] * dim), indexing="ij"), -1).reshape(-1, dim)
    v = rng.normal(size=x.shape) * 20.0
    rho = AL.rho0 * (1 + 1e-3 * rng.normal(size=len(x)))
    if shuffle:  # storage order unlike cell order: reordering then permutes for real
        order = rng.permutation(len(x))
        x, v, rho = x[order], v[order], rho[order]
    scene = Scene("box", dim, Domain(lo=(0.0,) * dim, hi=(n * dx,) * dim, periodic=(True,) * dim), {"al": AL})
    scene.add(ParticleSet("al", x=x, v=v, rho=rho, m=rho * dx**dim, e=0.0))
    return Simulation(scene, SolverConfig(scheme=scheme, precision="f64", **config), device="cpu")


@pytest.mark.parametrize("dim,scheme", [(1, "csph"), (2, "muscl")])
def test_elastoplastic_box_conserves_momentum_and_energy(dim, scheme):
    """Pair terms stay antisymmetric with the elastic contacts (§3): momentum and total energy to
    round-off over 200 steps of a randomly stirred periodic aluminium box that yields."""
    sim = _closed_box(dim, scheme)
    t0 = sim.totals()
    sim.run(steps=200)
    t1 = sim.totals()
    m_scale = t0["mass"] * 20.0
    assert np.abs(t1["momentum"] - t0["momentum"]).max() < 1e-12 * m_scale
    assert abs(t1["energy"] - t0["energy"]) < 1e-11 * abs(t0["energy"])
    assert sim.field("von_mises").max() <= AL.yield_stress * (1 + 1e-12)
    assert sim.field("von_mises").max() > 0.1 * AL.yield_stress  # the stress really took part


def test_leapfrog_box_conserves_and_keeps_its_stress_rate_through_batches_and_reordering():
    """The stirred box under the leapfrog (S kicked with the kept Jaumann rate, closed by the trapezoid and the
    radial return), stored in shuffled order: momentum and total energy to round-off over 40 steps, von Mises
    never above the yield stress, and the kept stress rate survives batch ends and reordering: one batch of 40
    with reordering every 5 steps, batches of 7, and no reordering at all agree to round-off (reordering
    changes the summation order only)."""
    def run(check_every, reorder_every):
        sim = _closed_box(2, "muscl", shuffle=True, integrator="leapfrog", reorder_every=reorder_every)
        t0 = sim.totals()
        sim.solver.step_many(sim.state, 40, check_every=check_every)
        return sim, t0

    one, t0 = run(40, 5)
    t1 = one.totals()
    assert np.abs(t1["momentum"] - t0["momentum"]).max() < 1e-12 * t0["mass"] * 20.0
    assert abs(t1["energy"] - t0["energy"]) < 1e-11 * abs(t0["energy"])
    vm = one.field("von_mises")
    assert vm.max() <= AL.yield_stress * (1 + 1e-12) and vm.max() > 0.1 * AL.yield_stress
    s1 = one.state.S.numpy()[np.argsort(one.state.pid.numpy())]
    for other, _ in (run(7, 5), run(40, 0)):
        s2 = other.state.S.numpy()[np.argsort(other.state.pid.numpy())]
        np.testing.assert_allclose(s2, s1, rtol=0, atol=1e-9 * np.abs(s1).max())


def test_fluid_pair_in_elastic_code_is_the_fluid_contact():
    """A water column next to (but out of reach of) an aluminium block: the elastic build gives the
    water the same motion as the fluid-only build (M11–M12 reduce to M6–M7, G = 0 carries no shear)."""
    water = load_material("water")
    dx = 1e-3
    x = (np.arange(60) + 0.5) * dx
    p = np.where(x < 0.03, 2e5, 1e5)

    def run(with_solid):
        mats = {"water": water} | ({"al": AL} if with_solid else {})
        scene = Scene("mix", 1, Domain(lo=(-0.2,), hi=(0.2,)), mats)
        scene.add(ParticleSet("water", x=x, rho=water.rho0, m=water.rho0 * dx, p=p))
        if with_solid:
            scene.add(ParticleSet("al", x=-0.1 + (np.arange(10) + 0.5) * dx, rho=AL.rho0, m=AL.rho0 * dx, e=0.0))
        sim = Simulation(scene, SolverConfig(precision="f64", reorder_every=0), device="cpu")
        assert sim.model.features.elastic == with_solid
        sim.run(steps=50)
        return sim.field("v")[:60, 0], sim.field("rho")[:60]

    v0, r0 = run(False)
    v1, r1 = run(True)
    np.testing.assert_allclose(v1, v0, rtol=0, atol=1e-10 * np.abs(v0).max())
    np.testing.assert_allclose(r1, r0, rtol=1e-13)


def test_gas_scene_allocates_no_stress():
    sim = Simulation(scenes.get("shock_tube").build(scenes.get("shock_tube").params(n=40)), device="cpu")
    assert sim.state.S is None and "S" not in sim.state.array_names()
    assert not sim.model.features.elastic
    assert sim.solver.S0.shape == (1,) and sim.solver.grad_u.shape == (1,)
    with pytest.raises(ValueError, match="von_mises"):
        sim.field("von_mises")


def test_piston_converges_to_exact_with_muscl():
    """ExactPack ep_piston (exact_elastoplastic): MUSCL at 100 and 200 particles per slab. The plateau is
    within 0.5 % and the front speeds within 2 % already at 100 (the issue's 1 %/2 % are met from 200 on,
    docs/verification.md); the sigma_xx L1 error falls by at least 1.4x per doubling (measured 1.6x)."""
    entry = scenes.get("elastic_piston")
    errs = []
    for n in (100, 200):
        p = entry.params(n=n)
        sim = Simulation(entry.build(p), SolverConfig(scheme="muscl"), device="cpu")
        sim.run()
        errs.append(entry.errors(sim, p))
    e100, e200 = errs
    assert abs(e100["plateau_err"]) < 5e-3
    assert abs(e100["elastic_speed_err"]) < 0.02 and abs(e100["plastic_speed_err"]) < 0.02
    assert abs(e200["elastic_speed_err"]) < 0.01 and abs(e200["plastic_speed_err"]) < 0.01
    assert e200["sigma_xx_L1"] < e100["sigma_xx_L1"] / 1.4


def test_sound_pulse_muscl_loses_less_than_csph():
    """Longitudinal pulse at C^l: the phase error is small for both (< 1e-3 of the travel) and MUSCL's
    amplitude loss is at least 3x below CSPH's at 200 particles (measured 0.052 vs 0.274)."""
    entry = scenes.get("elastic_pulse")
    p = entry.params(n=200)
    out = {}
    for scheme in ("csph", "muscl"):
        sim = Simulation(entry.build(p), SolverConfig(scheme=scheme), device="cpu")
        sim.run()
        out[scheme] = entry.errors(sim, p)
    for e in out.values():
        assert abs(e["phase_err"]) < 1e-3
    assert 0.0 < out["muscl"]["amplitude_loss"] < out["csph"]["amplitude_loss"] / 3.0


@pytest.mark.parametrize("kwargs,field", [({"shear_modulus": -1.0}, "shear_modulus"), ({"poisson": 0.5}, "poisson"),
                                          ({"poisson": -1.2}, "poisson"), ({"shear_modulus": 1e9, "yield_stress": -1.0}, "yield_stress"),
                                          ({"yield_stress": 1e8}, "yield_stress"), ({"poisson": float("nan")}, "poisson")])
def test_bad_strength_constants_are_refused(kwargs, field):
    with pytest.raises(ValueError, match=field):
        Material(name="bad", eos="mie_gruneisen", rho0=2790.0, c0=5330.0, s=1.34, gruneisen=2.0, **kwargs)


def test_poisson_ratio_gives_the_shear_modulus():
    """G = 3K(1 - 2 nu)/(2(1 + nu)) with K = rho0 c0^2: nu = 1/3 gives G = 3K/8."""
    m = Material(name="m", eos="mie_gruneisen", rho0=2790.0, c0=5330.0, s=1.34, gruneisen=2.0, poisson=1.0 / 3.0)
    assert m.shear_g == pytest.approx(3.0 * 2790.0 * 5330.0**2 / 8.0, rel=1e-12)


def test_verify_elastic_cases_apply_their_config_and_plot_profiles(tmp_path):
    """The verify suite runs the elastic cases with their solver overrides and plots sigma_xx vs exact."""
    from dataclasses import replace

    from warp_csph import verify

    rows = verify.run_suite(["elastic_piston"], ["muscl"], "cpu", resolutions=[40], report=tmp_path, log=lambda s: None)
    assert rows[0]["status"] == "ok" and rows[0]["errors"]["sigma_xx_L1"] > 0
    assert (tmp_path / "elastic_piston_profile.png").stat().st_size > 1000
    assert "_el_linv" in rows[0]["features"]
    case = replace(verify.cases()["rotating_cylinder_nonorm"], params={"turns": 0.002})
    rot = verify.run_case(case, "muscl", 5, "cpu")
    assert rot["config"] == {"strain_normalisation": False} and "_linv" not in rot["features"]


def test_shear_pulse_prefers_the_shear_impedance():
    """A v_y pulse travels at C^t = sqrt(G/rho) (phase error < 1 %) and the transverse contact with
    rho C^t damps it less than rho C^l (measured at 100 particles: see docs/verification.md)."""
    entry = scenes.get("elastic_pulse")
    p = entry.params(n=100, mode="shear", travel=0.2)
    loss = {}
    for zt in ("shear", "longitudinal"):
        sim = Simulation(entry.build(p), SolverConfig(scheme="muscl", transverse_impedance=zt), device="cpu")
        sim.run()
        e = entry.errors(sim, p)
        assert abs(e["phase_err"]) < 0.01
        loss[zt] = e["amplitude_loss"]
    assert 0.0 < loss["shear"] < loss["longitudinal"]


def test_solid_frames_carry_stress_fields(tmp_path):
    """VTKHDF frames of a solid hold S, von Mises and sigma_xx (ParaView colours by them)."""
    import h5py

    entry = scenes.get("rotating_cylinder")
    p = entry.params(n_radius=5, turns=0.005)
    sim = Simulation(entry.build(p), SolverConfig(scheme="muscl"), device="cpu")
    sim.open_output(tmp_path / "rot.vtkhdf")
    sim.run(output_interval=p.turns * 2 * np.pi / p.omega0 / 2)
    sim.close_output()
    with h5py.File(tmp_path / "rot.vtkhdf") as f:
        pd = f["VTKHDF/PointData"]
        assert {"S", "von_mises", "sigma_xx"} <= set(pd)
        n = sim.n_particles
        np.testing.assert_allclose(pd["von_mises"][-n:], sim.field("von_mises"), rtol=1e-6)


def test_singular_moment_matrix_falls_back_to_the_plain_sum():
    """Particles on a line in 2D have a rank-1 L (M19): the normalised gradient falls back to the
    unnormalised one instead of dividing by zero."""
    x = np.array([[0.0, 0.0], [1e-3, 0.0], [2e-3, 0.0]])
    v = np.array([[0.0, 0.0], [1.0, 2.0], [2.0, 4.0]])

    def grad(norm):
        scene = Scene("line", 2, Domain(lo=(-0.01, -0.01), hi=(0.01, 0.01)), {"al": AL})
        scene.add(ParticleSet("al", x=x, v=v, rho=AL.rho0, m=AL.rho0 * 1e-6, e=0.0))
        sim = Simulation(scene, SolverConfig(strain_normalisation=norm), device="cpu")
        sim.solver.rhs(sim.state)
        return sim.solver.grad_u.numpy()

    g = grad(True)
    assert np.all(np.isfinite(g)) and np.abs(g).max() > 0.0
    np.testing.assert_array_equal(g, grad(False))
