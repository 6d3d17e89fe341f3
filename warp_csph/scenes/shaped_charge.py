"""Shaped-charge-like liner collapse: a cumulative jet (issue 7; the method at its most dramatic).

A metal liner (copper by default, hydrodynamic Mie–Grüneisen with a spall floor) lines a cavity that
opens towards +y: a V (``shape = 'v'``, half-angle ``half_angle`` degrees, planar, i.e. a linear shaped
charge) or a half ring (``shape = 'hemi'``). Behind it, a block of detonation products fills the rest of
a ``width`` x ``height`` rectangle, closed by a metal casing ``casing`` thick (the liner's material) on the
sides, the bottom and the top face outside the liner's rim: an ideal gas (gamma ``gas_gamma``, default 3, the usual stand-in for
detonation products) of density ``gas_rho`` at pressure ``gas_p`` (default 18 GPa, about half the CJ
pressure of an HMX-based explosive, i.e. an instantaneous constant-volume detonation). The products push
the liner towards the axis x = 0, where its two sides collide: the inner layer squirts forward as a fast
thin jet, the rest follows as a slow slug. The casing keeps the products from expanding freely into vacuum
(``casing = 0`` removes it: the products' particles then spread to vanishing density and their growing
sizes D = (m / rho)^(1/d) make the neighbour search quadratic); nothing bounds the domain. 2D is planar; ``dim = 3`` revolves the section about the
y axis (a cone or a hemisphere), for small sizes.

Comparison (``errors``): the jet-tip velocity V_tip = max v_y of the liner, the slug velocity, and the
steady Birkhoff–MacDougall–Pugh–Taylor (1948) estimate V_j = V0 cot(beta / 2), with the collapse angle
beta taken as the half-angle of the V and V0 the mean normal speed of the liner's arms measured when the
arms reach the axis (``history`` then ``compare``); the jet mass fraction against BMPT's sin^2(beta / 2).
"""

import math
from dataclasses import dataclass

import numpy as np

from .. import jets, validation
from ..materials import ideal_gas, load_material
from ..scene import Domain, ParticleSet, Scene
from . import SceneEntry, register

SHAPES = ("v", "hemi")


@dataclass
class ShapedChargeParams:
    """shape 'v' or 'hemi'; liner 'copper' or 'tin'; half_angle [deg] of the V; arm [m] length of the V's
    arms (hemi: inner radius = arm / 2); thickness [m] of the liner; n_thick particles across it;
    width, height [m] of the charge (0: from the liner); gas_rho [kg/m^3], gas_p [Pa], gas_gamma of the
    products; casing [m] thickness of the metal casing around the products (< 0: the liner's thickness,
    0: none); p_min [Pa] liner spall floor; t_end [s] (<= 0: 1.6 x the liner's collapse-time estimate);
    dim 2 or 3 (revolved about the y axis)."""

    shape: str = "v"
    liner: str = "copper"
    half_angle: float = 30.0
    arm: float = 0.02
    thickness: float = 0.0015
    n_thick: int = 4
    width: float = 0.0
    height: float = 0.0
    gas_rho: float = 1800.0
    gas_p: float = 18.0e9
    gas_gamma: float = 3.0
    casing: float = -1.0
    p_min: float = -1.0e9
    t_end: float = -1.0
    dim: int = 2

    def __post_init__(self):
        validation.choice("shaped_charge", self, "shape", SHAPES)
        validation.choice("shaped_charge", self, "liner", ("copper", "tin"))
        validation.choice("shaped_charge", self, "dim", (2, 3))
        validation.count("shaped_charge", self, "n_thick", 2)
        validation.positive("shaped_charge", self, "arm", "thickness", "gas_rho", "gas_p")
        validation.finite("shaped_charge", self, "gas_gamma", "width", "height", "casing", "p_min", "t_end")
        validation.interval("shaped_charge", self, "half_angle", 5.0, 80.0, why="degrees")
        if self.gas_gamma <= 1.0:
            raise ValueError(f"shaped_charge.gas_gamma must be > 1, got {self.gas_gamma!r}")
        if self.thickness >= 0.5 * self.arm:
            raise ValueError(f"shaped_charge.thickness {self.thickness!r} must be below half the arm {self.arm!r}")
        if self.p_min > 0.0:
            raise ValueError(f"shaped_charge.p_min must be <= 0 Pa, got {self.p_min!r}")

    @property
    def dx(self) -> float:
        return self.thickness / self.n_thick

    @property
    def casing_thickness(self) -> float:
        """Casing thickness [m], a whole number of particle spacings."""
        c = self.thickness if self.casing < 0 else self.casing
        return round(c / self.dx) * self.dx

    @property
    def beta(self) -> float:
        """Collapse angle [rad] used for the BMPT estimate (the V's half-angle; 90 degrees at a hemisphere's pole)."""
        return math.radians(self.half_angle) if self.shape == "v" else 0.5 * math.pi

    def box(self) -> tuple:
        """(half width, height [m], apex height) of the charge."""
        a = math.radians(self.half_angle)
        if self.shape == "v":
            top_half = self.arm * math.sin(a) + self.thickness / math.cos(a)
            depth = self.arm * math.cos(a)
        else:
            top_half = 0.5 * self.arm + self.thickness
            depth = top_half
        half = 0.5 * self.width if self.width > 0 else top_half + 2.0 * self.thickness
        base = 2.0 * self.thickness
        height = self.height if self.height > 0 else depth + base + self.thickness
        return half, height, height - depth - self.thickness

    def collapse_time(self) -> float:
        """Rough time [s] for the liner's rim to reach the axis: rim distance / a Gurney-like speed
        sqrt(p_gas / rho_liner) (only to choose t_end)."""
        half, _, _ = self.box()
        liner = load_material(self.liner)
        return half / math.sqrt(self.gas_p / liner.rho0)

    @property
    def end_time(self) -> float:
        return self.t_end if self.t_end > 0.0 else 1.6 * self.collapse_time()


def _regions(p: ShapedChargeParams, pts: np.ndarray) -> tuple:
    """Masks (liner, gas, casing) of points [n, 2] in the (r, y) section (r >= 0 or signed x)."""
    half, height, y_apex = p.box()
    c = p.casing_thickness
    r, y = np.abs(pts[:, 0]), pts[:, 1]
    inside_box = (r < half) & (y > 0.0) & (y < height)
    if p.shape == "v":
        a = math.radians(p.half_angle)
        outer = r < (y - y_apex) * math.tan(a)  # inside the outer V surface
        inner = r < (y - y_apex - p.thickness / math.sin(a)) * math.tan(a)
        liner = outer & ~inner & (y < height)
        solid = outer
        rim = (height - y_apex) * math.tan(a)
    else:
        ri = 0.5 * p.arm
        yc = height
        rho = np.hypot(r, y - yc)
        liner = (rho >= ri) & (rho < ri + p.thickness) & (y <= yc)
        solid = (rho < ri + p.thickness) & (y <= yc)
        rim = ri + p.thickness
    gas = inside_box & ~solid
    outer_box = (r < half + c) & (y > -c) & (y < height + c)
    casing = outer_box & ~inside_box & ~((r < rim) & (y >= height)) & (c > 0)
    return liner & (y > 0.0), gas, casing


def build(p: ShapedChargeParams) -> Scene:
    dx = p.dx
    half, height, _ = p.box()
    c = p.casing_thickness
    nx, ny, nc = int(math.ceil((half + c) / dx)), int(math.ceil((height + c) / dx)), int(round(c / dx))
    ax = (np.arange(-nx, nx) + 0.5) * dx
    ay = (np.arange(-nc, ny) + 0.5) * dx
    if p.dim == 2:
        pts = np.stack(np.meshgrid(ax, ay, indexing="ij"), -1).reshape(-1, 2)
        sec = pts
    else:
        pts = np.stack(np.meshgrid(ax, ay, ax, indexing="ij"), -1).reshape(-1, 3)
        sec = np.stack([np.hypot(pts[:, 0], pts[:, 2]), pts[:, 1]], 1)
    liner_m, gas_m, case_m = _regions(p, sec)
    xl, xg, xc = pts[liner_m], pts[gas_m], pts[case_m]
    liner = load_material(p.liner, p_min=p.p_min)
    gas = ideal_gas(p.gas_gamma, name="products")
    t_end = p.end_time
    reach = 2.0 * math.sqrt(p.gas_gamma * p.gas_p / p.gas_rho) * t_end
    lo = (-half - c - reach, -c - reach) + ((-half - c - reach,) if p.dim == 3 else ())
    hi = (half + c + reach, height + c + reach) + ((half + c + reach,) if p.dim == 3 else ())
    mats = {"liner": liner, "products": gas}
    if xc.shape[0]:
        mats["casing"] = liner
    scene = Scene(name="shaped_charge", dim=p.dim, domain=Domain(lo=lo, hi=hi), materials=mats, end_time=t_end,
                  params=vars(p).copy())
    scene.add(ParticleSet("liner", x=xl, v=0.0, rho=liner.rho0, m=liner.rho0 * dx ** p.dim, p=0.0))  # liner first
    scene.add(ParticleSet("products", x=xg, v=0.0, rho=p.gas_rho, m=p.gas_rho * dx ** p.dim, p=p.gas_p))
    if xc.shape[0]:
        scene.add(ParticleSet("casing", x=xc, v=0.0, rho=liner.rho0, m=liner.rho0 * dx ** p.dim, p=0.0))
    return scene


def liner_state(sim) -> tuple:
    """(x [n, dim], v [n, dim], m [n]) of the liner particles (the first particle set)."""
    n = len(sim.scene.particles[0].x)
    d = sim.scene.dim
    return sim.field("x")[:n, :d], sim.field("v")[:n, :d], sim.field("m")[:n]


def radial(x: np.ndarray) -> np.ndarray:
    """Distance from the y axis of points [n, dim]."""
    return np.abs(x[:, 0]) if x.shape[1] == 2 else np.hypot(x[:, 0], x[:, 2])


def jet_stats(sim, p: ShapedChargeParams) -> dict:
    """Jet tip position / velocity (liner particle of largest y and the mean v_y of the 3 leading ones),
    slug velocity (mass-weighted mean v_y of the slowest half of the liner mass), jet mass fraction
    (liner mass moving faster than the mean of tip and slug velocities) and the liner's mean normal speed
    on its arms (|v . n| where the liner is still more than 3 thicknesses from the axis)."""
    x, v, m = liner_state(sim)
    y, vy = x[:, 1], v[:, 1]
    lead = np.argsort(y)[-3:]
    v_tip = float(vy[lead].mean())
    order = np.argsort(vy)
    cum = np.cumsum(m[order]) / m.sum()
    slow = order[cum <= 0.5]
    v_slug = float(np.sum(m[slow] * vy[slow]) / max(m[slow].sum(), 1e-300)) if slow.size else math.nan
    cut = 0.5 * (v_tip + v_slug)
    frac = float(m[vy > cut].sum() / m.sum())
    r = radial(x)
    arms = r > 3.0 * p.thickness
    if p.shape == "v":
        a = math.radians(p.half_angle)
        # inward normal of the arm, in the (r, y) plane: (-cos a, sin a)
        vr = v[:, 0] * np.sign(x[:, 0]) if x.shape[1] == 2 else (v[:, 0] * x[:, 0] + v[:, 2] * x[:, 2]) / np.maximum(r, 1e-300)
        vn = -vr * math.cos(a) + vy * math.sin(a)
    else:
        _, height, _ = p.box()
        rr = np.hypot(r, y - height)
        vr = v[:, 0] * np.sign(x[:, 0]) if x.shape[1] == 2 else (v[:, 0] * x[:, 0] + v[:, 2] * x[:, 2]) / np.maximum(r, 1e-300)
        vn = -(vr * r + vy * (y - height)) / np.maximum(rr, 1e-300)
    v0 = float(np.sum(m[arms] * vn[arms]) / m[arms].sum()) if arms.any() else math.nan
    return {"t": sim.t, "tip_y": float(y[lead].max()), "v_tip": v_tip, "v_slug": v_slug, "jet_fraction": frac,
            "v0_arms": v0, "min_r": float(r.min())}


def bmpt(v0: float, beta: float) -> dict:
    """Steady Birkhoff–MacDougall–Pugh–Taylor collapse with the liner driven normal to itself at ``v0``
    [m/s] and collapse angle ``beta`` [rad]: jet V0 cot(beta/2), slug -V0 tan(beta/2) (in the frame of
    the liner's initial rest), jet mass fraction sin^2(beta/2)."""
    return {"v_jet": v0 / math.tan(0.5 * beta), "v_slug": -v0 * math.tan(0.5 * beta), "jet_fraction": math.sin(0.5 * beta) ** 2}


def history(sim, p: ShapedChargeParams, samples: int = 20, callback=None) -> list:
    """Run to the end time taking ``samples`` + 1 jet_stats rows at equal times (``callback(sim, row)``
    after each); ``compare`` turns them into the BMPT comparison."""
    rows = [jet_stats(sim, p)]
    t_end = sim.scene.end_time
    for k in range(1, samples + 1):
        sim.run(t_end=t_end * k / samples)
        rows.append(jet_stats(sim, p))
        if callback is not None:
            callback(sim, rows[-1])
    return rows


def compare(rows: list, p: ShapedChargeParams) -> dict:
    """BMPT comparison from a ``history``: V0 = the largest mean normal speed of the arms over the samples
    (the arms accelerate until they reach the axis; afterwards no arm is left to measure)."""
    v0 = max((r["v0_arms"] for r in rows if math.isfinite(r["v0_arms"])), default=math.nan)
    est = bmpt(v0, p.beta) if math.isfinite(v0) else {"v_jet": math.nan, "v_slug": math.nan, "jet_fraction": math.nan}
    last = rows[-1]
    return {"v0": v0, "v_tip": last["v_tip"], "v_slug": last["v_slug"], "jet_fraction": last["jet_fraction"],
            "bmpt_v_jet": est["v_jet"], "bmpt_v_slug": est["v_slug"], "bmpt_jet_fraction": est["jet_fraction"],
            "tip_over_bmpt": last["v_tip"] / est["v_jet"] if est["v_jet"] else math.nan}


def errors(sim, p: ShapedChargeParams) -> dict:
    """Jet numbers at the end of the run (no history: V0 unknown): tip and slug velocities [m/s], their
    ratio, the jet mass fraction against BMPT's sin^2(beta / 2)."""
    s = jet_stats(sim, p)
    return {"v_tip": s["v_tip"], "v_slug": s["v_slug"],
            "tip_over_slug": s["v_tip"] / s["v_slug"] if s["v_slug"] else math.nan,
            "jet_fraction": s["jet_fraction"], "bmpt_jet_fraction": bmpt(1.0, p.beta)["jet_fraction"]}


def check(sim, p: ShapedChargeParams) -> None:
    """Smoke check: finite fields, positive density, mass conserved; once the liner has collapsed, a jet:
    the tip moves forward faster than the slug."""
    jets.check_health(sim)
    s = jet_stats(sim, p)
    if s["min_r"] < 0.5 * p.thickness:
        assert s["v_tip"] > 1.5 * max(s["v_slug"], 0.0) and s["v_tip"] > 0.0, s


register(SceneEntry("shaped_charge", ShapedChargeParams, build, errors, check,
                    "shaped-charge-like collapse of a V or hemispherical metal liner driven by detonation products: a cumulative jet"))
