"""Rotating elastic aluminium cylinder, 2D (method.md §8 'rotating elastic cylinder', §7).

A disk of radius R on a square lattice, unstressed, in rigid rotation U = omega0 e_z x r. The exact
motion is a rigid rotation with a tiny centrifugal expansion (rho omega^2 R^2 / G ~ 2e-4), so omega stays
omega0. The numerical contact damps relative transverse motion, and without the normalisation of M19–M20
the velocity gradient at the free surface is wrong, which builds spurious shear stress: both show as a
loss of omega = L_z / I_z (angular momentum over moment of inertia about the centre of mass).

Errors: omega(t_end) / omega0 - 1 and the angular-momentum drift L_z(t_end) / L_z(0) - 1. ``history``
gives (rotation angle, omega) samples for the plot.
"""

from dataclasses import dataclass

import numpy as np

from .. import validation
from ..materials import load_material
from ..scene import Domain, ParticleSet, Scene
from . import SceneEntry, register


@dataclass
class RotatingCylinderParams:
    """n_radius particles across the radius R [m]; omega0 [rad/s]; turns (t_end = turns 2 pi / omega0)."""

    n_radius: int = 20
    radius: float = 1.5
    omega0: float = 30.0
    turns: float = 1.0

    def __post_init__(self):
        validation.positive("rotating_cylinder", self, "radius", "omega0", "turns")
        validation.count("rotating_cylinder", self, "n_radius", 4)


def build(p: RotatingCylinderParams) -> Scene:
    m = load_material("aluminium", yield_stress=None)
    dx = p.radius / p.n_radius
    k = np.arange(-p.n_radius, p.n_radius) + 0.5
    g = np.stack(np.meshgrid(k * dx, k * dx, indexing="ij"), -1).reshape(-1, 2)
    x = g[np.hypot(g[:, 0], g[:, 1]) < p.radius]
    v = p.omega0 * np.stack([-x[:, 1], x[:, 0]], 1)
    box = 2.0 * p.radius
    scene = Scene(name="rotating_cylinder", dim=2, domain=Domain(lo=(-box, -box), hi=(box, box)),
                  materials={"aluminium": m}, end_time=p.turns * 2.0 * np.pi / p.omega0, params=vars(p).copy())
    return scene.add(ParticleSet("aluminium", x=x, v=v, rho=m.rho0, m=m.rho0 * dx * dx, e=0.0))


def spin(sim) -> tuple:
    """(L_z [kg m^2/s], I_z [kg m^2]) about the centre of mass, float64 on the host."""
    m = sim.field("m").astype(np.float64)
    x = sim.field("x")[:, :2].astype(np.float64)
    v = sim.field("v")[:, :2].astype(np.float64)
    xc = (m[:, None] * x).sum(0) / m.sum()
    vc = (m[:, None] * v).sum(0) / m.sum()
    r = x - xc
    u = v - vc
    lz = float(np.sum(m * (r[:, 0] * u[:, 1] - r[:, 1] * u[:, 0])))
    iz = float(np.sum(m * (r * r).sum(1)))
    return lz, iz


def history(sim, p: RotatingCylinderParams, samples: int = 40) -> np.ndarray:
    """Run ``sim`` to its end time and return rows (time [s], rotation angle [rad], omega [rad/s], L_z)."""
    lz, iz = spin(sim)
    angle = 0.0
    last_t, last_w = sim.t, lz / iz
    rows = [(sim.t, 0.0, last_w, lz)]
    for k in range(1, samples + 1):
        sim.run(t_end=sim.scene.end_time * k / samples)
        lz, iz = spin(sim)
        w = lz / iz
        angle += 0.5 * (w + last_w) * (sim.t - last_t)
        last_t, last_w = sim.t, w
        rows.append((sim.t, angle, w, lz))
    return np.array(rows)


def errors(sim, p: RotatingCylinderParams) -> dict:
    lz, iz = spin(sim)
    a = build(p).validated_arrays()
    r = a["x"][:, :2] - (a["m"][:, None] * a["x"][:, :2]).sum(0) / a["m"].sum()
    lz0 = float(np.sum(a["m"] * p.omega0 * (r * r).sum(1)))
    return {"omega_err": float(lz / iz / p.omega0 - 1.0), "angular_momentum_drift": float(lz / lz0 - 1.0)}


def check(sim, p: RotatingCylinderParams) -> None:
    """Smoke check: the contact can only brake the spin (first-order CSPH stops it within a tenth of a
    turn, docs/verification.md), never speed it up or reverse it."""
    lz, iz = spin(sim)
    assert -0.05 * p.omega0 < lz / iz < 1.001 * p.omega0, lz / iz


register(SceneEntry("rotating_cylinder", RotatingCylinderParams, build, errors, check,
                    "rotating elastic aluminium cylinder, 2D (omega vs rotation angle, angular momentum)"))
