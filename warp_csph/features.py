"""Feature flags that decide which kernels are generated and which arrays exist (style: Newton/PySPH).

A ``Features`` record is frozen and hashable: one record compiles one Warp module, reused from the
kernel cache on later runs. Runtime numbers (alpha, CFL, ...) are not features: changing them never
recompiles.
"""

from dataclasses import dataclass, field

import warp as wp

from .eos import FAMILY_NAMES
from .sph_kernel import KERNEL_NAMES

PRECISIONS = {"f32": wp.float32, "f64": wp.float64}
SCHEMES = ("csph", "muscl")
LIMITER_NAMES = ("minmod", "vanleer", "mc")
CONTINUITY = ("contact", "average", "normalised")


@dataclass(frozen=True)
class Features:
    """What a solver compiles.

    dim: spatial dimension 1, 2 or 3 (points are always 3-vectors, unused axes zero).
    precision: 'f32' or 'f64' for every particle array and all arithmetic.
    kernel: smoothing kernel name ('cubic' or 'wendland').
    eos_families: EOS family codes (eos.STIFFENED, eos.TAIT, eos.MIE_GRUNEISEN) the scene uses.
    scheme: 'csph' (first order, M3–M7) or 'muscl' (limited linear reconstruction at the contact, M15–M16).
    viscous: viscous contact stresses M8–M10 (some material has eta > 0).
    correction: subtract zeta times the viscous terms evaluated with eta_num = k Z D (M18).
    moment_correction: divide pair weights by the mean kernel moment (ell_i + ell_j)/2 (not in the
    method; removes the resolution-independent error of SPH sums at fixed h/dx, docs/verification.md).
    limiter: MUSCL slope limiter 'minmod' (M16), 'vanleer' or 'mc'; ignored (normalised to 'minmod') for csph.
    continuity: 'contact' uses U*^R in M3 as written; 'average' uses the pair mean (U_i^R + U_j^R)/2;
    'normalised' (fluids without bodies): U*^R along e_R plus the pair's tangential velocity difference, the sum
    times L_i^{-1} of M19, so that M3 is exact for linear velocity fields on any arrangement.
    elastic: some material has a shear modulus: deviatoric stress S per particle, the elastic contact
    M11–M13, the Jaumann update M14 and the radial return M2 (stress.py).
    strain_normalisation: the velocity gradient of M20 is multiplied by L_i^{-1} (M19); elastic only.
    linear_gradient: MUSCL in fluids (else normalised to False): the gradient pass's M15 times L_i^{-1} of M19
    instead of divided by the kernel moment (SolverConfig.muscl_gradient='linear'; elastic media with
    strain_normalisation have it already, and build_model refuses it for elastic media without).
    near_body_fade: MUSCL with bodies (else normalised to False): the near-body first-order flag fades with the
    nearest body particle's distance (SolverConfig.near_body='fade'); first_order holds that weight (scalar)
    instead of a 0 / 1 int.
    shifting: MUSCL fluids (else normalised to False): the gradient pass also sums grad C (the particle
    concentration's gradient) and the leapfrog's closing kick shifts the particles down it
    (SolverConfig.shifting).
    boundaries: the scene has bodies (walls, obstacles, free bodies) made of particles: mirror contacts
    with the fluid, body force/torque sums, rigid placement (bodies.py).
    reconstructed_k: MUSCL + correction only (else normalised to False): each pair's k in M18 is CSPH's k
    times the fraction of the pair's velocity jump v_j - v_i that the limited reconstruction keeps
    (passes.contact), instead of one table k for all pairs.
    arrangement_k: CSPH + correction, or MUSCL with reconstructed_k (else normalised to False): each particle's k
    in M18 from its current neighbours and shear directions (passes.arrangement_k, one more pair pass per
    evaluation); under MUSCL every pair weighted by its kept fraction, and a pair's k is its kept fraction times
    the mean of its particles' k.
    wall_ghost: viscous media with bodies (else normalised to False): a fluid particle's contact with a no-slip
    body solves M6 against its no-slip ghost (the velocity the viscous wall contact sees, v_f + beta (v_w - v_f))
    instead of its mirror image, so the wall pair dissipates the shear's jump along e_R as a fluid pair does, and
    the correction (M18) acts on it too (passes.contact; SolverConfig.wall_contact).
    """

    dim: int
    precision: str = "f64"
    kernel: str = "cubic"
    eos_families: frozenset = field(default_factory=lambda: frozenset({0}))
    scheme: str = "csph"
    continuity: str = "contact"
    limiter: str = "minmod"
    moment_correction: bool = False
    viscous: bool = False
    correction: bool = False
    elastic: bool = False
    strain_normalisation: bool = False
    linear_gradient: bool = False
    shifting: bool = False
    boundaries: bool = False
    reconstructed_k: bool = False
    arrangement_k: bool = False
    wall_ghost: bool = False
    near_body_fade: bool = False

    def __post_init__(self):
        if self.dim not in (1, 2, 3):
            raise ValueError(f"dim must be 1, 2 or 3, got {self.dim!r}")
        if self.precision not in PRECISIONS:
            raise ValueError(f"precision must be one of {tuple(PRECISIONS)}, got {self.precision!r}")
        if self.kernel not in KERNEL_NAMES:
            raise ValueError(f"kernel must be one of {KERNEL_NAMES}, got {self.kernel!r}")
        if self.scheme not in SCHEMES:
            raise ValueError(f"scheme must be one of {SCHEMES}, got {self.scheme!r}")
        if self.continuity not in CONTINUITY:
            raise ValueError(f"continuity must be one of {CONTINUITY}, got {self.continuity!r}")
        if self.continuity == "normalised" and (self.elastic or self.boundaries):
            raise ValueError("continuity='normalised' is built for fluids without bodies (the elastic contact and the "
                             f"mirror pairs keep M3's contact form), got elastic={self.elastic}, "
                             f"boundaries={self.boundaries}")
        if self.limiter not in LIMITER_NAMES:
            raise ValueError(f"limiter must be one of {LIMITER_NAMES}, got {self.limiter!r}")
        if self.scheme == "csph":
            object.__setattr__(self, "limiter", "minmod")
        if self.correction and not self.viscous:
            raise ValueError("the scheme-viscosity correction (correction=True) needs viscous=True")
        if self.boundaries and self.elastic:
            raise ValueError("bodies next to elastic media are not supported yet (the wall contact is the fluid mirror)")
        if self.reconstructed_k and not (self.scheme == "muscl" and self.correction):
            object.__setattr__(self, "reconstructed_k", False)
        if self.arrangement_k and not (self.correction and (self.scheme == "csph" or self.reconstructed_k)):
            object.__setattr__(self, "arrangement_k", False)
        if self.wall_ghost and not (self.boundaries and self.viscous):
            object.__setattr__(self, "wall_ghost", False)
        if self.strain_normalisation and not self.elastic:
            object.__setattr__(self, "strain_normalisation", False)
        if self.linear_gradient and not (self.scheme == "muscl" and not self.elastic):
            object.__setattr__(self, "linear_gradient", False)
        if self.shifting and not (self.scheme == "muscl" and not self.elastic):
            object.__setattr__(self, "shifting", False)
        if self.near_body_fade and not (self.scheme == "muscl" and self.boundaries):
            object.__setattr__(self, "near_body_fade", False)
        object.__setattr__(self, "eos_families", frozenset(self.eos_families))
        bad = set(self.eos_families) - set(FAMILY_NAMES)
        if bad or not self.eos_families:
            raise ValueError(f"eos_families must be a non-empty subset of {sorted(FAMILY_NAMES)}, got {sorted(self.eos_families)}")

    @property
    def scalar(self):
        """Warp scalar type of every particle field."""
        return PRECISIONS[self.precision]

    @property
    def vec3(self):
        """Warp 3-vector type of positions and velocities."""
        return wp.types.vector(3, self.scalar)

    @property
    def key(self) -> str:
        """Short identifier, used as the Warp module name of this configuration."""
        eos = "".join(str(k) for k in sorted(self.eos_families))
        scheme = self.scheme if self.scheme == "csph" else f"{self.scheme}_{self.limiter}"
        scheme += ("_lg" if self.linear_gradient else "") + ("_sh" if self.shifting else "")
        scheme += "_nf" if self.near_body_fade else ""
        mc = "_mc" if self.moment_correction else ""
        visc = ("_visc" if self.viscous else "") + ("_corr" if self.correction else "")
        el = ("_el" + ("_linv" if self.strain_normalisation else "")) if self.elastic else ""
        bd = ("_bd" + ("_wg" if self.wall_ghost else "")) if self.boundaries else ""
        rk = ("_rk" if self.reconstructed_k else "") + ("_ak" if self.arrangement_k else "")
        return f"d{self.dim}_{self.precision}_{self.kernel}_e{eos}_{scheme}_{self.continuity}{mc}{visc}{el}{bd}{rk}"

    @property
    def muscl(self) -> bool:
        return self.scheme == "muscl"

    @property
    def first_order_near_bodies(self) -> bool:
        """MUSCL + bodies + correction: the fluid particles whose velocity gradient the gradient pass zeroes
        (a body particle within their support) are flagged, and their pairs take the first-order (CSPH) k in
        the correction (passes.contact; docs/verification.md, walls and bodies)."""
        return self.muscl and self.boundaries and self.correction
