"""Conservation in a closed periodic box (method.md §3): the pair terms of M3–M5 are antisymmetric, so
mass is exact, momentum conserved to round-off and total energy to round-off plus time-step error
(Heun conserves each stage's sums exactly, so what remains is round-off accumulated over the steps)."""

import numpy as np
import pytest

from warp_csph import Simulation, SolverConfig, scenes


def _box(dim, precision, steps, **kw):
    entry = scenes.get("periodic_box")
    p = entry.params(dim=dim, n={1: 32, 2: 12}[dim], amplitude=0.2, **kw)
    sim = Simulation(entry.build(p), SolverConfig(precision=precision), device="cpu")
    before = sim.totals()
    sim.run(steps=steps)
    return sim, before, sim.totals()


@pytest.mark.parametrize("precision, energy_tol", [("f64", 1e-12), ("f32", 1e-5)])
@pytest.mark.parametrize("dim", [1, 2])
def test_closed_box_conserves_mass_momentum_energy(dim, precision, energy_tol):
    # Given a periodic box with random density, pressure and velocity (sound-speed scale 0.1 c)
    # When it runs 1000 steps
    sim, before, after = _box(dim, precision, 1000)
    # Then mass is exact (masses never change), momentum stays at round-off of the momentum scale
    # (sum m |v|; measured ~100 eps after 1000 steps, bound 1000 eps) and energy drifts less than the bound
    assert after["mass"] == before["mass"]
    m = sim.state.m.numpy().astype(np.float64)
    scale = float(np.sum(m * np.linalg.norm(sim.state.v.numpy(), axis=1)))
    eps = np.finfo(np.float32 if precision == "f32" else np.float64).eps
    assert np.all(np.abs(after["momentum"] - before["momentum"]) < 1000 * eps * scale)
    drift = abs(after["energy"] - before["energy"]) / abs(before["energy"])
    assert drift < energy_tol, drift
    assert sim.step_count == 1000


def test_closed_box_3d_liquid_conserves():
    # Given a 3D periodic box of Tait water (a second EOS family), 200 steps
    entry = scenes.get("periodic_box")
    p = entry.params(dim=3, n=8, dx=1e-3, material="water", rho=1000.0, p=1e5, amplitude=0.002)
    sim = Simulation(entry.build(p), SolverConfig(precision="f64"), device="cpu")
    before = sim.totals()
    sim.run(steps=200)
    after = sim.totals()
    # Then momentum and energy are conserved to round-off of their scales
    m = sim.state.m.numpy()
    scale = float(np.sum(m * np.linalg.norm(sim.state.v.numpy(), axis=1)))
    assert np.all(np.abs(after["momentum"] - before["momentum"]) < 1e-10 * scale)
    assert abs(after["energy"] - before["energy"]) < 1e-12 * abs(before["energy"]) + 1e-10 * float(np.sum(m * np.abs(sim.field("e"))))


def test_reordering_changes_only_round_off():
    # Given the same box run with and without physical reordering every 3 steps
    entry = scenes.get("periodic_box")
    p = entry.params(dim=2, n=12, amplitude=0.2)
    runs = []
    for every in (0, 3):
        sim = Simulation(entry.build(p), SolverConfig(precision="f64", reorder_every=every), device="cpu")
        sim.run(steps=30)
        runs.append(sim)
    # Then the fields, read back in original particle order, agree to round-off
    for name in ("x", "v", "rho", "p"):
        np.testing.assert_allclose(runs[0].field(name), runs[1].field(name), rtol=1e-11, atol=1e-11)
    assert not np.array_equal(runs[1].state.pid.numpy(), np.arange(runs[1].n_particles))


def test_isolated_particles_colliding_stay_finite():
    """Two gas particles with no neighbours (lagged kernel moment 0) meet head-on: the moment-corrected
    weight falls back to the plain one instead of dividing by zero; they bounce apart conserving momentum
    and total energy (a fragment re-collision in the jet scenes)."""
    import numpy as np

    from warp_csph.materials import ideal_gas
    from warp_csph.scene import Domain, ParticleSet, Scene
    from warp_csph.simulation import Simulation

    sc = Scene("two", 1, Domain(lo=(-1.0,), hi=(1.0,)), {"g": ideal_gas()}, end_time=0.3)
    sc.add(ParticleSet("g", x=np.array([-0.5, 0.5]), v=np.array([2.0, -2.0]), rho=1.0, m=0.01, p=1.0))
    sim = Simulation(sc, device="cpu")
    e0 = sim.totals()["energy"]
    sim.run()
    v = sim.field("v")[:, 0]
    assert np.all(np.isfinite(v)) and v[0] < 0.0 < v[1]  # they met and bounced
    assert abs(sim.totals()["energy"] - e0) < 1e-12 * e0 and abs(v.sum()) < 1e-12


@pytest.mark.parametrize("dim", [2, 3])
def test_normalised_continuity_is_exact_for_a_linear_shear_on_a_jittered_arrangement(dim):
    """M3 as written reads a shear on an irregular arrangement as a divergence (its first moment is not the
    identity); continuity='normalised' (L^-1 of M19) makes it exact for a linear velocity field. Interior
    particles only: the field is not periodic across the box's wrap."""
    from warp_csph import bench

    n = 16 if dim == 2 else 10
    scene = bench.case_scene(dim, n, "water", amplitude=0.0, u0=0.0, jitter=0.15)
    shear = 100.0  # dU_y/dx [1/s]
    rates = {}
    for continuity in ("contact", "normalised"):
        sim = Simulation(scene, SolverConfig(continuity=continuity), device="cpu")
        x = sim.state.x.numpy().copy()
        v = np.zeros_like(x)
        centre, half = x[:, 0].mean(), 0.5 * n * 1.0e-3
        v[:, 1] = shear * (x[:, 0] - centre)
        sim.state.v.assign(v)
        sim.solver.rhs(sim.state)
        sim.solver.rhs(sim.state)  # the lagged kernel moment of the first evaluation is the arrangement's now
        inner = np.abs(x[:, 0] - centre) < half - 4.0e-3  # 4 dx: two supports from the wrap
        rates[continuity] = np.abs(sim.solver.drho.numpy()[inner] / sim.state.rho.numpy()[inner]).max() / shear
        assert inner.sum() >= n ** (dim - 1)
    # Then the contact form compresses by a fraction of the shear per unit time, the normalised one by round-off
    assert rates["contact"] > 1e-3, rates
    assert rates["normalised"] < 1e-10, rates
