"""2D head-on collision of two water cylinders (drops): a splash, the viewer's showcase scene.

Two cylinders of radius R [m] of Tait water, on a square lattice of spacing dx = R / n_radius, start
with a surface gap ``gap`` [m] and move towards each other along x at ``speed`` [m/s] each. On contact a
water-hammer pressure of about rho0 c0 speed builds up; the liquid is squeezed out sideways (along y)
in two sheets. The domain is not periodic and nothing bounds it: CSPH needs no free-surface
treatment (a surface particle simply has no contacts on its outer side, i.e. vacuum at p = 0). The
domain box only sizes the neighbour grid. ``p_min`` [Pa] is the cavitation floor of the Tait EOS, so
the rarefactions that follow the impact put the water in limited tension instead of unbounded.

The sound speed defaults to c0 = 200 m/s, not water's 1480 m/s (the usual weakly compressible choice,
c0 about 10 x the flow speed): the contact Riemann solver's numerical viscosity scales like c0 dx, so
at a few thousand particles real water turns almost all of the kinetic energy into heat before any
sheet forms (measured: 124 J of 124 J gone by t = 1.5 R / speed at 20 m/s, n_radius = 12), while with
c0 = 150-200 m/s the drops flatten and squirt out two sheets.
"""

from dataclasses import dataclass

import numpy as np

from .. import validation
from ..materials import load_material
from ..scene import Domain, ParticleSet, Scene
from . import SceneEntry, register


@dataclass
class DropImpactParams:
    """radius [m] of each drop; n_radius particles per radius (dx = radius / n_radius); speed [m/s] of
    each drop towards the other (closing speed 2 x speed); gap [m] between the surfaces at t = 0;
    p_min [Pa] Tait pressure floor (< 0: tension allowed); c0 [m/s] Tait sound speed (default 200, the
    weakly compressible choice c0 = 10 x speed, see the module docstring; 1480 is real water);
    t_end [s] (<= 0: gap / (2 speed) plus the time 1.5 radius / speed for the sheets to form)."""

    radius: float = 0.01
    n_radius: int = 20
    speed: float = 20.0
    gap: float = 0.002
    p_min: float = -1.0e5
    c0: float = 200.0
    t_end: float = -1.0

    def __post_init__(self):
        validation.positive("drop_impact", self, "radius", "speed", "c0")
        validation.non_negative("drop_impact", self, "gap")
        validation.finite("drop_impact", self, "p_min", "t_end")
        validation.count("drop_impact", self, "n_radius", 3)
        if self.p_min > 0.0:
            raise ValueError(f"drop_impact.p_min must be <= 0 Pa (a floor below the ambient 0 Pa), got {self.p_min!r}")

    @property
    def dx(self) -> float:
        """Lattice spacing [m]."""
        return self.radius / self.n_radius

    @property
    def end_time(self) -> float:
        """t_end, or its default when t_end <= 0 [s]."""
        if self.t_end > 0.0:
            return self.t_end
        return self.gap / (2.0 * self.speed) + 1.5 * self.radius / self.speed


def disc(radius: float, dx: float) -> np.ndarray:
    """Square-lattice points of spacing dx [m] inside a disc of ``radius`` [m] centred at 0, shape [n, 2]."""
    k = int(np.ceil(radius / dx)) + 1
    a = (np.arange(-k, k) + 0.5) * dx
    xy = np.stack(np.meshgrid(a, a, indexing="ij"), axis=-1).reshape(-1, 2)
    return xy[np.einsum("ij,ij->i", xy, xy) <= radius * radius]


def build(p: DropImpactParams) -> Scene:
    water = load_material("water", p_min=p.p_min, c0=p.c0)
    dx, r = p.dx, p.radius
    xc = r + 0.5 * p.gap
    base = disc(r, dx)
    left, right = base + [-xc, 0.0], base + [xc, 0.0]
    # box for the neighbour grid: wide enough in y for the sheets at t_end (they travel at a few x speed)
    half_x = xc + r + 4.0 * dx
    half_y = r + 4.0 * p.speed * p.end_time + 4.0 * dx
    scene = Scene(name="drop_impact", dim=2,
                  domain=Domain(lo=(-half_x, -half_y), hi=(half_x, half_y), periodic=(False, False)),
                  materials={"water": water}, end_time=p.end_time, params=vars(p).copy())
    mass = water.rho0 * dx * dx
    scene.add(ParticleSet("water", x=left, v=np.tile([p.speed, 0.0], (len(left), 1)), rho=water.rho0, p=0.0, m=mass))
    scene.add(ParticleSet("water", x=right, v=np.tile([-p.speed, 0.0], (len(right), 1)), rho=water.rho0, p=0.0,
                          m=mass))
    return scene


def spread(sim) -> float:
    """Largest |y| [m] of any particle: how far the sheets have been squeezed out sideways."""
    return float(np.abs(sim.field("x")[:, 1]).max())


def check(sim, p: DropImpactParams) -> None:
    """Smoke check: fields finite, density positive, mass conserved, and -- once the drops have been in
    contact for a while -- the liquid spread sideways beyond the drops' initial half-height."""
    for name in ("x", "v", "rho", "p", "e"):
        assert np.all(np.isfinite(sim.field(name))), f"non-finite {name}"
    assert np.all(sim.field("rho") > 0.0)
    scene = sim.scene
    m0 = sum(float(np.sum(np.broadcast_to(ps.m, (len(ps.x),)))) for ps in scene.particles)
    m = float(np.sum(sim.field("m"), dtype=np.float64))
    assert abs(m - m0) <= 1e-12 * m0, (m, m0)
    contact = sim.t - p.gap / (2.0 * p.speed)
    if contact > 0.3 * p.radius / p.speed:
        r0 = float(max(np.abs(ps.x[:, 1]).max() for ps in scene.particles))
        assert spread(sim) > 1.05 * r0, (spread(sim), r0)
        # the x extent must shrink: the drops are flattened against each other
        assert np.abs(sim.field("x")[:, 0]).max() < p.radius + 0.5 * p.gap + p.radius


register(SceneEntry("drop_impact", DropImpactParams, build, None, check,
                    "2D head-on collision of two water cylinders (splash; viewer showcase)"))
