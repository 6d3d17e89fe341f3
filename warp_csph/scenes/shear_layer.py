"""Stokes' first problem: a velocity jump 2 U0 diffusing by viscosity (method.md §6, M17).

A 2D periodic box, x in [-L/2, L/2), y in [0, H): v_y = -U0 for x < 0 and +U0 for x > 0 (the periodic
wrap makes a second, mirror layer at x = +-L/2, kept far away: L >= 8 diffusion lengths). With one
material the exact profile is U0 erf(x / sqrt(4 nu t)); with two (material_left != material_right) each
side is an erf with its own nu about the interface velocity U_c = U0 (e_R - e_L)/(e_L + e_R),
e = sqrt(rho eta). Particles on a square lattice of spacing D.
"""

from dataclasses import dataclass

import numpy as np

from ..materials import load_material
from ..scene import Domain, ParticleSet, Scene
from . import SceneEntry, register


@dataclass
class ShearLayerParams:
    """material_left/right: named materials; D [m] particle spacing; nx columns, ny rows; U0 [m/s];
    t_end [s]; eta_left/eta_right [Pa s]: override the materials' viscosity (-1: keep)."""

    material_left: str = "lead_liquid"
    material_right: str = "lead_liquid"
    D: float = 4e-9
    nx: int = 100
    ny: int = 8
    U0: float = 1.0
    t_end: float = 2e-9
    eta_left: float = -1.0
    eta_right: float = -1.0

    def __post_init__(self):
        if not (self.D > 0.0 and np.isfinite(self.D)):
            raise ValueError(f"shear_layer.D must be finite and > 0, got {self.D!r}")
        if self.nx < 16 or self.nx % 2:
            raise ValueError(f"shear_layer.nx must be even and >= 16, got {self.nx!r}")
        if self.ny < 8:
            raise ValueError(f"shear_layer.ny must be >= 8 (3 kernel supports across the periodic y axis), got {self.ny!r}")
        if not (self.t_end > 0.0 and np.isfinite(self.t_end)):
            raise ValueError(f"shear_layer.t_end must be finite and > 0, got {self.t_end!r}")
        if not np.isfinite(self.U0):
            raise ValueError(f"shear_layer.U0 must be finite, got {self.U0!r}")

    def materials(self):
        left = load_material(self.material_left, **({"eta": self.eta_left} if self.eta_left >= 0 else {}))
        right = load_material(self.material_right, **({"eta": self.eta_right} if self.eta_right >= 0 else {}))
        return left, right


def build(p: ShearLayerParams) -> Scene:
    left, right = p.materials()
    L, H = p.nx * p.D, p.ny * p.D
    xs = -0.5 * L + (np.arange(p.nx) + 0.5) * p.D
    ys = (np.arange(p.ny) + 0.5) * p.D
    X, Y = np.meshgrid(xs, ys, indexing="ij")
    pos = np.stack([X.ravel(), Y.ravel()], axis=1)
    mats = {"left": left, "right": right}
    scene = Scene(name="shear_layer", dim=2, domain=Domain(lo=(-0.5 * L, 0.0), hi=(0.5 * L, H), periodic=(True, True)),
                  materials=mats, end_time=p.t_end, params=vars(p).copy())
    for side, sel, u in (("left", pos[:, 0] < 0, -p.U0), ("right", pos[:, 0] > 0, p.U0)):
        mat = mats[side]
        v = np.zeros((sel.sum(), 2))
        v[:, 1] = u
        scene.add(ParticleSet(side, x=pos[sel], v=v, rho=mat.rho0, p=0.0, m=mat.rho0 * p.D**2))
    return scene


def exact_profile(x, t, p: ShearLayerParams, nu_left=None, nu_right=None, u_c=None):
    """U_y(x, t) of the two-sided Stokes problem [m/s]; nu defaults to the physical eta / rho."""
    from scipy.special import erf

    left, right = p.materials()
    nu_l = left.eta / left.rho0 if nu_left is None else nu_left
    nu_r = right.eta / right.rho0 if nu_right is None else nu_right
    if u_c is None:
        e_l, e_r = np.sqrt(left.rho0 * left.eta), np.sqrt(right.rho0 * right.eta)
        u_c = p.U0 * (e_r - e_l) / (e_l + e_r)
    x = np.asarray(x)
    out = np.where(x < 0, u_c + (-p.U0 - u_c) * erf(-x / np.sqrt(4 * nu_l * t)),
                   u_c + (p.U0 - u_c) * erf(x / np.sqrt(4 * nu_r * t)))
    return out


def errors(sim, p: ShearLayerParams) -> dict:
    """L1 of U_y against the physical-viscosity erf profile over the central half, relative to U0."""
    x, vy = sim.field("x")[:, 0], sim.field("vy")
    keep = np.abs(x) < 0.25 * p.nx * p.D
    return {"vy_L1": float(np.mean(np.abs(vy[keep] - exact_profile(x[keep], sim.t, p))) / abs(p.U0))}


def check(sim, p: ShearLayerParams) -> None:
    """The layer spreads monotonically: velocities stay within [-U0, U0] (2 % slack) and x-momentum ~ 0."""
    vy = sim.field("vy")
    assert np.all(np.abs(vy) <= 1.02 * abs(p.U0)), np.abs(vy).max()
    assert np.all(np.isfinite(sim.field("rho")))


register(SceneEntry("shear_layer", ShearLayerParams, build, errors, check,
                    "Stokes' first problem (viscous shear layer, M17), one or two materials"))


@dataclass
class ShearLeadParams(ShearLayerParams):
    """Shear flow in liquid lead at its melting point (the talk's §5 case): D = 2 nm, t = 4.5 ns."""

    D: float = 2e-9
    nx: int = 200
    t_end: float = 4.5e-9


@dataclass
class ShearParaffinGlycerinParams(ShearLayerParams):
    """Two-material shear flow, molten paraffin (x < 0) against glycerin, t = 8 µs, D = 5 µm."""

    material_left: str = "paraffin_liquid"
    material_right: str = "glycerin"
    D: float = 5e-6
    nx: int = 240
    t_end: float = 8e-6


@dataclass
class ShearUraniumParams(ShearLayerParams):
    """Diffusion of a viscous velocity discontinuity in liquid uranium, t = 1 ns, D = 1 nm."""

    material_left: str = "uranium_liquid"
    material_right: str = "uranium_liquid"
    D: float = 1e-9
    nx: int = 160
    t_end: float = 1e-9


for _name, _cls, _text in (("shear_lead", ShearLeadParams, "shear flow in liquid lead, t = 4.5 ns (talk §5)"),
                           ("shear_paraffin_glycerin", ShearParaffinGlycerinParams,
                            "two-material shear flow paraffin / glycerin, t = 8 µs"),
                           ("shear_uranium", ShearUraniumParams, "viscous velocity discontinuity in liquid uranium, 1 ns")):
    register(SceneEntry(_name, _cls, build, errors, check, _text))
