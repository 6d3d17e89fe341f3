"""Tests for warp_csph.riemann: the acoustic contact solver (M6–M7) and the shock impedance (method.md §4).

The Warp funcs are evaluated through one test kernel module (float64); references are numpy and the exact
ideal-gas Riemann solver warp_csph.exact_riemann (Toro ch. 4).
"""

import math

import numpy as np
import pytest
import warp as wp

from warp_csph.exact_riemann import star_state
from warp_csph.riemann import riemann_acoustic, shock_impedance

wp.config.quiet = True

EPS = np.finfo(np.float64).eps
_MODULE = wp.get_module("test_riemann_eval")


@wp.kernel(module=_MODULE)
def eval_riemann(pl: wp.array(dtype=wp.float64), ul: wp.array(dtype=wp.float64), zl: wp.array(dtype=wp.float64),
                 pr: wp.array(dtype=wp.float64), ur: wp.array(dtype=wp.float64), zr: wp.array(dtype=wp.float64),
                 p_star: wp.array(dtype=wp.float64), u_star: wp.array(dtype=wp.float64)):
    i = wp.tid()
    ps, us = riemann_acoustic(pl[i], ul[i], zl[i], pr[i], ur[i], zr[i])
    p_star[i] = ps
    u_star[i] = us


@wp.kernel(module=_MODULE)
def eval_impedance(rho: wp.array(dtype=wp.float64), c: wp.array(dtype=wp.float64), approach: wp.array(dtype=wp.float64),
                   s: wp.array(dtype=wp.float64), z: wp.array(dtype=wp.float64)):
    i = wp.tid()
    z[i] = shock_impedance(rho[i], c[i], approach[i], s[i])


def _a(x):
    return wp.array(np.ascontiguousarray(np.atleast_1d(x), dtype=np.float64), dtype=wp.float64, device="cpu")


def contact(pl, ul, zl, pr, ur, zr):
    """(P*, U*) arrays from the Warp riemann_acoustic, inputs broadcast to a common shape."""
    args = np.broadcast_arrays(*(np.atleast_1d(np.asarray(v, dtype=np.float64)) for v in (pl, ul, zl, pr, ur, zr)))
    n = args[0].size
    ps = wp.empty(n, dtype=wp.float64, device="cpu")
    us = wp.empty(n, dtype=wp.float64, device="cpu")
    wp.launch(eval_riemann, n, [_a(v.ravel()) for v in args] + [ps, us], device="cpu")
    return ps.numpy(), us.numpy()


def impedance(rho, c, approach, s):
    args = np.broadcast_arrays(*(np.atleast_1d(np.asarray(v, dtype=np.float64)) for v in (rho, c, approach, s)))
    n = args[0].size
    z = wp.empty(n, dtype=wp.float64, device="cpu")
    wp.launch(eval_impedance, n, [_a(v.ravel()) for v in args] + [z], device="cpu")
    return z.numpy()


def random_states(n, seed):
    """n random contact problems with physical ranges: p in [1e4, 1e9] Pa, u in [-300, 300] m/s, Z in [1e2, 1e8]."""
    rng = np.random.default_rng(seed)
    p = 10.0 ** rng.uniform(4.0, 9.0, size=(2, n))
    u = rng.uniform(-300.0, 300.0, size=(2, n))
    z = 10.0 ** rng.uniform(2.0, 8.0, size=(2, n))
    return p[0], u[0], z[0], p[1], u[1], z[1]


def test_matches_m6_m7():
    # Given 500 random contact problems
    pl, ul, zl, pr, ur, zr = random_states(500, seed=1)
    # When P*, U* are evaluated
    ps, us = contact(pl, ul, zl, pr, ur, zr)
    # Then they are M6 and M7 to round-off (a few eps of the magnitude of the summed terms)
    zs = zl + zr
    ref_p = (pr * zl + pl * zr - zl * zr * (ur - ul)) / zs
    ref_u = (ul * zl + ur * zr - pr + pl) / zs
    scale_p = (pr * zl + pl * zr + zl * zr * (np.abs(ur) + np.abs(ul))) / zs
    scale_u = (np.abs(ul) * zl + np.abs(ur) * zr + pr + pl) / zs
    assert np.all(np.abs(ps - ref_p) <= 8 * EPS * scale_p)
    assert np.all(np.abs(us - ref_u) <= 8 * EPS * scale_u)


def test_characteristic_relations():
    # Given random contact problems
    pl, ul, zl, pr, ur, zr = random_states(500, seed=2)
    # When P*, U* are evaluated
    ps, us = contact(pl, ul, zl, pr, ur, zr)
    # Then the star state lies on both acoustic characteristics: P* = p_l - Z_l (U* - u_l) (left-facing wave)
    # and P* = p_r + Z_r (U* - u_r) (right-facing wave), to round-off of the largest term
    scale = pl + pr + zl * (np.abs(us) + np.abs(ul)) + zr * (np.abs(us) + np.abs(ur))
    assert np.all(np.abs(ps - (pl - zl * (us - ul))) <= 16 * EPS * scale)
    assert np.all(np.abs(ps - (pr + zr * (us - ur))) <= 16 * EPS * scale)


def test_symmetry_under_swap_and_flip():
    # Given random states i, j
    pl, ul, zl, pr, ur, zr = random_states(1000, seed=3)
    # When the problem is posed from j's side: left = j, right = i and the axis flipped (u -> -u, e_R -> -e_R)
    p_ij, u_ij = contact(pl, ul, zl, pr, ur, zr)
    p_ji, u_ji = contact(pr, -ur, zr, pl, -ul, zl)
    # Then P*_ji = P*_ij and U*_ji = -U*_ij (what makes the contact sums conserve momentum and energy, method.md §3),
    # to a few eps of the magnitude of the terms (the sums are evaluated in a different order)
    scale_p = (pr * zl + pl * zr + zl * zr * (np.abs(ur) + np.abs(ul))) / (zl + zr)
    scale_u = (np.abs(ul) * zl + np.abs(ur) * zr + pr + pl) / (zl + zr)
    assert np.all(np.abs(p_ji - p_ij) <= 8 * EPS * scale_p)
    assert np.all(np.abs(u_ji + u_ij) <= 8 * EPS * scale_u)


@pytest.mark.parametrize("p, u, zl, zr", [
    (1.0e5, 0.0, 413.0, 413.0),         # air at rest
    (2.5e9, -37.5, 1.48e6, 1.48e6),     # water, moving
    (3.0e10, 812.0, 1.5e7, 2.1e3),      # equal p and u across a contact of very different impedances
])
def test_uniform_state_preserved(p, u, zl, zr):
    # Given equal pressure and velocity on both sides (impedances equal or not: a contact discontinuity)
    # When the contact is solved
    ps, us = contact(p, u, zl, p, u, zr)
    # Then P* = p and U* = u (to round-off: 4 eps of the terms)
    assert abs(ps[0] - p) <= 4 * EPS * (p + abs(u) * max(zl, zr))
    assert abs(us[0] - u) <= 4 * EPS * (abs(u) + p / (zl + zr))


# Perturbation shapes (drho/rho, du/c, dp/p) for the left and right states, times the amplitude a. The generic ones
# have a non-zero second-order error in both P* and U*.
SHAPES = {
    "compression": ((1.0, 0.8, 1.4), (-0.5, -0.9, -0.7)),
    "expansion": ((0.3, -1.0, 0.5), (-0.2, 1.0, 0.4)),
    "mixed": ((0.4, 0.7, -0.9), (1.1, -0.2, 0.6)),
}
# Special shapes where the second-order term of the U* error vanishes (antisymmetric pressure jump at rest, equal
# pressures): U* is then at least third-order accurate, P* still second order.
SPECIAL_SHAPES = {
    "pressure jump at rest": ((0.0, 0.0, 1.0), (0.0, 0.0, -1.0)),
    "equal pressures": ((1.0, 0.3, 0.0), (-1.0, 0.1, 0.0)),
}


def acoustic_errors(shape, a, rho0=1.2, p0=1.0e5, gamma=1.4):
    """Relative errors |P* - p*| / p0 and |U* - u*| / c0 of the acoustic contact against the exact solver."""
    c0 = math.sqrt(gamma * p0 / rho0)
    states = []
    for dr, du, dp in shape:
        rho = rho0 * (1.0 + a * dr)
        p = p0 * (1.0 + a * dp)
        states.append((rho, a * du * c0, p))
    (rl, ul, pl), (rr, ur, pr) = states
    zl = rl * math.sqrt(gamma * pl / rl)
    zr = rr * math.sqrt(gamma * pr / rr)
    ps, us = contact(pl, ul, zl, pr, ur, zr)
    exact = star_state(states[0], states[1], gamma)
    return abs(ps[0] - exact.p_star) / p0, abs(us[0] - exact.u_star) / c0


@pytest.mark.parametrize("shape", list(SHAPES))
def test_acoustic_limit_second_order(shape):
    # Given small perturbations of an ideal gas (gamma = 1.4, rho = 1.2 kg/m^3, p = 1e5 Pa) of relative amplitude a
    # When P*, U* from M6–M7 (Z = rho c of each side) are compared with the exact Riemann solution
    e3 = acoustic_errors(SHAPES[shape], 1e-3)
    e4 = acoustic_errors(SHAPES[shape], 1e-4)
    # Then they agree to second order in a: the errors at a = 1e-4 are ~1e-8 of p and c (the exact solver's 1e-12
    # tolerance and round-off, ~1e-13, are far below) and the ratio of the errors between a = 1e-3 and 1e-4 is 100
    # within 10 % (the third-order term changes it by ~0.1 %: observed 99.9-100.1)
    for k, what in enumerate(("P*", "U*")):
        assert 1e-11 < e4[k] < 1e-7, (what, e4[k])
        ratio = e3[k] / e4[k]
        assert 90.0 < ratio < 110.0, (what, e3[k], e4[k], ratio)


@pytest.mark.parametrize("shape", list(SPECIAL_SHAPES))
def test_acoustic_limit_special_states(shape):
    # Given perturbations with an antisymmetric pressure jump at rest, or equal pressures
    e3 = acoustic_errors(SPECIAL_SHAPES[shape], 1e-3)
    e4 = acoustic_errors(SPECIAL_SHAPES[shape], 1e-4)
    # When compared with the exact solution
    # Then the P* error still shrinks by 100 (+-10 %), and the U* error at least as fast (ratio >= 90) or it is at
    # round-off already (< 1e-15 of c)
    assert 90.0 < e3[0] / e4[0] < 110.0, (e3, e4)
    assert e3[1] < 1e-15 or e3[1] / e4[1] > 90.0, (e3, e4)
    assert e4[1] < 1e-12


def test_two_vacuum_states_give_means():
    # Given two vacuum states (Z = 0 on both sides)
    ps, us = contact([0.0, 3.0e5], [4.0, -2.0], 0.0, [0.0, 1.0e5], [-1.0, 6.0], 0.0)
    # When solved / Then P* and U* are the arithmetic means, finite (no 0/0)
    np.testing.assert_array_equal(ps, [0.0, 2.0e5])
    np.testing.assert_array_equal(us, [1.5, 2.0])


def test_one_sided_vacuum_is_a_free_surface():
    # Given a vacuum (p = 0, Z = 0) on the left and water on the right
    pr, ur, zr = 2.0e5, -3.0, 1.48e6
    # When solved
    ps, us = contact(0.0, 17.0, 0.0, pr, ur, zr)
    # Then P* is the vacuum's pressure 0 and U* is the free-surface velocity u_r - p_r / Z_r
    assert ps[0] == 0.0
    assert abs(us[0] - (ur - pr / zr)) <= 4 * EPS * (abs(ur) + pr / zr)


def test_shock_impedance_acoustic_when_s_zero():
    # Given s = 0 / When Z is evaluated for approaching and separating particles / Then Z = rho c exactly
    approach = np.array([-500.0, -1.0, 0.0, 1.0, 500.0, 1.0e4])
    z = impedance(1000.0, 1480.0, approach, 0.0)
    np.testing.assert_array_equal(z, np.full(6, 1000.0 * 1480.0))


def test_shock_impedance_grows_only_in_compression():
    # Given s = 0.6 (gas, (gamma + 1)/4) and a range of approach speeds u_l - u_r
    approach = np.linspace(-800.0, 800.0, 161)
    rho, c, s = 1.2, 340.0, 0.6
    # When Z is evaluated
    z = impedance(rho, c, approach, s)
    # Then Z = rho c when separating or at rest, Z = rho (c + s approach) when approaching, strictly increasing there
    sep = approach <= 0.0
    np.testing.assert_array_equal(z[sep], rho * c)
    np.testing.assert_allclose(z[~sep], rho * (c + s * approach[~sep]), rtol=4 * EPS)
    assert np.all(np.diff(z[~sep]) > 0.0) and z[~sep][0] > rho * c


def test_shock_impedance_strong_collision_limit():
    # Given two ideal-gas streams (gamma = 1.4) colliding symmetrically at +-U with U = 100 c
    gamma, rho, p = 1.4, 1.0, 1.0e5
    c = math.sqrt(gamma * p / rho)
    big_u = 100.0 * c
    exact = star_state((rho, big_u, p), (rho, -big_u, p), gamma).p_star
    # When P* is evaluated with the two-shock impedance s = (gamma + 1)/4 at approach speed 2U, and with s = 0
    z_shock = impedance(rho, c, 2.0 * big_u, (gamma + 1.0) / 4.0)[0]
    p_shock, u_shock = contact(p, big_u, z_shock, p, -big_u, z_shock)
    p_acoustic, _ = contact(p, big_u, rho * c, p, -big_u, rho * c)
    # Then the shock impedance gives the strong-shock pressure within 2 c / ((gamma + 1) U) = 0.83 % (1 % bound),
    # the acoustic one underestimates it by ~98 %, and the contact stays at rest by symmetry
    assert abs(p_shock[0] / exact - 1.0) < 0.01
    assert p_acoustic[0] / exact < 0.05
    assert abs(u_shock[0]) <= 4 * EPS * big_u
