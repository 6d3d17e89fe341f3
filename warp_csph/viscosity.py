"""Viscous contact of two particles (method.md §4, M8–M10) and the scheme-viscosity correction (§6, M18).

In the pair frame (e_R along r_j - r_i, e_S, e_T transverse), with nu = eta / rho and q = sqrt(nu_i / nu_j):
    tau*^{RR} = 4/3 eta_bar (U_j^R - U_i^R) / r      (M8)
    tau*^{SR} = eta_bar (U_j^S - U_i^S) / r,  T alike (M9)
    eta_bar   = eta_i eta_j (1 + q) / (eta_i + eta_j q)
    U*^γ      = (eta_i U_i^γ + eta_j q U_j^γ) / (eta_i + eta_j q)   (M10)
q splits the pair distance r between the two media as sqrt(nu_i) : sqrt(nu_j) (the diffusion lengths of the
pair's own Riemann problem at early time). Across a viscosity jump that is not the discrete interface
condition: once the layer spans a few particles (t >> D^2 / nu) the profile is locally linear on each side,
the contact sits midway, and continuity of stress gives the series (harmonic) mean eta_bar = 2 eta_i eta_j /
(eta_i + eta_j) and U* = (eta_i U_i + eta_j U_j) / (eta_i + eta_j), i.e. q = 1. With M8's q the interface
conducts too much (paraffin | glycerin: eta_bar 7x the harmonic mean), an error of first order in
D / delta of the less viscous side that both sides' layers show (paraffin | glycerin, D = 1 um, CSPH
zeta = 1: +38 % / +39 % with q, -3.1 % / +0.4 % with q = 1; docs/verification.md). ``viscous_split`` gives
the choice: 'consistent' uses q = 1, 'method' M8–M10 as written. For one material q = 1 either way; for the
correction's eta_num = k Z D contact, q = 1 makes eta_bar 2 k D Z_i Z_j / (Z_i + Z_j), exactly the acoustic
solver's pair dissipation Z_i Z_j / (Z_i + Z_j) that it removes.
The traction tau*^{γR} e_γ in x, y, z is  (eta_bar / r) (a dU + b (dU . e_R) e_R),  dU = U_j - U_i, with
(a, b) = (1, 1/3) for M8–M9 as written. Summed over neighbours, a pair term (a dU + b (dU.e)e) G / r tends
to a lap(U) + b/(d+2) (lap(U) + 2 grad div U) (isotropic kernel moments), so the method's (1, 1/3) gives
the shear viscosity eta (1 + 1/(3(d+2))): 8 % too high in 2D, 7 % in 3D. The consistent pair, a = 5/6,
b = (d+2)/6, gives eta (lap U + grad div U / 3), the Newtonian stress; in 1D both reduce to 4/3 eta d2u/dx2.
On the 2D square lattice the fourth kernel moment is not isotropic, and the operator's shear gain g (eta_eff =
g eta for a shear along a lattice axis) is 0.967 (consistent) / 1.067 (method) at alpha = 0.6 and 0.994 /
1.080 at alpha = 0.8: calibration.lattice_prediction, measured to 0.3 % on Stokes' first problem
(docs/verification.md). The correction (M18) is fed eta_num / g for that reason (calibration.lookup_k).
``viscous_coefficients`` returns either. eta_bar and U* are symmetric in (i, j), the traction antisymmetric: the
momentum and energy sums keep conserving. SI units: eta [Pa s], rho [kg/m^3], U [m/s], r [m].
"""

from typing import Any

import warp as wp


@wp.func
def viscous_contact(eta_i: Any, eta_j: Any, rho_i: Any, rho_j: Any, v_i: Any, v_j: Any, e_r: Any, r: Any, a: Any,
                    b: Any, split: Any):
    """Traction [Pa] on particle i's side of the contact and the contact velocity U* [m/s] (M8–M10),
    with the pair-form coefficients (a, b) of ``viscous_coefficients`` and ``split`` of ``viscous_split``
    (1: M8's q = sqrt(nu_i / nu_j); 0: q = 1, the harmonic mean).

    Either viscosity zero: no traction, U* the mean (an inviscid partner transmits no shear).
    """
    zero = type(r)(0.0)
    if eta_i <= zero or eta_j <= zero:
        return v_i * zero, type(r)(0.5) * (v_i + v_j)
    q = type(r)(1.0)
    if split > zero:
        q = wp.sqrt((eta_i / rho_i) / (eta_j / rho_j))
    den = eta_i + eta_j * q
    eta_bar = eta_i * eta_j * (type(r)(1.0) + q) / den
    dv = v_j - v_i
    traction = (eta_bar / r) * (a * dv + (b * wp.dot(dv, e_r)) * e_r)
    u_star = (eta_i * v_i + (eta_j * q) * v_j) / den
    return traction, u_star


@wp.func
def scheme_viscosity(k: Any, rho: Any, c: Any, d: Any):
    """Numerical viscosity of the Riemann solver, eta_num = k Z D = k rho c D [Pa s] (§6)."""
    return k * rho * c * d


def viscous_coefficients(form: str, dim: int) -> tuple:
    """(a, b) of the pair traction: 'method' = M8–M9 as written (1, 1/3); 'consistent' = (5/6, (d+2)/6);
    'normalised' = the consistent pair, which the solver divides by its lattice gain (it depends on alpha and
    the kernel: calibration.lattice_prediction)."""
    if form == "method":
        return 1.0, 1.0 / 3.0
    if form in ("consistent", "normalised"):
        return 5.0 / 6.0, (dim + 2.0) / 6.0
    raise ValueError(f"viscous_form must be 'method', 'consistent' or 'normalised', got {form!r}")


def viscous_split(form: str) -> float:
    """How the pair distance is split between two media in M8–M10: 1.0 = as written ('method', q = sqrt(nu_i /
    nu_j)); 0.0 = halves ('consistent' and 'normalised': q = 1, the harmonic mean of eta, flux continuity at a
    viscosity jump)."""
    viscous_coefficients(form, 1)  # validates the name
    return 1.0 if form == "method" else 0.0
