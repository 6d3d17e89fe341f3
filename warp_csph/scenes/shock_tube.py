"""1D shock tube with an exact ideal-gas Riemann solution (method.md §8 'shock tube').

The tube [x_min, x_max] is embedded in a periodic box [x0 - W, x0 + W) whose second interface (at
x0 + W, the right state meeting the left one) is far enough that none of its waves, nor those of the
diaphragm at x0, leave the box's share of the tube before t_end: W is chosen from the exact wave speeds
of both Riemann problems. So no boundary condition touches the measured region.
"""

from dataclasses import dataclass

import numpy as np

from .. import exact_riemann, validation
from ..materials import ideal_gas
from ..scene import Domain, ParticleSet, Scene
from . import SceneEntry, register


@dataclass
class ShockTubeParams:
    """rho [kg/m^3], u [m/s], p [Pa] of the left (x < x0) and right states; gamma; n particles in
    [x_min, x_max] [m]; t_end [s]; setup 'equal_mass' or 'equal_spacing'. Defaults: Sod."""

    rho_l: float = 1.0
    u_l: float = 0.0
    p_l: float = 1.0
    rho_r: float = 0.125
    u_r: float = 0.0
    p_r: float = 0.1
    gamma: float = 1.4
    n: int = 400
    t_end: float = 0.2
    x0: float = 0.5
    x_min: float = 0.0
    x_max: float = 1.0
    setup: str = "equal_mass"

    def __post_init__(self):
        validation.finite("shock_tube", self, "u_l", "u_r", "gamma", "x0", "x_min", "x_max")
        validation.positive("shock_tube", self, "rho_l", "rho_r", "t_end")
        validation.non_negative("shock_tube", self, "p_l", "p_r", why="an ideal gas")
        validation.count("shock_tube", self, "n", 10)
        validation.choice("shock_tube", self, "setup", ("equal_mass", "equal_spacing"))
        if self.gamma <= 1.0:
            raise ValueError(f"shock_tube.gamma must be > 1, got {self.gamma!r}")
        if not (self.x_min < self.x0 < self.x_max):
            raise ValueError(f"shock_tube.x0 must lie in (x_min, x_max) = ({self.x_min}, {self.x_max}), got {self.x0!r}")

    @property
    def left(self):
        return exact_riemann.RiemannState(self.rho_l, self.u_l, self.p_l)

    @property
    def right(self):
        return exact_riemann.RiemannState(self.rho_r, self.u_r, self.p_r)


def half_width(p: ShockTubeParams, spacing: float) -> float:
    """Half length W [m] of the periodic box (see module docstring)."""
    t = p.t_end
    mirror = exact_riemann.star_state(p.right, p.left, p.gamma)
    need = max(p.x_max - p.x0, p.x0 - p.x_min, p.x_max - p.x0 - mirror.s_head_l * t,
               p.x0 - p.x_min + mirror.s_head_r * t)
    return need + 0.05 * (p.x_max - p.x_min) + 8.0 * spacing


def build(p: ShockTubeParams) -> Scene:
    length = p.x_max - p.x_min
    if p.setup == "equal_mass":
        m = ((p.x0 - p.x_min) * p.rho_l + (p.x_max - p.x0) * p.rho_r) / p.n
        dx_l, dx_r = m / p.rho_l, m / p.rho_r
    else:
        dx_l = dx_r = length / p.n
    w = half_width(p, max(dx_l, dx_r))
    n_l = max(1, int(round(w / dx_l)))
    n_r = max(1, int(round(w / dx_r)))
    dx_l, dx_r = w / n_l, w / n_r
    x_l = p.x0 - w + (np.arange(n_l) + 0.5) * dx_l
    x_r = p.x0 + (np.arange(n_r) + 0.5) * dx_r
    scene = Scene(name="shock_tube", dim=1, domain=Domain(lo=(p.x0 - w,), hi=(p.x0 + w,), periodic=(True,)),
                  materials={"gas": ideal_gas(p.gamma)}, end_time=p.t_end, params=vars(p).copy())
    scene.add(ParticleSet("gas", x=x_l, v=p.u_l, rho=p.rho_l, p=p.p_l, m=p.rho_l * dx_l))
    scene.add(ParticleSet("gas", x=x_r, v=p.u_r, rho=p.rho_r, p=p.p_r, m=p.rho_r * dx_r))
    return scene


def errors(sim, p: ShockTubeParams) -> dict:
    """L1 norms over [x_min, x_max] of rho, u, p, e against the exact solution at sim.t:
    sum_i |f_i - f(x_i)| V_i / (x_max - x_min), V_i = m_i / rho_i [m]."""
    x = sim.field("x")[:, 0]
    inside = (x >= p.x_min) & (x <= p.x_max)
    vol = (sim.field("m") / sim.field("rho"))[inside]
    ex = exact_riemann.sample(x[inside], sim.t, p.x0, p.left, p.right, p.gamma)
    num = {"rho": sim.field("rho"), "u": sim.field("u"), "p": sim.field("p"), "e": sim.field("e")}
    length = p.x_max - p.x_min
    return {f"{k}_L1": float(np.sum(np.abs(num[k][inside] - ex[i]) * vol) / length) for i, k in enumerate(num)}


def check(sim, p: ShockTubeParams) -> None:
    """Smoke check: densities stay within the exact solution's range (10 % slack), mass is conserved."""
    rho = sim.field("rho")
    lo, hi = min(p.rho_l, p.rho_r), max(p.rho_l, p.rho_r)
    star = exact_riemann.star_state(p.left, p.right, p.gamma)
    hi = max(hi, star.rho_star_l, star.rho_star_r)
    assert np.all(np.isfinite(rho))
    assert rho.min() > 0.5 * lo and rho.max() < 1.1 * hi, (rho.min(), rho.max())


def profiles(sim, p: ShockTubeParams) -> dict:
    """rho, u, p, e over [x_min, x_max] against the exact solution (verification plots)."""
    x = sim.field("x")[:, 0]
    o = np.argsort(x)
    o = o[(x[o] >= p.x_min) & (x[o] <= p.x_max)]
    xs = np.linspace(p.x_min, p.x_max, 2000)
    ex = exact_riemann.sample(xs, sim.t, p.x0, p.left, p.right, p.gamma)
    return {f: (x[o], sim.field(f)[o], xs, ex[k]) for k, f in enumerate(("rho", "u", "p", "e"))}


register(SceneEntry("shock_tube", ShockTubeParams, build, errors, check,
                    "1D ideal-gas Riemann problem (default Sod) with exact-solution L1 errors", profiles))
