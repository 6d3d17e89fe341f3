"""Tests for warp_csph.exact_riemann (Toro, Riemann Solvers ..., 3rd ed., ch. 4).

Reference values:
* Sod shock tube: Sod (1978) / Toro Table 4.3 test 1, wave positions at t = 0.2.
* Toro Table 4.3, tests 1-5 (p*, u*, rho*_L, rho*_R), gamma = 1.4.

Independent checks (not relying on published numbers): Rankine-Hugoniot
conditions across shocks, Riemann invariants through rarefactions,
conservation of mass/momentum/energy of the sampled profile, mirror symmetry,
uniform-state preservation and vacuum behaviour.
"""

import math
import re

import numpy as np
import pytest

from warp_csph.exact_riemann import RiemannState, StarSolution, sample, star_state

GAMMA = 1.4

SOD_L = RiemannState(1.0, 0.0, 1.0)
SOD_R = RiemannState(0.125, 0.0, 0.1)

# Toro Table 4.3 (gamma = 1.4): (left, right, p*, u*, rho*_L, rho*_R)
TORO_TESTS = {
    1: ((1.0, 0.0, 1.0), (0.125, 0.0, 0.1), "0.30313", "0.92745", "0.42632", "0.26557"),
    2: ((1.0, -2.0, 0.4), (1.0, 2.0, 0.4), "0.00189", "0.0", "0.02185", "0.02185"),
    3: ((1.0, 0.0, 1000.0), (1.0, 0.0, 0.01), "460.894", "19.5975", "0.57506", "5.99924"),
    4: ((1.0, 0.0, 0.01), (1.0, 0.0, 100.0), "46.0950", "-6.19633", "5.99242", "0.57511"),
    5: ((5.99924, 19.5975, 460.894), (5.99242, -6.19633, 46.0950),
        "1691.64", "8.68975", "14.2823", "31.0426"),
}


def half_unit_of_last_digit(text):
    """Tolerance implied by the number of digits printed in a table entry."""
    decimals = len(text.split(".")[1]) if "." in text else 0
    return 0.5 * 10.0 ** (-decimals) * (1.0 + 1e-9)


def sound_speed(rho, p, gamma=GAMMA):
    return math.sqrt(gamma * p / rho)


def rh_residuals(rho1, u1, p1, rho2, u2, p2, s, gamma=GAMMA):
    """Relative jumps of mass, momentum and energy flux in the shock frame."""
    v1, v2 = u1 - s, u2 - s
    mass = (rho1 * v1, rho2 * v2)
    mom = (rho1 * v1 ** 2 + p1, rho2 * v2 ** 2 + p2)
    ener = tuple(v * (gamma * pp / (gamma - 1.0) + 0.5 * r * v ** 2)
                 for r, v, pp in ((rho1, v1, p1), (rho2, v2, p2)))
    out = []
    for a, b in (mass, mom, ener):
        out.append(abs(a - b) / max(abs(a), abs(b)))
    return out


def assert_wave_consistency(left, right, st, gamma=GAMMA, tol=1e-10):
    """Each nonlinear wave satisfies its own exact jump/invariant relations."""
    L, R = RiemannState(*left), RiemannState(*right)
    # left wave
    if st.left_is_shock:
        assert st.s_head_l == st.s_tail_l
        res = rh_residuals(L.rho, L.u, L.p, st.rho_star_l, st.u_star, st.p_star,
                           st.s_head_l, gamma)
        assert max(res) < tol, res
    else:
        a_l = sound_speed(L.rho, L.p, gamma)
        a_s = math.sqrt(gamma * st.p_star / st.rho_star_l)
        j = L.u + 2 * a_l / (gamma - 1)
        assert st.u_star + 2 * a_s / (gamma - 1) == pytest.approx(j, rel=tol, abs=tol * a_l)
        assert st.p_star / st.rho_star_l ** gamma == pytest.approx(L.p / L.rho ** gamma, rel=tol)
    # right wave
    if st.right_is_shock:
        assert st.s_head_r == st.s_tail_r
        res = rh_residuals(st.rho_star_r, st.u_star, st.p_star, R.rho, R.u, R.p,
                           st.s_head_r, gamma)
        assert max(res) < tol, res
    else:
        a_r = sound_speed(R.rho, R.p, gamma)
        a_s = math.sqrt(gamma * st.p_star / st.rho_star_r)
        j = R.u - 2 * a_r / (gamma - 1)
        assert st.u_star - 2 * a_s / (gamma - 1) == pytest.approx(j, rel=tol, abs=tol * a_r)
        assert st.p_star / st.rho_star_r ** gamma == pytest.approx(R.p / R.rho ** gamma, rel=tol)


# --------------------------------------------------------------------------
# Sod
# --------------------------------------------------------------------------
def test_sod_star_state_matches_published_values():
    # Given the Sod shock tube
    # When the star state is computed
    st = star_state(SOD_L, SOD_R, GAMMA)
    # Then p*, u*, rho*L, rho*R and the shock speed match the published values
    assert isinstance(st, StarSolution)
    assert st.p_star == pytest.approx(0.303130, abs=1e-6)
    assert st.u_star == pytest.approx(0.927453, abs=1e-6)
    assert st.rho_star_l == pytest.approx(0.426319, abs=1e-6)
    assert st.rho_star_r == pytest.approx(0.265574, abs=1e-6)
    assert st.shock_speed_r == pytest.approx(1.752156, abs=1e-6)
    assert not st.left_is_shock and st.right_is_shock and not st.vacuum
    assert math.isnan(st.shock_speed_l)


def test_sod_wave_positions_at_t_0p2():
    # Given Sod with the diaphragm at x0 = 0.5
    x0, t = 0.5, 0.2
    # When the wave speeds are converted to positions at t = 0.2
    st = star_state(SOD_L, SOD_R, GAMMA)
    pos = lambda s: x0 + s * t  # noqa: E731
    # Then head/tail of the rarefaction, contact and shock are where published
    assert pos(st.s_head_l) == pytest.approx(0.26336, abs=1e-5)
    assert pos(st.s_tail_l) == pytest.approx(0.48595, abs=1e-5)
    assert pos(st.s_contact) == pytest.approx(0.68549, abs=1e-5)
    assert pos(st.s_head_r) == pytest.approx(0.85043, abs=1e-5)


def test_sod_sampled_profile_piecewise_values():
    # Given Sod at t = 0.2, x0 = 0.5
    x = np.array([0.1, 0.55, 0.65, 0.75, 0.84, 0.86, 0.95])
    # When sampled
    rho, u, p, e = sample(x, 0.2, 0.5, SOD_L, SOD_R, GAMMA)
    # Then each point carries the state of its region
    np.testing.assert_allclose(rho, [1.0, 0.426319, 0.426319, 0.265574, 0.265574, 0.125, 0.125],
                               atol=1e-6)
    np.testing.assert_allclose(u, [0.0, 0.927453, 0.927453, 0.927453, 0.927453, 0.0, 0.0],
                               atol=1e-6)
    np.testing.assert_allclose(p, [1.0, 0.30313, 0.30313, 0.30313, 0.30313, 0.1, 0.1],
                               atol=1e-5)
    np.testing.assert_allclose(e, p / ((GAMMA - 1) * rho), rtol=1e-14)
    assert rho.shape == x.shape


def test_sod_discontinuities_sit_at_the_published_positions():
    # Given Sod at t = 0.2 and points just either side of contact and shock
    st = star_state(SOD_L, SOD_R, GAMMA)
    xc, xs = 0.5 + 0.2 * st.s_contact, 0.5 + 0.2 * st.s_head_r
    eps = 1e-9
    # When sampled
    rho, _, _, _ = sample(np.array([xc - eps, xc + eps, xs - eps, xs + eps]),
                          0.2, 0.5, SOD_L, SOD_R, GAMMA)
    # Then density jumps there
    np.testing.assert_allclose(rho, [st.rho_star_l, st.rho_star_r, st.rho_star_r, 0.125],
                               rtol=1e-12)
    assert xc == pytest.approx(0.68549, abs=1e-5)
    assert xs == pytest.approx(0.85043, abs=1e-5)


def test_sod_sample_conserves_mass_momentum_energy():
    # Given Sod on [0, 1] at t = 0.2 (all waves inside, end states at rest)
    n = 400_000
    x = (np.arange(n) + 0.5) / n
    # When the sampled solution is integrated
    rho, u, p, e = sample(x, 0.2, 0.5, SOD_L, SOD_R, GAMMA)
    mass = rho.mean()
    mom = (rho * u).mean()
    energy = (rho * (e + 0.5 * u ** 2)).mean()
    # Then mass and energy are unchanged and momentum grew by (pL - pR) t
    assert mass == pytest.approx(0.5 * 1.0 + 0.5 * 0.125, abs=1e-5)
    assert mom == pytest.approx((1.0 - 0.1) * 0.2, abs=1e-5)
    assert energy == pytest.approx(0.5 * 1.0 / 0.4 + 0.5 * 0.1 / 0.4, abs=1e-5)


# --------------------------------------------------------------------------
# Toro Table 4.3
# --------------------------------------------------------------------------
@pytest.mark.parametrize("test_id", [1, 2, 3, 4])
def test_toro_table_4_3_star_values(test_id):
    # Given Toro's test problem
    left, right, p_ref, u_ref, rl_ref, rr_ref = TORO_TESTS[test_id]
    # When solved
    st = star_state(RiemannState(*left), RiemannState(*right), GAMMA)
    # Then p*, u*, rho*L, rho*R agree to the digits printed in Table 4.3
    assert abs(st.p_star - float(p_ref)) <= half_unit_of_last_digit(p_ref)
    if float(u_ref) == 0.0:
        assert abs(st.u_star) < 1e-12
    else:
        assert abs(st.u_star - float(u_ref)) <= half_unit_of_last_digit(u_ref)
    assert abs(st.rho_star_l - float(rl_ref)) <= half_unit_of_last_digit(rl_ref)
    assert abs(st.rho_star_r - float(rr_ref)) <= half_unit_of_last_digit(rr_ref)


def test_toro_test_5_from_unrounded_test_3_4_star_states():
    # Given test 5 built, as in Toro, from the exact star states of tests 3 and 4
    s3 = star_state((1.0, 0.0, 1000.0), (1.0, 0.0, 0.01), GAMMA)
    s4 = star_state((1.0, 0.0, 0.01), (1.0, 0.0, 100.0), GAMMA)
    left = (s3.rho_star_r, s3.u_star, s3.p_star)
    right = (s4.rho_star_l, s4.u_star, s4.p_star)
    # When solved
    st = star_state(left, right, GAMMA)
    # Then Table 4.3 is matched to all digits given
    _, _, p_ref, u_ref, rl_ref, rr_ref = TORO_TESTS[5]
    for value, ref in ((st.p_star, p_ref), (st.u_star, u_ref),
                       (st.rho_star_l, rl_ref), (st.rho_star_r, rr_ref)):
        assert abs(value - float(ref)) <= half_unit_of_last_digit(ref), (value, ref)
    assert st.left_is_shock and st.right_is_shock


def test_toro_test_5_with_rounded_inputs():
    # Given test 5 with the 6-digit input states as printed by Toro
    left, right, p_ref, u_ref, rl_ref, rr_ref = TORO_TESTS[5]
    # When solved
    st = star_state(left, right, GAMMA)
    # Then the star values agree with Table 4.3 up to the input rounding (~1e-5)
    assert st.p_star == pytest.approx(float(p_ref), rel=1e-5)
    assert st.u_star == pytest.approx(float(u_ref), rel=1e-5)
    assert st.rho_star_l == pytest.approx(float(rl_ref), rel=1e-5)
    assert st.rho_star_r == pytest.approx(float(rr_ref), rel=1e-5)


@pytest.mark.parametrize("test_id", [1, 2, 3, 4, 5])
def test_toro_wave_types(test_id):
    # Given Toro's tests; When solved; Then the wave pattern is as in Toro §4.3.3
    expected = {1: (False, True), 2: (False, False), 3: (False, True),
                4: (True, False), 5: (True, True)}[test_id]
    left, right = TORO_TESTS[test_id][:2]
    st = star_state(left, right, GAMMA)
    assert (st.left_is_shock, st.right_is_shock) == expected
    assert not st.vacuum


# --------------------------------------------------------------------------
# independent checks
# --------------------------------------------------------------------------
@pytest.mark.parametrize("test_id", [1, 2, 3, 4, 5])
def test_jump_conditions_and_invariants_hold_for_toro_tests(test_id):
    # Given Toro's tests
    left, right = TORO_TESTS[test_id][:2]
    # When solved
    st = star_state(left, right, GAMMA)
    # Then every shock satisfies Rankine-Hugoniot and every rarefaction
    # conserves its Riemann invariant and entropy, to 1e-10
    assert_wave_consistency(left, right, st)


@pytest.mark.parametrize("test_id", [3, 4, 5])
def test_rankine_hugoniot_across_each_shock_of_sampled_solution(test_id):
    # Given the strong-shock tests 3-5
    left, right = TORO_TESTS[test_id][:2]
    L, R = RiemannState(*left), RiemannState(*right)
    st = star_state(L, R, GAMMA)
    t, x0, eps = 0.01, 0.0, 1e-9
    shocks = []
    if st.left_is_shock:
        shocks.append(st.s_head_l)
    if st.right_is_shock:
        shocks.append(st.s_head_r)
    assert shocks
    for s in shocks:
        # When the sampled solution is read just either side of the shock
        xs = x0 + s * t
        rho, u, p, _ = sample(np.array([xs - eps, xs + eps]), t, x0, L, R, GAMMA)
        # Then mass, momentum and energy fluxes are continuous in the shock frame
        res = rh_residuals(rho[0], u[0], p[0], rho[1], u[1], p[1], s)
        assert max(res) < 1e-10, res
        assert rho[0] != pytest.approx(rho[1], rel=1e-3)  # it is a real jump


@pytest.mark.parametrize("left,right,side", [
    ((1.0, 0.0, 1.0), (0.125, 0.0, 0.1), "left"),      # Sod
    ((1.0, -2.0, 0.4), (1.0, 2.0, 0.4), "left"),       # 123 problem
    ((1.0, -2.0, 0.4), (1.0, 2.0, 0.4), "right"),
    ((1.0, 0.0, 1000.0), (1.0, 0.0, 0.01), "left"),    # Toro test 3
    ((1.0, 0.0, 0.01), (1.0, 0.0, 100.0), "right"),    # Toro test 4
])
def test_riemann_invariants_constant_through_rarefaction_fan(left, right, side):
    # Given a problem with a rarefaction on `side`
    st = star_state(left, right, GAMMA)
    if side == "left":
        lo, hi = st.s_head_l, st.s_tail_l
        rho0, u0, p0 = left
        sign = 1.0
    else:
        lo, hi = st.s_tail_r, st.s_head_r
        rho0, u0, p0 = right
        sign = -1.0
    assert hi > lo
    # When many points strictly inside the fan are sampled (t = 1, x0 = 0)
    xi = np.linspace(lo, hi, 503)[1:-1]
    rho, u, p, _ = sample(xi, 1.0, 0.0, left, right, GAMMA)
    a = np.sqrt(GAMMA * p / rho)
    # Then the Riemann invariant u +/- 2a/(gamma-1) and the entropy p/rho^gamma
    # equal their values in the undisturbed state
    j0 = u0 + sign * 2 * sound_speed(rho0, p0) / (GAMMA - 1)
    np.testing.assert_allclose(u + sign * 2 * a / (GAMMA - 1), j0, rtol=1e-12,
                               atol=1e-12 * sound_speed(rho0, p0))
    np.testing.assert_allclose(p / rho ** GAMMA, p0 / rho0 ** GAMMA, rtol=1e-11)
    # and inside the fan the flow is sonic along its own characteristic
    np.testing.assert_allclose(u - sign * a, xi, rtol=1e-12, atol=1e-12 * abs(j0) + 1e-13)
    # and the fan joins the star state continuously at its tail
    rho_t, u_t, p_t, _ = sample(np.array([lo, hi]), 1.0, 0.0, left, right, GAMMA)
    inner = 1 if side == "left" else 0
    assert rho_t[inner] == pytest.approx(st.rho_star_l if side == "left" else st.rho_star_r,
                                         rel=1e-12)
    assert p_t[inner] == pytest.approx(st.p_star, rel=1e-12)


@pytest.mark.parametrize("left,right", [
    ((1.0, 0.0, 1.0), (0.125, 0.0, 0.1)),
    ((1.0, 0.0, 1000.0), (1.0, 0.0, 0.01)),
    ((1.0, 0.0, 0.01), (1.0, 0.0, 100.0)),
    ((5.99924, 19.5975, 460.894), (5.99242, -6.19633, 46.0950)),
    ((1.0, 0.75, 1.0), (0.125, 0.0, 0.1)),
    ((1.0, -5.0, 0.4), (1.0, 5.0, 0.4)),   # vacuum generation
    ((1.0, 0.3, 1.0), (0.0, 0.0, 0.0)),    # right vacuum
])
def test_mirror_symmetry(left, right):
    # Given a problem and its mirror image (swap sides, negate velocities)
    mirrored_left = (right[0], -right[1], right[2])
    mirrored_right = (left[0], -left[1], left[2])
    x = np.linspace(0.0, 40.0, 4001)[1:]
    # When both are sampled at t = 1, x0 = 0, the mirror at -x
    rho, u, p, e = sample(x, 1.0, 0.0, left, right, GAMMA)
    rho_m, u_m, p_m, e_m = sample(-x, 1.0, 0.0, mirrored_left, mirrored_right, GAMMA)
    rho2, u2, p2, e2 = sample(-x, 1.0, 0.0, left, right, GAMMA)
    rho2_m, u2_m, p2_m, e2_m = sample(x, 1.0, 0.0, mirrored_left, mirrored_right, GAMMA)
    # Then the solutions are mirror images
    for a, b in ((rho, rho_m), (p, p_m), (e, e_m), (u, -u_m),
                 (rho2, rho2_m), (p2, p2_m), (e2, e2_m), (u2, -u2_m)):
        np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-14)
    st, st_m = star_state(left, right, GAMMA), star_state(mirrored_left, mirrored_right, GAMMA)
    assert st.p_star == pytest.approx(st_m.p_star, rel=1e-12, abs=1e-300)
    assert (st.left_is_shock, st.right_is_shock) == (st_m.right_is_shock, st_m.left_is_shock)


@pytest.mark.parametrize("state", [(1.0, 0.0, 1.0), (1.3, 0.7, 2.1), (0.2, -40.0, 1e5)])
def test_uniform_state_is_preserved(state):
    # Given identical left and right states
    # When solved and sampled
    st = star_state(state, state, GAMMA)
    x = np.linspace(-10.0, 10.0, 201)
    rho, u, p, e = sample(x, 0.3, 0.1, state, state, GAMMA)
    # Then nothing happens
    assert st.p_star == pytest.approx(state[2], rel=1e-12)
    assert st.u_star == pytest.approx(state[1], rel=1e-12, abs=1e-12)
    assert st.rho_star_l == pytest.approx(state[0], rel=1e-12)
    assert st.rho_star_r == pytest.approx(state[0], rel=1e-12)
    np.testing.assert_allclose(rho, state[0], rtol=1e-12)
    np.testing.assert_allclose(u, state[1], rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(p, state[2], rtol=1e-12)
    np.testing.assert_allclose(e, state[2] / ((GAMMA - 1) * state[0]), rtol=1e-12)


@pytest.mark.parametrize("left,right", [
    ((1.0, 0.0, 1e5), (1.0, 0.0, 1.0)),          # pressure ratio 1e5
    ((1.0, 0.0, 1e10), (1e-3, 0.0, 1e-10)),       # pressure ratio 1e20
    ((1e-3, 0.0, 1e-8), (10.0, 0.0, 1e8)),        # ratio 1e16, mirrored sense
    ((1.0, 100.0, 1.0), (1.0, -100.0, 1.0)),      # strong collision, two shocks
    ((1.0, -3.74, 0.4), (1.0, 3.74, 0.4)),        # near vacuum (du_crit = 7.4833)
    ((1.0, -3.7416573, 0.4), (1.0, 3.7416573, 0.4)),  # extremely near vacuum
    ((1.0, -3.0, 1.0), (0.5, 7.49, 0.3)),         # asymmetric near vacuum
    ((1.0, 0.0, 1.0), (1.0, 0.0, 0.0)),           # cold (p = 0) right gas
])
def test_robust_for_extreme_problems(left, right):
    # Given strong-shock and near-vacuum problems
    # When solved
    st = star_state(left, right, GAMMA)
    # Then the solution is finite, positive and self-consistent to 1e-10
    assert not st.vacuum
    assert st.p_star > 0.0 and math.isfinite(st.p_star)
    assert st.iterations < 50
    assert_wave_consistency(left, right, st)


def test_near_vacuum_star_pressure_tends_to_zero():
    # Given two receding gases approaching the critical velocity du_crit
    a = sound_speed(1.0, 0.4)
    du_crit = 4 * a / (GAMMA - 1)
    ps = []
    for frac in (0.9, 0.99, 0.999, 0.99999):
        u = 0.5 * frac * du_crit
        # When solved
        ps.append(star_state((1.0, -u, 0.4), (1.0, u, 0.4), GAMMA).p_star)
    # Then p* decreases monotonically to 0 like the exact two-rarefaction law
    assert all(p1 > p2 > 0.0 for p1, p2 in zip(ps, ps[1:]))
    z = (GAMMA - 1) / (2 * GAMMA)
    expected = 0.4 * (1 - 0.99999) ** (1 / z)
    assert ps[-1] == pytest.approx(expected, rel=1e-6)


def test_vacuum_generation_gives_zero_density_in_the_middle():
    # Given (1,-5,0.4)|(1,5,0.4), du = 10 > du_crit = 4a/(gamma-1) = 7.483
    left, right = (1.0, -5.0, 0.4), (1.0, 5.0, 0.4)
    a = sound_speed(1.0, 0.4)
    # When solved
    st = star_state(left, right, GAMMA)
    # Then vacuum is flagged, fronts move at u -/+ ... + 2a/(gamma-1)
    assert st.vacuum and st.p_star == 0.0
    assert not st.left_is_shock and not st.right_is_shock
    assert st.s_tail_l == pytest.approx(-5.0 + 2 * a / (GAMMA - 1), rel=1e-14)
    assert st.s_tail_r == pytest.approx(5.0 - 2 * a / (GAMMA - 1), rel=1e-14)
    assert st.s_head_l == pytest.approx(-5.0 - a, rel=1e-14)
    # and sampling gives exact zero in the middle, fans outside
    t, x0 = 0.1, 0.5
    x = np.linspace(0.0, 1.0, 1001)
    rho, u, p, e = sample(x, t, x0, left, right, GAMMA)
    xi = (x - x0) / t
    mid = np.abs(xi) < st.s_tail_r
    assert mid.sum() > 100
    assert np.all(rho[mid] == 0.0) and np.all(p[mid] == 0.0)
    assert np.all(u[mid] == 0.0) and np.all(e[mid] == 0.0)
    assert np.all(rho[~mid] > 0.0)
    # and density vanishes continuously at the vacuum fronts
    rho_edge, u_edge, _, _ = sample(np.array([st.s_tail_l - 1e-6, st.s_tail_r + 1e-6]),
                                    1.0, 0.0, left, right, GAMMA)
    assert np.all(rho_edge < 1e-20)
    np.testing.assert_allclose(u_edge, [st.s_tail_l, st.s_tail_r], atol=1e-5)


def test_critical_velocity_difference_gives_zero_star_pressure():
    # Given du exactly equal to du_crit (Toro eq. 4.40) for equal gases
    a = sound_speed(1.0, 0.4)
    u = 2 * a / (GAMMA - 1)
    # When solved
    st = star_state((1.0, -u, 0.4), (1.0, u, 0.4), GAMMA)
    # Then p* is (numerically) zero and the star density vanishes
    assert st.p_star < 1e-12
    assert st.rho_star_l < 1e-8


def test_right_vacuum():
    # Given gas (1, 0, 1) next to vacuum
    left, right = RiemannState(1.0, 0.0, 1.0), RiemannState(0.0, 0.0, 0.0)
    a = sound_speed(1.0, 1.0)
    # When solved
    st = star_state(left, right, GAMMA)
    # Then a single rarefaction runs from u-a to the front u + 2a/(gamma-1)
    assert st.vacuum and st.p_star == 0.0
    assert st.s_head_l == pytest.approx(-a, rel=1e-14)
    assert st.s_tail_l == pytest.approx(2 * a / (GAMMA - 1), rel=1e-14)
    assert st.u_star == st.s_tail_l
    # and the sampled profile is: left state | fan | vacuum
    t, x0 = 0.2, 0.0
    x = np.array([-0.5, 0.0, 1.0, 1.5])
    rho, u, p, e = sample(x, t, x0, left, right, GAMMA)
    assert rho[0] == 1.0 and u[0] == 0.0 and p[0] == 1.0
    assert 0.0 < rho[1] < 1.0 and 0.0 < rho[2] < rho[1]
    assert rho[3] == 0.0 and u[3] == 0.0 and p[3] == 0.0 and e[3] == 0.0
    assert u[1] == pytest.approx(2 * a / (GAMMA + 1), rel=1e-14)  # sonic point xi = 0


@pytest.mark.parametrize("vacuum_side", ["right", "left"])
def test_expansion_into_vacuum_conserves_mass_and_energy(vacuum_side):
    # Given gas occupying 1 m next to vacuum (gas at rest)
    gas, vac = (1.0, 0.0, 1.0), (0.0, 0.0, 0.0)
    a = sound_speed(1.0, 1.0)
    t = 0.1
    n = 200_000
    if vacuum_side == "right":
        left, right, lo, hi = gas, vac, -1.0, 2.0
    else:
        left, right, lo, hi = vac, gas, -2.0, 1.0
    assert t * 2 * a / (GAMMA - 1) < 1.0 and t * a < 1.0  # waves stay inside [lo, hi]
    dx = (hi - lo) / n
    x = lo + (np.arange(n) + 0.5) * dx
    # When the sampled profile is integrated
    rho, u, p, e = sample(x, t, 0.0, left, right, GAMMA)
    # Then mass and total energy equal their initial values; momentum balances
    # the pressure force of the undisturbed gas acting for time t
    assert rho.sum() * dx == pytest.approx(1.0, rel=1e-6)
    assert (rho * (e + 0.5 * u ** 2)).sum() * dx == pytest.approx(1.0 / (GAMMA - 1), rel=1e-6)
    sign = 1.0 if vacuum_side == "right" else -1.0
    assert (rho * u).sum() * dx == pytest.approx(sign * 1.0 * t, rel=1e-5)


def test_left_vacuum_mirrors_right_vacuum():
    # Given vacuum on the left of gas moving left
    st = star_state((0.0, 0.0, 0.0), (1.0, -0.3, 1.0), GAMMA)
    a = sound_speed(1.0, 1.0)
    # Then the front is at u - 2a/(gamma-1) and the head at u + a
    assert st.vacuum
    assert st.s_tail_r == pytest.approx(-0.3 - 2 * a / (GAMMA - 1), rel=1e-14)
    assert st.s_head_r == pytest.approx(-0.3 + a, rel=1e-14)


def test_cold_gas_is_swept_up_by_a_strong_shock():
    # Given a pressurised gas pushing into a cold (p = 0, rho > 0) gas
    left, right = (1.0, 0.0, 1.0), (1.0, 0.0, 0.0)
    # When solved
    st = star_state(left, right, GAMMA)
    # Then the right wave is a shock with the strong-shock density ratio
    assert st.right_is_shock and not st.vacuum
    assert st.rho_star_r == pytest.approx((GAMMA + 1) / (GAMMA - 1), rel=1e-13)
    assert st.s_head_r == pytest.approx((GAMMA + 1) / 2 * st.u_star, rel=1e-13)


def test_sample_accepts_scalar_and_tuple_states():
    # Given a scalar position and tuple states
    rho, u, p, e = sample(0.4, 0.2, 0.5, (1.0, 0.0, 1.0), (0.125, 0.0, 0.1), GAMMA)
    # Then 0-d arrays come back inside the fan
    assert np.ndim(rho) == 0
    assert 0.426 < float(rho) < 1.0
    assert float(e) == pytest.approx(float(p) / (0.4 * float(rho)), rel=1e-14)


# --------------------------------------------------------------------------
# bad input
# --------------------------------------------------------------------------
@pytest.mark.parametrize("kwargs,message", [
    (dict(gamma=1.0), "gamma must be > 1, got 1.0"),
    (dict(gamma=0.5), "gamma must be > 1, got 0.5"),
    (dict(gamma=float("nan")), "gamma must be finite, got nan"),
    (dict(left=(-1.0, 0.0, 1.0)), "left.rho must be >= 0, got -1.0"),
    (dict(right=(0.125, 0.0, -0.1)), "right.p must be >= 0, got -0.1"),
    (dict(left=(1.0, float("inf"), 1.0)), "left.u must be finite, got inf"),
    (dict(right=(float("nan"), 0.0, 0.1)), "right.rho must be finite, got nan"),
    (dict(right=(0.0, 0.0, 0.1)), "right.p must be 0 when right.rho is 0 (vacuum), got 0.1"),
    (dict(left="abc"), "left must be a RiemannState or (rho, u, p)"),
    (dict(t=0.0), "t must be > 0, got 0.0"),
    (dict(t=-1.0), "t must be > 0, got -1.0"),
    (dict(t=float("inf")), "t must be finite, got inf"),
    (dict(x=np.array([0.0, np.nan])), "x must be finite, got nan"),
])
def test_bad_input_raises_value_error_naming_the_field(kwargs, message):
    # Given otherwise valid Sod arguments with one bad field
    args = dict(x=np.linspace(0, 1, 5), t=0.2, x0=0.5, left=(1.0, 0.0, 1.0),
                right=(0.125, 0.0, 0.1), gamma=GAMMA)
    args.update(kwargs)
    # When sampled (and, for state/gamma errors, solved) Then ValueError names it
    with pytest.raises(ValueError, match=re.escape(message)):
        sample(**args)
    if not {"t", "x"} & kwargs.keys():
        with pytest.raises(ValueError, match=re.escape(message)):
            star_state(args["left"], args["right"], args["gamma"])


def test_randomised_problems_are_self_consistent():
    # Given 300 random problems spanning 12 decades in density and 20 in pressure
    rng = np.random.default_rng(20240611)
    for _ in range(300):
        g = float(rng.choice([1.01, 1.1, 4 / 3, 1.4, 5 / 3, 3.0]))
        left, right = [(10 ** rng.uniform(-6, 6), rng.normal() * 10 ** rng.uniform(-3, 3),
                        10 ** rng.uniform(-10, 10)) for _ in range(2)]
        # When solved
        st = star_state(left, right, g)
        if st.vacuum or st.p_star == 0.0:
            continue
        # Then each wave satisfies its exact relations to round-off, measured
        # relative to the conditioning of the shock-frame velocities
        for side, (r, u, p), rs, shock, s in (
                ("l", left, st.rho_star_l, st.left_is_shock, st.s_head_l),
                ("r", right, st.rho_star_r, st.right_is_shock, st.s_head_r)):
            if shock:
                if side == "l":
                    res = rh_residuals(r, u, p, rs, st.u_star, st.p_star, s, g)
                else:
                    res = rh_residuals(rs, st.u_star, st.p_star, r, u, p, s, g)
                cond = (abs(u) + abs(st.u_star) + abs(s)) / max(abs(u - s), abs(st.u_star - s))
                assert max(res) <= 1e-12 * cond, (left, right, g, res)
            else:
                sign = 1.0 if side == "l" else -1.0
                a, a_s = math.sqrt(g * p / r), math.sqrt(g * st.p_star / rs)
                j, j_s = u + sign * 2 * a / (g - 1), st.u_star + sign * 2 * a_s / (g - 1)
                assert abs(j - j_s) <= 1e-12 * (abs(u) + abs(st.u_star) + a + a_s)
                assert st.p_star / rs ** g == pytest.approx(p / r ** g, rel=1e-12)
