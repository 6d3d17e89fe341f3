"""Bad input is refused with an error that names the field and the value; a run that goes non-finite
stops with step, time and particle and keeps the frames written so far."""

import numpy as np
import pytest

from warp_csph import Domain, Material, NonFiniteError, ParticleSet, Scene, Simulation, SolverConfig, ideal_gas, scenes
from warp_csph.io_vtkhdf import VTKHDFReader


def _tube(**kw):
    entry = scenes.get("shock_tube")
    return entry.build(entry.params(**{"n": 50, **kw}))


def _scene(**particle_kw):
    args = dict(x=np.linspace(0.05, 0.95, 10), rho=1.0, m=0.1, p=1.0)
    args.update(particle_kw)
    s = Scene("manual", 1, Domain(lo=(0.0,), hi=(1.0,), periodic=(True,)), {"gas": ideal_gas(1.4)})
    return s.add(ParticleSet("gas", **args))


@pytest.mark.parametrize("field, value", [("rho_l", -1.0), ("rho_r", 0.0), ("p_l", -0.5), ("gamma", 1.0),
                                          ("gamma", 0.9), ("n", 3), ("t_end", 0.0), ("x0", 2.0), ("rho_l", float("nan")),
                                          ("setup", "random")])
def test_shock_tube_parameters_are_validated(field, value):
    # the message names the field and shows the value
    with pytest.raises(ValueError, match=rf"shock_tube\.{field} .*{value!r}"):
        _tube(**{field: value})


@pytest.mark.parametrize("field, value, message", [
    ("rho", -2.0, r"\.rho must be > 0, got -2\.0 at particle 0"),
    ("rho", 0.0, r"\.rho must be > 0, got 0\.0"),
    ("m", 0.0, r"\.m must be > 0, got 0\.0"),
    ("p", -1.0, r"p must be >= .* Pa for material 'gas' \(ideal\), got -1\.0"),
    ("p", np.array([1.0] * 9 + [np.inf]), r"\.p must be finite, got \[inf\] at particle 9"),
    ("v", np.array([0.0] * 4 + [np.nan] + [0.0] * 5), r"\.v must be finite, got \[nan, 0\.0, 0\.0\] at particle 4"),
])
def test_particle_values_are_validated(field, value, message):
    with pytest.raises(ValueError, match=message):
        Simulation(_scene(**{field: value}), device="cpu")


def test_unknown_material_and_missing_pressure():
    s = Scene("manual", 1, Domain(lo=(0.0,), hi=(1.0,), periodic=(True,)), {"gas": ideal_gas()})
    s.add(ParticleSet("steel", x=[0.5], rho=1.0, m=1.0, p=1.0))
    with pytest.raises(ValueError, match="unknown material 'steel'"):
        Simulation(s, device="cpu")
    with pytest.raises(ValueError, match="exactly one of p"):
        Simulation(_scene(p=None), device="cpu")


def test_material_and_solver_options_are_validated():
    with pytest.raises(ValueError, match="gamma must be > 1, got 1.0"):
        Material("g", "ideal", gamma=1.0)
    with pytest.raises(ValueError, match="eos must be one of"):
        Material("g", "van_der_waals")
    with pytest.raises(ValueError, match="cfl must be in"):
        SolverConfig(cfl=0.0)
    with pytest.raises(ValueError, match="alpha must be in"):
        SolverConfig(alpha=5.0)
    with pytest.raises(ValueError, match="precision must be one of"):
        SolverConfig(precision="f16")
    with pytest.raises(ValueError, match="dt_max must be > 0"):
        SolverConfig(dt_max=-1.0)


def test_unknown_scene_and_parameter():
    with pytest.raises(ValueError, match="unknown scene 'dam'"):
        scenes.get("dam")
    entry = scenes.get("shock_tube")
    with pytest.raises(ValueError, match="unknown parameter 'rho_left'"):
        scenes.parse_overrides(entry.params, ["rho_left=1"])
    with pytest.raises(ValueError, match="parameter 'n' expects int, got 'many'"):
        scenes.parse_overrides(entry.params, ["n=many"])


def test_impossible_run_requests():
    sim = Simulation(_tube(), device="cpu")
    with pytest.raises(ValueError, match="t_end must be finite"):
        sim.run(t_end=float("nan"))
    with pytest.raises(ValueError, match="steps must be an integer >= 0, got -3"):
        sim.run(steps=-3)
    with pytest.raises(ValueError, match="output_interval must be > 0"):
        sim.run(t_end=0.1, output_interval=0.0)


def _assert_frames_kept(out, err, at_least: int):
    """The output file was closed with at least ``at_least`` frames, none after the failure, the last finite."""
    with VTKHDFReader(out) as r:
        assert r.n_steps >= at_least and r.times[-1] <= err.time
        assert np.all(np.isfinite(r.frame(r.n_steps - 1)[1]["rho"]))


def test_non_finite_run_stops_with_step_time_particle_and_keeps_frames(tmp_path):
    # Given a shock tube writing a frame every 10 steps' worth of time, and a particle poisoned at step 25
    entry = scenes.get("shock_tube")
    params = entry.params(n=50)
    sim = Simulation(entry.build(params), device="cpu")
    out = tmp_path / "run.vtkhdf"
    sim.open_output(out)
    victim = 30

    def poison(s):
        if s.step_count == 25:
            E = s.state.E.numpy()
            E[np.argmax(s.state.pid.numpy() == victim)] = np.nan
            s.state.E.assign(E)

    # When it runs
    with pytest.raises(NonFiniteError) as info:
        sim.run(t_end=params.t_end, output_interval=params.t_end / 50, callback=poison)
    # Then the error names the step after the poisoning, its time, and a particle at or next to the victim
    err = info.value
    assert err.step == 26 and err.time == pytest.approx(sim.t)
    assert abs(err.particle - victim) <= 3
    assert f"step 26" in str(err) and f"particle {err.particle}" in str(err)
    # and the output file was closed with every frame written before the failure
    _assert_frames_kept(out, err, 2)


def _runaway(escape):
    """A gas slab at rest in [0.4, 0.6] of a non-periodic 1D box [0, 1] and one lone particle at 0.9 flying
    out at 10 m/s (no neighbours: ballistic, it passes x = 1 + escape at t = (0.1 + escape) / 10 s)."""
    x = np.append(np.linspace(0.405, 0.595, 20), 0.9)
    v = np.append(np.zeros(20), 10.0)
    s = Scene("runaway", 1, Domain(lo=(0.0,), hi=(1.0,), escape=escape), {"gas": ideal_gas(1.4)})
    return s.add(ParticleSet("gas", x=x, v=v, rho=1.0, m=0.01, p=1.0))


def test_particle_leaving_the_domain_stops_the_run_and_keeps_frames_and_checkpoint(tmp_path):
    from warp_csph import DomainExitError
    from warp_csph.checkpoint import load_checkpoint

    sim = Simulation(_runaway(0.5), device="cpu")
    out = tmp_path / "run.vtkhdf"
    sim.open_output(out)
    with pytest.raises(DomainExitError) as info:
        sim.run(t_end=0.1, output_interval=0.01, checkpoint_every=1000, checkpoint_path=tmp_path / "ck.h5")
    err = info.value
    # the lone particle (id 20) is named, past x = 1.5 within one step of t = 0.06 s
    assert err.particle == 20 and "particle 20 left the domain" in str(err)
    assert err.time == pytest.approx(0.06, abs=0.002) and f"step {err.step}" in str(err)
    assert "domain.escape = 0.5" in str(err)
    # every frame up to the failure is readable, the last good state is a restart file (x <= 1.5)
    _assert_frames_kept(out, err, 6)
    assert err.checkpoint is not None
    ck = load_checkpoint(err.checkpoint, device="cpu", scene=_runaway(0.5))  # not a registered scene
    assert ck.field("x")[:, 0].max() <= 1.5 and ck.step_count == err.step - 1


def _accelerating(speed_limit):
    """The runaway box's gas slab, cold (p = 1e-8: sound speed 1.2e-4 m/s), and the lone particle at 0.6 moving at
    0.4 m/s, all under a uniform acceleration of 1 m/s^2 along +x: the lone particle (no neighbours) has
    |v| = 0.4 + t exactly, the slab ~t; a speed limit of 0.5 m/s is passed by the lone particle at t = 0.1 s."""
    x = np.append(np.linspace(0.205, 0.395, 20), 0.6)
    v = np.append(np.zeros(20), 0.4)
    s = Scene("accelerating", 1, Domain(lo=(0.0,), hi=(1.0,)), {"gas": ideal_gas(1.4)}, gravity=(1.0, 0.0, 0.0),
              speed_limit=speed_limit)
    return s.add(ParticleSet("gas", x=x, v=v, rho=1.0, m=0.01, p=1e-8))


@pytest.mark.parametrize("integrator", ["heun", "leapfrog"])
def test_particle_faster_than_the_speed_limit_stops_the_run_and_keeps_frames(tmp_path, integrator):
    from warp_csph import RunawayError

    sim = Simulation(_accelerating(0.5), SolverConfig(integrator=integrator), device="cpu")
    out = tmp_path / "run.vtkhdf"
    sim.open_output(out)
    with pytest.raises(RunawayError) as info:
        sim.run(t_end=0.2, output_interval=0.01)
    err = info.value
    # the lone particle (id 20) is named within one step of t = 0.1 s (the steps are ~1e-3 s: CFL on D = 0.01 m)
    assert err.particle == 20 and "particle 20 moved at" in str(err)
    assert err.time == pytest.approx(0.1, abs=0.003) and f"step {err.step}" in str(err)
    assert "speed_limit = 0.5 m/s" in str(err)
    _assert_frames_kept(out, err, 10)


def test_speed_limit_is_validated_and_inf_lifts_the_guard():
    for bad in (0.0, -1.0, float("nan")):
        with pytest.raises(ValueError, match=r"speed_limit must be > 0 m/s .*" + repr(bad).replace(".", r"\.")):
            Simulation(_accelerating(bad), device="cpu")
    sim = Simulation(_accelerating(float("inf")), device="cpu")
    sim.run(t_end=0.2)
    # uniform acceleration is integrated exactly by Heun: v = 0.4 + 0.2 m/s; gravity's work goes into the kinetic
    # part of E, so the lone particle's internal energy E - v^2 / 2 stays p / ((gamma - 1) rho) = 2.5e-8 J/kg
    assert sim.field("v")[20, 0] == pytest.approx(0.6, rel=1e-9)
    assert sim.field("E")[20] - 0.5 * 0.6 ** 2 == pytest.approx(2.5e-8, abs=1e-14)


def test_domain_escape_is_validated_and_inf_lifts_the_guard():
    with pytest.raises(ValueError, match=r"domain\.escape must be >= 0 .*-1\.0"):
        Domain(lo=(0.0,), hi=(1.0,), escape=-1.0)
    with pytest.raises(ValueError, match=r"domain\.escape must be >= 0 .*nan"):
        Domain(lo=(0.0,), hi=(1.0,), escape=float("nan"))
    sim = Simulation(_runaway(float("inf")), device="cpu")
    sim.run(t_end=0.1)
    assert sim.field("x")[:, 0].max() == pytest.approx(1.9, rel=1e-9)


def _numeric_parameters():
    """(scene, field, bad value) for every numeric parameter of every registered scene: NaN for floats, -7
    for integers (no count, resolution, dimension or seed can be negative)."""
    import dataclasses

    cases = []
    for name in scenes.names():
        base = scenes.get(name).params()
        for f in dataclasses.fields(base):
            v = getattr(base, f.name)
            if isinstance(v, bool) or not isinstance(v, int | float):
                continue
            cases.append((name, f.name, float("nan") if isinstance(v, float) else -7))
    return cases


@pytest.mark.parametrize("scene, field, value", _numeric_parameters())
def test_every_scene_parameter_refuses_a_bad_value_by_name(scene, field, value):
    with pytest.raises(ValueError) as info:
        scenes.get(scene).params(**{field: value})
    assert field in str(info.value) and repr(value) in str(info.value)


def test_smallest_channel_period_runs_and_one_column_less_is_refused():
    """A periodic axis must hold 3 kernel supports (3 x 2.4 dx at alpha 0.6 = 7.2 dx): channel_flow's
    nx >= 8 is checked by name when the parameters are made (nx = 6 used to pass that check and fail
    later in the neighbour grid with a box length instead of a parameter), and nx = 8 runs."""
    entry = scenes.get("channel_flow")
    with pytest.raises(ValueError, match="channel_flow.nx must be an integer >= 8"):
        entry.params(nx=7)
    sim = Simulation(entry.build(entry.params(nx=8, ny=6, t_visc=0.01)), device="cpu")
    sim.run(steps=2)
    assert sim.step_count == 2


@pytest.mark.parametrize("integrator, fast", [("heun", False), ("heun", True), ("leapfrog", True)])
def test_particle_outgrowing_a_periodic_box_stops_with_step_time_particle(tmp_path, integrator, fast):
    from warp_csph import ParticleSizeError

    # Given a periodic 1D gas of 10 particles (D = 0.1 m: supports 2.4 D_max, 3 of them fit the 1 m box) writing
    # frames, and one particle's density quartered after step 6 (its D x 4: 3 supports of it need 2.9 m)
    sim = Simulation(_scene(), SolverConfig(integrator=integrator), device="cpu")
    out = tmp_path / "run.vtkhdf"
    sim.open_output(out)
    victim = 4

    def thin(s):
        if s.step_count == 6:
            rho = s.state.rho.numpy()
            rho[np.argmax(s.state.pid.numpy() == victim)] *= 0.25
            s.state.rho.assign(rho)

    # When it runs
    with pytest.raises(ParticleSizeError) as info:
        sim.run(t_end=1.0, output_interval=0.05, callback=thin, fast=fast)
    # Then the error (a NonFiniteError) names the next step, its time and the particle, not the grid's ValueError
    err = info.value
    assert isinstance(err, NonFiniteError)
    assert err.step == 7 and err.particle == victim and err.time == pytest.approx(sim.t)
    assert f"particle {victim}'s size D = " in str(err) and "step 7 could not be taken" in str(err)
    assert "periodic axis 0: box length" in str(err)  # the cause, from the grid
    # and the frames written before it are kept and finite
    _assert_frames_kept(out, err, 1)


def test_particles_too_large_for_a_periodic_box_at_the_start_are_bad_input():
    # Given particles whose supports do not fit the periodic box at the start / Then the grid's ValueError, as before
    with pytest.raises(ValueError, match=r"periodic axis 0: box length .* must be at least 3 kernel supports"):
        Simulation(_scene(m=0.5), device="cpu").run(steps=1)


def test_runaway_speed_is_the_factor_times_the_scale_and_no_guard_without_one():
    from warp_csph.scene import RUNAWAY_SPEED_FACTOR, runaway_speed

    assert runaway_speed(4.4e-3) == pytest.approx(RUNAWAY_SPEED_FACTOR * 4.4e-3, rel=1e-15)
    assert runaway_speed(-2.0) == RUNAWAY_SPEED_FACTOR * 2.0  # a speed scale's sign is its direction
    assert runaway_speed(0.0) == float("inf")
    # the flow scenes guard with their own scale: the cylinder array's mean speed U
    p = scenes.get("cylinder_array").params(n=20)
    assert scenes.get("cylinder_array").build(p).speed_limit == pytest.approx(RUNAWAY_SPEED_FACTOR * p.u_target)
