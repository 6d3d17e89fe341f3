"""Tests for warp_csph.eos (pressure and sound speed, inverse EOS, pressure floor) and warp_csph.materials.

Reference values come from numpy formulas written here, independently of eos.py:
* ideal / stiffened gas p = (gamma - 1) rho e - gamma p_inf;
* Tait p = B ((rho/rho0)^gamma - 1) + p0, B = rho0 c0^2 / gamma;
* Mie–Grüneisen on a linear Us–up Hugoniot written through the shock jump conditions
  (Us = c0 / (1 - s eta), up = eta Us, p_H = rho0 Us up, e_H = up^2 / 2, eta = 1 - rho0/rho; the tension branch is
  the acoustic one, s = 0), p = p_H + Gamma0 rho0 (e - e_H).
The sound speed is checked against the thermodynamic identity c^2 = (dp/drho)_e + (p/rho^2)(dp/de)_rho, evaluated
by central finite differences of the Warp pressure, which does not use eos.py's closed form for c.
"""

import math

import numpy as np
import pytest
import warp as wp

from warp_csph import eos
from warp_csph.eos import MIE_GRUNEISEN, STIFFENED, TAIT, escape_speed, make_eos
from warp_csph.materials import Material, load_material

wp.config.quiet = True

AIR = Material("air", "ideal", gamma=1.4)
STIFF = Material("stiff_water", "stiffened", gamma=4.4, p_inf=6.0e8)
WATER = load_material("water")
TAIT_P0 = Material("tait_p0", "tait", gamma=7.15, rho0=998.2, c0=1482.0, p0=1.0e5)
ALU = load_material("aluminium")
MG_S0 = Material("mg_s0", "mie_gruneisen", rho0=8930.0, c0=3940.0, s=0.0, gruneisen=2.0)
TAIT_CLIP = Material("tait_clip", "tait", gamma=7.0, rho0=1000.0, c0=1480.0, p_min=-1.0e8)
STIFF_CLIP = Material("stiff_clip", "stiffened", gamma=4.4, p_inf=6.0e8, p_min=0.0)
MATERIALS = [AIR, STIFF, WATER, TAIT_P0, ALU, MG_S0, TAIT_CLIP, STIFF_CLIP]
MAT = {m.name: k for k, m in enumerate(MATERIALS)}
ROWS = np.stack([m.row() for m in MATERIALS])

PRESSURE_SOUND, ENERGY_FROM_PRESSURE = make_eos(frozenset({STIFFENED, TAIT, MIE_GRUNEISEN}))
_MODULE = wp.get_module("test_eos_eval")


def _make_kernels(scalar):
    @wp.kernel(module=_MODULE)
    def eval_pc(table: wp.array2d(dtype=scalar), mat: wp.array(dtype=int), rho: wp.array(dtype=scalar),
                e: wp.array(dtype=scalar), p: wp.array(dtype=scalar), c: wp.array(dtype=scalar)):
        i = wp.tid()
        pi, ci = PRESSURE_SOUND(table, mat[i], rho[i], e[i])
        p[i] = pi
        c[i] = ci

    @wp.kernel(module=_MODULE)
    def eval_e(table: wp.array2d(dtype=scalar), mat: wp.array(dtype=int), rho: wp.array(dtype=scalar),
               p: wp.array(dtype=scalar), e_default: wp.array(dtype=scalar), e: wp.array(dtype=scalar)):
        i = wp.tid()
        e[i] = ENERGY_FROM_PRESSURE(table, mat[i], rho[i], p[i], e_default[i])

    @wp.kernel(module=_MODULE)
    def eval_escape(table: wp.array2d(dtype=scalar), mat: wp.array(dtype=int), c: wp.array(dtype=scalar),
                    esc: wp.array(dtype=scalar)):
        i = wp.tid()
        esc[i] = escape_speed(table, mat[i], c[i])

    return eval_pc, eval_e, eval_escape


# Both precisions are defined before the first launch so the module compiles once.
KERNELS = {np.float64: _make_kernels(wp.float64), np.float32: _make_kernels(wp.float32)}
WP_SCALAR = {np.float64: wp.float64, np.float32: wp.float32}


def _table(dtype):
    with np.errstate(over="ignore"):  # a "no floor" of -1e300 would become -inf in float32, still no floor
        return wp.array(ROWS.astype(dtype), dtype=WP_SCALAR[dtype], device="cpu")


def _arr(values, dtype):
    return wp.array(np.ascontiguousarray(values, dtype=dtype), dtype=WP_SCALAR[dtype], device="cpu")


def warp_pc(names, rho, e, dtype=np.float64):
    """(p, c) from the Warp pressure_sound for materials ``names`` (one name or a list) at (rho, e)."""
    mat = np.array([MAT[n] for n in np.atleast_1d(names)], dtype=np.int32)
    rho, e, mat = np.broadcast_arrays(np.atleast_1d(np.asarray(rho, dtype=np.float64)),
                                      np.atleast_1d(np.asarray(e, dtype=np.float64)), mat)
    n = rho.size
    p = wp.empty(n, dtype=WP_SCALAR[dtype], device="cpu")
    c = wp.empty(n, dtype=WP_SCALAR[dtype], device="cpu")
    wp.launch(KERNELS[dtype][0], n, [_table(dtype), wp.array(mat.ravel(), dtype=int, device="cpu"),
                                     _arr(rho.ravel(), dtype), _arr(e.ravel(), dtype), p, c], device="cpu")
    return p.numpy().astype(np.float64).reshape(rho.shape), c.numpy().astype(np.float64).reshape(rho.shape)


def warp_energy(name, rho, p, e_default=0.0, dtype=np.float64):
    rho, p, e_default = np.broadcast_arrays(*(np.atleast_1d(np.asarray(a, dtype=np.float64)) for a in (rho, p, e_default)))
    n = rho.size
    e = wp.empty(n, dtype=WP_SCALAR[dtype], device="cpu")
    wp.launch(KERNELS[dtype][1], n, [_table(dtype), wp.array(np.full(n, MAT[name], np.int32), dtype=int, device="cpu"),
                                     _arr(rho.ravel(), dtype), _arr(p.ravel(), dtype), _arr(e_default.ravel(), dtype), e],
              device="cpu")
    return e.numpy().astype(np.float64).reshape(rho.shape)


# ---------------------------------------------------------------------------------------------------------------
# Independent numpy references
# ---------------------------------------------------------------------------------------------------------------

def ref_pressure(m: Material, rho, e):
    """Unclipped p(rho, e) [Pa] from the textbook forms (see module docstring)."""
    rho = np.asarray(rho, dtype=np.float64)
    e = np.asarray(e, dtype=np.float64)
    if m.eos in ("ideal", "stiffened"):
        return (m.gamma - 1.0) * rho * e - m.gamma * m.p_inf
    if m.eos == "tait":
        b = m.rho0 * m.c0**2 / m.gamma
        return b * ((rho / m.rho0) ** m.gamma - 1.0) + m.p0
    eta = 1.0 - m.rho0 / rho
    s_eff = np.where(eta > 0.0, m.s, 0.0)
    us = m.c0 / (1.0 - s_eff * eta)      # shock speed of the reference Hugoniot
    up = eta * us                         # particle velocity behind it (mass jump: rho0 Us = rho (Us - up))
    p_h = m.rho0 * us * up                # momentum jump
    e_h = 0.5 * up * up                   # energy jump from rest at p = 0
    return p_h + m.gruneisen * m.rho0 * (e - e_h)


def term_scale(m: Material, rho, e):
    """Sum of the absolute values of the terms that add up to p [Pa]: the scale of its round-off."""
    rho = np.asarray(rho, dtype=np.float64)
    e = np.asarray(e, dtype=np.float64)
    if m.eos in ("ideal", "stiffened"):
        return (m.gamma - 1.0) * rho * np.abs(e) + m.gamma * m.p_inf
    if m.eos == "tait":
        b = m.rho0 * m.c0**2 / m.gamma
        return b * (rho / m.rho0) ** m.gamma + b + abs(m.p0)
    eta = 1.0 - m.rho0 / rho
    s_eff = np.where(eta > 0.0, m.s, 0.0)
    up = eta * m.c0 / (1.0 - s_eff * eta)
    # eta = 1 - rho0/rho itself cancels near rho0, so p_H carries an error ~ eps rho0 c0^2: include that term
    k = m.rho0 * m.c0**2
    return k + m.rho0 * np.abs(up) * m.c0 / (1.0 - s_eff * eta) + m.gruneisen * m.rho0 * (np.abs(e) + 0.5 * up * up)


def ref_sound_closed(m: Material, rho, e):
    """Closed-form c [m/s] for the gas and Tait families (isentropic derivative of the forms above)."""
    p = ref_pressure(m, rho, e)
    if m.eos in ("ideal", "stiffened"):
        return np.sqrt(m.gamma * (p + m.p_inf) / rho)
    return m.c0 * (rho / m.rho0) ** (0.5 * (m.gamma - 1.0))


def fd_sound(name, rho, e, e_scale):
    """c from c^2 = (dp/drho)_e + p/rho^2 (dp/de)_rho, central differences of the Warp pressure (float64)."""
    rho = np.asarray(rho, dtype=np.float64)
    e = np.asarray(e, dtype=np.float64)
    drho = 1e-5 * rho
    de = 1e-5 * np.maximum(np.abs(e), e_scale)
    p, _ = warp_pc(name, rho, e)
    dp_drho = (warp_pc(name, rho + drho, e)[0] - warp_pc(name, rho - drho, e)[0]) / (2.0 * drho)
    dp_de = (warp_pc(name, rho, e + de)[0] - warp_pc(name, rho, e - de)[0]) / (2.0 * de)
    return np.sqrt(dp_drho + p / rho**2 * dp_de)


# States (rho [kg/m^3], e [J/kg]) per material: no state sits on a branch switch, all are away from the floor.
GRIDS = {
    "air": (np.array([0.125, 1.0, 7.3]), np.array([2.0e3, 2.5e5, 3.0e6]), 1.0e5),
    # rho e > p_inf / ... so p + p_inf > 0; e = 7.7e5 at rho = 900 is in tension (p = -2.8e8 Pa)
    "stiff_water": (np.array([900.0, 1000.0, 1100.0]), np.array([7.7e5, 8.0e5, 1.2e6]), 1.0e5),
    "water": (np.array([950.0, 990.0, 1010.0, 1100.0]), np.array([0.0, 1.0e5]), 1.0e5),
    "tait_p0": (np.array([950.0, 998.2 * 1.003, 1100.0]), np.array([0.0, 3.0e5]), 1.0e5),
    # tension (2500, 2700) and compression (3000, 4000: s eta = 0.41 < 0.95, below the cap)
    "aluminium": (np.array([2500.0, 2700.0, 3000.0, 4000.0]), np.array([0.0, 1.0e5, 1.0e6]), 1.0e5),
    "mg_s0": (np.array([8000.0, 9500.0]), np.array([1.0e4, 1.0e5]), 1.0e5),
}


def _grid(name):
    rho, e, scale = GRIDS[name]
    r, ee = np.meshgrid(rho, e, indexing="ij")
    return r.ravel(), ee.ravel(), scale


@pytest.mark.parametrize("name", list(GRIDS))
def test_pressure_matches_reference(name):
    # Given a grid of (rho, e) states of one material
    m = MATERIALS[MAT[name]]
    rho, e, _ = _grid(name)
    # When the Warp EOS is evaluated in float64
    p, _ = warp_pc(name, rho, e)
    # Then p equals the independent formula to round-off (1e-13 of the sum of the absolute terms, gamma p_inf,
    # B (rho/rho0)^gamma, p_H, ..., since p itself may be a small difference of large terms: ~10 operations of 1.1e-16)
    ref = ref_pressure(m, rho, e)
    np.testing.assert_array_less(np.abs(p - ref), 1e-13 * term_scale(m, rho, e))


@pytest.mark.parametrize("name", list(GRIDS))
def test_sound_speed_thermodynamic_identity(name):
    # Given a grid of (rho, e) states
    rho, e, e_scale = _grid(name)
    # When c from pressure_sound is compared with sqrt((dp/drho)_e + p/rho^2 (dp/de)_rho) by finite differences
    _, c = warp_pc(name, rho, e)
    c_fd = fd_sound(name, rho, e, e_scale)
    # Then they agree: relative step 1e-5 gives truncation ~(1e-5)^2 |p''' rho^2 / p'| / 6 < 1e-9 (Tait gamma = 7:
    # 30/6 * 1e-10) and round-off ~1e-16 / 1e-5 relative to the largest term, so 1e-7 on c has ample margin
    np.testing.assert_allclose(c, c_fd, rtol=1e-7, atol=0.0)


@pytest.mark.parametrize("name", ["air", "stiff_water", "water", "tait_p0"])
def test_sound_speed_closed_form(name):
    # Given gas and Tait states / When c is evaluated / Then it is the textbook sqrt(gamma (p + p_inf)/rho)
    # or c0 (rho/rho0)^((gamma-1)/2), to a few ulps
    m = MATERIALS[MAT[name]]
    rho, e, _ = _grid(name)
    _, c = warp_pc(name, rho, e)
    np.testing.assert_allclose(c, ref_sound_closed(m, rho, e), rtol=1e-13)


def test_tait_is_barotropic_and_p0_at_rho0():
    # Given Tait materials with and without p0, at rho = rho0 and varying e
    e = np.array([0.0, 1.0e5, -3.0e4])
    # When p is evaluated
    p_w, c_w = warp_pc("water", np.full(3, 1000.0), e)
    p_t, c_t = warp_pc("tait_p0", np.full(3, 998.2), e)
    # Then p = p0 (0 and 1e5 Pa) and c = c0 exactly-ish, whatever e
    np.testing.assert_allclose(p_w, 0.0, atol=1e-6)
    np.testing.assert_allclose(p_t, 1.0e5, rtol=1e-12)
    np.testing.assert_allclose(c_w, 1480.0, rtol=1e-15)
    np.testing.assert_allclose(c_t, 1482.0, rtol=1e-15)


def test_mie_gruneisen_reference_state():
    # Given aluminium at rho0 / When e = 0 and e = 1e5 J/kg / Then p_H = 0 and p = Gamma0 rho0 e,
    # c = c0 sqrt(1 + Gamma0^2 e / c0^2) (c^2 = k/rho0 + p Gamma0 / rho0 at eta = 0)
    p, c = warp_pc("aluminium", np.full(2, 2790.0), np.array([0.0, 1.0e5]))
    np.testing.assert_allclose(p, [0.0, 2.0 * 2790.0 * 1.0e5], rtol=1e-14, atol=1e-6)
    np.testing.assert_allclose(c, [5330.0, math.sqrt(5330.0**2 + 2.0 * 2.0 * 1.0e5)], rtol=1e-14)


def test_mie_gruneisen_deep_tension_sound_floor():
    # Given aluminium stretched to rho = 1500 kg/m^3 at e = 0, where the EOS's c^2 is negative (about -4.8e7 m^2/s^2)
    m = ALU
    eta = 1.0 - m.rho0 / 1500.0
    k = m.rho0 * m.c0**2
    p_h, e_h = k * eta, k * eta * eta / (2.0 * m.rho0)
    p_ref = p_h - m.gruneisen * m.rho0 * e_h
    c2 = (m.rho0 / 1500.0**2) * (k - m.gruneisen * p_h) + p_ref * m.gruneisen * m.rho0 / 1500.0**2
    assert c2 < 0.0
    # When p, c are evaluated
    p, c = warp_pc("aluminium", 1500.0, 0.0)
    # Then p is the (unfloored) EOS value and c is floored at 0.01 c0 (positive impedance)
    np.testing.assert_allclose(p, p_ref, rtol=1e-13)
    np.testing.assert_allclose(c, 0.01 * m.c0, rtol=1e-15)


# ---------------------------------------------------------------------------------------------------------------
# Inverse EOS
# ---------------------------------------------------------------------------------------------------------------

ROUND_TRIP = {
    # name: (rho values, p values [Pa]) covering tension (p < 0, rho < rho0) and compression
    "air": (np.array([0.125, 1.0, 7.3]), np.array([1.0e3, 1.0e5, 3.0e7])),
    "stiff_water": (np.array([900.0, 1000.0, 1100.0]), np.array([-2.0e8, -1.0e6, 1.0e5, 3.0e9])),
    "aluminium": (np.array([2500.0, 2700.0, 2790.0, 3100.0, 4000.0]), np.array([-5.0e9, -1.0e8, 1.0e9, 4.0e10])),
    "mg_s0": (np.array([8000.0, 8930.0, 9500.0]), np.array([-2.0e9, 1.0e5, 3.0e10])),
}


@pytest.mark.parametrize("name", list(ROUND_TRIP))
def test_energy_from_pressure_inverts_pressure(name):
    # Given (rho, p) pairs in tension and compression
    rho, p = (a.ravel() for a in np.meshgrid(*ROUND_TRIP[name], indexing="ij"))
    # When e = energy_from_pressure(rho, p) and then p' = pressure_sound(rho, e)
    e = warp_energy(name, rho, p, e_default=-123.0)
    p_back, _ = warp_pc(name, rho, e)
    # Then p' = p to 1e-12 relative (float64; the only loss is the cancellation p - p_H, bounded by |p_H| / |p| <= 70
    # times eps ~ 1e-14)
    np.testing.assert_allclose(p_back, p, rtol=1e-12, atol=0.0)
    # and e -> p -> e returns e as well
    e_back = warp_energy(name, rho, p_back)
    np.testing.assert_allclose(e_back, e, rtol=1e-12, atol=0.0)


def test_energy_from_pressure_matches_reference_energy():
    # Given stiffened water and aluminium / When e is computed for p = 1e9 Pa / Then e solves the reference p(rho, e) = p
    for name, rho in (("stiff_water", 1050.0), ("aluminium", 3000.0)):
        e = warp_energy(name, rho, 1.0e9)
        m = MATERIALS[MAT[name]]
        np.testing.assert_allclose(ref_pressure(m, rho, e), 1.0e9, rtol=1e-12)


def test_tait_energy_from_pressure_keeps_default():
    # Given a barotropic Tait material / When inverted for any p / Then e is the e_default given
    e = warp_energy("water", np.array([990.0, 1000.0, 1010.0]), np.array([-1.0e7, 0.0, 2.0e7]),
                    e_default=np.array([0.0, 7.5, -3.0e4]))
    np.testing.assert_array_equal(e, [0.0, 7.5, -3.0e4])


# ---------------------------------------------------------------------------------------------------------------
# Pressure floor
# ---------------------------------------------------------------------------------------------------------------

def test_pressure_floor_clips():
    # Given a Tait liquid with p_min = -1e8 Pa and a stiffened gas with p_min = 0
    # When it is stretched beyond the floor (rho = 900: raw p = -1.632e8 Pa) and just within it (rho = 990: -2.12e7 Pa)
    p, c = warp_pc("tait_clip", np.array([900.0, 990.0]), 0.0)
    raw = ref_pressure(TAIT_CLIP, np.array([900.0, 990.0]), 0.0)
    assert raw[0] < -1.0e8 < raw[1]
    # Then p is clipped to p_min only where it falls below, and c is still the EOS sound speed of that state
    np.testing.assert_allclose(p, [-1.0e8, raw[1]], rtol=1e-13)
    np.testing.assert_allclose(c, ref_sound_closed(TAIT_CLIP, np.array([900.0, 990.0]), 0.0), rtol=1e-13)
    # and the stiffened gas in tension (rho = 900, e = 7.7e5: raw p = -2.8e8 Pa) is floored at 0
    p, c = warp_pc("stiff_clip", 900.0, 7.7e5)
    assert p == 0.0
    np.testing.assert_allclose(c, ref_sound_closed(STIFF_CLIP, 900.0, 7.7e5), rtol=1e-13)


def test_ideal_gas_default_floor_is_zero():
    # Given an ideal gas (default p_min = 0) / When e < 0 (raw p = -0.4 rho e < 0) and e = 0
    p, c = warp_pc("air", np.array([1.0, 1.0]), np.array([-10.0, 0.0]))
    # Then p = 0 and c = 0 (vacuum), no NaN
    np.testing.assert_array_equal(p, [0.0, 0.0])
    np.testing.assert_array_equal(c, [0.0, 0.0])
    assert AIR.pressure_floor == 0.0
    assert WATER.pressure_floor <= -1.0e300  # liquids: no floor unless asked


def warp_escape(names, c):
    mat = np.array([MAT[n] for n in names], dtype=np.int32)
    out = wp.empty(len(names), dtype=wp.float64, device="cpu")
    wp.launch(KERNELS[np.float64][2], len(names), [_table(np.float64), wp.array(mat, dtype=int, device="cpu"),
                                                   _arr(c, np.float64), out], device="cpu")
    return out.numpy()


def test_escape_speed_is_the_exact_vacuum_threshold():
    """MUSCL's vacuum switch (passes.contact) keeps a gas pair first order when u_j - u_i > esc_i + esc_j. The
    threshold must be where the exact Riemann solver (exact_riemann, Toro §4.6.3, written independently) starts to
    generate vacuum: two air states (gamma 1.4) of sound speeds 0.748 and 1.3 m/s separating 0.1 % below / above
    esc_l + esc_r have no vacuum / vacuum; liquids and solids (Tait, Mie–Grüneisen) have no escape speed."""
    from warp_csph.exact_riemann import star_state

    rho_l, p_l, rho_r, p_r = 1.0, 0.4, 0.5, 0.6
    c_l, c_r = math.sqrt(1.4 * p_l / rho_l), math.sqrt(1.4 * p_r / rho_r)
    esc = warp_escape(["air", "air", "stiff_water", "water", "aluminium"], [c_l, c_r, 1500.0, 1500.0, 5000.0])
    np.testing.assert_allclose(esc[:2], [5.0 * c_l, 5.0 * c_r], rtol=1e-14)  # 2 c / (gamma - 1)
    np.testing.assert_allclose(esc[2], 2.0 * 1500.0 / (STIFF.gamma - 1.0), rtol=1e-14)
    assert WATER.eos == "tait" and ALU.eos == "mie_gruneisen" and min(esc[3:]) >= 1e29
    du = esc[0] + esc[1]
    for f, vacuum in ((0.999, False), (1.001, True)):
        sol = star_state((rho_l, -0.5 * f * du, p_l), (rho_r, 0.5 * f * du, p_r), 1.4)
        assert sol.vacuum is vacuum


# ---------------------------------------------------------------------------------------------------------------
# float32
# ---------------------------------------------------------------------------------------------------------------

@pytest.mark.parametrize("name", list(GRIDS))
def test_float32_agrees_with_float64(name):
    # Given the grid states rounded to float32 (so that input rounding is not counted)
    rho, e, _ = _grid(name)
    rho = rho.astype(np.float32).astype(np.float64)
    e = e.astype(np.float32).astype(np.float64)
    # When p and c are evaluated with float32 and float64 tables and arithmetic
    p64, c64 = warp_pc(name, rho, e, np.float64)
    p32, c32 = warp_pc(name, rho, e, np.float32)
    # Then they agree to 1e-6 relative: float32 eps is 6e-8 and the formulas take ~10 roundings (pow counts a few),
    # so 1e-6 of the scale of the terms that add up to p (p itself may be a difference of large terms near rho0)
    m = MATERIALS[MAT[name]]
    scale = term_scale(m, rho, e)
    assert np.all(np.abs(p32 - p64) <= 1e-6 * scale), np.max(np.abs(p32 - p64) / scale)
    np.testing.assert_allclose(c32, c64, rtol=1e-6)
    # and the float32 inverse gives back the same e as float64
    if m.eos != "tait":
        e32 = warp_energy(name, rho, p64.astype(np.float32).astype(np.float64), dtype=np.float32)
        e64 = warp_energy(name, rho, p64.astype(np.float32).astype(np.float64), dtype=np.float64)
        # e = (p - terms) / (dp/de): its round-off scale is the term scale of p divided by dp/de
        dp_de = m.gruneisen * m.rho0 if m.eos == "mie_gruneisen" else (m.gamma - 1.0) * rho
        e_scale = term_scale(m, rho, e64) / dp_de
        assert np.all(np.abs(e32 - e64) <= 1e-6 * e_scale), np.max(np.abs(e32 - e64) / e_scale)


# ---------------------------------------------------------------------------------------------------------------
# make_eos and Material validation
# ---------------------------------------------------------------------------------------------------------------

def test_make_eos_rejects_unknown_family():
    # Given a family code that does not exist / When make_eos is asked for it / Then ValueError names the code
    with pytest.raises(ValueError, match=r"unknown EOS family codes \[7\]"):
        make_eos(frozenset({STIFFENED, 7}))


def test_material_row_layout():
    # Given aluminium / When it becomes a table row / Then each constant sits in its column
    row = ALU.row()
    assert row.shape == (eos.NCOL,)
    assert row[eos.KIND] == MIE_GRUNEISEN and row[eos.RHO0] == 2790.0 and row[eos.C0] == 5330.0
    # ("no floor" is any value <= -1e300: -inf or the most negative representable stand-in)
    assert row[eos.S] == 1.34 and row[eos.GRUNEISEN] == 2.0 and row[eos.PMIN] <= -1.0e300
    assert STIFF.row()[eos.PINF] == 6.0e8 and TAIT_P0.row()[eos.P0] == 1.0e5 and TAIT_CLIP.row()[eos.PMIN] == -1.0e8


@pytest.mark.parametrize("eos_name", ["ideal", "stiffened", "tait", "mie_gruneisen"])
@pytest.mark.parametrize("gamma", [1.0, 0.5, -2.0])
def test_gamma_must_exceed_one(eos_name, gamma):
    # Given gamma <= 1 / When a material is built / Then ValueError names gamma and its value
    with pytest.raises(ValueError, match=rf"gamma must be > 1, got {gamma!r}"):
        Material("bad", eos_name, gamma=gamma, rho0=1000.0, c0=1500.0, s=1.5, gruneisen=2.0)


@pytest.mark.parametrize("eos_name", ["tait", "mie_gruneisen"])
@pytest.mark.parametrize("field", ["rho0", "c0"])
@pytest.mark.parametrize("value", [-1.0, 0.0])
def test_rho0_c0_must_be_positive(eos_name, field, value):
    # Given a non-positive reference density or sound speed / When a liquid or solid is built / Then ValueError
    kw = dict(rho0=1000.0, c0=1500.0, s=1.5, gruneisen=2.0, gamma=7.0)
    kw[field] = value
    with pytest.raises(ValueError, match=rf"{field} must be > 0, got {value!r}"):
        Material("bad", eos_name, **kw)


@pytest.mark.parametrize("field", ["gamma", "rho0", "c0", "s", "gruneisen", "p_inf", "p0"])
@pytest.mark.parametrize("value", [math.nan, math.inf, -math.inf])
def test_non_finite_constants_rejected(field, value):
    # Given a non-finite constant / When a material is built / Then ValueError names the field
    kw = dict(rho0=2790.0, c0=5330.0, s=1.34, gruneisen=2.0, gamma=3.0)
    kw[field] = value
    with pytest.raises(ValueError, match=rf"'bad': {field} must be finite"):
        Material("bad", "mie_gruneisen", **kw)


def test_p_min_nan_rejected_and_minus_inf_means_no_floor():
    # Given p_min = NaN / When built / Then ValueError naming p_min
    with pytest.raises(ValueError, match="p_min must not be NaN"):
        Material("bad", "tait", gamma=7.0, rho0=1000.0, c0=1480.0, p_min=math.nan)
    # Given p_min = -inf / Then it is accepted as "no floor"
    m = Material("ok", "tait", gamma=7.0, rho0=1000.0, c0=1480.0, p_min=-math.inf)
    assert m.pressure_floor == -math.inf and m.row()[eos.PMIN] <= -1.0e300


@pytest.mark.parametrize("kw, message", [
    (dict(eos="plasma"), r"eos must be one of .*got 'plasma'"),
    (dict(eos="ideal", p_inf=1.0e5), r"an ideal gas has p_inf = 0, got 100000.0"),
    (dict(eos="stiffened", p_inf=-1.0), r"p_inf must be >= 0, got -1.0"),
    (dict(eos="mie_gruneisen", rho0=2790.0, c0=5330.0, s=-0.1, gruneisen=2.0), r"s must be >= 0, got -0.1"),
    (dict(eos="mie_gruneisen", rho0=2790.0, c0=5330.0, s=1.3, gruneisen=0.0), r"gruneisen must be > 0, got 0.0"),
])
def test_other_invalid_materials(kw, message):
    # Given an inconsistent material / When built / Then ValueError says which constant and why
    with pytest.raises(ValueError, match=message):
        Material("bad", **kw)


def test_load_material_water():
    # Given the library entry 'water' / When loaded / Then it is the Tait water of assets/materials.json
    m = load_material("water")
    assert (m.name, m.eos, m.rho0, m.c0, m.gamma, m.p0) == ("water", "tait", 1000.0, 1480.0, 7.0, 0.0)
    assert m.family == TAIT and not m.is_gas
    # and overrides replace constants, still validated
    assert load_material("water", c0=1500.0).c0 == 1500.0
    with pytest.raises(ValueError, match=r"c0 must be > 0, got -1.0"):
        load_material("water", c0=-1.0)


def test_load_material_unknown_name():
    # Given a name not in the library / When loaded / Then ValueError names it and lists the known ones
    with pytest.raises(ValueError, match=r"unknown material 'unobtainium'; known: .*water"):
        load_material("unobtainium")
