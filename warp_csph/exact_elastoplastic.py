"""Exact solution of the 1D elastic–perfectly-plastic piston problem in uniaxial strain (numpy/scipy only).

The case is LANL ExactPack's ``ep_piston`` with ``model='hypo'`` (Udaykumar et al. 2003; Lieberman et al.
2019): a half-space of a Mie–Grüneisen solid with a hypoelastic deviatoric stress and von Mises
yield at a constant yield stress Y0 is hit at t = 0 by a piston moving at u_p into +x. SI units
throughout: density rho [kg/m^3], velocity u [m/s], pressure and stresses [Pa], specific internal
energy e [J/kg], position x [m], time t [s].

Constitutive model (equation tags refer to ``shared/method.md``)
----------------------------------------------------------------
* Uniaxial strain along x: the deviator is S = diag(Sxx, -Sxx/2, -Sxx/2).
* Stress rate (M14) without rotation (Omega = 0 in 1D): dSxx/dt = 2G (eps_dot_xx - eps_dot_xx/3)
  = (4/3) G eps_dot_xx with eps_dot_xx = du/dx = -(1/rho) drho/dt, so on the elastic branch
  Sxx = -(4/3) G ln(rho/rho0) (logarithmic strain; ExactPack's ``rho_hypoYield``).
* Yield (M2, radial return in the square-root form f = min(Y0 / sqrt(1.5 S:S), 1)):
  S:S = 1.5 Sxx^2, so sqrt(1.5 S:S) = 1.5 |Sxx| <= Y0 and on the plastic branch |Sxx| = 2 Y0 / 3.
  Yield is reached at rho_y = rho0 exp(Y0 / (2 G)).
* Normal stress sigma_xx = -p + Sxx (compression negative); P = -sigma_xx = p - Sxx plays the role
  of the pressure in the jump conditions.
* Pressure: the package's Mie–Grüneisen EOS (``warp_csph/eos.py``, ``mie_gruneisen_hugoniot`` and
  ``mie_gruneisen_pc``), mirrored here in numpy with the same eta = 1 - rho0/rho cap at 0.95/s and
  the same linear tension branch: p = p_H(eta) + Gamma0 rho0 (e - e_H(eta)), i.e. Gamma rho = Gamma0 rho0.
  e is the specific internal energy of a total-energy code: the elastic deviatoric work goes into e.
  (The material table's pressure floor p_min is irrelevant here: every state is compressed.)

Jump conditions across a front of lab speed Us from state a (ahead) to state b (behind):
  mass      rho_a (Us - u_a) = rho_b (Us - u_b) = j  (mass flux, > 0 for a front moving into +x)
  momentum  sigma_b - sigma_a = -j (u_b - u_a)
  energy    e_b - e_a = -(sigma_a + sigma_b)/2 (1/rho_a - 1/rho_b)
Given rho_b and Sxx_b the energy equation is linear in e_b (p is linear in e), so e_b is closed form;
then j = sqrt((P_b - P_a) / (1/rho_a - 1/rho_b)), u_b = u_a + (P_b - P_a)/j, Us = u_a + j/rho_a.

Wave structure (``PistonSolution.regime``)
------------------------------------------
* ``"two_wave"``: an elastic precursor 0 -> 1 to the yield point (Sxx1 = -2 Y0/3, rho1 = rho_y), then a
  slower plastic shock 1 -> 2 with u2 = u_p and Sxx2 = -2 Y0/3 (rho2 from ``scipy.optimize.brentq``).
* ``"elastic"``: u_p <= u1 (too weak to yield; also G = 0 or Y0 = inf): a single elastic shock 0 -> 2,
  Sxx2 = -(4/3) G ln(rho2/rho0). With G = 0 it is the hydrodynamic shock, Us = c0 + s u_p exactly (the
  EOS reference curve is the Hugoniot of the state at rest); as u_p -> 0 its speed tends to the
  longitudinal sound speed C^l = sqrt(c0^2 + 4G/(3 rho0)) (``elastic_wave_speed``).
* ``"overdriven"``: the plastic shock computed from state 1 would not be slower than the precursor:
  a single shock 0 -> 2 straight to the plastic state (Sxx2 = -2 Y0/3, u2 = u_p).
In the single-wave regimes ``state1`` is ``state2`` and both speeds are that shock's speed, so the
sampled profile has no state-1 plateau. Y0 = 0 with G > 0 is ``"two_wave"`` with a zero-amplitude
precursor (state1 == state0, speed C^l) ahead of a hydrodynamic shock; u_p = 0 is ``"elastic"`` with all
states at rest and the speed C^l.

Frame. All speeds of ``PistonSolution`` are in the lab frame, in which the material ahead of the
precursor is at rest. ExactPack's plastic speed is lab-frame too: its ``Plastic_Residual`` uses
(wv_pl - vel_y) as the speed relative to state 1 and ``_run`` places the plastic front at x = wv_pl t,
and its 5506 m/s only matches the lab-frame value (the speed relative to state 1 is 5475.7 m/s).

Reference case (``shared/references.md``): rho0 = 2790, c0 = 5330, s = 1.34, Gamma0 = 2, G = 28.6 GPa,
Y0 = 0.26 GPa, u_p = 100 m/s. This module gives (reference values in brackets)::

    precursor  Us1 = 6520.64 m/s [6521]   rho1 = 2802.711 [2802.7]   u1 = 29.572 m/s [29.6]
               p1 = 0.36466 GPa [0.365]   sigma1 = -0.53799 GPa [-0.538]   e1 = 437.25 J/kg
    plastic    Us2 = 5505.31 m/s [5506]   rho2 = 2839.228 [2839.2]   u2 = 100 m/s
               p2 = 1.44551 GPa [1.446]   sigma2 = -1.61884 GPa [-1.619]   e2 = 5386.2 J/kg

All agree to the printed digits except Us2, which is 0.69 m/s (0.013 %) low. The reason is the EOS
form, not the energy or the strain measure: ExactPack's ``Gruneisen`` writes p = p_H + Gamma0 rho (e - e_H)
(Gamma constant), the package writes p = p_H + Gamma0 rho0 (e - e_H) (Gamma rho constant). Redoing this
calculation with ExactPack's form gives Us1 = 6520.66, Us2 = 5505.53 m/s, p2 = 1.44556 GPa,
sigma2 = -1.61889 GPa, which reproduce every reference digit (hence the reference is ExactPack's
``model='hypo'``, logarithmic strain). The hyperelastic infinitesimal model (ExactPack's default,
rho_y = rho0 / (1 - Y0/(2G)), linear strain) would give Us1 = 6518.3 m/s and sigma1 = -0.5388 GPa, which
do not match. Energy: both codes put the deviatoric work into e through the same jump conditions.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from . import validation

__all__ = ["State", "PistonSolution", "SymmetricImpact", "solve_piston", "symmetric_impact",
           "sample_symmetric", "elastic_wave_speed"]

#: eta = 1 - rho0/rho is capped at ETA_CAP_FACTOR / s, as in ``warp_csph.eos.mie_gruneisen_hugoniot``.
ETA_CAP_FACTOR = 0.95
#: Relative tolerance of the brentq density solves.
RTOL = 4.0 * np.finfo(float).eps


# ----------------------------------------------------------------------------------------------------
# numpy mirror of warp_csph.eos (Mie–Grüneisen, Gamma rho = Gamma0 rho0)
# ----------------------------------------------------------------------------------------------------
def _mg_hugoniot(rho, rho0, c0, s):
    """Mirror of ``eos.mie_gruneisen_hugoniot``: (eta, p_H [Pa], dp_H/deta [Pa], e_H [J/kg]).

    eta = min(1 - rho0/rho, 0.95/s); p_H = rho0 c0^2 eta / (1 - s eta)^2 for eta > 0, rho0 c0^2 eta in
    tension; e_H = p_H eta / (2 rho0).
    """
    cap = ETA_CAP_FACTOR / s if s > 0.0 else math.inf
    eta = min(1.0 - rho0 / rho, cap)
    k = rho0 * c0 * c0
    ph, dph = k * eta, k
    if eta > 0.0:
        den = 1.0 - s * eta
        ph = k * eta / (den * den)
        dph = k * (1.0 + s * eta) / (den * den * den)
    eh = ph * eta / (2.0 * rho0)
    return eta, ph, dph, eh


def _mg_pc(rho, e, rho0, c0, s, g0):
    """Mirror of ``eos.mie_gruneisen_pc``: (p [Pa], c [m/s]), c floored at 0.01 c0."""
    eta, ph, dph, eh = _mg_hugoniot(rho, rho0, c0, s)
    gr = g0 * rho0
    p = ph + gr * (e - eh)
    c2 = (rho0 / (rho * rho)) * (dph - g0 * 0.5 * (ph + eta * dph)) + p * gr / (rho * rho)
    return p, math.sqrt(max(c2, (0.01 * c0) ** 2))


# ----------------------------------------------------------------------------------------------------
# public data types
# ----------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class State:
    """A uniform state: rho [kg/m^3], u [m/s], p [Pa], e [J/kg], sxx = S_xx [Pa], sigma_xx = -p + sxx [Pa]."""

    rho: float
    u: float
    p: float
    e: float
    sxx: float
    sigma_xx: float


@dataclass(frozen=True)
class PistonSolution:
    """Exact piston solution: states 0 (at rest ahead), 1 (behind the precursor), 2 (at the piston).

    ``elastic_speed`` and ``plastic_speed`` [m/s] are lab-frame front speeds (material ahead at rest).
    ``regime`` is ``"two_wave"``, ``"elastic"`` or ``"overdriven"``; in the last two there is one shock,
    ``state1 is state2`` and both speeds are equal. The material parameters are kept for reference.
    """

    state0: State
    state1: State
    state2: State
    elastic_speed: float
    plastic_speed: float
    regime: str
    u_piston: float
    rho0: float
    c0: float
    s: float
    gruneisen: float
    shear_modulus: float
    yield_stress: float

    def sample(self, x, t, x0=0.0):
        """Fields at positions x [m] and time t [s] >= 0, piston starting at x0 [m] and moving into +x.

        Material occupies x > x0 + u_p t; fronts sit at x0 + Us t. Returns a dict of float arrays shaped
        like x: ``rho``, ``u``, ``p``, ``e``, ``sxx``, ``sigma_xx``; NaN inside the piston
        (x < x0 + u_p t). A point exactly on a front gets the state ahead of it.
        """
        x = np.asarray(x, dtype=float)
        return self._sample_xi(x - float(x0), t)

    def _sample_xi(self, xi, t):
        """``sample`` at distances xi [m] from the piston's starting position."""
        t = validation.real("t", t)
        if t < 0.0:
            raise ValueError(f"t must be >= 0, got {t!r}")
        out = {k: np.full(xi.shape, np.nan) for k in ("rho", "u", "p", "e", "sxx", "sigma_xx")}
        regions = (
            (xi >= self.elastic_speed * t, self.state0),
            ((xi >= self.plastic_speed * t) & (xi < self.elastic_speed * t), self.state1),
            ((xi >= self.u_piston * t) & (xi < self.plastic_speed * t), self.state2),
        )
        for mask, st in regions:
            for k in out:
                out[k][mask] = getattr(st, k)
        return out


@dataclass(frozen=True)
class SymmetricImpact:
    """Symmetric collision of two equal slabs at +-u_piston, centre plane at rest at x = xc [m].

    The right half (x > xc, moving at -u_piston before impact) is the piston problem seen from the
    piston; the left half is its mirror image (u antisymmetric). Valid until the precursor reaches the
    slabs' free ends. ``piston`` holds the lab-frame piston solution.
    """

    piston: PistonSolution
    xc: float = 0.0

    @property
    def elastic_speed(self) -> float:
        """Precursor speed [m/s] relative to the centre plane (lab speed - u_piston)."""
        return self.piston.elastic_speed - self.piston.u_piston

    @property
    def plastic_speed(self) -> float:
        """Plastic front speed [m/s] relative to the centre plane (lab speed - u_piston)."""
        return self.piston.plastic_speed - self.piston.u_piston

    def sample(self, x, t):
        """Fields at x [m], t [s] in the centre frame (see ``sample_symmetric``)."""
        return sample_symmetric(self.piston, x, t, self.xc)


# ----------------------------------------------------------------------------------------------------
# solver
# ----------------------------------------------------------------------------------------------------
def _check(name, v, *, positive=False, allow_inf=False):
    f = math.inf if allow_inf and isinstance(v, int | float) and v == math.inf else validation.real(name, v)
    if (positive and f <= 0.0) or f < 0.0:
        raise ValueError(f"{name} must be {'> 0' if positive else '>= 0'}, got {v!r}")
    return f


def elastic_wave_speed(rho0, c0, shear_modulus):
    """Longitudinal sound speed C^l = sqrt(c0^2 + 4G/(3 rho0)) [m/s] of the material at rest.

    rho0 [kg/m^3], c0 [m/s] (bulk sound speed of the EOS at rest), shear_modulus G [Pa]. It is the
    weak-piston limit of the elastic shock speed (the sound-pulse case).
    """
    rho0 = _check("rho0", rho0, positive=True)
    c0 = _check("c0", c0, positive=True)
    g = _check("shear_modulus", shear_modulus)
    return math.sqrt(c0 * c0 + 4.0 * g / (3.0 * rho0))


class _Material:
    def __init__(self, rho0, c0, s, g0, shear, yld):
        self.rho0, self.c0, self.s, self.g0, self.shear, self.yld = rho0, c0, s, g0, shear, yld

    def pressure(self, rho, e):
        return _mg_pc(rho, e, self.rho0, self.c0, self.s, self.g0)[0]

    def state(self, rho, u, e, sxx):
        p = self.pressure(rho, e)
        return State(rho, u, p, e, sxx, -p + sxx)

    def sxx_elastic(self, rho):
        return -(4.0 / 3.0) * self.shear * math.log(rho / self.rho0)

    def rho_limit(self, a: State):
        """Largest density reachable by a shock from a: below the eta cap and where e_b stays finite."""
        lim = math.inf
        if self.s > ETA_CAP_FACTOR:
            lim = self.rho0 / (1.0 - ETA_CAP_FACTOR / self.s)
        b = self.g0 * self.rho0
        if b > 0.0 and 1.0 / a.rho - 2.0 / b > 0.0:
            lim = min(lim, 1.0 / (1.0 / a.rho - 2.0 / b))
        return lim * (1.0 - 1e-12)

    def shock(self, a: State, rho_b, sxx_b):
        """State b and lab speed Us of the shock a -> b with given rho_b > a.rho and Sxx_b."""
        dv = 1.0 / a.rho - 1.0 / rho_b
        _, ph, _, eh = _mg_hugoniot(rho_b, self.rho0, self.c0, self.s)
        gr = self.g0 * self.rho0
        pa = a.p - a.sxx
        # e_b = e_a + (P_a + P_b) dv / 2 with P_b = ph + gr (e_b - eh) - sxx_b, solved for e_b
        e_b = (a.e + 0.5 * (pa + ph - gr * eh - sxx_b) * dv) / (1.0 - 0.5 * gr * dv)
        p_b = self.pressure(rho_b, e_b)
        dp = (p_b - sxx_b) - pa
        if dv <= 0.0 or dp <= 0.0:
            return self.state(rho_b, a.u, e_b, sxx_b), math.nan
        j = math.sqrt(dp / dv)
        return self.state(rho_b, a.u + dp / j, e_b, sxx_b), a.u + j / a.rho

    def solve_u(self, a: State, u_target, lo, hi, sxx_of_rho, what):
        """rho_b in [lo, hi] with u_b(rho_b) = u_target (u_b increases with rho_b)."""
        def f(r):
            if r <= a.rho:
                return a.u - u_target
            return self.shock(a, r, sxx_of_rho(r))[0].u - u_target

        if not math.isfinite(hi):  # no EOS limit (s <= 0.95, small Gamma0): expand the bracket
            hi = 2.0 * lo
            while f(hi) < 0.0 and hi < 1e6 * self.rho0:
                hi *= 2.0
        if f(hi) < 0.0:
            raise ValueError(
                f"u_piston={u_target!r} is too strong: the {what} shock would need rho > {hi:.6g} kg/m^3, "
                f"beyond the EOS range (eta cap {ETA_CAP_FACTOR}/s or the Grüneisen compression limit)")
        return brentq(f, lo, hi, xtol=1e-300, rtol=RTOL, maxiter=500)


def solve_piston(rho0, c0, s, gruneisen, shear_modulus, yield_stress, u_piston) -> PistonSolution:
    """Exact elastic–plastic piston solution (lab frame, material ahead at rest).

    rho0 [kg/m^3] > 0, c0 [m/s] > 0, s [-] >= 0 (linear Us–up slope of the reference Hugoniot),
    gruneisen Gamma0 [-] >= 0, shear_modulus G [Pa] >= 0, yield_stress Y0 [Pa] >= 0 (``math.inf``: no
    yield), u_piston [m/s] >= 0 finite. Raises ValueError naming the offending argument, or when the
    piston is so strong that the shock leaves the EOS range.
    """
    rho0 = _check("rho0", rho0, positive=True)
    c0 = _check("c0", c0, positive=True)
    s = _check("s", s)
    g0 = _check("gruneisen", gruneisen)
    shear = _check("shear_modulus", shear_modulus)
    yld = _check("yield_stress", yield_stress, allow_inf=True)
    up = _check("u_piston", u_piston)

    m = _Material(rho0, c0, s, g0, shear, yld)
    s0 = State(rho0, 0.0, 0.0, 0.0, 0.0, 0.0)
    cl = elastic_wave_speed(rho0, c0, shear)
    hi0 = m.rho_limit(s0)

    # yield point on the elastic branch (Sxx = -(4/3) G ln(rho/rho0) = -2 Y0/3)
    ratio = yld / (2.0 * shear) if shear > 0.0 else math.inf
    rho_y = rho0 * math.exp(ratio) if ratio < 700.0 else math.inf
    if rho_y >= hi0:  # yield is never reached inside the EOS range
        rho_y = math.inf
    sxx_y = -2.0 * yld / 3.0

    def result(st1, st2, us1, us2, regime):
        return PistonSolution(s0, st1, st2, us1, us2, regime, up, rho0, c0, s, g0, shear, yld)

    if up == 0.0:
        return result(s0, s0, cl, cl, "elastic")

    if rho_y == rho0:  # Y0 = 0: zero-amplitude precursor at C^l, then the plastic (hydrodynamic) shock
        st1, us1 = s0, cl
    elif math.isfinite(rho_y):
        st1, us1 = m.shock(s0, rho_y, sxx_y)
    else:
        st1, us1 = None, math.nan

    if st1 is not None and up == st1.u:  # exactly at yield
        return result(st1, st1, us1, us1, "elastic")
    if st1 is None or up < st1.u:  # elastic shock only
        hi = rho_y if st1 is not None else hi0

        def sxx(r):  # elastic branch, held on the yield surface at rho_y to the last bit
            return sxx_y if r >= rho_y else m.sxx_elastic(r)

        rho2 = m.solve_u(s0, up, rho0, hi, sxx, "elastic")
        st2, us = m.shock(s0, rho2, sxx(rho2))
        return result(st2, st2, us, us, "elastic")

    plastic = lambda r: sxx_y  # noqa: E731
    rho2 = m.solve_u(st1, up, rho_y, m.rho_limit(st1), plastic, "plastic")
    st2, us2 = m.shock(st1, rho2, sxx_y)
    if us2 < us1:
        return result(st1, st2, us1, us2, "two_wave")

    # overdriven: one shock from rest straight to the plastic state
    rho2 = m.solve_u(s0, up, rho_y, hi0, plastic, "overdriven")
    st2, us = m.shock(s0, rho2, sxx_y)
    return result(st2, st2, us, us, "overdriven")


def symmetric_impact(rho0, c0, s, gruneisen, shear_modulus, yield_stress, u_impact, xc=0.0) -> SymmetricImpact:
    """Two equal slabs colliding at +-u_impact [m/s] (left one moving +x), centre plane at rest at xc [m].

    Same material arguments as ``solve_piston``; equivalent to the piston problem at u_piston = u_impact
    seen from the piston. Speeds of the returned object are relative to the centre plane.
    """
    xc = validation.real("xc", xc)
    u_impact = _check("u_impact", u_impact)
    return SymmetricImpact(solve_piston(rho0, c0, s, gruneisen, shear_modulus, yield_stress, u_impact), xc)


def sample_symmetric(sol: PistonSolution, x, t, xc=0.0):
    """Fields of the symmetric impact built on ``sol`` at x [m], t [s] >= 0, centre plane at xc [m].

    For x >= xc: the piston sample at X = x + u_p t (piston starting at xc), u - u_p; for x < xc: the
    mirror image, same scalars, u -> -u. Returns the dict of ``PistonSolution.sample`` (no NaN: the
    slabs fill the line). Before impact the left slab moves at +u_p and the right one at -u_p.
    """
    xc = validation.real("xc", xc)
    t = validation.real("t", t)
    x = np.asarray(x, dtype=float)
    # distance from the piston's starting plane in the piston problem (d + u_p t >= u_p t exactly)
    out = sol._sample_xi(np.abs(x - xc) + sol.u_piston * t, t)
    out["u"] = np.where(x >= xc, 1.0, -1.0) * (out["u"] - sol.u_piston)
    return out
