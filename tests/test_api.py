"""The scripted-run API: build, run to a time or a step count with callbacks, read fields, write output."""

import numpy as np
import pytest

from warp_csph import Domain, ParticleSet, Scene, Simulation, SolverConfig, ideal_gas, scenes
from warp_csph.io_vtkhdf import VTKHDFReader


def _uniform_scene(n=40):
    # a uniform gas at rest: every field must stay exactly as it is (momentum and pressure balance)
    dx = 1.0 / n
    s = Scene("uniform", 1, Domain(lo=(0.0,), hi=(1.0,), periodic=(True,)), {"gas": ideal_gas(1.4)}, end_time=0.1)
    return s.add(ParticleSet("gas", x=(np.arange(n) + 0.5) * dx, rho=1.0, m=dx, p=1.0))


def test_uniform_state_is_preserved_and_fields_are_si():
    sim = Simulation(_uniform_scene(), device="cpu")
    sim.run()
    assert sim.t == pytest.approx(0.1)
    np.testing.assert_allclose(sim.field("rho"), 1.0, rtol=1e-12)
    np.testing.assert_allclose(sim.field("p"), 1.0, rtol=1e-12)
    np.testing.assert_allclose(sim.field("v"), 0.0, atol=1e-12)
    # e = p / ((gamma - 1) rho), c = sqrt(gamma p / rho), D = m / rho in 1D
    np.testing.assert_allclose(sim.field("e"), 2.5, rtol=1e-12)
    np.testing.assert_allclose(sim.field("c"), np.sqrt(1.4), rtol=1e-12)
    np.testing.assert_allclose(sim.field("D"), 1.0 / 40, rtol=1e-12)


def test_run_by_steps_with_callback_every_k():
    entry = scenes.get("shock_tube")
    sim = Simulation(entry.build(entry.params(n=50)), device="cpu")
    seen = []
    sim.run(steps=20, callback=lambda s: seen.append((s.step_count, s.t)), every=5)
    assert [k for k, _ in seen] == [5, 10, 15, 20]
    assert all(t2 > t1 for (_, t1), (_, t2) in zip(seen, seen[1:]))
    sim.run(steps=3)
    assert sim.step_count == 23
    assert sim.mean_neighbors > 3.0


def test_output_frames_at_interval_and_fields(tmp_path):
    entry = scenes.get("shock_tube")
    p = entry.params(n=50, t_end=0.1)
    sim = Simulation(entry.build(p), SolverConfig(precision="f32"), device="cpu")
    sim.open_output(tmp_path / "run.vtkhdf")
    sim.run(output_interval=0.025)
    sim.close_output()
    with VTKHDFReader(tmp_path / "run.vtkhdf") as r:
        np.testing.assert_allclose(r.times, [0.0, 0.025, 0.05, 0.075, 0.1], rtol=1e-9)
        pts, fields = r.frame(4)
        assert pts.dtype == np.float32 and pts.shape == (sim.n_particles, 3)
        np.testing.assert_allclose(fields["rho"], sim.field("rho"), rtol=1e-6)
        assert r.attrs["config"]["precision"] == "f32"
        assert {"v", "rho", "p", "e", "c", "D", "m", "mat", "pid"} <= set(r.field_names)


def test_unknown_field_is_named():
    sim = Simulation(_uniform_scene(), device="cpu")
    with pytest.raises(ValueError, match="unknown field 'temperature'"):
        sim.field("temperature")
