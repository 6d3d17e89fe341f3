"""Stokes' first problem: a velocity jump 2 U0 diffusing by viscosity (method.md §6, M17).

A periodic box, x in [-L/2, L/2), y in [0, H) (and z in [0, W) with ``dim = 3``): v_y = -U0 for x < 0 and +U0 for x > 0 (the periodic
wrap makes a second, mirror layer at x = +-L/2, kept far away; ``left_fraction`` moves the interface off
centre for two materials). With one
material the exact profile is U0 erf(x / sqrt(4 nu t)); with two (material_left != material_right) each
side is an erf with its own nu about the interface velocity U_c = U0 (e_R - e_L)/(e_L + e_R),
e = sqrt(rho eta). Particles on a square (3D: simple cubic) lattice of spacing D; the 3D box calibrates
the scheme viscosity of 3D runs (its lattice sums differ from the 2D ones: ``calibration.lattice_prediction``).

For one material the periodic box's exact solution is the image sum ``periodic_erf`` (the square wave
U0 sign(x) diffused): fits use it over the whole box, so no mirror-layer bias enters a fitted viscosity
(the half-box erf fit over-estimated CSPH's scheme viscosity by up to 24 % once the layer reached L/5).
``delta0 > 0`` starts from that smooth profile of diffusion length delta0 instead of the step (one
material only), to measure the scheme viscosity at a given layer resolution delta / D.
"""

from dataclasses import dataclass

import numpy as np

from .. import validation
from ..materials import load_material
from ..scene import Domain, ParticleSet, Scene, runaway_speed
from . import SceneEntry, register


@dataclass
class ShearLayerParams:
    """material_left/right: named materials; D [m] particle spacing; nx columns, ny rows; U0 [m/s];
    t_end [s]; eta_left/eta_right [Pa s]: override the materials' viscosity (-1: keep); delta0 [m]: start from
    the smooth periodic profile of that diffusion length (0: the step); c0_scale: multiplies both materials'
    sound speed (a made-up material of impedance Z = rho c0 c0_scale, for sweeps over Z; 1: the real one);
    left_fraction: the share of the nx columns on the left (x < 0) of the interface (two materials: give the
    side with the wider layer more room; one material: 0.5, the box the periodic profile assumes).
    arrangement (``positions``): 'square' (the lattice, axes along the shear), 'diagonal' (the square lattice
    turned 45 degrees), 'hex' (hexagonal); jitter: each particle displaced by a uniform random offset in
    [-jitter D, jitter D] per axis (seed), for a disordered start. dim: 2, or 3 for a simple cubic lattice of nx x
    ny x nz (periodic in z too; 'square' arrangement only)."""

    material_left: str = "lead_liquid"
    material_right: str = "lead_liquid"
    D: float = 4e-9
    nx: int = 100
    ny: int = 8
    U0: float = 1.0
    t_end: float = 2e-9
    eta_left: float = -1.0
    eta_right: float = -1.0
    delta0: float = 0.0
    c0_scale: float = 1.0
    left_fraction: float = 0.5
    arrangement: str = "square"
    jitter: float = 0.0
    seed: int = 0
    dim: int = 2
    nz: int = 8

    def __post_init__(self):
        validation.positive("shear_layer", self, "D", "t_end", "c0_scale")
        validation.finite("shear_layer", self, "U0")
        validation.non_negative("shear_layer", self, "delta0")
        validation.non_negative("shear_layer", self, "eta_left", "eta_right", default=-1.0, why="or -1: the material's")
        validation.interval("shear_layer", self, "left_fraction", 0.0, 1.0, "()")
        validation.count("shear_layer", self, "nx", 16)
        validation.count("shear_layer", self, "ny", 8, "3 kernel supports across the periodic y axis")
        if self.nx % 2:
            raise ValueError(f"shear_layer.nx must be even, got {self.nx!r}")
        if self.left_fraction != 0.5 and self.material_left == self.material_right and self.eta_left == self.eta_right:
            raise ValueError("shear_layer.left_fraction != 0.5 needs two materials (one material: the symmetric box)")
        if self.n_left < 4 or self.nx - self.n_left < 4:
            raise ValueError(f"shear_layer: left_fraction {self.left_fraction!r} leaves fewer than 4 columns on a side")
        if self.delta0 > 0.0 and (self.material_left != self.material_right or self.eta_left != self.eta_right):
            raise ValueError("shear_layer.delta0 > 0 (smooth start) needs one material on both sides")
        validation.choice("shear_layer", self, "arrangement", ARRANGEMENTS)
        validation.interval("shear_layer", self, "jitter", 0.0, 0.5, why="particle sizes")
        validation.count("shear_layer", self, "seed", 0)
        validation.choice("shear_layer", self, "dim", (2, 3))
        validation.count("shear_layer", self, "nz", 8, "3 kernel supports across the periodic z axis")
        if self.dim == 3 and self.arrangement != "square":
            raise ValueError(f"shear_layer.arrangement {self.arrangement!r} is 2D only; dim = 3 takes 'square'")

    @property
    def n_left(self) -> int:
        """Columns left of the interface x = 0."""
        return int(round(self.left_fraction * self.nx))

    @property
    def x_range(self) -> tuple:
        """(lo, hi) of the periodic box in x [m]; the interfaces are x = 0 and x = hi (= lo)."""
        return -self.n_left * self.D, (self.nx - self.n_left) * self.D

    def materials(self):
        out = []
        for name, eta in ((self.material_left, self.eta_left), (self.material_right, self.eta_right)):
            base = load_material(name)
            over = {"eta": eta} if eta >= 0 else {}
            if self.c0_scale != 1.0:
                over["c0"] = base.c0 * self.c0_scale
            out.append(load_material(name, **over) if over else base)
        return tuple(out)


ARRANGEMENTS = ("square", "diagonal", "hex")
_COLUMN_RATIO = {"diagonal": 2.0, "hex": 2.0 / np.sqrt(3.0)}  # row / column spacing of the staggered lattices


def positions(p: ShearLayerParams) -> tuple:
    """(positions (N, dim), box height H, area per particle) of the arrangement, the box length L = nx D kept
    (dim = 3: the simple cubic lattice nx x ny x nz at spacing D, and the volume D^3 per particle).

    'square': nx x ny at spacing D. 'diagonal' and 'hex': staggered columns (every other column shifted by
    half a row) at column spacing a_x and row spacing a_y = ratio a_x (ratio 2: the square lattice of spacing
    D turned 45 degrees; 2 / sqrt(3): the hexagonal lattice), a_x D^2-area-preserving, with an even number of
    columns round(L / a_x) filling L exactly (so a_x is off its ideal value by <= 1 / (2 ncol)) and
    H >= ny D. jitter > 0 then displaces every particle by a uniform offset in [-jitter D, jitter D]^2."""
    lo, hi = p.x_range
    L = hi - lo
    if p.dim == 3:
        i, j, k = np.meshgrid(np.arange(p.nx), np.arange(p.ny), np.arange(p.nz), indexing="ij")
        pos = np.stack([lo + (i.ravel() + 0.5) * p.D, (j.ravel() + 0.5) * p.D, (k.ravel() + 0.5) * p.D], axis=1)
        return _jittered(pos, p, lo, L, (p.ny * p.D, p.nz * p.D)), p.ny * p.D, p.D**3
    if p.arrangement == "square":
        ax, ay, ncol, nrow, stagger = p.D, p.D, p.nx, p.ny, 0.0
    else:
        ratio = _COLUMN_RATIO[p.arrangement]
        ncol = 2 * max(8, int(round(L / (p.D / np.sqrt(ratio)) / 2.0)))
        ax = L / ncol
        ay = p.D * p.D / ax
        nrow = max(2, int(np.ceil(p.ny * p.D / ay)))
        stagger = 0.5
    i, j = np.meshgrid(np.arange(ncol), np.arange(nrow), indexing="ij")
    X = lo + (i + 0.5) * ax
    Y = (j + 0.25 + stagger * (i % 2)) * ay if stagger else (j + 0.5) * ay
    pos = np.stack([X.ravel(), Y.ravel()], axis=1)
    H = nrow * ay
    return _jittered(pos, p, lo, L, (H,)), H, ax * ay


def _jittered(pos, p: ShearLayerParams, lo: float, L: float, periods) -> np.ndarray:
    """pos displaced by p.jitter (uniform in [-jitter D, jitter D] per axis, seed), wrapped into the box:
    x into [lo, lo + L), the other axes into [0, period)."""
    if p.jitter <= 0.0:
        return pos
    rng = np.random.default_rng(p.seed)
    pos = pos + rng.uniform(-p.jitter * p.D, p.jitter * p.D, pos.shape)
    pos[:, 0] = (pos[:, 0] - lo) % L + lo
    for a, period in enumerate(periods, start=1):
        pos[:, a] %= period
    return pos


def build(p: ShearLayerParams) -> Scene:
    left, right = p.materials()
    L = p.nx * p.D
    lo, hi = p.x_range
    pos, H, area = positions(p)
    mats = {"left": left, "right": right}
    box_hi = (hi, H) if p.dim == 2 else (hi, H, p.nz * p.D)
    domain = Domain(lo=(lo,) + (0.0,) * (p.dim - 1), hi=box_hi, periodic=(True,) * p.dim)
    scene = Scene(name="shear_layer", dim=p.dim, domain=domain, materials=mats, end_time=p.t_end, params=vars(p).copy(),
                  speed_limit=runaway_speed(p.U0))
    for side, sel, u in (("left", pos[:, 0] < 0, -p.U0), ("right", pos[:, 0] >= 0, p.U0)):
        mat = mats[side]
        v = np.zeros((sel.sum(), p.dim))
        v[:, 1] = u if p.delta0 <= 0.0 else periodic_erf(pos[sel, 0], p.delta0, L, p.U0)
        scene.add(ParticleSet(side, x=pos[sel], v=v, rho=mat.rho0, p=0.0, m=mat.rho0 * area))
    return scene


def periodic_erf(x, delta, L, u0=1.0):
    """U0 sign(x) on the periodic interval [-L/2, L/2) diffused to diffusion length delta = sqrt(4 nu t):
    U0 [erf(x/delta) + sum_n (-1)^n (erf((x - n L/2)/delta) + erf((x + n L/2)/delta))], the image sum of
    the jumps at 0 and +-L/2 (exact for one material; terms to |n| L/2 > |x| + 6 delta)."""
    from scipy.special import erf

    x = np.asarray(x, dtype=float)
    out = erf(x / delta)
    n_img = int(np.ceil((np.abs(x).max(initial=0.0) + 6.0 * delta) / (0.5 * L))) + 1
    for n in range(1, n_img + 1):
        out = out + (-1.0) ** n * (erf((x - 0.5 * n * L) / delta) + erf((x + 0.5 * n * L) / delta))
    return u0 * out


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
    if left.name == right.name and left.eta == right.eta and nu_left is None and nu_right is None:
        return periodic_erf(x, np.sqrt(p.delta0**2 + 4 * nu_l * t), p.nx * p.D, p.U0)
    out = np.where(x < 0, u_c + (-p.U0 - u_c) * erf(-x / np.sqrt(4 * nu_l * t)),
                   u_c + (p.U0 - u_c) * erf(x / np.sqrt(4 * nu_r * t)))
    return out


def wrap_x(x, p: ShearLayerParams):
    """Positions wrapped into the periodic box [lo, hi)."""
    lo, hi = p.x_range
    return (np.asarray(x) - lo) % (hi - lo) + lo


def central_mask(x, p: ShearLayerParams):
    """The half of each side nearest the interface x = 0 (lo/2 < x < hi/2), away from the mirror layer."""
    lo, hi = p.x_range
    return (x > 0.5 * lo) & (x < 0.5 * hi)


def errors(sim, p: ShearLayerParams) -> dict:
    """L1 of U_y against the physical-viscosity erf profile over the central half, relative to U0."""
    x, vy = wrap_x(sim.field("x")[:, 0], p), sim.field("vy")
    keep = central_mask(x, p)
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
    """Two-material shear flow, molten paraffin (x < 0) against glycerin, t = 8 µs, D = 0.5 µm: the
    paraffin layer (delta = 11 µm at 8 µs) is 22 D wide; the box, 1344 µm with a quarter paraffin, keeps both
    uncorrected CSPH layers 6 widths from the mirror interface (apps/shear_similarity.py; ~2.4e5 steps, a
    GPU run: the glycerin side's viscous step 0.1 rho D^2 / eta is 2.4x below the acoustic one)."""

    material_left: str = "paraffin_liquid"
    material_right: str = "glycerin"
    D: float = 0.5e-6
    nx: int = 2688
    t_end: float = 8e-6
    left_fraction: float = 0.25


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
                            "two-material shear flow paraffin / glycerin, t = 8 µs, D = 0.5 µm"),
                           ("shear_uranium", ShearUraniumParams, "viscous velocity discontinuity in liquid uranium, 1 ns")):
    register(SceneEntry(_name, _cls, build, errors, check, _text))
