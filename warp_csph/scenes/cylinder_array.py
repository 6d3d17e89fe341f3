"""Stokes flow through a periodic square array of parallel cylinders (method.md §8; issue 6).

One periodic cell of side s holds a fixed cylinder of diameter d (three particle layers, taken from the
liquid's lattice by default, geometry.lattice_ball, or concentric rings, geometry.cylinder) in a viscous liquid driven along x by a uniform acceleration g. With U the
superficial velocity (liquid flux over the whole cell) the dimensionless drag F / (eta U) is compared
with Sangani & Acrivos (1982, Table 1), interpolated in the solid fraction c = pi d^2 / (4 s^2), and
C_D = F / (0.5 rho U^2 d) = 2 (F / (eta U)) / Re, Re = rho U d / eta (shared/references.md).

Sangani & Acrivos drive the flow by a mean pressure gradient G; their F, the force of the fluid on a
cylinder, includes G pi d^2 / 4, the push of the linear part of the pressure on the cylinder's volume,
so that F = G s^2 (the pressure drop across the cell's full face). A body force rho g on the liquid
gives the same velocity field with G = rho g, but the force measured on the cylinder is then the liquid's
share only, F_cyl = rho g (s^2 - pi d^2 / 4) = (1 - c) F at steady state. The scene therefore reports
F = F_cyl + rho g pi d^2 / 4 (comparing F_cyl with their F would read (1 - c) = 20 % low at d/s = 0.5).

Cases of the talk (Re = 0.005): paraffin d = 0.1 mm, U = 4.40 mm/s; glycerin d = 1 mm, U = 5.92 mm/s;
d/s = 0.5 and 0.3. The viscosity follows from Re (paraffin: 0.0686 Pa s; glycerin: 1.49 Pa s, glycerol
near 20 C); the density and sound speed are the material's. g is set so that the exact drag gives the
target U. The liquid's real sound speed makes the run stiff (Mach ~ 1e-6: ~1e5 steps to steady state; a
GPU run); ``c0_factor`` < 1 lowers it for tests. The error norm uses the drag measured on the cylinder
(mean over the last ``average`` fraction of the run) and the measured U.
"""

from dataclasses import dataclass

import numpy as np

from .. import geometry, validation
from ..materials import Material, load_material
from ..scene import Body, Domain, ParticleSet, Scene, runaway_speed
from . import SceneEntry, register

# Sangani & Acrivos (1982), Table 1: solid fraction c -> F / (eta U) per unit length (shared/references.md)
SANGANI_ACRIVOS = np.array([(0.05, 15.56), (0.10, 24.83), (0.20, 51.53), (0.30, 102.90), (0.40, 217.89),
                            (0.50, 532.55)])
CASES = {"paraffin": ("paraffin_liquid", 1e-4, 4.40e-3), "glycerin": ("glycerin", 1e-3, 5.92e-3)}


def sangani_acrivos(c: float) -> float:
    """F / (eta U) at solid fraction c, log-log interpolated in Table 1 (0.05 <= c <= 0.5)."""
    if not (SANGANI_ACRIVOS[0, 0] <= c <= SANGANI_ACRIVOS[-1, 0]):
        raise ValueError(f"solid fraction {c!r} outside Sangani & Acrivos' table [0.05, 0.5]")
    return float(np.exp(np.interp(np.log(c), np.log(SANGANI_ACRIVOS[:, 0]), np.log(SANGANI_ACRIVOS[:, 1]))))


@dataclass
class CylinderArrayParams:
    """liquid 'paraffin' or 'glycerin' (sets d, U); d_over_s; n particles across the cell; Re; c0_factor:
    scales the liquid's sound speed; t_visc: end time in units of s^2 / nu; average: fraction of the run
    over which the drag is averaged; body_particles: 'layers' (concentric rings, default: a no-slip radius ~0.24 dx
    smaller than the surface) or 'lattice' (the cylinder's particles are the liquid lattice's points inside it: no
    gap at the surface, K 3-4 points closer at c0 / 200, but at the real sound speed the flow through the array
    dies away over ~4e5 steps at 80 across, docs/verification.md "Curved bodies from the fluid's lattice")."""

    liquid: str = "paraffin"
    d_over_s: float = 0.5
    n: int = 40
    re: float = 0.005
    c0_factor: float = 1.0
    t_visc: float = 0.5
    average: float = 0.2
    body_particles: str = "layers"

    def __post_init__(self):
        validation.choice("cylinder_array", self, "liquid", CASES)
        validation.choice("cylinder_array", self, "body_particles", geometry.BODY_PARTICLES)
        validation.interval("cylinder_array", self, "d_over_s", 0.25, 0.75, why="Sangani & Acrivos' range")
        validation.positive("cylinder_array", self, "re", "c0_factor", "t_visc")
        validation.interval("cylinder_array", self, "average", 0.0, 1.0, "(]")
        if self.n * self.d_over_s < 8 * geometry.LAYERS / 3:
            raise ValueError(f"cylinder_array.n = {self.n!r} gives fewer than 8 particles across the cylinder")

    @property
    def d(self) -> float:
        return CASES[self.liquid][1]

    @property
    def u_target(self) -> float:
        return CASES[self.liquid][2]

    @property
    def s(self) -> float:
        return self.d / self.d_over_s

    @property
    def solid_fraction(self) -> float:
        return np.pi * self.d**2 / (4.0 * self.s**2)

    def liquid_material(self) -> Material:
        base = load_material(CASES[self.liquid][0])
        eta = base.rho0 * self.u_target * self.d / self.re
        return Material(name=base.name, eos="tait", rho0=base.rho0, c0=base.c0 * self.c0_factor, gamma=base.gamma,
                        eta=eta, source=f"{base.source}; eta set by Re = {self.re} (cylinder_array)")


def build(p: CylinderArrayParams) -> Scene:
    liq = p.liquid_material()
    s, d = p.s, p.d
    dx = s / p.n
    points = geometry.lattice((0.0, 0.0), (s, s), dx)
    center = (0.5 * s, 0.5 * s)
    x = points[np.hypot(points[:, 0] - center[0], points[:, 1] - center[1]) > 0.5 * d]
    g = sangani_acrivos(p.solid_fraction) * liq.eta * p.u_target / (liq.rho0 * s * s)  # G = rho g, F = G s^2
    nu = liq.eta / liq.rho0
    scene = Scene(name="cylinder_array", dim=2, domain=Domain(lo=(0.0, 0.0), hi=(s, s), periodic=(True, True)),
                  materials={"liquid": liq}, end_time=p.t_visc * s * s / nu, params=vars(p).copy(), gravity=(g, 0.0, 0.0),
                  speed_limit=runaway_speed(p.u_target))
    scene.add(ParticleSet("liquid", x=x, rho=liq.rho0, m=liq.rho0 * dx * dx, p=0.0))
    if p.body_particles == "lattice":
        xc, nc, dc = geometry.lattice_ball(points, center, 0.5 * d, dx)
    else:
        xc, nc, dc = geometry.cylinder(center, 0.5 * d, dx)
    scene.add_body(Body("cylinder", "liquid", xc, nc, dc, rho=liq.rho0, m=liq.rho0 * dx * dx))
    return scene


def superficial_velocity(sim, p: CylinderArrayParams) -> float:
    """Liquid volume flux along x over the whole cell area [m/s]."""
    f = sim.field("body") < 0
    vol = sim.field("m")[f] / sim.field("rho")[f]
    return float(np.sum(vol * sim.field("u")[f]) / p.s**2)


def drag(sim, p: CylinderArrayParams) -> float:
    """Sangani & Acrivos' drag per unit length [N/m]: the contact force on the cylinder plus the equivalent
    pressure gradient's push rho g pi d^2 / 4 on its volume (module docstring)."""
    rho_g = p.liquid_material().rho0 * float(sim.scene.gravity[0])
    return float(sim.model.bodies.force[0][0]) + rho_g * np.pi * p.d**2 / 4.0


def drag_history(sim, p: CylinderArrayParams, samples: int = 20, on_sample=None) -> np.ndarray:
    """Run to the end; rows (t [s], drag per unit length F [N/m] (``drag``), superficial U [m/s]).
    ``on_sample(k, row)``, if given, sees each row as it is taken (a long run that is stopped keeps its samples)."""
    rows = []
    for k in range(1, samples + 1):
        sim.run(t_end=sim.scene.end_time * k / samples)
        rows.append((sim.t, drag(sim, p), superficial_velocity(sim, p)))
        if on_sample is not None:
            on_sample(k, rows[-1])
    return np.array(rows)


def drag_errors(h: np.ndarray, p: CylinderArrayParams, eta: float) -> dict:
    """K = F / (eta U) from the last ``average`` of the history, its error against Sangani & Acrivos,
    C_D with the measured U against S&A's at the nominal Re (the talk's measure: under a fixed driving force
    C_D / C_D_exact = (K / K_SA)^2, the error counted twice; at the run's own Re the ratio is K's), and the
    steadiness (relative change of U over the averaging window)."""
    tail = h[h[:, 0] >= h[-1, 0] * (1.0 - p.average)]
    f, u = tail[:, 1].mean(), tail[:, 2].mean()
    k_exact = sangani_acrivos(p.solid_fraction)
    k = f / (eta * u)
    c_d, c_d_exact = 2.0 * k / (p.liquid_material().rho0 * u * p.d / eta), 2.0 * k_exact / p.re
    return {"K": float(k), "K_err": float(k / k_exact - 1.0), "C_D": float(c_d), "C_D_exact": float(c_d_exact),
            "C_D_err": float(c_d / c_d_exact - 1.0), "U_drift": float((tail[-1, 2] - tail[0, 2]) / u)}


def errors(sim, p: CylinderArrayParams) -> dict:
    """K from the current drag and U (the time-averaged value: ``drag_history`` / ``drag_errors``)."""
    u = superficial_velocity(sim, p)
    eta = p.liquid_material().eta
    f = drag(sim, p)
    return {"K_err": float(f / (eta * u) / sangani_acrivos(p.solid_fraction) - 1.0) if u > 0 else float("inf")}


def check(sim, p: CylinderArrayParams) -> None:
    """Smoke check: the liquid flows along the driving force, and none enters the cylinder."""
    f = sim.field("body") < 0
    x = sim.field("x")[f]
    r = np.hypot(x[:, 0] - 0.5 * p.s, x[:, 1] - 0.5 * p.s)
    assert r.min() > 0.5 * p.d - 0.25 * p.s / p.n, r.min()
    assert superficial_velocity(sim, p) > 0.0


register(SceneEntry("cylinder_array", CylinderArrayParams, build, errors, check,
                    "Stokes flow through a periodic cylinder array (drag vs Sangani & Acrivos)"))
