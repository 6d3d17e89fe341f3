"""Viscous flow between two no-slip walls, periodic along the channel (issue 6: walls hold, no-slip is exact).

mode 'poiseuille': the liquid starts at rest and is driven by a uniform acceleration g along x;
mode 'couette': the top wall starts moving at u_wall (prescribed body), the bottom one stays fixed.
Both have exact series solutions from rest (H the gap, nu = eta / rho):
  Poiseuille  u = g y (H - y) / (2 nu) - sum_{n odd} 4 g H^2 / (nu pi^3 n^3) sin(n pi y / H) exp(-n^2 pi^2 nu t / H^2)
  Couette     u = U y / H + sum_{n >= 1} 2 U (-1)^n / (n pi) sin(n pi y / H) exp(-n^2 pi^2 nu t / H^2)
The walls are three particle layers each (geometry.wall_layers) with the mirror contact and the Morris
no-slip extrapolation (passes.contact), so the no-slip planes are y = 0 and y = H exactly.
A weakly compressible liquid (Tait, c0 = ``c0``) keeps the run short; Mach = u / c0 stays below 0.01.
"""

from dataclasses import dataclass

import numpy as np

from .. import geometry, validation
from ..materials import Material
from ..scene import Body, Domain, ParticleSet, Scene, runaway_speed
from . import SceneEntry, register


@dataclass
class ChannelFlowParams:
    """ny particles across the gap H [m]; nx along the periodic length; eta [Pa s]; rho [kg/m^3];
    c0 [m/s]; mode 'poiseuille' (acceleration g [m/s^2]) or 'couette' (top wall speed u_wall [m/s]);
    t_end as a fraction of the viscous time H^2 / nu."""

    ny: int = 20
    nx: int = 8
    gap: float = 1e-3
    eta: float = 0.1
    rho: float = 1000.0
    c0: float = 1.0
    mode: str = "poiseuille"
    g: float = 0.8
    u_wall: float = 1e-3
    t_visc: float = 0.1

    def __post_init__(self):
        validation.positive("channel_flow", self, "gap", "eta", "rho", "c0", "t_visc")
        validation.finite("channel_flow", self, "g", "u_wall")
        validation.choice("channel_flow", self, "mode", ("poiseuille", "couette"))
        validation.count("channel_flow", self, "ny", 6)
        validation.count("channel_flow", self, "nx", 8, "three kernel supports of 2.4 dx (alpha 0.6) along the period")

    @property
    def nu(self) -> float:
        return self.eta / self.rho


def exact_u(y, t, p: ChannelFlowParams, terms: int = 200):
    """The series solution of the module docstring at heights y [m] and time t [s]."""
    y = np.asarray(y, dtype=np.float64)
    h, nu = p.gap, p.nu
    n = np.arange(1, terms + 1)[:, None]
    decay = np.exp(-(n * np.pi / h) ** 2 * nu * t)
    s = np.sin(n * np.pi * y[None, :] / h)
    if p.mode == "poiseuille":
        odd = (n % 2 == 1)
        series = np.sum(np.where(odd, 4.0 * p.g * h * h / (nu * np.pi**3 * n**3), 0.0) * s * decay, axis=0)
        return p.g * y * (h - y) / (2.0 * nu) - series
    return p.u_wall * y / h + np.sum(2.0 * p.u_wall * (-1.0) ** n / (n * np.pi) * s * decay, axis=0)


def build(p: ChannelFlowParams) -> Scene:
    dx = p.gap / p.ny
    length = p.nx * dx
    liquid = Material(name="liquid", eos="tait", rho0=p.rho, c0=p.c0, gamma=7.0, eta=p.eta,
                      source="weakly compressible test liquid (channel_flow scene)")
    x = geometry.lattice((0.0, 0.0), (length, p.gap), dx)
    span = [(0.0, length)]
    xb, nb, db = geometry.wall_layers(2, 1, 0.0, +1, span, dx)
    xt, nt, dt = geometry.wall_layers(2, 1, p.gap, -1, span, dx)
    pad = (geometry.LAYERS + 1) * dx
    scene = Scene(name="channel_flow", dim=2, domain=Domain(lo=(0.0, -pad), hi=(length, p.gap + pad), periodic=(True, False)),
                  materials={"liquid": liquid}, end_time=p.t_visc * p.gap**2 / p.nu, params=vars(p).copy(),
                  gravity=(p.g if p.mode == "poiseuille" else 0.0, 0.0, 0.0),
                  speed_limit=runaway_speed(p.g * p.gap**2 / (8.0 * p.nu) if p.mode == "poiseuille" else p.u_wall))
    scene.add(ParticleSet("liquid", x=x, rho=p.rho, m=p.rho * dx * dx, p=0.0))
    scene.add_body(Body("bottom", "liquid", xb, nb, db, rho=p.rho, m=p.rho * dx * dx))
    top = dict(motion="prescribed", velocity=(p.u_wall, 0.0, 0.0)) if p.mode == "couette" else {}
    scene.add_body(Body("top", "liquid", xt, nt, dt, rho=p.rho, m=p.rho * dx * dx, **top))
    return scene


def _fluid(sim):
    return sim.field("body") < 0


def errors(sim, p: ChannelFlowParams) -> dict:
    """L1 of u_x against the series solution relative to its largest value, and the largest wall crossing
    (fluid particles beyond a no-slip plane, in units of the gap; 0 when the walls hold)."""
    f = _fluid(sim)
    y = sim.field("x")[f, 1]
    u = sim.field("u")[f]
    ex = exact_u(y, sim.t, p)
    crossing = max(0.0, -y.min(), y.max() - p.gap) / p.gap
    return {"u_L1": float(np.mean(np.abs(u - ex)) / np.abs(ex).max()), "wall_crossing": float(crossing)}


def check(sim, p: ChannelFlowParams) -> None:
    """Smoke check: no fluid particle crosses a wall and the flow goes the driven way."""
    e = errors(sim, p)
    assert e["wall_crossing"] == 0.0, e
    assert sim.field("u")[_fluid(sim)].mean() > 0.0


register(SceneEntry("channel_flow", ChannelFlowParams, build, errors, check,
                    "Poiseuille / Couette flow between no-slip walls vs the series solution from rest"))
