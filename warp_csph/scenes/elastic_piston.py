"""Elastic–plastic piston (Riemann) problem in aluminium (method.md §8 'elastoplastic Riemann problem').

Two equal aluminium slabs of length ``length`` collide at +-u_impact: seen from the centre plane (which
stays at rest) each half is the piston problem of LANL ExactPack ``ep_piston`` at u_p = u_impact, an
elastic precursor at the yield point followed by a slower plastic shock (``exact_elastoplastic``).
The slabs' outer ends are free and stress-free, so no wave starts there; t_end is checked against the
time the precursor needs to reach them. dim = 2 runs the same problem as a slab periodic in y with
``ny`` rows (a genuinely 2D particle set, plane strain).

Errors (``errors``): sigma_xx L1 over the compressed region relative to the plastic plateau, the
plateau's mean relative error, and the lab-frame speeds of both fronts from where sigma_xx crosses the
mid-level between the plateaus, each relative to the exact speed.
"""

from dataclasses import dataclass

import numpy as np

from .. import exact_elastoplastic, validation
from ..materials import load_material
from ..scene import Domain, ParticleSet, Scene
from . import SceneEntry, register


@dataclass
class ElasticPistonParams:
    """n particles per slab along x; length [m] of each slab; u_impact [m/s]; t_end [s]; dim 1 or 2;
    ny rows in y for dim 2; yield_stress [Pa] of the aluminium (0: the material table's 0.26 GPa)."""

    n: int = 400
    length: float = 0.01
    u_impact: float = 100.0
    t_end: float = 1.0e-6
    dim: int = 1
    ny: int = 8
    yield_stress: float = 0.0

    def __post_init__(self):
        validation.positive("elastic_piston", self, "length", "u_impact", "t_end")
        validation.non_negative("elastic_piston", self, "yield_stress", why="0 = the table's")
        validation.choice("elastic_piston", self, "dim", (1, 2))
        validation.count("elastic_piston", self, "n", 10)
        validation.count("elastic_piston", self, "ny", 1)

    def material(self):
        return load_material("aluminium", **({"yield_stress": self.yield_stress} if self.yield_stress > 0 else {}))


def exact(p: ElasticPistonParams) -> exact_elastoplastic.SymmetricImpact:
    m = p.material()
    return exact_elastoplastic.symmetric_impact(m.rho0, m.c0, m.s, m.gruneisen, m.shear_g, m.yield_stress,
                                                p.u_impact, xc=0.0)


def build(p: ElasticPistonParams) -> Scene:
    ex = exact(p)
    reach = ex.elastic_speed * p.t_end
    if reach > 0.8 * p.length:
        raise ValueError(f"elastic_piston.t_end = {p.t_end!r} s lets the precursor travel {reach:.3g} m, more than "
                         f"0.8 of the slab length {p.length!r} m: lengthen the slabs or shorten the run")
    mat = p.material()
    dx = p.length / p.n
    xs = (np.arange(2 * p.n) + 0.5) * dx - p.length
    if p.dim == 1:
        x = xs[:, None]
        lo, hi, periodic = (-2 * p.length,), (2 * p.length,), (False,)
    else:
        ys = (np.arange(p.ny) + 0.5) * dx
        x = np.stack(np.meshgrid(xs, ys, indexing="ij"), -1).reshape(-1, 2)
        lo, hi, periodic = (-2 * p.length, 0.0), (2 * p.length, p.ny * dx), (False, True)
    v = np.zeros_like(x)
    v[:, 0] = np.where(x[:, 0] < 0.0, p.u_impact, -p.u_impact)
    scene = Scene(name="elastic_piston", dim=p.dim, domain=Domain(lo=lo, hi=hi, periodic=periodic),
                  materials={"aluminium": mat}, end_time=p.t_end, params=vars(p).copy())
    return scene.add(ParticleSet("aluminium", x=x, v=v, rho=mat.rho0, m=mat.rho0 * dx**p.dim, e=0.0))


def _crossing(x, f, level):
    """Largest x where the profile f(x) (x sorted ascending) crosses ``level``, linearly interpolated."""
    above = f <= level  # compressive stresses are negative: 'above' = more compressed than the level
    idx = np.nonzero(above[:-1] & ~above[1:])[0]
    if idx.size == 0:
        return np.nan
    k = idx[-1]
    return x[k] + (level - f[k]) * (x[k + 1] - x[k]) / (f[k + 1] - f[k])


def profile(sim):
    """Mirror-averaged sigma_xx profile on |x| (the problem is symmetric): (|x| sorted, sigma_xx) [m, Pa].
    In 2D the rows are averaged in bins of one particle spacing."""
    x = sim.field("x")[:, 0]
    s = sim.field("sigma_xx")
    order = np.argsort(np.abs(x))
    return np.abs(x)[order], s[order]


def errors(sim, p: ElasticPistonParams) -> dict:
    ex = exact(p)
    st1, st2 = ex.piston.state1, ex.piston.state2
    ax, s = profile(sim)
    if p.dim == 2:
        dx = p.length / p.n
        bins = np.floor(ax / dx).astype(int)
        counts = np.bincount(bins)
        keep = counts > 0
        ax = (np.bincount(bins, ax) / np.maximum(counts, 1))[keep]
        s = (np.bincount(bins, s) / np.maximum(counts, 1))[keep]
    t = sim.t
    ref = ex.sample(ax, t)["sigma_xx"]
    region = ax < 0.5 * (ex.elastic_speed * t + p.length)
    scale = abs(st2.sigma_xx)
    l1 = float(np.mean(np.abs(s[region] - ref[region])) / scale)
    plateau = ax < 0.5 * ex.plastic_speed * t
    x_el = _crossing(ax, s, 0.5 * st1.sigma_xx)
    x_pl = _crossing(ax, s, 0.5 * (st1.sigma_xx + st2.sigma_xx))
    u = p.u_impact
    return {"sigma_xx_L1": l1,
            "plateau_err": float(np.mean(s[plateau]) / st2.sigma_xx - 1.0),
            "elastic_speed_err": float((x_el / t + u) / ex.piston.elastic_speed - 1.0),
            "plastic_speed_err": float((x_pl / t + u) / ex.piston.plastic_speed - 1.0)}


def check(sim, p: ElasticPistonParams) -> None:
    """Smoke check: the centre is compressed beyond the precursor level, and nothing is in tension."""
    ex = exact(p)
    _, s = profile(sim)
    assert np.all(np.isfinite(s))
    assert s[0] < ex.piston.state1.sigma_xx, (s[0], ex.piston.state1.sigma_xx)
    assert s.max() < 0.05 * abs(ex.piston.state2.sigma_xx), s.max()


def profiles(sim, p: ElasticPistonParams) -> dict:
    """sigma_xx, u and rho along x against the exact solution (verification plots)."""
    x = sim.field("x")[:, 0]
    o = np.argsort(x)
    xs = np.linspace(-p.length, p.length, 4001)
    ex = exact(p).sample(xs, sim.t)
    return {f: (x[o], sim.field(f)[o], xs, ex[k]) for f, k in (("sigma_xx", "sigma_xx"), ("u", "u"), ("rho", "rho"))}


register(SceneEntry("elastic_piston", ElasticPistonParams, build, errors, check,
                    "elastic-plastic piston in aluminium (symmetric impact, exact ExactPack ep_piston solution)", profiles))
