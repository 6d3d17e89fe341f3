"""Solver options (runtime numbers and the choices that become ``Features``)."""

import math
from dataclasses import asdict, dataclass

from . import validation
from .features import CONTINUITY, LIMITER_NAMES, PRECISIONS, SCHEMES
from .sph_kernel import KERNEL_NAMES

TRANSVERSE_IMPEDANCE = ("longitudinal", "shear")


VISCOUS_FORMS = ("consistent", "method", "normalised")
WALL_CONTACTS = ("mirror", "ghost")
MUSCL_KS = ("table", "reconstruction", "arrangement", "floor")
MUSCL_GRADIENTS = ("moment", "linear")
NEAR_BODY = ("switch", "fade")


@dataclass
class SolverConfig:
    """Options of a CSPH run.

    scheme: 'csph' (first order) or 'muscl' (M15–M16). limiter: 'minmod', 'vanleer' or 'mc' (MUSCL only). kernel: 'cubic' or 'wendland'. precision: 'f32' or 'f64'.
    continuity: 'contact' (U* in M3, as the method writes), 'average' (pair mean velocity) or 'normalised' (fluids
        without bodies: M3's U* along e_R plus the pair's tangential velocity difference, the sum times L^-1 of M19,
        exact for linear velocity fields on any arrangement: a shear flow on the sheared lattice no longer compresses
        the box, docs/verification.md).
    moment_correction: divide pair weights by the mean kernel moment (passes.moments_pass). On by default:
        conservative, and it removes the resolution-independent error of the sums (docs/verification.md);
        off = M3–M7 exactly as the method writes them.
    zeta: scheme-viscosity correction strength in [0, 1] (M18); 0 = off.
    eta_num_k: k in eta_num = k Z D [-]; None = from assets/scheme_viscosity.json for (scheme, kernel, alpha).
    muscl_k: how MUSCL's correction picks k: 'table' (eta_num_k, or the table's k, for every pair) or
        'reconstruction' (each pair: CSPH's k times the fraction of its velocity jump the limited
        reconstruction keeps; eta_num_k is then unused; passes.contact, docs/verification.md; it removes a lattice
        constant more than M6 dissipates, calibration.reconstruction_gain: 5.9 % with minmod) or 'arrangement'
        (each pair: its kept fraction times the mean of its two particles' k, each from its neighbours and shear
        directions as csph_k='arrangement' takes them, every pair weighted by its kept fraction, capped at CSPH's k;
        one more pair pass per evaluation; passes.arrangement_k). Both take the kept fraction regularised by a
        thousandth of the flow's largest jump across one particle (passes.KEPT_JUMP_FLOOR): unregularised, a mode
        grew from round-off in ~1.5 us where MUSCL's eta_num exceeds eta (docs/verification.md). 'floor': the
        table's k with MUSCL's own part left out, i.e. muscl_floor times CSPH's k for every pair (0 without a
        floor; eta_num_k is then unused): only the first-order dissipation that does not fall with the flow's
        resolution is removed (the floor's share, and next to bodies the flagged side's CSPH k). MUSCL's own
        k falls ~r^-2.8 with the layer resolution r = delta / D (0.0053 at r = 8, 0.0008 at 16, cubic
        spline), so the table's r = 8 value can over-state it on a resolved flow (the cylinder array at 40 across,
        c0 / 3: K -7.2 % with the table, -2.4 % with 'floor'); opt-in: on a flat no-slip wall the table does
        better (steady Poiseuille at c0 = 50 m/s, 20 across: eta +9.3 % against +14.7 %; docs/verification.md).
    csph_k: how CSPH's correction picks k: 'table' (eta_num_k, or the table's k, for every particle) or
        'arrangement' (each particle's k from its current neighbours and shear directions, one more pair pass
        per evaluation; passes.arrangement_k: the lattice sheared by a fast shear flow dissipates more than
        the table's unstrained lattice, docs/verification.md). MUSCL ignores it, as CSPH ignores muscl_k.
    viscous_cfl: C of the viscous step limit dt <= C rho D^2 / (eta + zeta eta_num) (explicit diffusion in
        SPH is stable up to about 0.125 with h = 1.2 D; 0.1 leaves a margin).
    viscous_form: 'normalised' (default: the consistent traction divided by its long-wave gain on the particle
        lattice, calibration.viscous_gain: 0.967 in 2D, 0.978 in 3D at alpha 0.6, so that the lattice's viscous
        stress is the Newtonian one; a scene with viscosity or the correction needs moment_correction with it;
        the correction's table k is scaled to match),
        'consistent' (pair traction that sums to the Newtonian stress for isotropic kernel moments, and the
        harmonic mean of eta at a viscosity jump; on the lattice 3.3 % / 2.2 % low) or 'method' (M8–M10 as
        written: shear viscosity 8 % high in 2D, M8's sqrt(nu) interface mean); see viscosity.py and
        docs/verification.md ("The viscous operator's lattice gain").
    strain_normalisation: multiply the contact velocity gradient (M20) by L_i^{-1} (M19) in elastic media;
        makes it exact for linear velocity fields on any particle set and at free surfaces.
    muscl_gradient: how MUSCL's gradient pass (M15) is normalised in a fluid: 'moment' (divided by the kernel
        moment ell_i: exact for linear fields on the regular lattice; default) or 'linear' (times L_i^{-1} of
        M19, as elastic media with strain_normalisation: exact for linear fields on any particle set and at
        free surfaces). Measured on the shear layer (lead, D = 4 nm, delta = 8 D, floor 0.05): MUSCL's
        scheme viscosity grows with the particles' disorder (eta_num / eta 0.32 -> 0.41 -> 0.59 at a jitter of
        0 / 0.15 / 0.3 D) and 'linear' takes ~40 % of that growth away (0.38 / 0.49); docs/verification.md.
    shifting: MUSCL with the leapfrog, flows that fill their domain (no free surface): particle shifting (not in
        the method; Lind et al. 2012) with this coefficient A, 0 = off (default). At the end of each step a fluid
        particle moves by dr = -A h |v| dt grad C (h = alpha D [m], C the particle concentration sum_j V_j W_ij,
        its gradient from the gradient pass, body particles included), away from crowded neighbours, and its v and
        rho are carried to the new place to first order (grad_v, grad_p / c^2 from the same pass; the specific
        internal energy kept). It keeps the arrangement regular where the flow would disorder it, and MUSCL's
        scheme viscosity grows with disorder (docs/verification.md). Mass is exact; momentum and energy change
        by the interpolation's O(dr^2) error. A free surface's particles would be pushed outwards: not for
        free-surface flows.
    transverse_impedance: impedance of the transverse elastic contact (M13): 'shear' (rho C^t,
        C^t = sqrt(G / rho), the shear-wave impedance; default) or 'longitudinal' (rho C^l, as the talk
        writes). Measured (docs/verification.md): rho C^t loses less of a shear pulse (0.054 vs 0.062
        MUSCL, 0.29 vs 0.34 CSPH, 200 particles) with 3x less phase error, and less spin of the rotating
        cylinder (omega -0.46 % vs -0.68 % after one turn, MUSCL + L^-1, n_radius 12).
    muscl_floor: MUSCL only: the fraction of each pair's first-order normal-velocity jump U_i^R - U_j^R that
        the contact states keep (u_l - u_r = f (U_i^R - U_j^R) + (1 - f) (M16's jump)), so that M6 always
        dissipates at least f of CSPH's share; 0 (default) = M16 as written, 1 = first order in velocity. The
        correction's table k then adds f times CSPH's. 0.05 keeps the uncorrected cylinder array at the real
        sound speed steady to t_visc 1 (20 across; without it MUSCL breaks down after ~71 000 steps) at the price
        of 5 % of CSPH's scheme viscosity (docs/verification.md, walls: MUSCL's real-c0 mode).
    wall_contact: how a fluid particle's contact with a no-slip body solves M6: 'mirror' (default: against its mirror
        image in the body surface, so only the motion along the body's normal compresses and a flow gliding along
        the wall dissipates nothing there) or 'ghost' (against its no-slip ghost v_f + beta (v_w - v_f), the
        velocity the viscous wall contact sees: the wall pair then dissipates the shear's jump along e_R as a fluid
        pair does, and zeta's correction acts on it too; docs/verification_sphere.md). Free-slip bodies keep the
        mirror either way.
    near_body: MUSCL next to bodies: how a fluid particle with a body particle within its support is made first
        order (its velocity gradient zeroed, its pairs' correction k CSPH's): 'switch' (default: all or nothing
        as a body particle enters the support) or 'fade' (by s = clamp((2 h - r_b) / h, 0, 1) of the nearest body
        particle at r_b: the gradient times 1 - s, the k k_num + s (k_first - k_num); first order within r_b <= h,
        nothing at the support's edge), so that a particle moving past a body changes its dissipation smoothly.
        At the real sound speed the switch moves the cylinder array's K by ~2 points when two particles leave
        the layer (docs/verification.md, "What makes K rise").
    alpha: h_ij = alpha (D_i + D_j) (M1), 0.3–1.0. cfl: Courant number in (0, 1].
    impedance_slope: s of the contact impedance rho (c + s max(u_i - u_j, 0)); 0 = acoustic (M6–M7).
    integrator: 'heun' (SSP-RK2: two right-hand-side evaluations per step, default) or 'leapfrog'
        (kick-drift-kick, one evaluation per step: the derivatives at a step's end open the next; fluids,
        elastic media (the kept Jaumann rate) and bodies, not under MPI; solver.py, docs/verification.md
        "Leapfrog").
    reorder_every: sort particle arrays by grid cell every this many steps (0: never).
    dt_max [s]: upper bound of the step (inf: none).
    """

    scheme: str = "csph"
    limiter: str = "minmod"
    kernel: str = "cubic"
    precision: str = "f64"
    continuity: str = "contact"
    moment_correction: bool = True
    zeta: float = 0.0
    eta_num_k: float | None = None
    muscl_k: str = "table"
    csph_k: str = "table"
    viscous_cfl: float = 0.1
    viscous_form: str = "normalised"
    strain_normalisation: bool = True
    muscl_gradient: str = "moment"
    shifting: float = 0.0
    transverse_impedance: str = "shear"
    muscl_floor: float = 0.0
    wall_contact: str = "mirror"
    near_body: str = "switch"
    alpha: float = 0.6
    cfl: float = 0.3
    impedance_slope: float = 0.0
    integrator: str = "heun"
    reorder_every: int = 20
    dt_max: float = math.inf

    def __post_init__(self):
        choices = {"scheme": SCHEMES, "limiter": LIMITER_NAMES, "kernel": KERNEL_NAMES, "precision": tuple(PRECISIONS),
                   "continuity": CONTINUITY, "viscous_form": VISCOUS_FORMS,
                   "transverse_impedance": TRANSVERSE_IMPEDANCE, "muscl_k": MUSCL_KS,
                   "csph_k": ("table", "arrangement"), "muscl_gradient": MUSCL_GRADIENTS, "wall_contact": WALL_CONTACTS,
                   "near_body": NEAR_BODY, "integrator": ("heun", "leapfrog")}
        for name, allowed in choices.items():
            validation.choice("", self, name, allowed)
        validation.interval("", self, "zeta", 0.0, 1.0)
        validation.interval("", self, "muscl_floor", 0.0, 1.0)
        if self.muscl_floor > 0.0 and self.scheme != "muscl":
            raise ValueError(f"muscl_floor applies to scheme='muscl' only (CSPH is first order), got muscl_floor="
                             f"{self.muscl_floor!r} with scheme={self.scheme!r}")
        validation.interval("", self, "shifting", 0.0, 10.0, why="A = 0 (off) to 10, the range measured")
        if self.shifting > 0.0 and (self.scheme != "muscl" or self.integrator != "leapfrog"):
            raise ValueError(f"shifting applies to scheme='muscl' with integrator='leapfrog' (it takes the gradient "
                             f"pass's gradients into the closing kick), got shifting={self.shifting!r} with "
                             f"scheme={self.scheme!r}, integrator={self.integrator!r}")
        validation.interval("", self, "viscous_cfl", 0.0, 0.5, "(]")
        validation.interval("", self, "alpha", 0.3, 1.0)
        validation.interval("", self, "cfl", 0.0, 1.0, "(]")
        validation.non_negative("", self, "impedance_slope")
        validation.count("", self, "reorder_every", 0)
        if self.eta_num_k is not None:
            validation.non_negative("", self, "eta_num_k")
        if not (isinstance(self.dt_max, int | float) and self.dt_max > 0.0):  # inf: no cap
            raise ValueError(f"dt_max must be > 0, got {self.dt_max!r}")

    def to_dict(self) -> dict:
        return asdict(self)
