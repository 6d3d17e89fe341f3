"""A rigid sphere settling in a viscous liquid inside a closed cylinder, 3D (method.md §8, talk §6.3; issue 6).

A free no-slip sphere of radius R and density rho_s = ``density_ratio`` rho_f starts at rest on the axis of
a vertical cylinder of radius Rc = R / ``lam`` (no-slip wall, floor and lid: three particle layers each),
half-way up, with ``end_gap`` Rc of liquid between the sphere and the floor and the lid. The liquid starts
at hydrostatic rest under gravity g (-z). At low Reynolds number the sphere reaches (Haberman & Sayre 1958,
David Taylor Model Basin Report 1143; shared/references.md)
    U = U_Stokes / K,  U_Stokes = 2/9 (rho_s - rho_f) g R^2 / eta,
    K(lam) = (1 - 0.75857 lam^5) / (1 - 2.1050 lam + 2.0865 lam^3 - 1.7068 lam^5 + 0.72603 lam^6),
the wall factor of a sphere on the axis of an infinitely long cylinder (``wall_factor``). The ends' effect
decays along the tube like exp(-4.47 z / Rc) (the first axisymmetric Stokes eigenmode of a tube), so one Rc
of clearance leaves it at ~1 %.

The scheme viscosity (talk §6.3): the run behaves as a liquid of viscosity eta_eff = eta U_ref / U, so with
zeta = 0, eta_num = eta_eff - eta, to compare with the shear-flow calibration k Z D (calibration.py,
viscosity.scheme_viscosity; Z = rho c0, D the particle size; the table's 3D entries, measured on the simple
cubic lattice). ``lattice_k_3d`` is that lattice's linear theory (``calibration.lattice_prediction(dim=3)``).

The liquid is a weakly compressible Tait material from assets/ with its sound speed scaled by
``c0_factor`` (Mach ~1e-4 at the defaults; the scheme viscosity scales with it too, which is what makes it
measurable). The liquid barely moves over the run (U t / R ~ Re), so the fluid lattice stays a lattice.
SI units throughout.
"""

from dataclasses import dataclass

import numpy as np

from .. import geometry, validation
from ..materials import Material, load_material
from ..scene import Body, Domain, ParticleSet, Scene, runaway_speed
from . import SceneEntry, register

G = 9.81
# Haberman & Sayre (1958): numerator and denominator coefficients of K(lam) (powers of lam)
_HS_NUM = {0: 1.0, 5: -0.75857}
_HS_DEN = {0: 1.0, 1: -2.1050, 3: 2.0865, 5: -1.7068, 6: 0.72603}
LAM_MAX = 0.5  # keep d / Dc small (shared/references.md); the formula is fitted to ~0.6
MODES = ("settling", "towed", "held")


def wall_factor(lam: float) -> float:
    """Haberman & Sayre's K(lam) of a sphere on the axis of a cylinder, lam = R / Rc (U = U_Stokes / K)."""
    if not (0.0 <= lam <= LAM_MAX):
        raise ValueError(f"wall_factor needs 0 <= lam = R / Rc <= {LAM_MAX}, got {lam!r}")
    num = sum(c * lam**k for k, c in _HS_NUM.items())
    den = sum(c * lam**k for k, c in _HS_DEN.items())
    return float(num / den)


def stokes_velocity(radius: float, rho_s: float, rho_f: float, eta: float, g: float = G) -> float:
    """Unbounded Stokes settling speed 2/9 (rho_s - rho_f) g R^2 / eta [m/s] (positive = falling)."""
    return 2.0 / 9.0 * (rho_s - rho_f) * g * radius**2 / eta


def lattice_k_3d(alpha: float = 0.6, kernel: str = "cubic", form: str = "consistent") -> dict:
    """``calibration.lattice_prediction`` on the simple cubic lattice, long-wave limit (k of M6's dissipation,
    the viscous operator's gain g, k / g): what a 3D shear layer measures (docs/verification.md)."""
    from ..calibration import lattice_prediction

    return lattice_prediction(alpha, kernel, form, dim=3)


@dataclass
class FallingSphereParams:
    """liquid: a viscous Tait material of assets/materials.json ('glycerin', 'paraffin_liquid', ...);
    radius R [m]; density_ratio rho_s / rho_f (> 1 falls, 1 neutral); n particles per sphere diameter;
    lam = R / Rc (sphere over cylinder radius, <= 0.5); end_gap: liquid between the sphere and the floor or
    lid, in units of Rc; c0_factor: scales the liquid's sound speed; t_visc: end time in units of R^2 / nu;
    g [m/s^2]: gravity (along -z); mode 'settling' (free sphere under gravity), 'towed' (no gravity, the
    sphere prescribed at -U_ref through liquid at rest: the drag alone, without the hydrostatic pressure) or
    'held' (gravity, the sphere fixed: its contact force over time is the scheme's buoyancy, rho_f g V);
    body_particles: 'lattice' (the sphere and the tube's side wall are the liquid lattice's points inside
    them, geometry.lattice_ball / lattice_tube) or 'layers' (Fibonacci shells and staggered rings)."""

    liquid: str = "glycerin"
    radius: float = 1e-3
    density_ratio: float = 3.0
    n: int = 8
    lam: float = 1.0 / 3.0
    end_gap: float = 1.0
    c0_factor: float = 0.005
    t_visc: float = 6.0
    g: float = G
    mode: str = "settling"
    body_particles: str = "lattice"

    def __post_init__(self):
        validation.positive("falling_sphere", self, "radius", "density_ratio", "c0_factor", "t_visc", "g")
        validation.interval("falling_sphere", self, "lam", 0.0, LAM_MAX, "(]", why="R / Rc; Haberman & Sayre, small d / Dc")
        validation.interval("falling_sphere", self, "end_gap", 0.5, 10.0, why="cylinder radii")
        validation.choice("falling_sphere", self, "mode", MODES)
        validation.choice("falling_sphere", self, "body_particles", geometry.BODY_PARTICLES)
        validation.count("falling_sphere", self, "n", 7, f"the sphere's {geometry.LAYERS} particle shells need "
                                                         f"R > {geometry.LAYERS} dx")
        if self.mode == "towed" and self.density_ratio == 1.0:
            raise ValueError("falling_sphere.mode 'towed' needs density_ratio != 1 (it sets the towing speed U_ref)")
        try:
            base = load_material(self.liquid)
        except (KeyError, ValueError) as err:
            raise ValueError(f"falling_sphere.liquid: unknown material {self.liquid!r} ({err})") from None
        if base.eos != "tait" or not base.eta > 0.0:
            raise ValueError(f"falling_sphere.liquid must be a viscous Tait liquid, {self.liquid!r} has eos "
                             f"{base.eos!r}, eta {base.eta!r}")

    @property
    def dx(self) -> float:
        return 2.0 * self.radius / self.n

    def geometry(self) -> dict:
        """Cylinder radius Rc, height H (both whole multiples of dx, so the lattice is symmetric about the
        sphere centre) and the sphere centre [m]."""
        dx = self.dx
        rc = max(np.round(self.radius / self.lam / dx), np.ceil(self.radius / dx) + 1) * dx
        gap = np.round(self.end_gap * rc / dx) * dx
        half = np.round((self.radius + gap) / dx) * dx
        return {"Rc": float(rc), "H": float(2 * half), "center": (0.0, 0.0, float(half)), "lam": float(self.radius / rc)}

    def liquid_material(self) -> Material:
        base = load_material(self.liquid)
        return Material(name=base.name, eos="tait", rho0=base.rho0, c0=base.c0 * self.c0_factor, gamma=base.gamma,
                        eta=base.eta, source=f"{base.source}; c0 x {self.c0_factor:g} (falling_sphere)")

    def net_weight(self) -> float:
        """(rho_s - rho_f) g V [N]: the drag at terminal speed, 6 pi eta R U_ref K."""
        return (self.density_ratio - 1.0) * self.liquid_material().rho0 * self.g * 4.0 / 3.0 * np.pi * self.radius**3

    @property
    def nu(self) -> float:
        m = self.liquid_material()
        return m.eta / m.rho0

    def reference(self) -> dict:
        """U_Stokes, the wall factor K of the built geometry's lam, U_ref = U_Stokes / K [m/s], Reynolds
        number 2 R U_ref / nu, Mach U_ref / c0, and the Stokes relaxation time 2/9 (rho_s + rho_f / 2) R^2 / eta."""
        liq = self.liquid_material()
        lam = self.geometry()["lam"]
        u_st = stokes_velocity(self.radius, self.density_ratio * liq.rho0, liq.rho0, liq.eta, self.g)
        k = wall_factor(lam)
        u = u_st / k
        return {"U_stokes": u_st, "K": k, "lam": lam, "U_ref": u, "Re": 2.0 * self.radius * abs(u) / self.nu,
                "Mach": abs(u) / liq.c0, "tau": 2.0 / 9.0 * (self.density_ratio + 0.5) * liq.rho0 * self.radius**2 / liq.eta}


def tube_wall(rc: float, height: float, dx: float, layers: int = geometry.LAYERS, lattice_points=None):
    """A closed vertical cylinder: side wall of ``layers`` rings of radius Rc + (k + 1/2) dx at heights
    (i + 1/2) dx over [0, H], normals pointing in (-r), or, given the liquid's ``lattice_points``, those of them
    within ``layers`` dx outside r = Rc (geometry.lattice_tube); floor and lid of ``layers`` planes
    (geometry.wall_layers) over the disk r < Rc + layers dx. Lengths in m. Returns {'side' | 'floor' | 'lid':
    (x [n, 3], normal [n, 3], depth [n])}."""
    out = {"side": _ring_side(rc, height, dx, layers) if lattice_points is None
           else geometry.lattice_tube(lattice_points, rc, dx, layers)}
    outer = rc + layers * dx
    span = [(-outer, outer), (-outer, outer)]
    for name, surface, side in (("floor", 0.0, +1), ("lid", height, -1)):
        x, nrm, d = geometry.wall_layers(3, 2, surface, side, span, dx, layers)
        keep = np.hypot(x[:, 0], x[:, 1]) < outer
        out[name] = (x[keep], nrm[keep], d[keep])
    return out


def _ring_side(rc: float, height: float, dx: float, layers: int):
    nz = int(round(height / dx))
    xs, ns, ds = [], [], []
    for k in range(layers):
        r = rc + (k + 0.5) * dx
        nphi = max(8, int(round(2.0 * np.pi * r / dx)))
        for iz in range(nz):
            phi = (np.arange(nphi) + 0.5 * ((iz + k) % 2)) * 2.0 * np.pi / nphi  # staggered rings
            c, s = np.cos(phi), np.sin(phi)
            xs.append(np.stack([r * c, r * s, np.full(nphi, (iz + 0.5) * dx)], 1))
            ns.append(np.stack([-c, -s, np.zeros(nphi)], 1))
            ds.append(np.full(nphi, (k + 0.5) * dx))
    return np.concatenate(xs), np.concatenate(ns), np.concatenate(ds)


def build(p: FallingSphereParams) -> Scene:
    liq = p.liquid_material()
    geo = p.geometry()
    rc, height, center, dx = geo["Rc"], geo["H"], np.asarray(geo["center"]), p.dx
    outer = rc + geometry.LAYERS * dx
    points = geometry.lattice((-outer, -outer, 0.0), (outer, outer, height), dx)  # the liquid's lattice, widened
    x = points[(np.hypot(points[:, 0], points[:, 1]) < rc) & (np.linalg.norm(points - center, axis=1) > p.radius)]
    towed = p.mode == "towed"
    g = 0.0 if towed else p.g
    pres = liq.rho0 * g * (height - x[:, 2])
    rho = liq.rho0 * (1.0 + liq.gamma * pres / (liq.rho0 * liq.c0**2)) ** (1.0 / liq.gamma)  # Tait: carries p
    pad = (geometry.LAYERS + 1) * dx
    scene = Scene(name="falling_sphere", dim=3,
                  domain=Domain(lo=(-rc - pad, -rc - pad, -pad), hi=(rc + pad, rc + pad, height + pad)),
                  materials={"liquid": liq}, end_time=p.t_visc * p.radius**2 / p.nu, params=vars(p).copy(),
                  gravity=(0.0, 0.0, -g), speed_limit=runaway_speed(p.reference()["U_ref"]))
    scene.add(ParticleSet("liquid", x=x, rho=rho, m=rho * dx**3, p=pres))
    lattice = p.body_particles == "lattice"
    walls = tube_wall(rc, height, dx, lattice_points=points if lattice else None)
    if lattice:
        xs, ns, ds = geometry.lattice_ball(points, center, p.radius, dx)
    else:
        xs, ns, ds = geometry.sphere(tuple(center), p.radius, dx)
    for name, (xw, nw, dw) in walls.items():
        scene.add_body(Body(name, "liquid", xw, nw, dw, rho=liq.rho0, m=liq.rho0 * dx**3))
    rho_s = p.density_ratio * liq.rho0
    mass, inertia = geometry.sphere_mass_properties(p.radius, rho_s)
    motion = {"settling": dict(motion="free"), "held": dict(motion="fixed"),
              "towed": dict(motion="prescribed", velocity=(0.0, 0.0, -p.reference()["U_ref"]))}[p.mode]
    scene.add_body(Body("sphere", "liquid", xs, ns, ds, rho=liq.rho0, m=liq.rho0 * dx**3, center=tuple(center),
                        density=rho_s, mass=mass, inertia=inertia, **motion))
    return scene


def _sphere(sim) -> int:
    return sim.model.bodies.names.index("sphere")


def sphere_state(sim) -> tuple:
    """Sphere centre [m] (absolute) and velocity [m/s]."""
    b = sim.model.bodies
    k = _sphere(sim)
    return b.X[k] + sim.model.origin, b.V[k].copy()


def history(sim, p: FallingSphereParams, samples: int = 40, progress=None) -> np.ndarray:
    """Run to the end time; rows (t [s], sphere z [m], sphere w = v_z [m/s], contact force F_z [N]).
    ``progress(row, step)``, if given, sees each row as it is taken (a long GPU run killed by a time limit
    then still leaves its history in the log)."""
    k = _sphere(sim)
    rows = []

    def row():
        x, v = sphere_state(sim)
        rows.append((sim.t, x[2], v[2], float(sim.model.bodies.force[k][2])))
        if progress is not None:
            progress(rows[-1], sim.step_count)

    row()
    for s in range(1, samples + 1):
        sim.run(t_end=sim.scene.end_time * s / samples)
        row()
    return np.array(rows)


def fit_tail(t: np.ndarray, y: np.ndarray, fit_from: float = 0.4) -> dict:
    """y at the end of a history and extrapolated: a least-squares fit of y(t) = y_inf + A exp(-t / tau) over
    t >= fit_from t_end (scipy), with the last sample and the relative change over the last 20 % of the run
    (how settled it is)."""
    from scipy.optimize import curve_fit

    sel = t >= fit_from * t[-1]
    out = {"end": float(y[-1]), "inf": float(y[-1]), "tau_fit": float("nan"), "settled": float("nan")}
    scale = max(abs(y[-1]), 1e-300)
    if sel.sum() >= 4 and np.all(np.isfinite(y[sel])):
        try:
            (y_inf, _, tau), _ = curve_fit(lambda tt, yi, aa, ta: yi + aa * np.exp(-tt / ta), t[sel], y[sel],
                                           p0=(y[-1], -scale, 0.2 * t[-1]), maxfev=20000)
            if np.isfinite(y_inf) and tau > 0:
                out.update(inf=float(y_inf), tau_fit=float(tau))
        except RuntimeError:
            pass
    tail = y[t >= 0.8 * t[-1]]
    out["settled"] = float((tail[-1] - tail[0]) / scale) if len(tail) > 1 else float("nan")
    return out


def terminal_velocity(h: np.ndarray, p: FallingSphereParams | None = None, fit_from: float = 0.4) -> dict:
    """Settling: the falling speed U = -w (``fit_tail``: U_end, U_inf). Held: the buoyancy F_z against
    F_ref = rho_f g V (no speed). Towed (``p.mode``): the drag F_z
    fitted the same way (F_end, F_inf), and the settling speed it implies, U = U_ref F_ref / F with
    F_ref = (rho_s - rho_f) g V = 6 pi eta R U_ref K (drag is linear in U at Stokes' Re)."""
    mode = "settling" if p is None else p.mode
    f = fit_tail(h[:, 0], -h[:, 2] if mode == "settling" else h[:, 3], fit_from)
    if mode == "settling":
        return {"U_end": f["end"], "U_inf": f["inf"], "tau_fit": f["tau_fit"], "settled": f["settled"]}
    if mode == "held":  # no speed: the force is the buoyancy; U_* = nan
        b0 = p.liquid_material().rho0 * p.g * 4.0 / 3.0 * np.pi * p.radius**3
        return {"F_end": f["end"], "F_inf": f["inf"], "F_ref": b0, "U_end": float("nan"), "U_inf": float("nan"),
                "tau_fit": f["tau_fit"], "settled": f["settled"]}
    ref = p.reference()
    f_ref = p.net_weight()
    return {"F_end": f["end"], "F_inf": f["inf"], "F_ref": f_ref, "U_end": ref["U_ref"] * f_ref / f["end"],
            "U_inf": ref["U_ref"] * f_ref / f["inf"], "tau_fit": f["tau_fit"], "settled": f["settled"]}


def scheme_viscosity_estimates(u: float, p: FallingSphereParams, k_table: float | None = None) -> dict:
    """eta_eff = eta U_ref / U and eta_num = eta_eff - eta (meaningful with zeta = 0) against k Z D of the
    shear-flow calibration (``k_table``: the table's k, calibration.eta_num_coefficient; and the 3D lattice
    theory's k of ``lattice_k_3d``)."""
    liq = p.liquid_material()
    ref = p.reference()
    zd = liq.rho0 * liq.c0 * p.dx
    eta_eff = liq.eta * ref["U_ref"] / u if u != 0 else float("inf")
    out = {"eta": liq.eta, "eta_eff": float(eta_eff), "eta_num": float(eta_eff - liq.eta), "ZD": float(zd),
           "k_inferred": float((eta_eff - liq.eta) / zd), "eta_num_lattice3d": lattice_k_3d()["k"] * zd}
    if k_table is not None:
        out["eta_num_table"] = float(k_table * zd)
        out["eta_num_vs_table"] = float(out["eta_num"] / out["eta_num_table"] - 1.0)
    out["eta_num_vs_lattice3d"] = float(out["eta_num"] / out["eta_num_lattice3d"] - 1.0)
    return out


def crossings(sim, p: FallingSphereParams) -> dict:
    """Fluid particles inside the sphere (centre closer than R - dx / 4 to the sphere centre), outside the
    tube (r > Rc) or beyond the floor or lid: counts (0 when the walls hold)."""
    geo = p.geometry()
    f = sim.field("body") < 0
    x = sim.field("x")[f]
    c, _ = sphere_state(sim)
    inside = int(np.sum(np.linalg.norm(x - c, axis=1) < p.radius - 0.25 * p.dx))
    out = int(np.sum((np.hypot(x[:, 0], x[:, 1]) > geo["Rc"]) | (x[:, 2] < 0.0) | (x[:, 2] > geo["H"])))
    return {"in_sphere": inside, "out_of_tube": out}


def buoyancy_at_rest(sim) -> float:
    """Upward contact force on the sphere [N] in the initial state (the liquid at hydrostatic rest): the
    discrete buoyancy, to compare with rho_f g V (solver.stable_dt evaluates the right-hand side only)."""
    sim.solver.stable_dt(sim.state)
    return float(sim.solver.body_force[_sphere(sim)][2])


def measure(p: FallingSphereParams, config=None, device="cpu", samples: int = 40, progress=None) -> dict:
    """One run to the end time: the history (t, z, w, F_z), the terminal velocity (``terminal_velocity``), its
    error against U_ref (U_err: the fitted U_inf; U_err_end: the last sample), the discrete buoyancy at rest
    against rho_f g V, the scheme-viscosity estimates (``scheme_viscosity_estimates``, with zeta = 0 only the
    'nominal' ones mean eta_num; 'buoyancy-corrected': the measured drag rho_s g V - B_rest instead of the
    nominal (rho_s - rho_f) g V), wall crossings, particles, steps, wall time and device. ``progress``: as in
    ``history``."""
    import time

    from ..calibration import eta_num_coefficient
    from ..config import SolverConfig
    from ..simulation import Simulation

    config = config or SolverConfig()
    sim = Simulation(build(p), config, device=device)
    liq = p.liquid_material()
    vol = 4.0 / 3.0 * np.pi * p.radius**3
    b_rest = buoyancy_at_rest(sim)
    vol0 = float(np.sum(sim.field("m")[sim.field("body") < 0] / sim.field("rho")[sim.field("body") < 0]))
    start = time.perf_counter()
    h = history(sim, p, samples, progress)
    wall = time.perf_counter() - start
    f = sim.field("body") < 0
    vol1 = float(np.sum(sim.field("m")[f] / sim.field("rho")[f]))
    ref = p.reference()
    term = terminal_velocity(h, p)
    try:
        k_table = eta_num_coefficient(config.scheme, config.kernel, config.alpha, 3, config.moment_correction)
    except ValueError:
        k_table = None
    visc = scheme_viscosity_estimates(term["U_inf"], p, k_table)
    # the drag that balances the sphere at terminal speed is its weight less the discrete buoyancy
    drag_factor = (p.density_ratio * liq.rho0 * vol * p.g - b_rest) / p.net_weight() \
        if p.density_ratio != 1.0 and p.mode == "settling" else float("nan")
    visc_b = scheme_viscosity_estimates(term["U_inf"] / drag_factor, p, k_table) if np.isfinite(drag_factor) else {}
    return {"params": vars(p).copy(), "geometry": p.geometry(), "reference": ref, "scheme": config.scheme,
            "zeta": config.zeta, "k_num": sim.solver.k_num, "history": h.tolist(), **term,
            "U_err": float(term["U_inf"] / ref["U_ref"] - 1.0), "U_err_end": float(term["U_end"] / ref["U_ref"] - 1.0),
            "buoyancy_rest": b_rest,
            "buoyancy_err": float(b_rest / (liq.rho0 * p.g * vol) - 1.0) if p.mode != "towed" else float("nan"),
            "viscosity_nominal": visc, "viscosity_buoyancy_corrected": visc_b, "liquid_volume_drift": vol1 / vol0 - 1.0,
            **crossings(sim, p), "n_particles": sim.n_particles, "steps": sim.step_count, "wall_s": wall,
            "device": str(sim.device), "precision": config.precision, "integrator": config.integrator}


def verify_runner(case, config, resolution, device):
    """VerifyCase runner: (errors, particles, steps) of ``measure`` at n = resolution (verify.py)."""
    from .. import scenes

    p = scenes.get(case.scene).params(**{**case.params, case.resolution: resolution})
    r = measure(p, config, device)
    errs = {"U_err": r["U_err"], "U_err_end": r["U_err_end"], "buoyancy_err": r["buoyancy_err"],
            "wall_crossing": float(r["in_sphere"] + r["out_of_tube"]), "k_inferred": r["viscosity_nominal"]["k_inferred"]}
    return errs, r["n_particles"], r["steps"]


def errors(sim, p: FallingSphereParams) -> dict:
    """U_err: the falling speed now against U_ref = U_Stokes / K (signed, relative; towed: the speed the drag
    implies, U_ref F_ref / F; the settled value: ``history`` / ``terminal_velocity``), and wall crossings (fluid particles inside the sphere or outside
    the tube; 0 when the walls hold)."""
    _, v = sphere_state(sim)
    ref = p.reference()
    c = crossings(sim, p)
    if p.mode == "held":  # the buoyancy error now
        b0 = p.liquid_material().rho0 * p.g * 4.0 / 3.0 * np.pi * p.radius**3
        return {"buoyancy_err": float(sim.model.bodies.force[_sphere(sim)][2] / b0 - 1.0),
                "wall_crossing": float(c["in_sphere"] + c["out_of_tube"])}
    if p.mode == "towed":  # the settling speed the drag now implies
        f = float(sim.model.bodies.force[_sphere(sim)][2])
        u_err = p.net_weight() / f - 1.0 if f > 0.0 else float("inf")
    else:
        u_err = -v[2] / ref["U_ref"] - 1.0
    return {"U_err": float(u_err), "wall_crossing": float(c["in_sphere"] + c["out_of_tube"])}


def check(sim, p: FallingSphereParams) -> None:
    """Smoke check: no fluid particle enters the sphere or leaves the tube, the sphere stays on the axis,
    and a settling sphere heavier than the liquid moves down (one lighter, up)."""
    c = crossings(sim, p)
    assert c["in_sphere"] == 0 and c["out_of_tube"] == 0, c
    x, v = sphere_state(sim)
    assert np.hypot(x[0], x[1]) < 0.05 * p.dx, x
    if p.mode == "settling" and p.density_ratio != 1.0:
        assert np.sign(v[2]) == -np.sign(p.density_ratio - 1.0), v


register(SceneEntry("falling_sphere", FallingSphereParams, build, errors, check,
                    "sphere settling in a viscous liquid in a closed cylinder (Stokes / Haberman & Sayre; scheme viscosity)"))
