"""Periodic box of a gas or liquid with random perturbations: conservation tests and benchmarks.

Particles sit on a jittered lattice of spacing dx in a periodic box of n^dim cells; density, velocity
and pressure get random perturbations of relative size ``amplitude``. Nothing leaves the box, so
mass, momentum and total energy are conserved exactly by the scheme (method.md §3).
"""

from dataclasses import dataclass

import numpy as np

from .. import validation
from ..materials import ideal_gas, load_material
from ..scene import Domain, ParticleSet, Scene
from . import SceneEntry, register


@dataclass
class PeriodicBoxParams:
    """dim; n particles per axis; dx [m] spacing; material 'gas' (ideal, gamma 1.4) or a named material;
    rho [kg/m^3], p [Pa] mean state (for a named material rho defaults to rho0); amplitude: relative
    perturbation; u0 [m/s]: velocity perturbation scale (default: 0.1 x sound speed); jitter: position
    jitter in units of dx; seed; t_end [s]."""

    dim: int = 2
    n: int = 16
    dx: float = 1.0
    material: str = "gas"
    rho: float = 1.0
    p: float = 1.0
    amplitude: float = 0.1
    u0: float = -1.0
    jitter: float = 0.1
    seed: int = 1
    t_end: float = 1.0

    def __post_init__(self):
        validation.choice("periodic_box", self, "dim", (1, 2, 3))
        validation.count("periodic_box", self, "n", 4)
        validation.count("periodic_box", self, "seed", 0)
        validation.positive("periodic_box", self, "dx", "rho", "t_end")
        validation.non_negative("periodic_box", self, "p")
        validation.non_negative("periodic_box", self, "u0", default=-1.0, why="or -1: 0.1 x sound speed")
        validation.interval("periodic_box", self, "amplitude", 0.0, 1.0, "[)")
        validation.interval("periodic_box", self, "jitter", 0.0, 0.5, "[)")


def build(p: PeriodicBoxParams) -> Scene:
    rng = np.random.default_rng(p.seed)
    mat = ideal_gas(1.4) if p.material == "gas" else load_material(p.material)
    axes = [np.arange(p.n) + 0.5] * p.dim
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, p.dim)
    x = (grid + p.jitter * rng.uniform(-1, 1, grid.shape)) * p.dx
    n = x.shape[0]
    rho = p.rho * (1.0 + p.amplitude * rng.uniform(-1, 1, n))
    pres = p.p * (1.0 + p.amplitude * rng.uniform(-1, 1, n))
    c_ref = np.sqrt(mat.gamma * p.p / p.rho) if mat.is_gas else mat.c0
    u0 = p.u0 if p.u0 >= 0.0 else 0.1 * c_ref
    v = u0 * rng.uniform(-1, 1, (n, p.dim))
    length = p.n * p.dx
    scene = Scene(name="periodic_box", dim=p.dim,
                  domain=Domain(lo=(0.0,) * p.dim, hi=(length,) * p.dim, periodic=(True,) * p.dim),
                  materials={p.material: mat}, end_time=p.t_end, params=vars(p).copy())
    volume = p.dx ** p.dim
    scene.add(ParticleSet(p.material, x=x, v=v, rho=rho, p=pres, m=rho * volume))
    return scene


def check(sim, p: PeriodicBoxParams) -> None:
    """Smoke check: every field finite and density positive."""
    assert np.all(np.isfinite(sim.field("rho"))) and np.all(sim.field("rho") > 0)
    assert np.all(np.isfinite(sim.field("v")))


register(SceneEntry("periodic_box", PeriodicBoxParams, build, None, check,
                    "periodic box with random perturbations (conservation, benchmarks)"))
