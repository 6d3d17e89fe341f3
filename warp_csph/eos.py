"""Equations of state p(rho, e) and sound speed c (method.md §2), SI units.

rho [kg/m^3], specific internal energy e [J/kg], pressure p [Pa], sound speed c [m/s].

Material parameters live in one row per material of a ``(n_materials, NCOL)`` table on the device;
column indices are the constants below. A solver compiles only the EOS families its scene uses
(``make_eos``), so a gas scene contains no Mie–Grüneisen code.
"""

from typing import Any

import warp as wp

# Columns of the material table (EOS constants, then transport: ETA = dynamic viscosity [Pa s], then
# strength: SHEAR = shear modulus G [Pa] (0 = fluid), YIELD = von Mises yield stress Y0 [Pa] (inf = elastic)).
KIND, GAMMA, RHO0, C0, S, GRUNEISEN, PINF, P0, PMIN, ETA, SHEAR, YIELD = range(12)
NCOL = 12

# EOS families (the KIND column). The ideal gas is the stiffened gas with p_inf = 0.
STIFFENED = 0
TAIT = 1
MIE_GRUNEISEN = 2
FAMILY_NAMES = {STIFFENED: "stiffened", TAIT: "tait", MIE_GRUNEISEN: "mie_gruneisen"}


@wp.func
def stiffened_pc(rho: Any, e: Any, gamma: Any, pinf: Any):
    """Stiffened gas: p = (gamma - 1) rho e - gamma p_inf; c^2 = gamma (p + p_inf) / rho.

    p_inf = 0 is the ideal gas. Returns (p, c); c is 0 where p + p_inf <= 0 (vacuum).
    """
    p = (gamma - type(rho)(1.0)) * rho * e - gamma * pinf
    c2 = gamma * (p + pinf) / rho
    return p, wp.sqrt(wp.max(c2, type(rho)(0.0)))


@wp.func
def stiffened_energy(rho: Any, p: Any, gamma: Any, pinf: Any):
    """Inverse of ``stiffened_pc``: e = (p + gamma p_inf) / ((gamma - 1) rho) [J/kg]."""
    return (p + gamma * pinf) / ((gamma - type(rho)(1.0)) * rho)


@wp.func
def tait_pc(rho: Any, rho0: Any, c0: Any, gamma: Any, p0: Any):
    """Tait (Cole) liquid: p = B ((rho/rho0)^gamma - 1) + p0, B = rho0 c0^2 / gamma; c^2 = c0^2 (rho/rho0)^(gamma-1).

    Barotropic: the internal energy is carried but does not enter p.
    """
    ratio = rho / rho0
    b = rho0 * c0 * c0 / gamma
    p = b * (wp.pow(ratio, gamma) - type(rho)(1.0)) + p0
    c = c0 * wp.sqrt(wp.pow(ratio, gamma - type(rho)(1.0)))
    return p, c


@wp.func
def mie_gruneisen_hugoniot(rho: Any, rho0: Any, c0: Any, s: Any):
    """Reference Hugoniot of a linear Us = c0 + s up material.

    With eta = 1 - rho0/rho: p_H = rho0 c0^2 eta / (1 - s eta)^2 in compression (eta > 0), the linear
    acoustic branch rho0 c0^2 eta in tension; e_H = p_H eta / (2 rho0). eta is capped at 0.95/s so the
    Hugoniot's pole at s eta = 1 is never reached. Returns (eta, p_H, dp_H/deta, e_H).
    """
    one = type(rho)(1.0)
    eta = wp.min(one - rho0 / rho, type(rho)(0.95) / s)
    k = rho0 * c0 * c0
    ph = k * eta
    dph = k
    if eta > type(rho)(0.0):
        den = one - s * eta
        ph = k * eta / (den * den)
        dph = k * (one + s * eta) / (den * den * den)
    eh = ph * eta / (type(rho)(2.0) * rho0)
    return eta, ph, dph, eh


@wp.func
def mie_gruneisen_pc(rho: Any, e: Any, rho0: Any, c0: Any, s: Any, g0: Any):
    """Mie–Grüneisen with Gamma rho = Gamma0 rho0: p = p_H + Gamma0 rho0 (e - e_H).

    c^2 = dp/drho|_s = (rho0/rho^2) [dp_H/deta - Gamma0 (p_H + eta dp_H/deta) / 2] + p Gamma0 rho0 / rho^2,
    floored at (0.01 c0)^2 so deep tension keeps a positive impedance.
    """
    eta, ph, dph, eh = mie_gruneisen_hugoniot(rho, rho0, c0, s)
    gr = g0 * rho0
    p = ph + gr * (e - eh)
    half = type(rho)(0.5)
    c2 = (rho0 / (rho * rho)) * (dph - g0 * half * (ph + eta * dph)) + p * gr / (rho * rho)
    cmin = type(rho)(0.01) * c0
    return p, wp.sqrt(wp.max(c2, cmin * cmin))


@wp.func
def mie_gruneisen_energy(rho: Any, p: Any, rho0: Any, c0: Any, s: Any, g0: Any):
    """Inverse of ``mie_gruneisen_pc``: e = e_H + (p - p_H) / (Gamma0 rho0) [J/kg]."""
    eta, ph, dph, eh = mie_gruneisen_hugoniot(rho, rho0, c0, s)
    return eh + (p - ph) / (g0 * rho0)


@wp.func
def escape_speed(table: wp.array2d(dtype=Any), mat: int, c: Any):
    """Escape speed 2 c / (gamma - 1) [m/s] of a (stiffened) gas at sound speed c [m/s]: the largest velocity
    its rarefaction can reach, so two states separating faster than the sum of theirs open a vacuum between
    them (Toro, *Riemann Solvers*, 3rd ed., §4.6). Other EOS families cavitate at p_min instead: no limit
    (returned as 1e30)."""
    if int(table[mat, KIND]) == STIFFENED:
        return type(c)(2.0) * c / (table[mat, GAMMA] - type(c)(1.0))
    return type(c)(1.0e30)

def make_eos(families: frozenset):
    """Return ``(pressure_sound, energy_from_pressure)`` wp.funcs for the EOS families in ``families``.

    ``pressure_sound(table, mat, rho, e) -> (p, c)`` applies the material's pressure floor p_min
    (cavitation cutoff); ``energy_from_pressure(table, mat, rho, p, e_default) -> e`` inverts the EOS
    for initial conditions (a barotropic Tait material keeps ``e_default``). Families not in the set
    compile to nothing.
    """
    unknown = set(families) - set(FAMILY_NAMES)
    if unknown:
        raise ValueError(f"unknown EOS family codes {sorted(unknown)}")
    has_stiff = STIFFENED in families
    has_tait = TAIT in families
    has_mg = MIE_GRUNEISEN in families

    @wp.func
    def pressure_sound(table: wp.array2d(dtype=Any), mat: int, rho: Any, e: Any):
        kind = int(table[mat, KIND])
        p = type(rho)(0.0)
        c = type(rho)(0.0)
        if wp.static(has_stiff):
            if kind == STIFFENED:
                p, c = stiffened_pc(rho, e, table[mat, GAMMA], table[mat, PINF])
        if wp.static(has_tait):
            if kind == TAIT:
                p, c = tait_pc(rho, table[mat, RHO0], table[mat, C0], table[mat, GAMMA], table[mat, P0])
        if wp.static(has_mg):
            if kind == MIE_GRUNEISEN:
                p, c = mie_gruneisen_pc(rho, e, table[mat, RHO0], table[mat, C0], table[mat, S], table[mat, GRUNEISEN])
        return wp.max(p, table[mat, PMIN]), c

    @wp.func
    def energy_from_pressure(table: wp.array2d(dtype=Any), mat: int, rho: Any, p: Any, e_default: Any):
        kind = int(table[mat, KIND])
        e = e_default
        if wp.static(has_stiff):
            if kind == STIFFENED:
                e = stiffened_energy(rho, p, table[mat, GAMMA], table[mat, PINF])
        if wp.static(has_mg):
            if kind == MIE_GRUNEISEN:
                e = mie_gruneisen_energy(rho, p, table[mat, RHO0], table[mat, C0], table[mat, S], table[mat, GRUNEISEN])
        return e

    return pressure_sound, energy_from_pressure
