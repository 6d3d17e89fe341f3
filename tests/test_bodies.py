"""Walls, rigid bodies and gravity (issue 6): no-slip channel flows against their series solutions,
hydrostatic rest, momentum exchange with a free body, added-mass acceleration, builders, bad input."""

import numpy as np
import pytest

from warp_csph import geometry, scenes
from warp_csph.config import SolverConfig
from warp_csph.materials import Material
from warp_csph.scene import Body, Domain, ParticleSet, Scene
from warp_csph.simulation import Simulation


def _run_channel(mode, ny, scheme):
    entry = scenes.get("channel_flow")
    p = entry.params(ny=ny, mode=mode)
    sim = Simulation(entry.build(p), SolverConfig(scheme=scheme), device="cpu")
    sim.run()
    return entry.errors(sim, p)


@pytest.mark.parametrize("mode", ["poiseuille", "couette"])
def test_channel_flow_matches_the_series_solution(mode):
    """MUSCL at 10 particles across the gap: u within 2.5 % (L1 / max; measured 1.88 % Poiseuille, 0.91 % Couette
    with the default, normalised viscous pair, 0.68 / 0.32 % at 20 across; the consistent pair's 1.10 / 0.51 % were
    its -3.4 % viscosity cancelling the near-wall layer's dissipation, and it converges to that -3.4 %; the no-slip
    planes sit within 0.05 dx of the surfaces). CSPH adds its scheme viscosity k Z D, so its error falls toward 2x
    per doubling (measured 2026-12-23, 10 -> 20 -> 40 across: Poiseuille 0.0243 -> 0.0150 -> 0.0087, x1.62 / x1.72;
    Couette 0.0142 -> 0.0087 -> 0.0048, x1.64 / x1.80): held to x1.5 from 10 to 20; a resolution-independent error
    of the size of the consistent pair's gain lowers that ratio (it gave 0.0194 -> 0.0073 -> 0.0012 by cancelling
    against k Z D, and rises again beyond)."""
    muscl = _run_channel(mode, 10, "muscl")
    assert muscl["u_L1"] < 0.025 and muscl["wall_crossing"] == 0.0
    coarse, fine = _run_channel(mode, 10, "csph"), _run_channel(mode, 20, "csph")
    assert fine["u_L1"] < coarse["u_L1"] / 1.5
    assert coarse["wall_crossing"] == fine["wall_crossing"] == 0.0


@pytest.mark.parametrize("mode", ["poiseuille", "couette"])
def test_muscl_arrangement_k_next_to_walls(mode):
    """MUSCL's data-dependent correction k (muscl_k='arrangement', zeta 1) next to no-slip walls, whose particles
    enter its neighbour sums (10 across the gap): the error against the series solution falls below the uncorrected
    run's, as with the table's k (measured 2026-12-24: Poiseuille 1.01 % against 1.88 % uncorrected and 0.91 % with
    the table's k; Couette 0.27 / 0.91 / 0.22 %), and no particle crosses a wall."""
    entry = scenes.get("channel_flow")
    p = entry.params(ny=10, mode=mode)
    errors = {}
    for zeta, muscl_k in ((0.0, "table"), (1.0, "arrangement")):
        sim = Simulation(entry.build(p), SolverConfig(scheme="muscl", zeta=zeta, muscl_k=muscl_k), device="cpu")
        sim.run()
        errors[zeta] = entry.errors(sim, p)
    assert errors[1.0]["u_L1"] < 0.7 * errors[0.0]["u_L1"], errors
    assert errors[1.0]["wall_crossing"] == 0.0


def _steady_poiseuille_eta(ny, c0, zeta, wall_contact):
    """CSPH's Poiseuille flow at t = 0.8 H^2 / nu (steady): (eta_eff / eta with eta_eff = rho g H^2 / (12 u_mean),
    Z D / eta with Z = rho c0 and D the spacing, the module key it compiled)."""
    entry = scenes.get("channel_flow")
    p = entry.params(ny=ny, mode="poiseuille", c0=c0, t_visc=0.8)
    sim = Simulation(entry.build(p), SolverConfig(scheme="csph", zeta=zeta, wall_contact=wall_contact), device="cpu")
    sim.run()
    assert entry.errors(sim, p)["wall_crossing"] == 0.0
    u_mean = sim.field("u")[sim.field("body") < 0].mean()
    return p.rho * p.g * p.gap**2 / (12.0 * u_mean) / p.eta, p.rho * c0 * p.gap / ny / p.eta, sim.model.features.key


def test_ghost_wall_contact_carries_csph_scheme_viscosity_to_the_wall():
    """SolverConfig.wall_contact='ghost': a fluid particle's contact with a no-slip wall solves M6 against its no-slip
    ghost, so the wall pair dissipates the shear's jump along e_R as a fluid pair does. Steady Poiseuille flow, CSPH,
    10 across, c0 = 6.8 m/s (k Z D = 0.99 eta): uncorrected, the viscosity the flow implies exceeds eta by the
    shear-layer calibration's k Z D (eta_num_coefficient, an independent measurement in a periodic box) within 10 %
    with the ghost (measured 95.3 % at 10 across, 98.0 % at 20: the truncated kernel sums of the wall layer), against
    49 % / 76 % with the mirror, whose wall pairs dissipate no shear (docs/verification_sphere.md). With zeta = 1 the
    correction acts on the ghost pairs too: eta_eff within 3 % of eta (measured 0.979; mirror 0.987)."""
    from warp_csph.calibration import eta_num_coefficient

    k = eta_num_coefficient("csph", "cubic", 0.6, dim=2)
    ghost, zd, key = _steady_poiseuille_eta(10, 6.8, 0.0, "ghost")
    mirror, _, key_mirror = _steady_poiseuille_eta(10, 6.8, 0.0, "mirror")
    assert key.endswith("_bd_wg") and key_mirror.endswith("_bd")
    assert abs((ghost - 1.0) / (k * zd) - 1.0) < 0.10, (ghost, k * zd)
    assert (mirror - 1.0) / (k * zd) < 0.6, (mirror, k * zd)
    corrected, _, _ = _steady_poiseuille_eta(10, 6.8, 1.0, "ghost")
    assert abs(corrected - 1.0) < 0.03, corrected


def test_ghost_wall_contact_is_compiled_only_for_viscous_scenes_with_bodies():
    from warp_csph.features import Features

    assert Features(dim=2, boundaries=True, viscous=True, wall_ghost=True).wall_ghost
    assert not Features(dim=2, boundaries=True, viscous=False, wall_ghost=True).wall_ghost
    assert not Features(dim=2, boundaries=False, viscous=True, wall_ghost=True).wall_ghost
    with pytest.raises(ValueError, match="wall_contact"):
        SolverConfig(wall_contact="sticky")


def _tank(g=9.81, width=0.04, height=0.04, dx=2e-3, c0=10.0, free_body=None):
    """Water at hydrostatic rest in a 2D tank with a floor and two side walls (open top)."""
    water = Material(name="water", eos="tait", rho0=1000.0, c0=c0, gamma=7.0, eta=1e-3)
    x = geometry.lattice((0.0, 0.0), (width, height), dx)
    if free_body is not None:
        center, radius = free_body
        x = x[np.hypot(x[:, 0] - center[0], x[:, 1] - center[1]) > radius]
    p = 1000.0 * g * (height - x[:, 1])
    b = 1000.0 * c0 * c0 / 7.0
    rho = 1000.0 * (1.0 + p / b) ** (1.0 / 7.0)  # Tait inverted: the density that carries p
    sc = Scene("tank", 2, Domain(lo=(-0.01, -0.01), hi=(width + 0.01, height + 0.03)), {"water": water},
               gravity=(0.0, -g, 0.0))
    sc.add(ParticleSet("water", x=x, rho=rho, m=rho * dx * dx, p=p))
    pad = geometry.LAYERS * dx
    floor = geometry.wall_layers(2, 1, 0.0, +1, [(-pad, width + pad)], dx)
    left = geometry.wall_layers(2, 0, 0.0, +1, [(0.0, height + 4 * dx)], dx)
    right = geometry.wall_layers(2, 0, width, -1, [(0.0, height + 4 * dx)], dx)
    for name, (xw, nw, dw) in (("floor", floor), ("left", left), ("right", right)):
        sc.add_body(Body(name, "water", xw, nw, dw, rho=1000.0, m=1000.0 * dx * dx))
    if free_body is not None:
        center, radius = free_body
        xc, nc, dc = geometry.cylinder(center, radius, dx)
        mass, inertia = geometry.disk_mass_properties(radius, 2000.0)
        sc.add_body(Body("disk", "water", xc, nc, dc, rho=1000.0, m=1000.0 * dx * dx, motion="free", density=2000.0,
                         mass=mass, inertia=inertia))
    return sc


def test_hydrostatic_column_stays_at_rest():
    """Walls hold a column under gravity: after 300 steps (> 5 acoustic crossings) no particle crossed
    a wall, the flow is quiet (|v| < 3 % of sqrt(g H)) and the floor pressure is rho g H within 5 %."""
    sim = Simulation(_tank(), SolverConfig(scheme="muscl"), device="cpu")
    sim.run(steps=300)
    f = sim.field("body") < 0
    x = sim.field("x")[f]
    assert x[:, 0].min() > 0.0 and x[:, 0].max() < 0.04 and x[:, 1].min() > 0.0
    assert np.abs(sim.field("v")[f]).max() < 0.03 * np.sqrt(9.81 * 0.04)
    bottom = x[:, 1] < 4e-3
    p_exact = 1000.0 * 9.81 * (0.04 - x[bottom, 1])
    assert abs(sim.field("p")[f][bottom].mean() / p_exact.mean() - 1.0) < 0.05


def stirred_disk(config):
    """A free disk moving through water in a periodic box (no gravity, no walls): the simulation and a function
    giving fluid plus body momentum."""
    water = Material(name="water", eos="tait", rho0=1000.0, c0=10.0, gamma=7.0, eta=1e-2)
    dx, box = 1e-3, 0.03
    center, radius = (0.015, 0.015), 0.005
    x = geometry.lattice((0.0, 0.0), (box, box), dx)
    x = x[np.hypot(x[:, 0] - center[0], x[:, 1] - center[1]) > radius]
    sc = Scene("stir", 2, Domain(lo=(0.0, 0.0), hi=(box, box), periodic=(True, True)), {"water": water})
    sc.add(ParticleSet("water", x=x, rho=1000.0, m=1000.0 * dx * dx, p=0.0))
    xc, nc, dc = geometry.cylinder(center, radius, dx)
    mass, inertia = geometry.disk_mass_properties(radius, 3000.0)
    sc.add_body(Body("disk", "water", xc, nc, dc, rho=1000.0, m=1000.0 * dx * dx, motion="free", density=3000.0,
                     velocity=(0.05, 0.02, 0.0), omega=(0.0, 0.0, 3.0), mass=mass, inertia=inertia))
    sim = Simulation(sc, config, device="cpu")
    bodies = sim.model.bodies

    def total():
        f = sim.field("body") < 0
        pf = (sim.field("m")[f, None] * sim.field("v")[f]).sum(0)
        return pf + bodies.M[0] * bodies.V[0]

    return sim, total


@pytest.mark.parametrize("config", [dict(scheme="muscl"), dict(scheme="csph", zeta=1.0, wall_contact="ghost"),
                                    dict(scheme="muscl", zeta=1.0, wall_contact="ghost")],
                         ids=["muscl", "csph_ghost_zeta1", "muscl_ghost_zeta1"])
def test_free_body_exchanges_momentum_exactly(config):
    """The stirred disk: fluid plus body momentum is conserved to round-off (the body integrates the same pair
    reactions, Heun-averaged), with the mirror wall contact and with the no-slip ghost and its correction."""
    sim, total = stirred_disk(SolverConfig(precision="f64", **config))
    bodies = sim.model.bodies
    p0 = total()
    sim.run(steps=150)
    p1 = total()
    assert np.linalg.norm(bodies.V[0]) < np.linalg.norm([0.05, 0.02]) * 0.999  # the fluid did take momentum
    np.testing.assert_allclose(p1, p0, rtol=0, atol=1e-12 * bodies.M[0] * 0.05)


def test_wall_pressure_on_a_body_gives_archimedes_buoyancy():
    """The mirror contact carries the hydrostatic pressure onto a body: the contact force on a disk
    (R = 8 dx) in water at rest is rho g pi R^2 upwards within 6 % (measured -4.1 % at R = 8 dx,
    -2.7 % at 16 dx; +10.7 % at 4 dx, where the lattice cut around the disk is coarse)."""
    sc = _tank(width=0.06, height=0.06, dx=1e-3, c0=20.0, free_body=((0.03, 0.03), 0.008))
    sim = Simulation(sc, SolverConfig(scheme="muscl"), device="cpu")
    sim.solver.stable_dt(sim.state)
    k = sim.model.bodies.names.index("disk")
    force = sim.solver.body_force[k]
    assert force[1] == pytest.approx(1000.0 * 9.81 * np.pi * 0.008**2, rel=0.06)
    assert abs(force[0]) < 1e-3 * force[1]


def test_builders_give_unit_normals_and_layer_depths():
    x, n, d = geometry.cylinder((0.0, 0.0), 0.01, 1e-3)
    np.testing.assert_allclose(np.linalg.norm(n, axis=1), 1.0)
    np.testing.assert_allclose(np.hypot(x[:, 0], x[:, 1]) + d, 0.01, atol=1e-15)
    assert sorted(set(np.round(d / 1e-3, 6))) == [0.5, 1.5, 2.5]
    xs, ns, ds = geometry.sphere((0.0, 0.0, 0.0), 0.01, 1e-3)
    np.testing.assert_allclose(np.linalg.norm(xs, axis=1) + ds, 0.01, atol=1e-15)
    xw, nw, dw = geometry.wall_layers(3, 2, 0.5, -1, [(0, 1e-2), (0, 2e-2)], 1e-3)
    assert len(xw) == 3 * 10 * 20 and np.all(nw[:, 2] == -1.0)
    np.testing.assert_allclose(xw[:, 2] - 0.5, dw)
    with pytest.raises(ValueError, match="radius"):
        geometry.cylinder((0, 0), 2e-3, 1e-3)


def test_lattice_bodies_are_the_lattice_points_the_fluid_leaves():
    """lattice_ball / lattice_tube take the points of the fluid's own lattice: exactly those the fluid carve
    leaves out, within three dx of the surface (their count = the shell's area or volume / dx^dim within the
    lattice's counting error), with radial unit normals and depth = distance below the surface."""
    dx, radius = 1e-3, 8.3e-3
    pts = geometry.lattice((-0.012, -0.012), (0.012, 0.012), dx)
    x, n, d = geometry.lattice_ball(pts, (0.0, 0.0), radius, dx)
    r = np.hypot(pts[:, 0], pts[:, 1])
    assert len(x) == int(np.sum((r <= radius) & (r > radius - 3 * dx)))
    assert len(x) == pytest.approx(np.pi * (radius**2 - (radius - 3 * dx) ** 2) / dx**2, rel=0.05)
    np.testing.assert_allclose(np.linalg.norm(n, axis=1), 1.0)
    np.testing.assert_allclose(np.hypot(x[:, 0], x[:, 1]) + d, radius, atol=1e-15)
    assert d.min() >= 0.0 and d.max() < 3 * dx
    pts3 = geometry.lattice((-0.012, -0.012, 0.0), (0.012, 0.012, 0.004), dx)
    xs, _, ds = geometry.lattice_ball(pts3, (0.0, 0.0, 0.002), 0.002 + 3.5 * dx, dx)
    assert np.all(ds < 3 * dx) and len(xs) > 0
    xt, nt, dt = geometry.lattice_tube(pts3, radius, dx)
    rt = np.hypot(xt[:, 0], xt[:, 1])
    np.testing.assert_allclose(rt - radius, dt, atol=1e-15)
    np.testing.assert_allclose(nt[:, :2], -xt[:, :2] / rt[:, None], atol=1e-15)
    assert np.all(nt[:, 2] == 0.0) and len(xt) == pytest.approx(
        np.pi * ((radius + 3 * dx) ** 2 - radius**2) / dx**2 * 4, rel=0.05)
    with pytest.raises(ValueError, match="radius"):
        geometry.lattice_ball(pts, (0.0, 0.0), 2e-3, dx)


def test_a_cylinder_from_the_fluid_lattice_holds_its_no_slip_radius_better_than_rings_and_the_gain_is_divided_out():
    """Cylinder array d/s = 0.5, 20 across, MUSCL zeta 1, c0_factor 0.005 (leapfrog, 10 samples): concentric rings
    under the carved liquid leave a gap between the liquid's last particle volumes and the body's first where the
    nearest lattice row sits more than dx / 2 out, and the drag is 10.2 % low (K); the body taken from the liquid's
    lattice has no gap: 6.4 % low (measured 2026-12-23; 40 across: 5.6 / 3.8 %). The lattice body must remove at
    least a quarter of the rings' error (it removes 37 %) and stay within 8 %. With viscous_form 'normalised'
    -3.25 % (40 across: -0.56 %)."""
    from warp_csph.scenes import cylinder_array as ca

    entry = scenes.get("cylinder_array")
    k = {}
    for body, form in (("layers", "consistent"), ("lattice", "consistent"), ("lattice", "normalised")):
        p = entry.params(n=20, d_over_s=0.5, c0_factor=0.005, body_particles=body)
        cfg = SolverConfig(scheme="muscl", zeta=1.0, integrator="leapfrog", viscous_form=form)
        k[body, form] = ca.drag_errors(ca.drag_history(sim := Simulation(entry.build(p), cfg, device="cpu"), p, samples=10),
                                       p, p.liquid_material().eta)["K_err"]
    assert -0.08 < k["lattice", "consistent"] < 0.0
    assert abs(k["lattice", "consistent"]) < 0.75 * abs(k["layers", "consistent"])
    # the normalised pair (its lattice gain g = 0.967 divided out): Stokes drag is linear in eta, so K rises by
    # (1/g - 1)(1 + K_err) = 3.18 points (measured 3.16), within 0.5 point (what the correction's k, scaled by g
    # too, and the flow's change may move)
    g = sim.solver.visc_norm
    assert g == pytest.approx(0.9672, abs=1e-4)
    shift = k["lattice", "normalised"] - k["lattice", "consistent"]
    assert shift == pytest.approx((1.0 / g - 1.0) * (1.0 + k["lattice", "consistent"]), abs=0.005)


@pytest.mark.parametrize("kwargs,match", [({"motion": "flying"}, "motion"), ({"depth": -1.0}, "depth"),
                                          ({"normal": np.array([[0.0, 2.0]])}, "unit"),
                                          ({"motion": "free"}, "density"), ({"rho": 0.0}, "rho"),
                                          ({"velocity": (1.0, 2.0)}, "velocity"),
                                          ({"motion": "free", "density": 2e3, "mass": -1.0}, "mass"),
                                          ({"motion": "free", "density": 2e3, "inertia": (1.0, 2.0)}, "inertia")])
def test_bad_body_is_refused(kwargs, match):
    args = dict(name="b", material="water", x=np.array([[0.0, 0.0]]), normal=np.array([[0.0, 1.0]]), depth=0.5e-3,
                rho=1000.0, m=1e-3)
    args.update(kwargs)
    water = Material(name="water", eos="tait", rho0=1000.0, c0=10.0, gamma=7.0)
    sc = Scene("bad", 2, Domain(lo=(0, 0), hi=(1, 1)), {"water": water})
    sc.add(ParticleSet("water", x=np.array([[0.5, 0.5]]), rho=1000.0, m=1e-3, p=0.0))
    sc.add_body(Body(**args))
    with pytest.raises(ValueError, match=match):
        Simulation(sc, device="cpu")


def test_dam_break_front_follows_martin_and_moyce():
    """Column collapse (MUSCL, 20 particles across the column, to T = 1.7): walls hold and the front at
    T = 1.602 is within 5 % of Martin & Moyce's Z = 1.884 (measured +0.1 % in the no-slip tank; the run to T = 3
    stays within 5.1 % of every data point; at 10 across the front lags by 10 % at T = 1.6, docs/verification.md)."""
    from warp_csph.scenes import dam_break

    entry = scenes.get("dam_break")
    p = entry.params(n=20, T_end=1.7)
    sim = Simulation(entry.build(p), SolverConfig(scheme="muscl"), device="cpu")
    h = dam_break.history(sim, p, samples=17)
    z = np.interp(1.602, h[:, 0], h[:, 1])
    assert z == pytest.approx(1.884, rel=0.05)
    entry.check(sim, p)


def test_dam_break_no_slip_tank_brakes_the_water_by_its_own_viscosity():
    """The no-slip tank (the default, as the experiment's) takes x-momentum from the water along the floor, and
    no more than water's 1 mPa s can: at T = 1 (n = 8, MUSCL, zeta 0) the water's x-momentum per unit depth is
    below the free-slip run's, by less than the largest floor impulse eta beta_max u_max / (dx / 2) x (wetted
    length Z a) x t, with u_max = sqrt(2 g H) (measured 2026-12-24: 6.8e-5 kg/s against the bound's 2.2e-3; a
    friction of 50 water viscosities would exceed it, one of CSPH's scheme viscosity, 5.7 Pa s at n = 8, 170-fold)."""
    from warp_csph.scenes import dam_break
    from warp_csph.solver import BETA_MAX

    entry = scenes.get("dam_break")
    px, z = {}, {}
    for no_slip in (False, True):
        p = entry.params(n=8, T_end=1.0, no_slip=no_slip)
        sim = Simulation(entry.build(p), SolverConfig(scheme="muscl"), device="cpu")
        assert all(b.no_slip == no_slip for b in sim.scene.bodies)
        sim.run()
        water = sim.field("body") < 0
        px[no_slip] = float((sim.field("m")[water] * sim.field("v")[water][:, 0]).sum())
        z[no_slip] = entry.errors(sim, p)["Z_end"]
    dx = p.a / p.n
    bound = 1e-3 * BETA_MAX * np.sqrt(2.0 * dam_break.G * p.n2 * p.a) / (dx / 2) * z[True] * p.a * sim.t
    assert 0.0 < px[False] - px[True] < bound


def test_dam_break_refuses_a_no_slip_flag_that_is_not_a_bool():
    """A string is not a wall condition: 'false' would be truthy, so it is refused with the field's name."""
    from warp_csph.scenes import dam_break

    with pytest.raises(ValueError, match=r"dam_break.no_slip must be True or False, got 'false'"):
        dam_break.DamBreakParams(no_slip="false")


def test_dam_break_errors_cover_the_data_within_the_run():
    """errors_from_history compares only the data points inside the run (a front 10 % ahead at every data
    point gives +10 %, exactly when the samples include the data's times), and the full-range verify cases
    reach Martin & Moyce's last point, T = 5.316, inside the tank (Z = 6.7 < 8)."""
    from warp_csph import verify
    from warp_csph.scenes import dam_break

    data = dam_break.MARTIN_MOYCE
    t = np.union1d(np.linspace(0.0, 5.5, 56), data[:, 0])  # the samples hold the data's times
    z = 1.1 * np.interp(t, data[:, 0], data[:, 1])
    full = dam_break.errors_from_history(np.column_stack([t, z]))
    assert full["Z_max_err"] == pytest.approx(0.1, abs=1e-12) and full["Z_mean_err"] == pytest.approx(0.1, abs=1e-12)
    # a run to T = 1.0 holds the first data point only; one ending before T = 0.849 holds none
    assert dam_break.errors_from_history(np.column_stack([t, z])[t <= 1.0])["Z_mean_err"] == pytest.approx(0.1, abs=1e-12)
    assert np.isnan(dam_break.errors_from_history(np.column_stack([t, z])[t <= 0.8])["Z_max_err"])
    for name in ("dam_break_full_zeta0", "dam_break_full_zeta1"):
        case = verify.cases()[name]
        assert case.params["T_end"] >= data[-1, 0] and max(data[:, 1]) < dam_break.DamBreakParams().tank


def test_dam_break_release_offset_recovers_a_late_start():
    """A front that runs the data's curve 0.25 T early (as if the experiment's gate had opened 0.25 T late) is
    matched exactly at tau = 0.25 and at no other delay of the grid; a run that ends before every shifted data
    point gives NaN."""
    from warp_csph.scenes import dam_break

    data = dam_break.MARTIN_MOYCE
    t = np.union1d(np.linspace(0.0, 5.5, 56), data[:, 0] - 0.25)  # the samples hold the shifted data times
    z = np.interp(t + 0.25, data[:, 0], data[:, 1])
    fit = dam_break.release_offset(np.column_stack([t, z]))
    assert fit["tau"] == pytest.approx(0.25, abs=1e-9) and fit["Z_max_err_shifted"] == pytest.approx(0.0, abs=1e-12)
    unshifted = dam_break.errors_from_history(np.column_stack([t, z]))["Z_max_err"]
    assert unshifted > 0.05  # the early front leads the data where it is compared at equal T
    none = dam_break.release_offset(np.column_stack([t, z])[t <= 0.2])
    assert np.isnan(none["tau"]) and np.isnan(none["Z_max_err_shifted"])


def test_cylinder_array_drag_against_sangani_acrivos():
    """Stokes flow through the square array, d/s = 0.5, MUSCL, 20 particles across the cell, sound speed
    lowered 100x (Mach 3e-4), no correction: K = F / (eta U) within 5 % of Sangani & Acrivos (measured -0.83 %,
    2026-12-23, with the default rings body and normalised viscous pair: MUSCL's near-body scheme viscosity at this
    sound speed, +, against the rings' no-slip radius ~0.24 dx inside the surface, -; the consistent pair, whose
    lattice gain is 0.967, gave -3.9 % at 20 across, -3.0 % at 40, and +0.91 % with the lattice body;
    docs/verification.md has the zeta = 1 and sound-speed scans). The flow is steady (U changes < 0.1 %
    over the averaging window) and the contact force on the cylinder balances the driving force on the liquid
    to 1 % (momentum)."""
    from warp_csph.scenes import cylinder_array as ca

    entry = scenes.get("cylinder_array")
    p = entry.params(n=20, d_over_s=0.5, c0_factor=0.01)
    sim = Simulation(entry.build(p), SolverConfig(scheme="muscl"), device="cpu")
    h = ca.drag_history(sim, p, samples=10)
    e = ca.drag_errors(h, p, p.liquid_material().eta)
    assert abs(e["K_err"]) < 0.05 and abs(e["U_drift"]) < 1e-3
    f = sim.field("body") < 0
    driving = float(np.sum(sim.field("m")[f])) * sim.scene.gravity[0]
    assert float(sim.model.bodies.force[0][0]) == pytest.approx(driving, rel=0.01)


def test_cylinder_array_drag_errors_count_c_d_as_the_talk():
    """drag_errors on a made-up steady history under the scene's driving force F = K_SA eta U_nominal with the
    liquid 10 % too slow: K is 10 % high, and C_D with the measured U against S&A's at the nominal Re is
    1.1^2 - 1 = 21 % high (the talk's measure); no drift."""
    from warp_csph.scenes import cylinder_array as ca

    p = scenes.get("cylinder_array").params(n=30, d_over_s=0.3)
    liquid = p.liquid_material()
    u_nominal = p.re * liquid.eta / (liquid.rho0 * p.d)
    force = ca.sangani_acrivos(p.solid_fraction) * liquid.eta * u_nominal
    h = np.array([(t, force, u_nominal / 1.1) for t in np.linspace(0.1, 1.0, 10)])
    e = ca.drag_errors(h, p, liquid.eta)
    assert e["K_err"] == pytest.approx(0.1, rel=1e-12) and e["C_D_err"] == pytest.approx(0.21, rel=1e-12)
    assert e["C_D_exact"] == pytest.approx(2.0 * ca.sangani_acrivos(p.solid_fraction) / p.re) and e["U_drift"] == 0.0


def test_cylinder_array_correction_removes_a_drag_proportional_to_z():
    """The correction on a curved body (MUSCL, near-body k of M18), d/s = 0.5, 20 across, leapfrog, at two sound
    speeds 4x apart (c0_factor 0.005 / 0.02; nominal eta_num / eta 0.11 / 0.43, the small-eta_num regime): what
    zeta = 1 removes from K is proportional to Z (measured with the rings body 3.0 / 11.2 points, ratio 3.73; 4 is
    exact linearity, the dissipation turns sublinear as eta_num nears eta), and what is left does not depend on Z
    (zeta 1, rings: -10.15 / -9.89 %: the sound-speed-independent error of the curved body,
    docs/verification_sphere.md). With the body from the liquid's lattice: removed 3.67 / 13.76 points (ratio 3.75),
    zeta 1 -6.41 / -6.75 %. The defaults since 2026-12-23 (rings, normalised pair): removed 3.00 / 11.24 (ratio
    3.74), zeta 1 -7.13 / -6.80 %."""
    from warp_csph.scenes import cylinder_array as ca

    entry = scenes.get("cylinder_array")
    k = {}
    for c0 in (0.005, 0.02):
        p = entry.params(n=20, d_over_s=0.5, c0_factor=c0)
        for zeta in (0.0, 1.0):
            sim = Simulation(entry.build(p), SolverConfig(scheme="muscl", zeta=zeta, integrator="leapfrog"), device="cpu")
            k[c0, zeta] = ca.drag_errors(ca.drag_history(sim, p, samples=10), p, p.liquid_material().eta)["K_err"]
    removed = {c0: k[c0, 0.0] - k[c0, 1.0] for c0 in (0.005, 0.02)}
    assert removed[0.005] > 0.0 and 3.3 < removed[0.02] / removed[0.005] < 4.4
    assert abs(k[0.02, 1.0] - k[0.005, 1.0]) < 0.015


def _disk_in_periodic_liquid(box=0.04, radius=6e-3, dx=1e-3, p0=300.0):
    """Water at rest and uniform pressure p0 [Pa] in a periodic box around a fixed no-slip disk (no gravity)."""
    c0 = 20.0
    water = Material(name="water", eos="tait", rho0=1000.0, c0=c0, gamma=7.0, eta=1e-3)
    x = geometry.lattice((0.0, 0.0), (box, box), dx)
    x = x[np.hypot(x[:, 0] - box / 2, x[:, 1] - box / 2) > radius]
    rho = 1000.0 * (1.0 + 7.0 * p0 / (1000.0 * c0 * c0)) ** (1.0 / 7.0)  # Tait inverted
    sc = Scene("disk_at_rest", 2, Domain(lo=(0.0, 0.0), hi=(box, box), periodic=(True, True)), {"water": water})
    sc.add(ParticleSet("water", x=x, rho=rho, m=rho * dx * dx, p=p0))
    xc, nc, dc = geometry.cylinder((box / 2, box / 2), radius, dx)
    return sc.add_body(Body("disk", "water", xc, nc, dc, rho=1000.0, m=1000.0 * dx * dx))


def test_muscl_liquid_at_rest_around_a_curved_body_stays_quiet():
    """Regression for the MUSCL instability next to curved bodies (docs/verification.md): the liquid only
    settles around the lattice-cut disk, its kinetic energy grows less than 2x from step 500 to 1500 (with the
    one-sided velocity gradient of the near-wall particles it grew ~5x every 500 steps, measured 2026-12-12 in
    this setup and in a tank, where it blew up after ~3000 steps)."""
    sim = Simulation(_disk_in_periodic_liquid(), SolverConfig(scheme="muscl"), device="cpu")

    def kinetic():
        f = sim.field("body") < 0
        return 0.5 * float(np.sum(sim.field("m")[f] * np.sum(sim.field("v")[f] ** 2, axis=1)))

    sim.run(steps=500)
    k500 = kinetic()
    sim.run(steps=1000)
    assert 0.0 < kinetic() < 2.0 * k500


def test_fixed_bodies_keep_their_force_on_the_device():
    """Where every body is fixed the force sums stay on the device: steps run in batches (one read-back
    per batch, not two per step), the reported mean force is the same as stepping one at a time (the same
    launches: equal to round-off), and one evaluation's body force balances the liquid's contact forces
    (pairwise antisymmetric contact: sum over liquid of m (dv - g) = -F, an independent numpy sum)."""
    def run(check_every):
        sim = Simulation(_disk_in_periodic_liquid(p0=0.0), SolverConfig(scheme="csph"), device="cpu")
        sim.solver.gravity = sim.solver.vec3(5.0, 0.0, 0.0)  # drive the liquid along +x
        syncs = sim.solver.syncs
        res = sim.solver.step_many(sim.state, 20, check_every=check_every)
        return sim, res, sim.solver.syncs - syncs

    batched, res_b, syncs_b = run(10)
    single, res_s, syncs_s = run(1)
    assert res_b.steps == res_s.steps == 20
    assert syncs_b <= 4 < syncs_s
    f = batched.model.bodies.force
    np.testing.assert_allclose(f, single.model.bodies.force, rtol=1e-12, atol=0)
    assert f[0][0] > 0.0  # the driven liquid pushes the disk along +x

    solver, state = batched.solver, batched.state
    solver.rhs(state)
    np.testing.assert_allclose(batched.model.bodies.force, solver.body_force, rtol=1e-12, atol=0)  # its own mean
    liquid = state.body.numpy() < 0
    dv = solver.dv.numpy()[liquid].astype(np.float64) - np.array([5.0, 0.0, 0.0])
    reaction = -np.sum(state.m.numpy()[liquid][:, None] * dv, axis=0)
    np.testing.assert_allclose(solver.body_force[0][:2], reaction[:2], rtol=1e-9, atol=1e-9 * abs(reaction[0]))
    batched.model.bodies.force = np.array([[1.0, 2.0, 0.0]])  # a restart's value reads back until the next step
    np.testing.assert_allclose(batched.model.bodies.force, [[1.0, 2.0, 0.0]])


def test_fixed_body_force_survives_a_batch_that_stops_early():
    """A batch that reaches t_stop after 4 of its 10 steps runs 6 no-op steps (as a captured graph does): the
    reported force is still that of the 4th step (it read ~0 when the no-op steps cleared the sums)."""
    def sim_():
        sim = Simulation(_disk_in_periodic_liquid(p0=0.0), SolverConfig(scheme="csph"), device="cpu")
        sim.solver.gravity = sim.solver.vec3(5.0, 0.0, 0.0)
        return sim

    ref = sim_()
    res = ref.solver.step_many(ref.state, 4, check_every=1)
    early = sim_()
    stop = res.t * (1.0 - 1e-9)  # reached by the 4th step
    res_e = early.solver.step_many(early.state, 10, t_stop=stop, check_every=10)
    assert res_e.steps == 4 and res_e.reason == "stop"
    np.testing.assert_allclose(early.model.bodies.force, ref.model.bodies.force, rtol=1e-12, atol=0)
    assert ref.model.bodies.force[0][0] > 0.0


def test_fading_near_body_weight_matches_an_independent_sum():
    """SolverConfig.near_body='fade': after one step from rest the first-order weight of every fluid particle is
    clamp((2 h - r_b) / h, 0, 1) of its nearest body particle (h = alpha (D_i + D_j)), 0 with none in its support,
    computed here in numpy from the starting positions (both Heun stages see them: v = 0 at the start); 'switch'
    keeps the 0 / 1 int flag, 1 exactly where the weight is > 0."""
    scene = _disk_in_periodic_liquid()
    sims = {}
    for nb in ("switch", "fade"):
        sims[nb] = Simulation(scene, SolverConfig(scheme="muscl", zeta=1.0, near_body=nb, reorder_every=0), device="cpu")
        x = sims[nb].field("x")
        sims[nb].solver.step(sims[nb].state)
    fade, switch = sims["fade"], sims["switch"]
    assert "_nf" in fade.model.features.key and "_nf" not in switch.model.features.key
    d, body, box = fade.field("D"), fade.field("body"), 0.04
    fluid, wall = body < 0, body >= 0
    dx = x[fluid][:, None, :2] - x[wall][None, :, :2]
    dx -= box * np.round(dx / box)
    r = np.linalg.norm(dx, axis=2)
    h = fade.config.alpha * (d[fluid][:, None] + d[wall][None, :])
    s = np.where(r < 2.0 * h, np.clip((2.0 * h - r) / h, 0.0, 1.0), 0.0).max(axis=1)
    assert ((0.0 < s) & (s < 1.0)).sum() > 20 and (s == 1.0).sum() > 20  # both regimes are exercised
    np.testing.assert_allclose(fade.solver.first_order.numpy()[fluid], s, rtol=0.0, atol=1e-12)
    flag = switch.solver.first_order.numpy()
    assert flag.dtype.kind == "i"
    np.testing.assert_array_equal(flag[fluid], (s > 0.0).astype(flag.dtype))
    with pytest.raises(ValueError, match="near_body"):
        SolverConfig(scheme="muscl", near_body="smooth")
