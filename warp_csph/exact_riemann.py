"""Exact Riemann solver for the one-dimensional Euler equations of an ideal gas.

This module implements the exact solution of the Riemann problem

    U_t + F(U)_x = 0,    U(x, 0) = W_L  for x < x0,   W_R  for x > x0,

for the 1D Euler equations closed by the ideal-gas (gamma-law) equation of
state ``p = (gamma - 1) rho e``, following

    E. F. Toro, *Riemann Solvers and Numerical Methods for Fluid Dynamics*,
    3rd ed., Springer (2009), chapter 4.

Section references below ("Toro §4.x") are to that chapter:

* §4.2  structure of the solution, pressure function f(p) = f_L + f_R + du
        (eqs. 4.5-4.9) and its derivative (eq. 4.37);
* §4.3  Newton-Raphson iteration for the star pressure and the initial
        guesses PVRS (eq. 4.47), two-rarefaction TRRS (eq. 4.46) and
        two-shock TSRS (eq. 4.48); the adaptive choice between them is
        Toro's (ch. 9, adaptive noniterative solvers, threshold Q = 2);
* §4.4  star-region densities (eqs. 4.50, 4.53, 4.57, 4.60), wave speeds
        (eqs. 4.52, 4.55, 4.59, 4.62);
* §4.5  sampling of the solution, including the rarefaction fans
        (eqs. 4.56 and 4.63);
* §4.6  vacuum: right vacuum (§4.6.1), left vacuum (§4.6.2) and vacuum
        generation (§4.6.3: the pressure positivity condition
        (du)_crit = 2 (a_L + a_R)/(gamma - 1) > u_R - u_L, eq. 4.40, fails).

Units are SI throughout: density rho [kg/m^3], velocity u [m/s],
pressure p [Pa], position x [m], time t [s], specific internal energy
e [J/kg]; ``gamma`` (ratio of specific heats) is dimensionless.

Conventions
-----------
* A state with ``rho == 0`` is *vacuum*; its pressure must then be 0 too
  (its velocity is ignored).
* A state with ``rho > 0`` and ``p == 0`` is a *cold* (pressureless) gas.
  It is not vacuum: it carries mass, has zero sound speed, is swept up by a
  shock (strong-shock limit, density jump (gamma+1)/(gamma-1)) and, if it
  is pulled apart, separates from its neighbour leaving vacuum in between
  (the critical velocity difference is then just the other side's
  2 a / (gamma - 1)).  This is the correct physical limit of p -> 0.
* Inside a vacuum region ``sample`` returns rho = u = p = e = 0 (the
  velocity of vacuum is undefined; 0 is reported).

Only numpy (and the standard library) is used.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Tuple, Union, Sequence

import numpy as np

from . import validation

__all__ = ["RiemannState", "StarSolution", "star_state", "sample"]

#: Relative convergence tolerance of the Newton-Raphson iteration for p*.
PRESSURE_TOL = 1.0e-12
#: Maximum number of (safeguarded) Newton-Raphson iterations.
MAX_ITER = 200


@dataclass(frozen=True)
class RiemannState:
    """Primitive state W = (rho, u, p) on one side of the diaphragm.

    Attributes
    ----------
    rho : float
        Density [kg/m^3], >= 0 (0 means vacuum, which requires p = 0).
    u : float
        Velocity [m/s].
    p : float
        Pressure [Pa], >= 0.

    Validation is done by :func:`star_state` / :func:`sample`, so that error
    messages can name the side (``left.rho`` / ``right.p`` ...).
    """

    rho: float
    u: float
    p: float


@dataclass(frozen=True)
class StarSolution:
    """Solution of the Riemann problem in the star region (Toro §4.2-4.4, §4.6).

    All speeds are characteristic speeds dx/dt [m/s] in the frame of the
    input data, i.e. the wave is at ``x = x0 + speed * t``.

    Attributes
    ----------
    p_star : float
        Star-region pressure p* [Pa] (0 in vacuum cases).
    u_star : float
        Star-region (contact) velocity u* [m/s].  With one vacuum side it is
        the speed of the gas/vacuum front; for vacuum *generation* (vacuum
        between two fans) it is undefined and set to NaN.
    rho_star_l, rho_star_r : float
        Densities [kg/m^3] left and right of the contact in the star region
        (0 in vacuum cases).
    s_head_l, s_tail_l : float
        Head and tail speeds of the left wave.  For a left shock both equal
        the shock speed S_L (eq. 4.52); for a left rarefaction they are
        u_L - a_L and u* - a*_L (eq. 4.55).  With a right vacuum / vacuum
        generation the tail is the vacuum front S*_L = u_L + 2 a_L/(gamma-1).
    s_contact : float
        Contact-discontinuity speed (= u_star; NaN for vacuum generation).
    s_tail_r, s_head_r : float
        Tail and head speeds of the right wave (eqs. 4.59, 4.62); for a
        right shock both equal S_R.  With a left vacuum / vacuum generation
        the tail is the vacuum front S*_R = u_R - 2 a_R/(gamma-1).
    left_is_shock, right_is_shock : bool
        True if the left/right nonlinear wave is a shock, False if it is a
        rarefaction (a wave of zero strength counts as a rarefaction).
    vacuum : bool
        True if the solution contains vacuum: one (or both) initial states
        are vacuum, or vacuum is generated (Toro §4.6.3, du >= du_crit).
    iterations : int
        Number of Newton-Raphson iterations used (0 when p* was obtained in
        closed form: vacuum cases and the exact two-rarefaction solution).

    When a side is itself vacuum it has no wave: its head/tail speeds are set
    equal to the front speed of the opposite gas.  When both sides are vacuum
    all speeds are NaN.
    """

    p_star: float
    u_star: float
    rho_star_l: float
    rho_star_r: float
    s_head_l: float
    s_tail_l: float
    s_contact: float
    s_tail_r: float
    s_head_r: float
    left_is_shock: bool
    right_is_shock: bool
    vacuum: bool
    iterations: int = 0

    @property
    def shock_speed_l(self) -> float:
        """Left shock speed S_L [m/s] (NaN if the left wave is a rarefaction)."""
        return self.s_head_l if self.left_is_shock else math.nan

    @property
    def shock_speed_r(self) -> float:
        """Right shock speed S_R [m/s] (NaN if the right wave is a rarefaction)."""
        return self.s_head_r if self.right_is_shock else math.nan


StateLike = Union[RiemannState, Sequence[float]]


# --------------------------------------------------------------------------
# validation
# --------------------------------------------------------------------------
def _validate_gamma(gamma) -> float:
    g = validation.real("gamma", gamma)
    if not g > 1.0:
        raise ValueError(f"gamma must be > 1, got {g!r}")
    return g


def _validate_state(state: StateLike, side: str) -> RiemannState:
    if isinstance(state, RiemannState):
        vals = (state.rho, state.u, state.p)
    elif isinstance(state, (str, bytes)):
        raise ValueError(
            f"{side} must be a RiemannState or (rho, u, p), got {state!r}"
        )
    else:
        try:
            vals = tuple(state)
        except TypeError:
            raise ValueError(
                f"{side} must be a RiemannState or (rho, u, p), got {state!r}"
            ) from None
        if len(vals) != 3:
            raise ValueError(
                f"{side} must be a RiemannState or (rho, u, p), got {state!r}"
            )
    rho = validation.real(f"{side}.rho", vals[0])
    u = validation.real(f"{side}.u", vals[1])
    p = validation.real(f"{side}.p", vals[2])
    if rho < 0.0:
        raise ValueError(f"{side}.rho must be >= 0, got {rho!r}")
    if p < 0.0:
        raise ValueError(f"{side}.p must be >= 0, got {p!r}")
    if rho == 0.0 and p != 0.0:
        raise ValueError(
            f"{side}.p must be 0 when {side}.rho is 0 (vacuum), got {p!r}"
        )
    # normalise -0.0 and ints
    return RiemannState(rho + 0.0, u + 0.0, p + 0.0)


# --------------------------------------------------------------------------
# pressure function (Toro §4.2, §4.3)
# --------------------------------------------------------------------------
def _sound_speed(s: RiemannState, g: float) -> float:
    """a = sqrt(gamma p / rho) [m/s]; 0 for vacuum / cold gas."""
    if s.rho == 0.0 or s.p == 0.0:
        return 0.0
    return math.sqrt(g * s.p / s.rho)


def _f_k(p: float, s: RiemannState, a: float, g: float) -> Tuple[float, float]:
    """f_K(p) and f_K'(p) of Toro eqs. 4.6/4.7 and 4.37 for a non-vacuum state.

    Shock branch (p > p_K):
        f_K = (p - p_K) sqrt(A_K / (p + B_K)),
        A_K = 2 / ((gamma+1) rho_K),  B_K = (gamma-1)/(gamma+1) p_K.
    Rarefaction branch (p <= p_K):
        f_K = 2 a_K/(gamma-1) [(p/p_K)^((gamma-1)/(2 gamma)) - 1].
    """
    pk = s.p
    if p > pk:
        A = 2.0 / ((g + 1.0) * s.rho)
        B = (g - 1.0) / (g + 1.0) * pk
        sq = math.sqrt(A / (p + B))
        f = (p - pk) * sq
        df = sq * (1.0 - 0.5 * (p - pk) / (p + B))
        return f, df
    if pk == 0.0:  # cold gas, p == 0: no wave
        return 0.0, math.inf
    z = (g - 1.0) / (2.0 * g)
    if p == 0.0:
        return -2.0 * a / (g - 1.0), math.inf
    lr = math.log(p) - math.log(pk)  # (p/pk may underflow)
    # expm1 keeps full relative accuracy for weak waves (p close to p_K)
    f = 2.0 * a / (g - 1.0) * math.expm1(z * lr)
    log_df = -(g + 1.0) / (2.0 * g) * lr - math.log(s.rho * a)
    df = math.exp(log_df) if log_df < 709.0 else math.inf
    return f, df


def _initial_guess(L: RiemannState, R: RiemannState, aL: float, aR: float,
                   g: float) -> float:
    """Adaptive initial guess for p* (Toro §4.3.2; selection as in Toro ch. 9).

    PVRS (eq. 4.47) if the pressure ratio is < 2 and the PVRS value lies
    between p_L and p_R; TRRS (eq. 4.46) if PVRS is below min(p_L, p_R);
    otherwise TSRS (eq. 4.48) with PVRS as its estimate.
    """
    du = R.u - L.u
    pmin, pmax = min(L.p, R.p), max(L.p, R.p)
    ppv = 0.5 * (L.p + R.p) - 0.125 * du * (L.rho + R.rho) * (aL + aR)
    ppv = max(0.0, ppv)
    if pmin > 0.0 and pmax / pmin < 2.0 and pmin <= ppv <= pmax:
        return ppv
    if ppv < pmin:
        z = (g - 1.0) / (2.0 * g)
        num = aL + aR - 0.5 * (g - 1.0) * du
        den = aL * L.p ** -z + aR * R.p ** -z
        if num > 0.0:
            return math.exp(min((math.log(num) - math.log(den)) / z, 700.0))
        return ppv
    p0 = max(ppv, 1e-300)
    gL = math.sqrt(2.0 / ((g + 1.0) * L.rho) / (p0 + (g - 1.0) / (g + 1.0) * L.p))
    gR = math.sqrt(2.0 / ((g + 1.0) * R.rho) / (p0 + (g - 1.0) / (g + 1.0) * R.p))
    return (gL * L.p + gR * R.p - du) / (gL + gR)


def _solve_pressure(L: RiemannState, R: RiemannState, aL: float, aR: float,
                    g: float) -> Tuple[float, int]:
    """Root p* >= 0 of f(p) = f_L(p) + f_R(p) + (u_R - u_L) (Toro §4.3).

    Both states are non-vacuum and f(0) < 0 is assumed (no vacuum
    generation).  f is monotone increasing and concave (Toro §4.3.1), so a
    Newton iterate never lies to the right of the root and iterates from
    the left converge monotonically.  An iterate that would leave the
    current bracket [lo, hi] (overshoot from the right, possibly to p < 0)
    is replaced by the Newton step in ln p, or failing that by (geometric)
    bisection.  Convergence: relative Newton correction <= PRESSURE_TOL.
    When both waves are rarefactions the closed-form TRRS value (eq. 4.46)
    is exact and is returned without iterating (this keeps near-vacuum
    problems accurate).  Returns (p*, iterations).
    """
    du = R.u - L.u
    f0 = du - 2.0 * (aL + aR) / (g - 1.0)  # f(0)
    if f0 >= 0.0:
        return 0.0, 0

    pmin = min(L.p, R.p)
    z = (g - 1.0) / (2.0 * g)
    if pmin > 0.0:
        # Two-rarefaction solution (eq. 4.46) is exact if p_TR <= min(p_L, p_R):
        # f coincides with the two-rarefaction function on [0, pmin].
        # (evaluated in logs: the exponent 1/z = 2 gamma/(gamma-1) is large
        # for gamma -> 1 and the power would overflow for colliding flows)
        log_ptr = (math.log(aL + aR - 0.5 * (g - 1.0) * du)
                   - math.log(aL * L.p ** -z + aR * R.p ** -z)) / z
        if log_ptr <= math.log(pmin):
            return min(math.exp(log_ptr), pmin), 0

    p = _initial_guess(L, R, aL, aR, g)
    if not (math.isfinite(p) and p > 0.0):
        scale = max(L.p, R.p, 0.25 * (L.rho + R.rho) * du * du)
        p = scale if scale > 0.0 else 1e-300

    lo, hi = 0.0, math.inf
    for it in range(1, MAX_ITER + 1):
        fl, dfl = _f_k(p, L, aL, g)
        fr, dfr = _f_k(p, R, aR, g)
        f = fl + fr + du
        if f == 0.0:
            return p, it
        if f < 0.0:
            lo = max(lo, p)
        else:
            hi = min(hi, p)
        df = dfl + dfr
        p_new = p - f / df if (df > 0.0 and math.isfinite(df)) else math.nan
        if abs(p_new - p) <= PRESSURE_TOL * p:
            # Newton correction below tolerance: converged (the test must come
            # before the bracket check, a sub-ulp step does not leave p).
            return min(max(p_new, lo), hi), it
        if not (lo < p_new < hi):
            # Newton overshot (only possible from the right of the root, where
            # it may even go negative): try the Newton step in ln p, which
            # keeps p > 0 and shrinks p geometrically, then bisect.
            if math.isfinite(p_new) and df > 0.0:
                p_new = p * math.exp(max(-f / (p * df), -50.0))
            if not (lo < p_new < hi):
                if math.isinf(hi):
                    p_new = 2.0 * max(p, lo, 1e-300)
                elif lo > 0.0:
                    p_new = math.sqrt(lo * hi)
                else:
                    p_new = 0.5 * hi
        if abs(p_new - p) <= PRESSURE_TOL * 0.5 * (p_new + p):
            return p_new, it
        if math.isfinite(hi) and hi - lo <= PRESSURE_TOL * hi:
            return 0.5 * (lo + hi), it
        p = p_new
    raise RuntimeError(
        f"exact Riemann solver: Newton-Raphson for p* did not converge in "
        f"{MAX_ITER} iterations (left={L}, right={R}, gamma={g}, last p={p!r})"
    )


# --------------------------------------------------------------------------
# star state
# --------------------------------------------------------------------------
def _star_state_validated(L: RiemannState, R: RiemannState, g: float) -> StarSolution:
    nan = math.nan
    g1 = g - 1.0
    aL = _sound_speed(L, g)
    aR = _sound_speed(R, g)
    l_vac = L.rho == 0.0
    r_vac = R.rho == 0.0

    if l_vac and r_vac:
        return StarSolution(0.0, nan, 0.0, 0.0, nan, nan, nan, nan, nan,
                            False, False, True, 0)

    if r_vac:
        # Toro §4.6.1: left rarefaction into a right vacuum.
        front = L.u + 2.0 * aL / g1  # vacuum front S*_L
        return StarSolution(0.0, front, 0.0, 0.0,
                            L.u - aL, front, front, front, front,
                            False, False, True, 0)
    if l_vac:
        # Toro §4.6.2: right rarefaction into a left vacuum.
        front = R.u - 2.0 * aR / g1  # vacuum front S*_R
        return StarSolution(0.0, front, 0.0, 0.0,
                            front, front, front, front, R.u + aR,
                            False, False, True, 0)

    du = R.u - L.u
    du_crit = 2.0 * (aL + aR) / g1  # pressure positivity condition, eq. 4.40
    if du > du_crit:
        # Toro §4.6.3: vacuum generated between two rarefactions.
        sL = L.u + 2.0 * aL / g1
        sR = R.u - 2.0 * aR / g1
        return StarSolution(0.0, nan, 0.0, 0.0,
                            L.u - aL, sL, nan, sR, R.u + aR,
                            False, False, True, 0)

    p_star, iters = _solve_pressure(L, R, aL, aR, g)
    fl, dfl = _f_k(p_star, L, aL, g)
    fr, dfr = _f_k(p_star, R, aR, g)
    # u* (eq. 4.9).  At the exact root u_L - f_L(p*) = u_R + f_R(p*); with p*
    # known to round-off, the two one-sided values are averaged with weights
    # f_R' and f_L' (equivalent to evaluating them at the Newton-corrected
    # pressure), so that u* is not spoiled by a very stiff wave function.
    ul_side = L.u - fl
    ur_side = R.u + fr
    if math.isfinite(dfl) and math.isfinite(dfr) and dfl + dfr > 0.0:
        u_star = (dfr * ul_side + dfl * ur_side) / (dfl + dfr)
    elif math.isfinite(dfr):
        u_star = ur_side
    elif math.isfinite(dfl):
        u_star = ul_side
    else:
        u_star = 0.5 * (ul_side + ur_side)

    z = g1 / (2.0 * g)
    g6 = g1 / (g + 1.0)

    # left wave
    if p_star > L.p:  # shock, eqs. 4.50, 4.52 (via the mass flux Q_L)
        rho_sl = L.rho * (p_star + g6 * L.p) / (g6 * p_star + L.p)
        QL = math.sqrt(L.rho * (0.5 * (g + 1.0) * p_star + 0.5 * g1 * L.p))
        sl = L.u - QL / L.rho
        head_l = tail_l = sl
        l_shock = True
    else:  # rarefaction, eqs. 4.53-4.55
        if L.p > 0.0:
            ratio = p_star / L.p
            rho_sl = L.rho * ratio ** (1.0 / g)
            a_sl = aL * ratio ** z
        else:  # cold gas, p* == 0: no wave
            rho_sl = L.rho
            a_sl = 0.0
        head_l = L.u - aL
        tail_l = u_star - a_sl
        l_shock = False

    # right wave
    if p_star > R.p:  # shock, eqs. 4.57, 4.59
        rho_sr = R.rho * (p_star + g6 * R.p) / (g6 * p_star + R.p)
        QR = math.sqrt(R.rho * (0.5 * (g + 1.0) * p_star + 0.5 * g1 * R.p))
        sr = R.u + QR / R.rho
        head_r = tail_r = sr
        r_shock = True
    else:  # rarefaction, eqs. 4.60-4.62
        if R.p > 0.0:
            ratio = p_star / R.p
            rho_sr = R.rho * ratio ** (1.0 / g)
            a_sr = aR * ratio ** z
        else:
            rho_sr = R.rho
            a_sr = 0.0
        head_r = R.u + aR
        tail_r = u_star + a_sr
        r_shock = False

    return StarSolution(p_star, u_star, rho_sl, rho_sr,
                        head_l, tail_l, u_star, tail_r, head_r,
                        l_shock, r_shock, False, iters)


def star_state(left: StateLike, right: StateLike, gamma: float) -> StarSolution:
    """Solve the Riemann problem for the star region (Toro ch. 4, §4.2-4.4, §4.6).

    Parameters
    ----------
    left, right : RiemannState or (rho, u, p)
        Initial states left/right of the diaphragm: rho [kg/m^3] >= 0,
        u [m/s], p [Pa] >= 0; rho = 0 is vacuum and then requires p = 0.
    gamma : float
        Ratio of specific heats, > 1.

    Returns
    -------
    StarSolution
        Star pressure p* [Pa] and velocity u* [m/s] from a safeguarded
        Newton-Raphson iteration on f(p) = f_L(p) + f_R(p) + (u_R - u_L)
        (relative tolerance 1e-12, adaptive PVRS/TRRS/TSRS initial guess),
        the star densities, the wave speeds [m/s] and shock/rarefaction and
        vacuum flags.

    Raises
    ------
    ValueError
        If gamma <= 1, a density or pressure is negative, a value is not
        finite, or a vacuum state (rho = 0) has non-zero pressure.  The
        message names the offending field, e.g. ``left.rho must be >= 0,
        got -1.0``.
    """
    g = _validate_gamma(gamma)
    L = _validate_state(left, "left")
    R = _validate_state(right, "right")
    return _star_state_validated(L, R, g)


# --------------------------------------------------------------------------
# sampling (Toro §4.5, §4.6)
# --------------------------------------------------------------------------
def sample(x, t: float, x0: float, left: StateLike, right: StateLike,
           gamma: float) -> Tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Sample the exact solution at positions ``x`` and time ``t`` (Toro §4.5).

    Parameters
    ----------
    x : array_like
        Positions [m] (any shape; scalars allowed).
    t : float
        Time [s], > 0.
    x0 : float
        Diaphragm position [m] at t = 0.
    left, right : RiemannState or (rho, u, p)
        Initial states (see :func:`star_state`).
    gamma : float
        Ratio of specific heats, > 1.

    Returns
    -------
    rho, u, p, e : numpy.ndarray
        Density [kg/m^3], velocity [m/s], pressure [Pa] and specific
        internal energy e = p / ((gamma - 1) rho) [J/kg] at each x, with the
        shape of ``x``.  Inside rarefaction fans the exact self-similar fan
        formulas (Toro eqs. 4.56, 4.63) are used.  In vacuum rho = u = p =
        e = 0.  Points exactly on a discontinuity get the state on its left
        for the left wave and contact, on its right for the right wave.

    Raises
    ------
    ValueError
        For invalid gamma/states (see :func:`star_state`), t <= 0, or
        non-finite t, x0 or x.
    """
    g = _validate_gamma(gamma)
    L = _validate_state(left, "left")
    R = _validate_state(right, "right")
    tt = validation.real("t", t)
    if not tt > 0.0:
        raise ValueError(f"t must be > 0, got {tt!r}")
    xx0 = validation.real("x0", x0)
    try:
        xa = np.asarray(x, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"x must be an array of real numbers, got {x!r}") from None
    if not np.all(np.isfinite(xa)):
        bad = float(xa[~np.isfinite(xa)].ravel()[0])
        raise ValueError(f"x must be finite, got {bad!r}")

    star = _star_state_validated(L, R, g)
    xi = (xa - xx0) / tt
    rho, u, p, e = _sample_xi(xi, L, R, g, star)
    return rho, u, p, e


def _fan_left(xi: np.ndarray, L: RiemannState, aL: float, g: float):
    """Left rarefaction fan, Toro eq. 4.56 (aL > 0).

    Returns rho, u, p and e; e = a^2 / (gamma (gamma-1)) is evaluated from
    the fan sound speed a = c a_L so that it stays exact (and finite) as
    rho -> 0 at a vacuum front.
    """
    c = 2.0 / (g + 1.0) + (g - 1.0) / ((g + 1.0) * aL) * (L.u - xi)
    c = np.maximum(c, 0.0)
    rho = L.rho * c ** (2.0 / (g - 1.0))
    u = 2.0 / (g + 1.0) * (aL + 0.5 * (g - 1.0) * L.u + xi)
    p = L.p * c ** (2.0 * g / (g - 1.0))
    e = L.p / ((g - 1.0) * L.rho) * c * c
    return rho, u, p, e


def _fan_right(xi: np.ndarray, R: RiemannState, aR: float, g: float):
    """Right rarefaction fan, Toro eq. 4.63 (aR > 0); see :func:`_fan_left`."""
    c = 2.0 / (g + 1.0) - (g - 1.0) / ((g + 1.0) * aR) * (R.u - xi)
    c = np.maximum(c, 0.0)
    rho = R.rho * c ** (2.0 / (g - 1.0))
    u = 2.0 / (g + 1.0) * (-aR + 0.5 * (g - 1.0) * R.u + xi)
    p = R.p * c ** (2.0 * g / (g - 1.0))
    e = R.p / ((g - 1.0) * R.rho) * c * c
    return rho, u, p, e


def _internal_energy(rho: float, p: float, g: float) -> float:
    """e = p / ((gamma-1) rho) [J/kg]; 0 for vacuum."""
    return p / ((g - 1.0) * rho) if rho > 0.0 else 0.0


def _sample_xi(xi: np.ndarray, L: RiemannState, R: RiemannState, g: float,
               s: StarSolution):
    """Solution (rho, u, p, e) at similarity coordinates xi = (x - x0)/t [m/s]."""
    rho = np.zeros_like(xi)
    u = np.zeros_like(xi)
    p = np.zeros_like(xi)
    e = np.zeros_like(xi)
    aL = _sound_speed(L, g)
    aR = _sound_speed(R, g)

    def put(mask, r, v, q):
        rho[mask] = r
        u[mask] = v
        p[mask] = q
        e[mask] = _internal_energy(r, q, g)

    def put_fan(mask, fan, state, a):
        if np.any(mask):
            r, v, q, en = fan(xi[mask], state, a, g)
            rho[mask] = r
            u[mask] = v
            p[mask] = q
            e[mask] = en

    def finish():
        # velocity and energy of vacuum are undefined: report 0 where rho == 0
        vac = rho == 0.0
        u[vac] = 0.0
        e[vac] = 0.0
        p[vac] = 0.0
        return rho, u, p, e

    if L.rho == 0.0 and R.rho == 0.0:
        return rho, u, p, e  # all vacuum

    if s.vacuum:
        # Toro §4.6: left state | left fan | vacuum | right fan | right state.
        # A vacuum side has head == tail == front of the other gas, so its
        # "state" region is vacuum and its fan is empty.
        m_l = xi < s.s_head_l
        m_lf = (xi >= s.s_head_l) & (xi < s.s_tail_l)
        m_r = xi > s.s_head_r
        m_rf = (xi > s.s_tail_r) & (xi <= s.s_head_r)
        if L.rho > 0.0:
            put(m_l, L.rho, L.u, L.p)
            if aL > 0.0:
                put_fan(m_lf, _fan_left, L, aL)
        if R.rho > 0.0:
            put(m_r, R.rho, R.u, R.p)
            if aR > 0.0:
                put_fan(m_rf, _fan_right, R, aR)
        # remaining points are vacuum (already zero)
        return finish()

    left_side = xi <= s.s_contact
    right_side = ~left_side

    # left of contact
    if s.left_is_shock:
        put(left_side & (xi < s.s_head_l), L.rho, L.u, L.p)
        put(left_side & (xi >= s.s_head_l), s.rho_star_l, s.u_star, s.p_star)
    else:
        put(left_side & (xi < s.s_head_l), L.rho, L.u, L.p)
        m_fan = left_side & (xi >= s.s_head_l) & (xi < s.s_tail_l)
        put(left_side & (xi >= s.s_tail_l), s.rho_star_l, s.u_star, s.p_star)
        if aL > 0.0:
            put_fan(m_fan, _fan_left, L, aL)

    # right of contact
    if s.right_is_shock:
        put(right_side & (xi > s.s_head_r), R.rho, R.u, R.p)
        put(right_side & (xi <= s.s_head_r), s.rho_star_r, s.u_star, s.p_star)
    else:
        put(right_side & (xi > s.s_head_r), R.rho, R.u, R.p)
        m_fan = right_side & (xi <= s.s_head_r) & (xi > s.s_tail_r)
        put(right_side & (xi <= s.s_tail_r), s.rho_star_r, s.u_star, s.p_star)
        if aR > 0.0:
            put_fan(m_fan, _fan_right, R, aR)

    return finish()
