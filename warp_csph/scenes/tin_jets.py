"""Jets (ejecta) from a shocked, sinusoidally corrugated tin free surface (issue 7; method.md §8, talk
§7.3; the experiments of Buttler et al. 2012, J. Fluid Mech. 703:60).

Geometry (2D, y up; 3D: z up): a tin target of thickness ``target_depth`` wavelengths whose upper free
surface is y = a0 cos(k x), k = 2 pi / lambda, a0 = ka0 / k, faces vacuum. Below it, in contact at t = 0,
a flyer plate of thickness ``flyer_depth`` wavelengths moves up at ``u_flyer``: a symmetric impact
(tin on tin, up = u_flyer / 2, u_fs ~ u_flyer; 2 km/s gives 29.7 GPa) or a copper flyer (``flyer =
'copper'``, impedance match). The surface axis is periodic with ``n_waves`` wavelengths; nothing bounds
the other axis (free surfaces need nothing in CSPH). dim = 3 gives the egg-crate surface
a0 cos(k x) cos(k y), periodic in x and y.

The lattice is square, spacing dx = lambda / n_lambda, and conforms to the surface: a lattice row at depth
eta below the mean surface sits at y = eta + a0 cos(k x) (1 + eta / H) (H the target thickness), so the
surface is smooth at any resolution and the flyer–target interface flat; masses rho0 dx dy keep the
initial density uniform.

Material model (documented choice): the shocked tin of Buttler et al. melts on release, so the default
target is a **hydrodynamic** Mie–Grüneisen tin (G = 0; Steinberg's constants, ``assets/materials.json``)
with a cavitation/spall floor ``p_min`` (default -1 GPa: a liquid-metal spall strength of order 1 GPa),
which lets the jets neck and break. ``strength = 'elastoplastic'`` gives the solid variant instead:
elastic–perfectly plastic tin with the table's shear modulus and yield stress (``G_solid``, ``Y_solid``)
unless ``shear_modulus`` / ``yield_stress`` are given.

``errors`` returns the jet diagnostics of ``warp_csph.jets`` (spike and bubble velocities, their ratio to
the linear Richtmyer–Meshkov estimate k a0 u_fs, ejected mass), with u_fs from the release isentrope;
``flat_reference`` runs the flat problem in 1D to measure u_fs with the same scheme.
"""

import math
from dataclasses import dataclass

import numpy as np

from .. import jets, validation
from ..materials import load_material, material_library
from ..scene import Domain, ParticleSet, Scene
from . import SceneEntry, register

STRENGTHS = ("hydro", "elastoplastic")
FLYERS = ("tin", "copper")


@dataclass
class TinJetsParams:
    """wavelength [m]; ka0: k a0 of the corrugation; u_flyer [m/s]; n_lambda particles per wavelength;
    n_waves wavelengths across the periodic width; target_depth, flyer_depth: thicknesses in wavelengths;
    flyer: 'tin' or 'copper'; p_min [Pa] spall floor of the tin (< 0); strength: 'hydro' (G = 0,
    default) or 'elastoplastic'; shear_modulus, yield_stress [Pa] of the elastoplastic variant (0: the
    table's); travel: run time after the shock breakout in units of lambda / u_fs (the time the surface
    needs to move one wavelength); t_end [s] (<= 0: breakout + travel lambda / u_fs); dim 2 or 3
    (egg crate)."""

    wavelength: float = 200e-6
    ka0: float = 0.5
    u_flyer: float = 2000.0
    n_lambda: int = 48
    n_waves: int = 1
    target_depth: float = 0.6
    flyer_depth: float = 2.0
    flyer: str = "tin"
    p_min: float = -1.0e9
    strength: str = "hydro"
    shear_modulus: float = 0.0
    yield_stress: float = 0.0
    travel: float = 1.5
    t_end: float = -1.0
    dim: int = 2

    def __post_init__(self):
        validation.positive("tin_jets", self, "wavelength", "u_flyer", "target_depth", "flyer_depth", "travel")
        validation.non_negative("tin_jets", self, "shear_modulus", "yield_stress", why="0: the table's values")
        validation.finite("tin_jets", self, "p_min", "t_end")
        validation.interval("tin_jets", self, "ka0", 0.0, 2.0)
        validation.count("tin_jets", self, "n_lambda", 8)
        validation.count("tin_jets", self, "n_waves", 1)
        validation.choice("tin_jets", self, "dim", (2, 3))
        validation.choice("tin_jets", self, "flyer", FLYERS)
        validation.choice("tin_jets", self, "strength", STRENGTHS)
        if self.ka0 / (2.0 * math.pi) >= 0.5 * self.target_depth:
            raise ValueError(f"tin_jets.ka0 = {self.ka0!r} gives an amplitude a0 = {self.ka0 / (2 * math.pi):.3g} lambda, "
                             f"more than half the target depth {self.target_depth!r} lambda")
        if self.n_lambda * self.n_waves < 12:  # the periodic width must hold 3 kernel supports (2.4 dx each)
            raise ValueError(f"tin_jets: n_lambda x n_waves = {self.n_lambda * self.n_waves} particles across the periodic "
                             f"width, need >= 12 (three kernel supports)")
        if self.p_min > 0.0:
            raise ValueError(f"tin_jets.p_min must be <= 0 Pa, got {self.p_min!r}")

    @property
    def k(self) -> float:
        return 2.0 * math.pi / self.wavelength

    @property
    def a0(self) -> float:
        """Initial amplitude [m]."""
        return self.ka0 / self.k

    @property
    def dx(self) -> float:
        return self.wavelength / self.n_lambda

    def tin(self):
        """The target's material (hydrodynamic or elastoplastic tin with the spall floor)."""
        if self.strength == "hydro":
            return load_material("tin", p_min=self.p_min)
        lib = material_library()["tin"]
        g = self.shear_modulus or lib["G_solid"]
        y = self.yield_stress or lib["Y_solid"]
        return load_material("tin", p_min=self.p_min, shear_modulus=g, yield_stress=y)

    def flyer_material(self):
        if self.flyer == "tin":
            return self.tin()
        return load_material("copper", p_min=self.p_min)

    def drive(self) -> dict:
        """Shock state in the target (impedance match), u_fs from the release isentrope, breakout time."""
        t, f = self.tin(), self.flyer_material()
        st = jets.impedance_match({"rho0": f.rho0, "c0": f.c0, "s": f.s}, {"rho0": t.rho0, "c0": t.c0, "s": t.s},
                                  self.u_flyer)
        fs = jets.free_surface_velocity(t, st["up"])
        depth = self.target_depth * self.wavelength
        return {"up": st["up"], "us": st["us"], "p_shock": st["p"], "u_fs": fs["u_fs"], "t_breakout": depth / st["us"]}

    @property
    def end_time(self) -> float:
        if self.t_end > 0.0:
            return self.t_end
        d = self.drive()
        return d["t_breakout"] + self.travel * self.wavelength / d["u_fs"]


def _lattice(p: TinJetsParams, depth: float, top: float):
    """Tangential lattice [n, dim - 1] and depth rows (centres below ``top``) of a slab ``depth`` thick."""
    dx = p.dx
    nt = p.n_lambda * p.n_waves
    ax = (np.arange(nt) + 0.5) * dx
    tang = ax[:, None] if p.dim == 2 else np.stack(np.meshgrid(ax, ax, indexing="ij"), -1).reshape(-1, 2)
    rows = top - (np.arange(int(round(depth / dx))) + 0.5) * dx
    return tang, rows


def build(p: TinJetsParams) -> Scene:
    dx, lam, a0 = p.dx, p.wavelength, p.a0
    tin, flyer = p.tin(), p.flyer_material()
    h_t = int(round(p.target_depth * lam / dx)) * dx
    h_f = int(round(p.flyer_depth * lam / dx)) * dx
    tang, rows = _lattice(p, h_t, 0.0)
    geom = jets.JetGeometry(p.dim, lam, p.n_waves, a0, slice(0, 1), dx, tin.rho0, 0.0, 0.0)
    shape = geom.phase(tang)  # cos(k x) (cos(k y))
    # target: row at depth eta (<= 0) -> height eta + a0 shape (1 + eta / H): conforming, flat at the bottom
    eta = rows[None, :]
    height = eta + a0 * shape[:, None] * (1.0 + eta / h_t)
    dy = dx * (1.0 + a0 * shape[:, None] / h_t) * np.ones_like(eta)
    xt = np.concatenate([np.repeat(tang, rows.size, axis=0), height.reshape(-1, 1)], axis=1)
    mt = (tin.rho0 * dx ** (p.dim - 1) * dy).reshape(-1)
    ftang, frows = _lattice(p, h_f, -h_t)
    xf = np.concatenate([np.repeat(ftang, frows.size, axis=0), np.tile(frows, ftang.shape[0])[:, None]], axis=1)
    vf = np.zeros_like(xf)
    vf[:, -1] = p.u_flyer
    width = p.n_waves * lam
    t_end = p.end_time
    top = a0 + 3.0 * p.u_flyer * t_end + 4.0 * dx
    bottom = -h_t - h_f - 2.0 * p.u_flyer * t_end - 4.0 * dx
    lo = (0.0,) * (p.dim - 1) + (bottom,)
    hi = (width,) * (p.dim - 1) + (top,)
    periodic = (True,) * (p.dim - 1) + (False,)
    mats = {"tin": tin} if p.flyer == "tin" else {"tin": tin, "copper": flyer}
    scene = Scene(name="tin_jets", dim=p.dim, domain=Domain(lo=lo, hi=hi, periodic=periodic), materials=mats,
                  end_time=t_end, params=vars(p).copy())
    scene.add(ParticleSet("tin", x=xt, v=0.0, rho=tin.rho0, m=mt, p=0.0))  # target first: jets.JetGeometry.target
    scene.add(ParticleSet(p.flyer, x=xf, v=vf, rho=flyer.rho0, m=flyer.rho0 * dx ** p.dim, p=0.0))
    return scene


def geometry(p: TinJetsParams, n_target: int, u_fs: float | None = None) -> jets.JetGeometry:
    """The diagnostics' geometry for a scene of these parameters (``n_target`` target particles first);
    ``u_fs`` [m/s] overrides the isentrope estimate (e.g. from ``flat_reference``)."""
    d = p.drive()
    return jets.JetGeometry(p.dim, p.wavelength, p.n_waves, p.a0, slice(0, n_target), p.dx, p.tin().rho0,
                            d["t_breakout"], d["u_fs"] if u_fs is None else u_fs)


def recorder(sim, p: TinJetsParams, u_fs: float | None = None) -> jets.JetRecorder:
    """A ``JetRecorder`` for ``sim`` (built from ``build(p)``)."""
    return jets.JetRecorder(geometry(p, len(sim.scene.particles[0].x), u_fs))


def flat_reference(p: TinJetsParams, config=None, device="cpu") -> dict:
    """u_fs [m/s] measured in a 1D run of the flat problem (same spacing, materials and solver options):
    the mean velocity of the 3 outermost target particles once the surface has moved 0.3 lambda (before
    the reflected release from the flyer's back can arrive; the run stops there)."""
    from ..config import SolverConfig
    from ..simulation import Simulation

    tin, flyer = p.tin(), p.flyer_material()
    dx = p.dx
    nt = int(round(p.target_depth * p.wavelength / dx))
    nf = int(round(p.flyer_depth * p.wavelength / dx))
    xt = -(np.arange(nt) + 0.5) * dx
    xf = -nt * dx - (np.arange(nf) + 0.5) * dx
    d = p.drive()
    t_stop = d["t_breakout"] + 0.3 * p.wavelength / d["u_fs"]
    span = (nt + nf) * dx
    mats = {"tin": tin} if p.flyer == "tin" else {"tin": tin, "copper": flyer}
    scene = Scene("tin_jets_flat", 1, Domain(lo=(-3 * span,), hi=(3 * span,)), mats, end_time=t_stop)
    scene.add(ParticleSet("tin", x=xt[:, None], v=0.0, rho=tin.rho0, m=tin.rho0 * dx, p=0.0))
    scene.add(ParticleSet(p.flyer, x=xf[:, None], v=p.u_flyer, rho=flyer.rho0, m=flyer.rho0 * dx, p=0.0))
    sim = Simulation(scene, config or SolverConfig(), device=device)
    sim.run()
    x, u = sim.field("x")[:nt, 0], sim.field("u")[:nt]
    top = np.argsort(x)[-3:]
    return {"u_fs": float(u[top].mean()), "u_fs_isentrope": d["u_fs"], "steps": sim.step_count, "wall_s": sim.wall_s}


def run_recorded(p: TinJetsParams, config=None, device="cpu", writer_path=None) -> dict:
    """Run the scene with a ``JetRecorder`` (u_fs from ``flat_reference`` with the same solver), optionally
    writing a VTKHDF file whose frames carry the jet field data. Returns {'sim', 'recorder', 'summary',
    'flat', 'wall_s'}."""
    import time

    from ..config import SolverConfig
    from ..simulation import Simulation

    config = config or SolverConfig()
    flat = flat_reference(p, config, device)
    sim = Simulation(build(p), config, device=device)
    rec = recorder(sim, p, u_fs=flat["u_fs"])
    if writer_path is not None:
        rec.attach(sim, sim.open_output(writer_path))
    start = time.perf_counter()
    try:
        rec(sim)
        sim.run(callback=rec, every=max(1, p.n_lambda // 8),
                output_interval=sim.scene.end_time / 20 if writer_path is not None else None)
        rec(sim)
    finally:
        sim.close_output()
    return {"sim": sim, "recorder": rec, "summary": rec.summary(), "flat": flat, "wall_s": time.perf_counter() - start}


def verify_runner(case, config, resolution, device):
    """``verify`` runner: late-time spike / bubble velocities over the linear estimate k a0 u_fs at
    n_lambda = ``resolution`` (u_fs measured on the flat 1D problem), ejected mass / (rho0 a0) and the
    flat run's u_fs against the release isentrope."""
    p = TinJetsParams(**{**case.params, "n_lambda": resolution})
    res = run_recorded(p, config, device)
    s, flat = res["summary"], res["flat"]
    errors = {k: s[k] for k in ("spike_over_linear", "bubble_over_linear", "growth_over_linear", "m_above_bubble_norm")}
    a_post = p.a0 * (1.0 - s["u_fs"] / p.drive()["us"])  # amplitude once the whole surface moves (Richtmyer)
    errors["spike_over_linear_post"] = s["v_spike_rel"] / (p.k * a_post * s["u_fs"])
    errors["u_fs_err"] = flat["u_fs"] / flat["u_fs_isentrope"] - 1.0
    return errors, res["sim"].n_particles, res["sim"].step_count


def errors(sim, p: TinJetsParams) -> dict:
    """Jet diagnostics at the end of the run, from the final state (no time history: velocities are
    averages since breakout, (y - y(0)) / t, relative to u_fs; ``JetRecorder`` gives late-time slopes)."""
    rec = recorder(sim, p)
    s = rec(sim)
    g = rec.geom
    tb = max(s["t_since_breakout"], 1e-300)
    y_s0, y_b0 = -p.a0, p.a0  # trough and crest heights at t = 0
    v_s = (s["spike_y"] - y_s0) / tb  # includes the time the surface was still at rest -> averaged from breakout
    v_b = (s["bubble_y"] - y_b0) / tb
    vl = jets.linear_spike_velocity(g.k, g.a0, g.u_fs)
    return {"spike_over_linear": (v_s - g.u_fs) / vl if vl > 0 else math.nan,
            "bubble_over_linear": (g.u_fs - v_b) / vl if vl > 0 else math.nan,
            "amplitude_over_a0": s["amplitude"] / p.a0 if p.a0 > 0 else math.nan,
            "m_above_bubble_norm": s["m_above_bubble"] / (g.rho0 * p.a0) if p.a0 > 0 else math.nan}


def check(sim, p: TinJetsParams) -> None:
    """Smoke check: finite fields, positive density, mass conserved, and -- once the surface has travelled
    half of ``travel`` -- jets formed: the amplitude inverted (the spike tip at the initial trough has
    outrun the bubble at the initial crest by more than a0 / 2)."""
    jets.check_health(sim)
    if sim.t > p.drive()["t_breakout"] + 0.5 * p.travel * p.wavelength / p.drive()["u_fs"] and p.ka0 > 0:
        s = recorder(sim, p)(sim)
        assert s["spike_y"] > s["bubble_y"] + 0.5 * p.a0, s


register(SceneEntry("tin_jets", TinJetsParams, build, errors, check,
                    "shocked corrugated tin free surface into vacuum: Richtmyer-Meshkov jets / ejecta (2D, 3D egg crate)"))
