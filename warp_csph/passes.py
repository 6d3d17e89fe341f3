"""Per-particle and pair passes of first-order CSPH, generated for one ``Features`` record.

``make_passes(features)`` returns the kernels of one Warp module named by ``features.key``: a gas scene
compiles only the stiffened-gas EOS, the acoustic contact and the integrator, nothing else.

Equations (method.md): D = (m/rho)^(1/d) (§1), h_ij = alpha (D_i + D_j) (M1), contact sums M3–M5 with
the acoustic contact M6–M7. All quantities SI. Pair terms are exactly antisymmetric in (i, j), so
mass, momentum and total energy are conserved to round-off (§3).
"""

from types import SimpleNamespace
from typing import Any

import warp as wp

from .eos import make_eos
from .neighbors import CellGrid, bin_particle, min_image, query_box, query_rows, row_span, wrap_position
from .reconstruct import make_reconstruct
from .eos import ETA, KIND, PINF, PMIN, SHEAR, STIFFENED, escape_speed
from .riemann import riemann_acoustic, riemann_elastic, riemann_transverse, shock_impedance
from .sph_kernel import kernel_spec
from .stress import flow_stress, make_stress
from .viscosity import scheme_viscosity, viscous_contact

_CACHE = {}
# MUSCL falls back to the first-order contact for a pair whose densities differ by more than this factor
MUSCL_MAX_DENSITY_RATIO = 10.0
# MUSCL's data-dependent correction k (muscl_k 'reconstruction' / 'arrangement'): a pair's kept fraction is regularised
# by a velocity jump of KEPT_JUMP_FLOOR times the flow's largest jump across one particle, max_i D_i |grad v_i|, so
# that where the jumps are negligible (the tails of a shear layer, uniform flow) it falls to 0 instead of taking the
# round-off's ratio: unregularised, CSPH's k times a kept fraction set by round-off-sized jumps let a mode grow from
# round-off to ~5 % of the flow within ~1.5 us in liquid paraffin at D = 2 um (docs/verification.md); 2e-4 to 4e-3 of
# that jump held it at round-off to 4-7 us and left the fitted viscosity unchanged to ~1e-3 while it had not grown
KEPT_JUMP_FLOOR = 1.0e-3

# Device control block of a step (``SolverCSPH.step_many``): int32 slots of ``ctrl`` (CTRL_OPENED: the current step
# opened unhalted, so the next step's first kernel or ``batch_end`` ends it) ...
CTRL_HALT, CTRL_STEPS, CTRL_BAD, CTRL_COLLAPSE, CTRL_OPENED = 0, 1, 2, 3, 4
CTRL_SIZE = 5
# ... the halt codes in ctrl[CTRL_HALT] (once set, every later step of the launch is a no-op) ...
HALT_NONE, HALT_STOP, HALT_GRID, HALT_DT, HALT_COLLAPSE, HALT_NONFINITE = 0, 1, 2, 3, 4, 5
# ... and the float64 slots of ``ctrlf``: time, the time steps land on, the time that stops the launch, the
# latest dt, the first dt (collapse guard), min_dt_fraction, dt_max, the largest D of the current step's stages
F_T, F_T_LIMIT, F_T_STOP, F_DT, F_DT_FIRST, F_DT_FRACTION, F_DT_MAX, F_D_STEP = 0, 1, 2, 3, 4, 5, 6, 7
# ... and the leapfrog's kept step limit at its step's start (put back if the step is undone)
F_DT_KEPT = 8
F_SIZE = 9
# The leapfrog's predictor weight on the kept derivative f0, with 1 - THETA on the one before it (f_-1):
# v, rho, E (and S) are predicted to the step's end by y0 + dt (THETA f0 + (1 - THETA) f_-1) for the one
# evaluation there (the closing kick stays the trapezoid y0 + dt (f0 + f1) / 2; any THETA keeps second order).
# THETA = 1 (y0 + dt f0) is stable on a damping term v' = -lambda v only for lambda dt < 1, half Heun's 2, which
# made the leapfrog halve its viscous and near-wall step limits; 3/4 is stable for lambda dt < 2, Heun's, and keeps
# the leapfrog's undamped oscillation limit omega dt < 2 (the 4 x 4 recurrence of x, v, dt^2 f0, dt^2 f_-1 on
# x'' = -omega^2 x - lambda x'; with lambda = 0.2 omega: omega dt < 1.81 against 1.64 for THETA = 1 and 1.05 for
# Heun): docs/verification.md "Time integration".
LEAPFROG_THETA = 0.75


@wp.func
def stable_step(d: Any, c: Any, vsig: Any, a: Any, rho: Any, eta_eff: Any, cfl: Any, viscous_cfl: Any):
    """A particle's stable step before the factor cfl [s]: D / (c + vsig) (vsig the largest normal velocity
    difference to a neighbour), limited by sqrt(D / |a|) where |a| > 0 and by the viscous limit
    (C_v / cfl) rho D^2 / eta_eff where eta_eff > 0 (eta_eff = eta + zeta eta_num). One rule for the contact
    pass and the MPI ranks' owned-particle step (distributed.py), so both give the same bits."""
    zero = type(d)(0.0)
    dt = d / (c + vsig + type(d)(1.0e-30) * d)
    if a > zero:
        dt = wp.min(dt, wp.sqrt(d / a))
    if eta_eff > zero:
        dt = wp.min(dt, (viscous_cfl / cfl) * rho * d * d / eta_eff)
    return dt


def make_passes(features):
    """Kernels for ``features`` (cached: one module per feature set)."""
    if features.key in _CACHE:
        return _CACHE[features.key]
    scalar = features.scalar
    vec3 = features.vec3
    dim = features.dim
    spec = kernel_spec(features.kernel, dim)
    sigma = spec.sigma
    dshape = spec.dshape
    contact_continuity = features.continuity in ("contact", "normalised")
    norm_continuity = features.continuity == "normalised"  # M3 times L^-1 (fluids without bodies)
    muscl = features.muscl
    moments = features.moment_correction
    lagged_moments = moments and not features.muscl
    viscous = features.viscous
    correction = features.correction
    near_k = features.first_order_near_bodies  # MUSCL's near-body pairs take the first-order k in M18
    fade = features.near_body_fade  # that flag a weight in [0, 1] fading with the nearest body particle's distance
    flag_t = scalar if fade else int
    recon_k = features.reconstructed_k  # MUSCL + correction: a pair's k follows its reconstructed velocity jump
    pair_k = near_k or recon_k  # the correction's k is chosen per pair (the reconstruction rule, if on, wins)
    local_k = features.arrangement_k  # CSPH + correction: each particle's k from its arrangement (``arrangement_k``)
    gas_vacuum = muscl and not features.elastic and STIFFENED in features.eos_families  # MUSCL's vacuum switch
    reconstruct = make_reconstruct(features.limiter)
    pressure_sound, energy_from_pressure = make_eos(features.eos_families)
    mat33 = wp.types.matrix((3, 3), scalar)
    elastic = features.elastic
    bounded = features.boundaries
    wall_ghost = features.wall_ghost
    normalise = features.strain_normalisation
    grad_normalise = normalise or features.linear_gradient  # the gradient pass's L^-1 (elastic, or muscl_gradient)
    shifting = features.shifting
    st = make_stress(dim, scalar)
    svec, sgrad = st.svec, st.sgrad
    four_thirds = 4.0 / 3.0
    one_third = 1.0 / 3.0  # a closure float keeps full precision; an inline literal 1.0 / 3.0 would be float32
    module = wp.get_module(f"warp_csph_{features.key}")

    @wp.func
    def particle_size(m: scalar, rho: scalar):
        vol = m / rho
        if wp.static(dim == 1):
            return vol
        if wp.static(dim == 2):
            return wp.sqrt(vol)
        return wp.pow(vol, scalar(one_third))

    @wp.func
    def pair_weight(r: scalar, h: scalar, vol_j: scalar):
        """V_j e_R . grad_i W_ij = V_j G [m^-1], G = -dW/dr >= 0, as (V_j / h^d) (sigma |f'(q)| / h):
        both factors are moderate numbers at any length scale (float32 range)."""
        inv_h = scalar(1.0) / h
        w = vol_j * inv_h  # V_j / h^d by repeated products: each stays moderate (V_j ~ D^d, h ~ D)
        if wp.static(dim >= 2):
            w = w * inv_h
        if wp.static(dim == 3):
            w = w * inv_h
        return w * (-scalar(sigma) * dshape(r * inv_h) * inv_h)

    @wp.func
    def viscous_pair(eta_i: scalar, eta_j: scalar, eta_n_i: scalar, eta_n_j: scalar, rho_i: scalar, rho_j: scalar,
                     v_i: vec3, v_j: vec3, e_r: vec3, r: scalar, a: scalar, b: scalar, split: scalar, zeta: scalar):
        """Viscous traction of a pair (M8–M10) and its power (traction . U*), minus zeta times the same
        contact with the scheme viscosities eta_n (M18) when the correction is compiled in."""
        trac, u_v = viscous_contact(eta_i, eta_j, rho_i, rho_j, v_i, v_j, e_r, r, a, b, split)
        power = wp.dot(trac, u_v)
        if wp.static(correction):
            trac_n, u_n = viscous_contact(eta_n_i, eta_n_j, rho_i, rho_j, v_i, v_j, e_r, r, a, b, split)
            power = power - zeta * wp.dot(trac_n, u_n)
            trac = trac - zeta * trac_n
        return trac, power

    @wp.func
    def own_k(i: int, k_num: scalar, k_local: wp.array(dtype=scalar), first_order: wp.array(dtype=flag_t),
              k_first: scalar):
        """Particle i's k in eta_num = k Z D (M18): the arrangement's k_local[i] (features.arrangement_k), CSPH's
        k_first where MUSCL flagged i first order next to a body (features.first_order_near_bodies; with
        features.near_body_fade blended by i's weight, k + w (k_first - k)), else k_num."""
        k = k_num
        if wp.static(local_k):
            k = k_local[i]
        if wp.static(near_k):
            if wp.static(fade):
                k = k + first_order[i] * (k_first - k)
            else:
                if first_order[i] != 0:
                    k = k_first
        return k

    @wp.func
    def moment_weight(vol_g: scalar, ell_i: scalar, ell_j: scalar):
        """The kernel-moment correction of a pair weight, vol_g / ((ell_i + ell_j) / 2). Two particles that
        had no neighbours in the previous evaluation (lagged ell = 0) meet with the plain weight: a guard
        against dividing by zero when fragments re-collide."""
        sm = ell_i + ell_j
        if sm > scalar(0.0):
            return vol_g * scalar(2.0) / sm
        return vol_g

    @wp.func
    def pair_in_support(xi: vec3, xj: vec3, di: scalar, D: wp.array(dtype=scalar), j: int, period: vec3,
                        alpha: scalar, r_max2: scalar):
        """(inside, dx, r, h) for a candidate j: the minimum-image offset dx = r_j - r_i [m], r = |dx|,
        h_ij = alpha (D_i + D_j) (M1); inside iff 0 < r < 2 h_ij. D[j] is read only after the cheap test
        |dx|^2 < r_max2 (the largest support squared) has passed."""
        dx = min_image(xj - xi, period)
        d2 = wp.dot(dx, dx)
        zero = scalar(0.0)
        if d2 >= r_max2 or d2 <= zero:
            return False, dx, zero, zero
        r = wp.sqrt(d2)
        h = alpha * (di + D[j])
        return r < scalar(2.0) * h, dx, r, h

    @wp.func
    def reconstruct_vec(a_i: vec3, a_j: vec3, slope_i: vec3, slope_j: vec3):
        """M16 for each Cartesian component of a vector (limiter applied per component)."""
        l0, r0 = reconstruct(a_i[0], a_j[0], slope_i[0], slope_j[0])
        l1, r1 = reconstruct(a_i[1], a_j[1], slope_i[1], slope_j[1])
        l2, r2 = reconstruct(a_i[2], a_j[2], slope_i[2], slope_j[2])
        return vec3(l0, l1, l2), vec3(r0, r1, r2)

    @wp.func
    def floored(u_i: scalar, u_j: scalar, u_l: scalar, u_r: scalar, keep: scalar):
        """M16's contact states (u_l, u_r) moved back towards the first-order (u_i, u_j) so that a fraction 1 - keep
        of the first-order jump u_i - u_j is always in u_l - u_r (SolverConfig.muscl_floor); keep = 1: M16 as
        written (returned as they are, so the default floor 0 leaves M16 bit for bit)."""
        if keep >= scalar(1.0):
            return u_l, u_r
        return u_i + keep * (u_l - u_i), u_j + keep * (u_r - u_j)

    @wp.func
    def kept_eps2(jump_scale: wp.array(dtype=scalar)):
        """eps^2 [m^2/s^2] of ``kept_fraction``: (KEPT_JUMP_FLOOR max_i D_i |grad v_i|)^2, the gradient pass's
        jump_scale[0] of this evaluation."""
        eps = scalar(KEPT_JUMP_FLOOR) * jump_scale[0]
        return eps * eps

    @wp.func
    def kept_fraction(v_i: vec3, v_j: vec3, slope_i: vec3, slope_j: vec3, keep: scalar, eps2: scalar):
        """Fraction of the pair's velocity jump v_j - v_i that the limited reconstruction (M16, per
        component) keeps between its contact states, in [0, 1]: 0 for exact linear data, 1 first order (a
        zero slope on both sides), regularised as (v_r - v_l) . dv / (|dv|^2 + eps2) [eps2 in m^2/s^2,
        ``KEPT_JUMP_FLOOR``], so a jump small against sqrt(eps2) keeps ~0; 1 where there is no jump and eps2 = 0.
        With the floor (``floored``, keep < 1) the states keep 1 - keep of the first-order jump more:
        1 - keep (1 - fraction)."""
        v_l, v_r = reconstruct_vec(v_i, v_j, slope_i, slope_j)
        dv = v_j - v_i
        d2 = wp.dot(dv, dv) + eps2
        if d2 <= scalar(0.0):
            return scalar(1.0)
        frac = wp.clamp(wp.dot(v_r - v_l, dv) / d2, scalar(0.0), scalar(1.0))
        if keep >= scalar(1.0):
            return frac
        return scalar(1.0) - keep * (scalar(1.0) - frac)

    @wp.func
    def transverse_impedance(rho: scalar, c: scalar, g: scalar, shear_mode: int):
        """Impedance of the transverse contact (M13) [kg/(m^2 s)]: rho C^l (shear_mode 0, the talk) or
        rho C^t = sqrt(rho G) (shear_mode 1); 0 for a fluid (G = 0), which carries no shear traction."""
        zero = scalar(0.0)
        if g <= zero:
            return zero
        if shear_mode == 1:
            return wp.sqrt(rho * g)
        return rho * c

    @wp.func
    def moment_inverse(lm: mat33):
        """(ok, L^{-1}) of the symmetric moment matrix L of M19, inverting only the dim x dim block (the
        unused axes stay zero). ok is False for a nearly singular L (an isolated or edge particle whose
        neighbours lie on a line): the caller then keeps the unnormalised sum."""
        zero = scalar(0.0)
        if wp.static(dim == 1):
            if lm[0, 0] > scalar(1.0e-3):
                return True, mat33(scalar(1.0) / lm[0, 0], zero, zero, zero, zero, zero, zero, zero, zero)
            return False, lm
        if wp.static(dim == 2):
            det = lm[0, 0] * lm[1, 1] - lm[0, 1] * lm[1, 0]
            tr = scalar(0.5) * (lm[0, 0] + lm[1, 1])
            if det > scalar(1.0e-3) * tr * tr and tr > zero:
                return True, mat33(lm[1, 1] / det, -lm[0, 1] / det, zero, -lm[1, 0] / det, lm[0, 0] / det, zero,
                                   zero, zero, zero)
            return False, lm
        det = wp.determinant(lm)
        tr = (lm[0, 0] + lm[1, 1] + lm[2, 2]) / scalar(3.0)
        if det > scalar(1.0e-3) * tr * tr * tr and tr > zero:
            return True, wp.inverse(lm)
        return False, lm

    @wp.kernel(module=module)
    def init_energy(table: wp.array2d(dtype=scalar), mat: wp.array(dtype=int), rho: wp.array(dtype=scalar),
                    v: wp.array(dtype=vec3), p: wp.array(dtype=scalar), e: wp.array(dtype=scalar),
                    # outputs
                    E: wp.array(dtype=scalar)):
        """Total specific energy E = e + |v|^2/2 [J/kg]; e from the EOS where a finite initial pressure is given."""
        i = wp.tid()
        ei = e[i]
        if wp.isfinite(p[i]):
            ei = energy_from_pressure(table, mat[i], rho[i], p[i], e[i])
        E[i] = ei + scalar(0.5) * wp.dot(v[i], v[i])

    @wp.func
    def eos_particle(i: int, table: wp.array2d(dtype=scalar), mat: wp.array(dtype=int), m: wp.array(dtype=scalar),
                     rho: wp.array(dtype=scalar), v: wp.array(dtype=vec3), E: wp.array(dtype=scalar),
                     p: wp.array(dtype=scalar), c: wp.array(dtype=scalar), D: wp.array(dtype=scalar)):
        """Particle i's pressure, sound speed and size from (rho, e = E - |v|^2/2) (§2, §1) into p, c, D;
        returns D [m]."""
        e = E[i] - scalar(0.5) * wp.dot(v[i], v[i])
        pi, ci = pressure_sound(table, mat[i], rho[i], e)
        if wp.static(elastic):
            # C^l = sqrt(c_bulk^2 + 4G/(3 rho)): the impedance of M11–M12 and the CFL speed of a solid
            ci = wp.sqrt(ci * ci + scalar(four_thirds) * table[mat[i], SHEAR] / rho[i])
        p[i] = pi
        c[i] = ci
        di = particle_size(m[i], rho[i])
        D[i] = di
        return di

    @wp.func
    def block_max_into(value: scalar, lane: int, out: wp.array(dtype=scalar)):
        """out[0] = max(out[0], the largest ``value`` of this thread block): one atomic per block. Warp's
        float atomic_max is a compare-and-swap loop, and one per particle on a single address made the
        EOS pass a constant ~0.1 ms at 1M and 4M particles alike on an H100 (docs/benchmarks.md): the first
        wave of threads all found the zeroed target below their value. Launch with ``block_launch``."""
        best = wp.tile_max(wp.tile(value))
        if lane == 0:
            wp.atomic_max(out, 0, best[0])

    @wp.func
    def stage_support(d_max: wp.array(dtype=scalar), factor: wp.float64):
        """The stage's largest pair support r_max = factor D_max [m] (factor = 2 x 2 alpha, D_max the EOS pass's
        largest D in d_max[0]) in float64, and r_max^2 in the pair passes' precision."""
        rm = factor * wp.float64(d_max[0])
        return rm, scalar(rm * rm)

    @wp.func
    def open_stage(tid: int, d_max: wp.array(dtype=scalar), factor: wp.float64, w_min: wp.float64,
                   ctrl: wp.array(dtype=int), ctrlf: wp.array(dtype=wp.float64), r_max2: wp.array(dtype=scalar)):
        """What a stage's pair passes do before their walk, in every thread instead of a one-thread kernel of
        its own (each such graph node cost ~4.5 us of a 0.78 ms step at 1M particles, H100: docs/benchmarks.md):
        r_max^2 (``stage_support``; thread 0 stores it in r_max2[0] for later readers), and whether the support
        fits the neighbour cells' narrowest width w_min [m]. Thread 0 of an unhalted step raises the step's
        largest D (ctrlf[F_D_STEP]) and, if it does not fit (or D_max is not finite), halts the step (HALT_GRID)
        so that the host re-sizes the grid and takes it again. Every thread computes the same test from the same
        d_max, so none walks a support that does not fit whether or not it saw thread 0's halt. Returns
        (r_max^2, go on)."""
        rm, r2 = stage_support(d_max, factor)
        fits = rm <= w_min
        if tid == 0:
            r_max2[0] = r2
            if ctrl[CTRL_HALT] == 0:
                d = wp.float64(d_max[0])
                ctrlf[F_D_STEP] = wp.max(ctrlf[F_D_STEP], d)
                if not fits:
                    ctrlf[F_D_STEP] = d
                    ctrl[CTRL_HALT] = HALT_GRID
        return r2, fits and ctrl[CTRL_HALT] == 0

    @wp.kernel(module=module)
    def eos_update(n: int, table: wp.array2d(dtype=scalar), mat: wp.array(dtype=int), m: wp.array(dtype=scalar),
                   rho: wp.array(dtype=scalar), v: wp.array(dtype=vec3), E: wp.array(dtype=scalar),
                   # outputs
                   p: wp.array(dtype=scalar), c: wp.array(dtype=scalar), D: wp.array(dtype=scalar),
                   d_max: wp.array(dtype=scalar)):
        """Pressure, sound speed and particle size of the n particles (``eos_particle``); the largest D into
        d_max[0] (``block_max_into``: a block launch)."""
        b, lane = wp.tid()
        i = b * wp.block_dim() + lane
        di = scalar(0.0)
        if i < n:
            di = eos_particle(i, table, mat, m, rho, v, E, p, c, D)
        block_max_into(di, lane, d_max)

    @wp.kernel(module=module)
    def contact(grid: CellGrid, xs: wp.array(dtype=vec3), x: wp.array(dtype=vec3), v: wp.array(dtype=vec3),
                m: wp.array(dtype=scalar), rho: wp.array(dtype=scalar), p: wp.array(dtype=scalar),
                c: wp.array(dtype=scalar), D: wp.array(dtype=scalar), d_max: wp.array(dtype=scalar),
                support: wp.float64, w_min: wp.float64, ctrl: wp.array(dtype=int),
                ctrlf: wp.array(dtype=wp.float64), grad_p: wp.array(dtype=vec3),
                grad_v: wp.array(dtype=mat33), ell: wp.array(dtype=scalar), table: wp.array2d(dtype=scalar),
                mat: wp.array(dtype=int), period: vec3, alpha: scalar, impedance_slope: scalar, cfl: scalar,
                k_num: scalar, zeta: scalar, viscous_cfl: scalar, visc_a: scalar, visc_b: scalar, visc_s: scalar,
                S: wp.array(dtype=svec), grad_S: wp.array(dtype=sgrad), shear_mode: int,
                body: wp.array(dtype=int), normal: wp.array(dtype=vec3), depth: wp.array(dtype=scalar),
                no_slip: wp.array(dtype=int), gravity: vec3, beta_max: scalar,
                first_order: wp.array(dtype=flag_t), k_first: scalar, muscl_keep: scalar,
                jump_scale: wp.array(dtype=scalar), k_local: wp.array(dtype=scalar),
                # outputs
                drho: wp.array(dtype=scalar), dv: wp.array(dtype=vec3), dE: wp.array(dtype=scalar),
                dt_min: wp.array(dtype=scalar), nbr_count: wp.array(dtype=int), ell_next: wp.array(dtype=scalar),
                grad_u: wp.array(dtype=mat33), r_max2_dev: wp.array(dtype=scalar)):
        """Fused contact pass: M3 (continuity), M4 (momentum), M5 (energy) with M6–M7 at every contact.

        Viscous media add the traction of M8–M10 (and, with the correction, minus zeta times the same
        contact evaluated with eta_num = k_num Z D, M18) to M4 and its work to M5, and limit the step by
        viscous_cfl rho D^2 / (eta + zeta eta_num).
        With MUSCL next to bodies (features.first_order_near_bodies) the gradient pass flags in first_order
        the fluid particles whose velocity gradient it zeroed; a pair's eta_num then uses k = (k_i + k_j) / 2,
        k_i = k_first (CSPH's calibrated k) on a flagged side and k_num otherwise: M6's dissipation acts on
        the normal jump u_l - u_r, to which each side contributes its half-slope, so a flagged side brings
        CSPH's half of it.
        CSPH with the moment correction uses ell from the previous evaluation (symmetric, so still
        conservative) and writes this configuration's ell_i into ell_next from the same pair loop:
        no separate moments pass per evaluation. With features.arrangement_k each particle's k in M18 is
        k_local[i] (``arrangement_k``, this evaluation's) instead of the table's k_num.
        With MUSCL the contact sees the reconstructed (p, U^R) of M16 (grad_p, grad_v from the gradient
        pass); for CSPH those arrays are unused placeholders and the branch compiles away.

        Elastic media (features.elastic): the traction sigma . e_R (sigma = -p I + S) of each side enters
        the normal contact M11–M12 and the transverse contact M13 (impedance by ``shear_mode``); the
        contact traction and velocity replace -P* e_R and U*^R e_R in M4–M5, and grad_u[i] receives the
        velocity gradient of M20 built with the contact velocities (times L_i^{-1} of M19 with
        strain_normalisation), from which ``stress_predict``/``stress_correct`` integrate S (M14).
        With MUSCL the normal and transverse tractions and velocities are reconstructed (M16; the stress
        slopes from grad_S).

        Boundaries (features.boundaries): a pair of a fluid particle f and a body particle w is the mirror
        contact: the right state is f's mirror image in the body surface (normal n_w, velocity v_w), so
        with vn = (v_f - v_w) . n_w and ne = n_w . e_fw, P* = max(p_f + Z_f vn ne, p_min) and U*^R =
        U_f^R - vn ne (first order, also under MUSCL): only motion relative to the body along its normal
        compresses, and the energy equation takes the body's work P* v_w . e_R (a fixed wall exchanges
        none); with
        no_slip[body] the viscous contact (without the zeta correction) sees the body velocity extrapolated
        behind the surface, v_f + beta (v_w - v_f), beta = min(1 + depth_w / d_f, beta_max) with d_f the
        fluid particle's distance from the surface (Morris et al. 1997); with features.wall_ghost a no-slip
        body's pair solves M6 against that ghost instead of the mirror image, U_l - U_r = (v_f - v_b) . e_fw (so a
        flow gliding along the wall dissipates its jump along e_R there as between fluid particles) with U*^R =
        U_f^R - (U_l - U_r) / 2, and the viscous contact takes the correction with the fluid's eta_num.
        A body particle sums the reaction of the same pair terms into dv (for the body's force and torque) and
        gets no drho, dE or step limit; body-body pairs do not interact. ``gravity`` [m/s^2] accelerates the fluid
        and does the work g . v on its total energy E (M5 with a body force).

        e_R . grad_i W_ij = G = -dW/dr >= 0. Also the CFL step D_i / (c_i + max_j |U_j^R - U_i^R|),
        limited by sqrt(D_i / |a_i|), times cfl, into dt_min[0]; neighbours within the support into
        nbr_count[i] (no single-address atomic). Candidates are rejected on |dx|^2 >= r_max2 (the largest
        pair support squared, from d_max[0] by ``open_stage``, which also halts a step whose support outgrew
        the cells, support = 2 x 2 alpha) before any other neighbour field is read. A halted step (ctrl[0] != 0,
        see ``SolverCSPH.step_many``) returns at once.
        """
        tid = wp.tid()
        r_max2, go = open_stage(tid, d_max, support, w_min, ctrl, ctrlf, r_max2_dev)
        if not go:
            return
        i = grid.ids[tid]
        xi = x[i]
        vi = v[i]
        rhoi = rho[i]
        pi = p[i]
        ci = c[i]
        di = D[i]
        zero = scalar(0.0)
        two = scalar(2.0)
        deps = zero
        acc = vec3(zero, zero, zero)
        de = zero
        vsig = zero
        count = int(0)
        mom = zero
        two_over_rho_i = two / rhoi  # per particle, not per pair
        eta_i = zero
        eta_n_i = zero
        if wp.static(viscous):
            eta_i = table[mat[i], ETA]
        k_i = own_k(i, k_num, k_local, first_order, k_first)
        eps2 = zero
        if wp.static(recon_k):
            eps2 = kept_eps2(jump_scale)
        if wp.static(correction):
            eta_n_i = scheme_viscosity(k_i, rhoi, ci, di)
        eta_n_max = eta_n_i
        s_mat_i = mat33()
        zt_i = zero
        gu = mat33()
        lm = mat33()
        if wp.static(elastic):
            s_mat_i = st.to_mat(S[i])
            zt_i = transverse_impedance(rhoi, ci, table[mat[i], SHEAR], shear_mode)
        esc_i = zero
        if wp.static(gas_vacuum):
            esc_i = escape_speed(table, mat[i], ci)
        bi = int(-1)
        if wp.static(bounded):
            bi = body[i]
        nb_lo, nb_hi = query_box(grid, xs[i])
        for nb_q in range(query_rows(nb_lo, nb_hi)):
            nb_a, nb_b = row_span(grid, nb_lo, nb_hi, nb_q)
            for nb_s in range(nb_a, nb_b):
                j = grid.ids[nb_s]
                if j == i:
                    continue
                inside, dx, r, h = pair_in_support(xi, x[j], di, D, j, period, alpha, r_max2)
                if not inside:
                    continue
                if wp.static(bounded):
                    bj = body[j]
                    if bi >= 0 and bj >= 0:
                        if wp.static(lagged_moments):
                            # body-body pairs exchange nothing, but they are in the body particle's kernel moment
                            # (as in ``moments`` and the gradient pass): without them a wall particle's lagged ell
                            # fell to ~half after the first step and its pairs with the fluid weighed ~1.3x
                            mom += pair_weight(r, h, m[j] / rho[j]) * r
                        continue
                count += 1
                e_r = dx * (scalar(1.0) / r)  # one division per pair, not three
                vj = v[j]
                u_i = wp.dot(vi, e_r)
                u_j = wp.dot(vj, e_r)
                if wp.static(bounded):
                    if bi >= 0 or bj >= 0:
                        fl = i
                        wl = j
                        sgn = scalar(1.0)
                        if bi >= 0:
                            fl = j
                            wl = i
                            sgn = scalar(-1.0)
                        v_f = v[fl]
                        v_w = v[wl]
                        # the fluid particle against its mirror image in the body surface (normal n_w): only the
                        # velocity relative to the body along n_w enters, a flow gliding along the wall sees none
                        e_fw = sgn * e_r
                        n_w = normal[wl]
                        vn = wp.dot(v_f - v_w, n_w)
                        ne = wp.dot(n_w, e_fw)
                        approach = scalar(2.0) * vn * ne  # U_l - U_r of the mirror pair along fluid -> body
                        v_b = v_f  # the no-slip ghost's velocity, behind the surface
                        slip = int(1)
                        if wp.static(viscous):
                            if no_slip[body[wl]] != 0:
                                slip = 0
                                d_f = -sgn * wp.dot(dx, n_w) - depth[wl]
                                beta = beta_max
                                if d_f > zero:
                                    beta = wp.min(scalar(1.0) + depth[wl] / d_f, beta_max)
                                v_b = v_f + beta * (v_w - v_f)
                                if wp.static(wall_ghost):
                                    approach = wp.dot(v_f - v_b, e_fw)
                        z_f = shock_impedance(rho[fl], c[fl], approach, impedance_slope)
                        p_w = wp.max(p[fl] + scalar(0.5) * z_f * approach, table[mat[fl], PMIN])
                        un_w = sgn * (wp.dot(v_f, e_fw) - scalar(0.5) * approach)  # the contact's U*^R, along e_R
                        vol_g = pair_weight(r, h, m[j] / rho[j])
                        if wp.static(lagged_moments):
                            mom += vol_g * r
                        if wp.static(moments):
                            vol_g = moment_weight(vol_g, ell[i], ell[j])
                        f = two * vol_g / rhoi
                        acc -= (f * p_w) * e_r
                        if bi < 0:
                            deps -= two * vol_g * (u_i - un_w)
                            # work of the body's own velocity: a fixed wall exchanges no energy (exactly)
                            de -= f * p_w * wp.dot(v_w, e_r)
                        if wp.static(viscous):
                            if slip == 0:
                                eta_f = table[mat[fl], ETA]
                                rho_f = rho[fl]
                                va = v_f
                                vb = v_b
                                if bi >= 0:
                                    va = v_b
                                    vb = v_f
                                # the mirror contact dissipates only the normal approach (vn): it adds none of the
                                # shear scheme viscosity that zeta removes; the ghost contact adds the fluid's own,
                                # so the correction removes it here too
                                eta_n_f = zero
                                if wp.static(wall_ghost and correction):
                                    eta_n_f = eta_n_i
                                    if bi >= 0:
                                        eta_n_f = scheme_viscosity(own_k(fl, k_num, k_local, first_order, k_first),
                                                                   rho[fl], c[fl], D[fl])
                                trac, power = viscous_pair(eta_f, eta_f, eta_n_f, eta_n_f, rho_f, rho_f, va, vb, e_r,
                                                           r, visc_a, visc_b, visc_s, zeta)
                                acc += f * trac
                                if bi < 0:
                                    de += f * power
                        vsig = wp.max(vsig, wp.abs(approach))
                        continue
                p_l = pi
                p_r = p[j]
                u_l = u_i
                u_r = u_j
                kept = scalar(1.0)  # first order unless reconstructed (features.reconstructed_k)
                zvec = vec3(zero, zero, zero)
                tt_l = zvec
                tt_r = zvec
                vt_l = zvec
                vt_r = zvec
                if wp.static(elastic):
                    # normal total stress sigma^RR (in the p slot, sign flipped) and transverse traction / velocity
                    t_i = s_mat_i * e_r - pi * e_r
                    t_j = st.to_mat(S[j]) * e_r - p[j] * e_r
                    p_l = -wp.dot(t_i, e_r)
                    p_r = -wp.dot(t_j, e_r)
                    tt_l = t_i + p_l * e_r
                    tt_r = t_j + p_r * e_r
                    vt_l = vi - u_i * e_r
                    vt_r = vj - u_j * e_r
                    if wp.static(muscl):
                        tr_i = r * (st.to_mat(grad_S[i] * e_r) * e_r - wp.dot(grad_p[i], e_r) * e_r)
                        tr_j = r * (st.to_mat(grad_S[j] * e_r) * e_r - wp.dot(grad_p[j], e_r) * e_r)
                        dn_i = wp.dot(tr_i, e_r)
                        dn_j = wp.dot(tr_j, e_r)
                        p_l, p_r = reconstruct(p_l, p_r, -dn_i, -dn_j)
                        tt_l, tt_r = reconstruct_vec(tt_l, tt_r, tr_i - dn_i * e_r, tr_j - dn_j * e_r)
                        dv_i = r * (grad_v[i] * e_r)
                        dv_j = r * (grad_v[j] * e_r)
                        du_i = wp.dot(dv_i, e_r)
                        du_j = wp.dot(dv_j, e_r)
                        u_l, u_r = reconstruct(u_i, u_j, du_i, du_j)
                        u_l, u_r = floored(u_i, u_j, u_l, u_r, muscl_keep)
                        vt_l, vt_r = reconstruct_vec(vt_l, vt_r, dv_i - du_i * e_r, dv_j - du_j * e_r)
                        if wp.static(recon_k):
                            kept = kept_fraction(vi, vj, dv_i, dv_j, muscl_keep, eps2)
                elif wp.static(muscl):
                    # M16 along r_ji = r e_R: pressure, and the normal velocity u^R = v . e_R. Across a density
                    # jump of more than MUSCL_MAX_DENSITY_RATIO between the two particles (a material contact)
                    # the pair stays first order: the slopes of the dense side there drove the light particle's
                    # internal energy negative (1000:1 gas contact, lead/air: docs/verification.md). So does a gas
                    # pair separating faster than its escape speeds allow (u_j - u_i > 2 c_i / (gamma_i - 1) + 2 c_j /
                    # (gamma_j - 1)): its exact Riemann problem opens a vacuum, which a linear profile between the
                    # two cannot represent, and the reconstructed P* (near the mean pressure, where the first-order
                    # one is a tension) drained a rarefied particle's internal energy (the shaped charge's detonation
                    # products, docs/verification.md "Jets"). Both tests are symmetric in (i, j): conservation holds.
                    rho_j = rho[j]
                    smooth = rhoi < scalar(MUSCL_MAX_DENSITY_RATIO) * rho_j and rho_j < scalar(MUSCL_MAX_DENSITY_RATIO) * rhoi
                    if wp.static(gas_vacuum):
                        if u_j - u_i > esc_i + escape_speed(table, mat[j], c[j]):
                            smooth = False
                    if smooth:
                        p_l, p_r = reconstruct(pi, p[j], r * wp.dot(grad_p[i], e_r), r * wp.dot(grad_p[j], e_r))
                        u_l, u_r = reconstruct(u_i, u_j, r * wp.dot(e_r, grad_v[i] * e_r), r * wp.dot(e_r, grad_v[j] * e_r))
                        u_l, u_r = floored(u_i, u_j, u_l, u_r, muscl_keep)
                        if wp.static(recon_k):
                            kept = kept_fraction(vi, vj, r * (grad_v[i] * e_r), r * (grad_v[j] * e_r), muscl_keep, eps2)
                z_i = shock_impedance(rhoi, ci, u_l - u_r, impedance_slope)
                z_j = shock_impedance(rho[j], c[j], u_l - u_r, impedance_slope)
                p_star = zero
                u_star = zero
                if wp.static(elastic):
                    sig_star, u_star = riemann_elastic(-p_l, u_l, z_i, -p_r, u_r, z_j)
                    p_star = -sig_star
                else:
                    p_star, u_star = riemann_acoustic(p_l, u_l, z_i, p_r, u_r, z_j)
                trac_c = -p_star * e_r
                u_c = u_star * e_r
                if wp.static(elastic):
                    zt_j = transverse_impedance(rho[j], c[j], table[mat[j], SHEAR], shear_mode)
                    t_star, ut_star = riemann_transverse(tt_l, vt_l, zt_i, tt_r, vt_r, zt_j)
                    trac_c = trac_c + t_star
                    u_c = u_c + ut_star
                vol_g = pair_weight(r, h, m[j] / rho[j])
                if wp.static(lagged_moments):
                    mom += vol_g * r
                if wp.static(moments):
                    vol_g = moment_weight(vol_g, ell[i], ell[j])
                u_cont = u_star
                if wp.static(not contact_continuity):
                    u_cont = scalar(0.5) * (u_i + u_j)
                deps -= two * vol_g * (u_i - u_cont)
                f = vol_g * two_over_rho_i
                if wp.static(elastic):
                    acc += f * trac_c
                    de += f * wp.dot(trac_c, u_c)
                    gu += wp.outer((two * vol_g) * (u_c - vi), e_r)
                else:
                    acc -= (f * p_star) * e_r
                    de -= f * p_star * u_star
                    if wp.static(norm_continuity):
                        # the pair's velocity difference: twice U* - U_i along e_R (M3's), the tangential as it is
                        dvt = (vj - vi) - (u_j - u_i) * e_r
                        gu += wp.outer(vol_g * (two * (u_cont - u_i) * e_r + dvt), e_r)
                if wp.static(normalise or norm_continuity):  # L of M19 (elastic media, or the normalised M3)
                    lm += wp.outer(vol_g * dx, e_r)
                if wp.static(viscous):
                    eta_n_ip = eta_n_i
                    eta_n_j = zero
                    if wp.static(correction and not pair_k and not local_k):
                        eta_n_j = scheme_viscosity(k_num, rho[j], c[j], D[j])
                    if wp.static(local_k):
                        eta_n_j = scheme_viscosity(k_local[j], rho[j], c[j], D[j])
                    if wp.static(pair_k):
                        k_p = k_num
                        if wp.static(recon_k):
                            # M6's dissipation acts on the reconstructed jump, so the pair's eta_num is CSPH's (whose
                            # jump is the raw one) times the part of v_j - v_i the limited reconstruction keeps: small
                            # where the slopes are unlimited, CSPH's-sized where the limiter clips them (a slope kink
                            # such as a viscosity jump; a side whose gradient was zeroed keeps its half)
                            if wp.static(local_k):  # muscl_k='arrangement': the two particles' weighted k
                                k_p = kept * scalar(0.5) * (k_i + k_local[j])
                            else:
                                k_p = k_first * kept
                        if wp.static(near_k and not recon_k):
                            # the pair's normal jump u_l - u_r is the sum of a half from each side: a side whose
                            # velocity gradient was zeroed (next to a body) gives CSPH's half, so the pair dissipates
                            # with the mean of the two sides' k (both first order: CSPH's k; neither: MUSCL's);
                            # own_k's k_local branch is off here (MUSCL's arrangement k needs recon_k)
                            k_p = scalar(0.5) * (k_i + own_k(j, k_num, k_local, first_order, k_first))
                        eta_n_ip = scheme_viscosity(k_p, rhoi, ci, di)
                        eta_n_j = scheme_viscosity(k_p, rho[j], c[j], D[j])
                        eta_n_max = wp.max(eta_n_max, eta_n_ip)
                    trac, power = viscous_pair(eta_i, table[mat[j], ETA], eta_n_ip, eta_n_j, rhoi, rho[j], vi, vj, e_r, r,
                                               visc_a, visc_b, visc_s, zeta)
                    acc += f * trac
                    de += f * power
                vsig = wp.max(vsig, wp.abs(u_j - u_i))
        if wp.static(lagged_moments):
            ell_next[i] = mom / scalar(dim)
        if wp.static(elastic):
            if wp.static(normalise):
                ok, inv = moment_inverse(lm)
                if ok:
                    gu = gu * inv
            grad_u[i] = gu
        if wp.static(bounded):
            if bi >= 0:
                # a body particle: the reaction, summed into the body's force by body_sums; no step limit
                drho[i] = zero
                dv[i] = acc
                dE[i] = zero
                nbr_count[i] = count
                return
        acc += gravity
        de += wp.dot(gravity, vi)  # the body force's work: E is the total energy, e must not pay for the fall
        if wp.static(norm_continuity):
            # tr(G L^-1): the sheared lattice's first moment is not the identity, and without it the layer's shear
            # reads as a divergence (docs/verification.md, "What the sheared lattice does at U0 = 1 m/s")
            ok_c, inv_c = moment_inverse(lm)
            if ok_c:
                deps = wp.trace(gu * inv_c)
        drho[i] = -rhoi * deps
        dv[i] = acc
        dE[i] = de
        eta_eff = zero
        if wp.static(viscous):
            eta_eff = eta_i + zeta * eta_n_max
        wp.atomic_min(dt_min, 0, cfl * stable_step(di, ci, vsig, wp.length(acc), rhoi, eta_eff, cfl, viscous_cfl))
        nbr_count[i] = count

    @wp.kernel(module=module)
    def gradient(grid: CellGrid, xs: wp.array(dtype=vec3), x: wp.array(dtype=vec3), v: wp.array(dtype=vec3),
                 m: wp.array(dtype=scalar), rho: wp.array(dtype=scalar), p: wp.array(dtype=scalar),
                 D: wp.array(dtype=scalar), d_max: wp.array(dtype=scalar), support: wp.float64, w_min: wp.float64,
                 ctrl: wp.array(dtype=int), ctrlf: wp.array(dtype=wp.float64),
                 period: vec3, alpha: scalar, S: wp.array(dtype=svec),
                 body: wp.array(dtype=int),
                 # outputs
                 grad_p: wp.array(dtype=vec3), grad_v: wp.array(dtype=mat33), ell: wp.array(dtype=scalar),
                 grad_S: wp.array(dtype=sgrad), first_order: wp.array(dtype=flag_t), jump_scale: wp.array(dtype=scalar),
                 grad_c: wp.array(dtype=vec3), r_max2_dev: wp.array(dtype=scalar)):
        """SPH gradients (M15) of pressure [Pa/m] and velocity [1/s] (grad_v[a, b] = dv_a/dx_b):
        grad Φ_i = Σ_j (Φ_j - Φ_i) grad_i W_ij m_j / rho_j, grad_i W_ij = G e_R.

        With the moment correction the gradients are divided by the kernel moment ell_i (see ``moments``),
        which makes them exact for linear fields on a regular lattice, and ell_i is stored.
        Elastic media also get the gradient of each stored deviatoric stress component, grad_S [Pa/m];
        with strain_normalisation (or, in a fluid, features.linear_gradient) every gradient is multiplied by
        L_i^{-1} (M19) instead, which makes it exact for linear fields on any particle set and at free
        surfaces (so MUSCL reconstructs a rigid rotation exactly and its contact dissipates nothing).
        With boundaries, body particles are left out of a fluid particle's gradients (their p and v are
        not the fluid's: the wall contact is first order) but not out of its kernel moment ell_i, and a
        fluid particle with a body particle within its support gets a zero velocity gradient: the normal
        velocity of its pairs is first order on its side (its pressure is still reconstructed). Its one-sided
        velocity gradient drove an instability next to curved (cut-lattice) bodies under MUSCL (liquid at
        rest around a fixed disk: kinetic energy x5.5 every 500 steps until it blew up; zero gradient: x5.6
        over 3500 steps; mirrored wall velocities in the gradient: still x3.8 per 500) and biased the
        flat-wall flows (Poiseuille error 1.55 -> 1.10 %, dam-break front's largest error 10.5 -> 5.1 % at 20
        across): docs/verification.md. With features.first_order_near_bodies that flag goes into
        first_order[i] for the correction's k (``contact``). With features.near_body_fade the zeroing fades
        instead: grad_v times 1 - s, s = clamp((2 h - r) / h, 0, 1) of the nearest body particle, and s goes
        into first_order[i] (SolverConfig.near_body). With features.shifting, grad_c[i] = sum_j V_j
        grad_i W_ij [1/m], the particle concentration's gradient (body particles included: a wall is neighbours
        too), for ``leapfrog_close``'s shift. The support and the halt: ``open_stage``."""
        tid = wp.tid()
        r_max2, go = open_stage(tid, d_max, support, w_min, ctrl, ctrlf, r_max2_dev)
        if not go:
            return
        i = grid.ids[tid]
        xi = x[i]
        vi = v[i]
        pi = p[i]
        di = D[i]
        zero = scalar(0.0)
        gp = vec3(zero, zero, zero)
        gv = mat33()
        gs = sgrad()
        si = svec()
        if wp.static(elastic):
            si = S[i]
        mom = zero
        mom_g = zero
        lm = mat33()
        gc = vec3(zero, zero, zero)
        near_body = int(0)
        near_s = zero  # features.near_body_fade: the nearest body particle's weight clamp((2 h - r) / h, 0, 1)
        nb_lo, nb_hi = query_box(grid, xs[i])
        for nb_q in range(query_rows(nb_lo, nb_hi)):
            nb_a, nb_b = row_span(grid, nb_lo, nb_hi, nb_q)
            for nb_s in range(nb_a, nb_b):
                j = grid.ids[nb_s]
                if j == i:
                    continue
                inside, dx, r, h = pair_in_support(xi, x[j], di, D, j, period, alpha, r_max2)
                if not inside:
                    continue
                w = pair_weight(r, h, m[j] / rho[j]) / r
                mom += w * r * r
                if wp.static(shifting):
                    gc += w * dx
                if wp.static(bounded):
                    if body[j] >= 0:
                        if wp.static(fade):
                            near_s = wp.max(near_s, wp.min(scalar(1.0), (scalar(2.0) * h - r) / h))
                        else:
                            near_body = 1
                        continue
                mom_g += w * r * r
                gp += ((p[j] - pi) * w) * dx
                gv += wp.outer((v[j] - vi) * w, dx)
                if wp.static(elastic):
                    gs += wp.outer((S[j] - si) * w, dx)
                if wp.static(grad_normalise):
                    lm += wp.outer(w * dx, dx)
        normalised = False
        if wp.static(grad_normalise):
            ok, inv = moment_inverse(lm)
            if ok:
                gp = inv * gp
                gv = gv * inv
                gs = gs * inv
                normalised = True
        if wp.static(moments):
            lg = mom_g / scalar(dim)
            if lg > zero and not normalised:
                gp = gp / lg
                gv = gv / lg
                gs = gs / lg
            ell[i] = mom / scalar(dim)
        if wp.static(fade):
            gv = gv * (scalar(1.0) - near_s)
            if wp.static(near_k):
                first_order[i] = near_s
        else:
            if near_body != 0:
                gv = mat33()
            if wp.static(near_k):
                first_order[i] = near_body
        if wp.static(recon_k):
            # the flow's largest jump across one particle (KEPT_JUMP_FLOOR); the test first keeps the
            # compare-and-swap atomics to the few particles that raise it
            s_i = di * wp.sqrt(wp.ddot(gv, gv))
            if s_i > jump_scale[0]:
                wp.atomic_max(jump_scale, 0, s_i)
        grad_p[i] = gp
        grad_v[i] = gv
        if wp.static(elastic):
            grad_S[i] = gs
        if wp.static(shifting):
            grad_c[i] = gc

    @wp.kernel(module=module)
    def moments_pass(grid: CellGrid, xs: wp.array(dtype=vec3), x: wp.array(dtype=vec3), m: wp.array(dtype=scalar),
                     rho: wp.array(dtype=scalar), D: wp.array(dtype=scalar), d_max: wp.array(dtype=scalar),
                     support: wp.float64, period: vec3,
                     alpha: scalar,
                     # outputs
                     ell: wp.array(dtype=scalar)):
        """Kernel moment ell_i = (1/d) Σ_j V_j r_ij e_R . grad_i W_ij (the trace of M19 over d): 1 in the
        continuum, 1.022 for the cubic spline at h = 1.2 dx on a 1D lattice. Pair weights divided by
        (ell_i + ell_j)/2 make the contact sums exact for linear fields on a lattice and stay symmetric.
        The support from d_max (``stage_support``); no halt: the stage's contact pass makes that test."""
        rm, r_max2 = stage_support(d_max, support)
        tid = wp.tid()
        i = grid.ids[tid]
        xi = x[i]
        di = D[i]
        mom = scalar(0.0)
        nb_lo, nb_hi = query_box(grid, xs[i])
        for nb_q in range(query_rows(nb_lo, nb_hi)):
            nb_a, nb_b = row_span(grid, nb_lo, nb_hi, nb_q)
            for nb_s in range(nb_a, nb_b):
                j = grid.ids[nb_s]
                if j == i:
                    continue
                inside, dx, r, h = pair_in_support(xi, x[j], di, D, j, period, alpha, r_max2)
                if not inside:
                    continue
                mom += pair_weight(r, h, m[j] / rho[j]) * r
        ell[i] = mom / scalar(dim)

    if local_k:
        @wp.func
        def shear_axes(gv: mat33):
            """(ok, n, t) of the velocity gradient G [1/s] (G[a, b] = dv_a / dx_b): n, the direction the velocity
            varies along, is the right vector of G's largest singular pair (G ~ sigma t' n^T), and t the part of its
            left vector t' normal to n (a simple shear U_y(x) gives n = x, t = y); ok is False without a gradient or
            where the largest pair is a pure stretch (t' along n)."""
            u, sig, w = wp.svd3(gv)
            top = int(0)
            for a in range(1, 3):
                if sig[a] > sig[top]:
                    top = a
            n = vec3(w[0, top], w[1, top], w[2, top])
            t = vec3(u[0, top], u[1, top], u[2, top])
            t = t - wp.dot(t, n) * n
            tl = wp.length(t)
            ok = sig[top] > scalar(0.0) and tl > scalar(0.1)
            if ok:
                t = t / tl
            return ok, n, t

        @wp.kernel(module=module)
        def arrangement_k(grid: CellGrid, xs: wp.array(dtype=vec3), x: wp.array(dtype=vec3), v: wp.array(dtype=vec3),
                          m: wp.array(dtype=scalar), rho: wp.array(dtype=scalar), D: wp.array(dtype=scalar),
                          d_max: wp.array(dtype=scalar), support: wp.float64, w_min: wp.float64,
                          ctrl: wp.array(dtype=int), ctrlf: wp.array(dtype=wp.float64), period: vec3, alpha: scalar,
                          visc_a: scalar, visc_b: scalar, k_num: scalar, grad_v: wp.array(dtype=mat33),
                          muscl_keep: scalar, jump_scale: wp.array(dtype=scalar),
                          # outputs
                          k_local: wp.array(dtype=scalar), r_max2_dev: wp.array(dtype=scalar)):
            """Each particle's k of M18 (eta_num = k Z D) from its neighbours as they are and its flow's shear
            (SolverConfig(csph_k='arrangement')): the long-wave ratio of M6's dissipation to the viscous pair's
            for the shear mode of the particle's flow, velocity along t varying along n (``shear_axes`` of the SPH
            velocity gradient of M15 times L^-1 of M19): the sums of ``calibration.lattice_prediction`` taken over
            the actual neighbours,
              k D = [sum_j w_j (e.t)^2 (r.n)^2 / 2] / [sum_j (w_j / r) (a + b (e.t)^2) (r.n)^2],
            w_j = V_j e_R . grad W (any common factor, such as the kernel moment, cancels), (a, b) the viscous
            pair's coefficients as the contact uses them. On the unstrained square lattice this is the table's k
            (0.1513 at alpha 0.6, consistent pair); a lattice sheared by the flow raises it (+2.8 % at strain
            0.2, which the table's k leaves as +138 % of paraffin's viscosity at D = 1 um: docs/verification.md).
            Two walks: the first finds the axes (the gradient times L^-1), the second sums three scalars along
            them (one walk summing the fourth moments instead, two Voigt matrices per thread, cost 2.4-2.8x the
            contact pass in 3D on the GPU: docs/benchmarks.md). MUSCL (muscl_k='arrangement'): the axes from
            the gradient pass's grad_v (no first walk), and every pair of both sums weighted
            by phi_ij, the fraction of its jump the limited reconstruction keeps (``kept_fraction``): M6 dissipates
            phi_ij of CSPH's share, and phi grows with the pair's offset along the shear, which the two sums weigh
            differently (``calibration.reconstruction_gain``); the contact then takes phi_ij (k_i + k_j) / 2, and
            k_num is CSPH's k, the cap and the fallback. A particle without a velocity gradient, or whose largest
            gradient is a pure stretch, keeps k_num. (The mode averaged with its transpose, n and t swapped,
            under-corrects the shear layer: +16 % instead of +7 % for paraffin alone at U0 = 1 m/s; t taken as G's
            left vector without removing its part along n diverged.) The support and the halt: ``open_stage``."""
            tid = wp.tid()
            r_max2, go = open_stage(tid, d_max, support, w_min, ctrl, ctrlf, r_max2_dev)
            if not go:
                return
            i = grid.ids[tid]
            xi = x[i]
            vi = v[i]
            di = D[i]
            zero = scalar(0.0)
            gv = mat33()
            eps2 = zero
            if wp.static(muscl):
                eps2 = kept_eps2(jump_scale)
                gv = grad_v[i]
            else:
                lm = mat33()
                nb_lo, nb_hi = query_box(grid, xs[i])
                for nb_q in range(query_rows(nb_lo, nb_hi)):
                    nb_a, nb_b = row_span(grid, nb_lo, nb_hi, nb_q)
                    for nb_s in range(nb_a, nb_b):
                        j = grid.ids[nb_s]
                        if j == i:
                            continue
                        inside, dx, r, h = pair_in_support(xi, x[j], di, D, j, period, alpha, r_max2)
                        if inside:
                            w = pair_weight(r, h, m[j] / rho[j]) / r
                            gv += wp.outer((v[j] - vi) * w, dx)
                            lm += wp.outer(w * dx, dx)
                # times L^-1 (M19): exact for linear fields on any arrangement, so a sheared lattice's anisotropic
                # second moment does not tilt the shear axes
                inv_ok, inv = moment_inverse(lm)
                if inv_ok:
                    gv = gv * inv
            ok, n, t = shear_axes(gv)
            k = k_num
            if ok:
                s_n = zero  # sum_j w_j (r.n)^2: n . (second moment) . n, the viscous pair's a part
                s_r = zero  # sum_j (w_j / r) (r.t)^2 (r.n)^2: M6's
                s_v = zero  # sum_j (w_j / r^2) (r.t)^2 (r.n)^2: the viscous pair's (e.t)^2 part
                nb_lo, nb_hi = query_box(grid, xs[i])
                for nb_q in range(query_rows(nb_lo, nb_hi)):
                    nb_a, nb_b = row_span(grid, nb_lo, nb_hi, nb_q)
                    for nb_s in range(nb_a, nb_b):
                        j = grid.ids[nb_s]
                        if j == i:
                            continue
                        inside, dx, r, h = pair_in_support(xi, x[j], di, D, j, period, alpha, r_max2)
                        if inside:
                            w = pair_weight(r, h, m[j] / rho[j]) / r
                            if wp.static(muscl):
                                e_r = dx / r
                                w = w * kept_fraction(vi, v[j], r * (grad_v[i] * e_r), r * (grad_v[j] * e_r),
                                                      muscl_keep, eps2)
                            rn = wp.dot(dx, n)
                            rt = wp.dot(dx, t)
                            wn = w * rn * rn
                            s_n += wn
                            q = wn * rt * rt / r
                            s_r += q
                            s_v += q / r
                visc = visc_a * s_n + visc_b * s_v
                if visc > zero:
                    k = scalar(0.5) * s_r / (visc * di)
            if wp.static(muscl):
                # where only a few pairs keep a jump (phi ~ 0 elsewhere) their share of the two sums need not be the
                # lattice's: no more than CSPH's k (k_num here), whose pairs keep all of theirs
                k = wp.min(k, k_num)
            k_local[i] = k

    @wp.func
    def copy_state(i: int, x: wp.array(dtype=vec3), v: wp.array(dtype=vec3), rho: wp.array(dtype=scalar),
                   E: wp.array(dtype=scalar), x_to: wp.array(dtype=vec3), v_to: wp.array(dtype=vec3),
                   rho_to: wp.array(dtype=scalar), E_to: wp.array(dtype=scalar)):
        """Particle i's (x, v, rho, E) into the *_to arrays: a step's start saved, or put back."""
        x_to[i] = x[i]
        v_to[i] = v[i]
        rho_to[i] = rho[i]
        E_to[i] = E[i]

    @wp.func
    def exchange_step(i: int, x: wp.array(dtype=vec3), v: wp.array(dtype=vec3), rho: wp.array(dtype=scalar),
                      E: wp.array(dtype=scalar), dv: wp.array(dtype=vec3), drho: wp.array(dtype=scalar),
                      dE: wp.array(dtype=scalar), S: wp.array(dtype=svec), dS: wp.array(dtype=svec),
                      x_to: wp.array(dtype=vec3), v_to: wp.array(dtype=vec3), rho_to: wp.array(dtype=scalar),
                      E_to: wp.array(dtype=scalar), dv_to: wp.array(dtype=vec3), drho_to: wp.array(dtype=scalar),
                      dE_to: wp.array(dtype=scalar), S_to: wp.array(dtype=svec), dS_to: wp.array(dtype=svec)):
        """The leapfrog's y and f of particle i (and S, dS/dt of elastic media) into the *_to arrays, and the f
        the *_to arrays held into the source's f arrays: the opening saves (y0, f0) and leaves f_-1 in the f
        arrays; a closing that undoes a halted step puts (y0, f0) back and f_-1 into the saved f arrays (the same
        exchange the other way)."""
        copy_state(i, x, v, rho, E, x_to, v_to, rho_to, E_to)
        held_v = dv_to[i]
        held_rho = drho_to[i]
        held_E = dE_to[i]
        dv_to[i] = dv[i]
        drho_to[i] = drho[i]
        dE_to[i] = dE[i]
        dv[i] = held_v
        drho[i] = held_rho
        dE[i] = held_E
        if wp.static(elastic):
            held_S = dS_to[i]
            S_to[i] = S[i]
            dS_to[i] = dS[i]
            dS[i] = held_S

    @wp.func
    def euler_update(i: int, dt: scalar, dv: wp.array(dtype=vec3), drho: wp.array(dtype=scalar),
                     dE: wp.array(dtype=scalar), v: wp.array(dtype=vec3), rho: wp.array(dtype=scalar),
                     E: wp.array(dtype=scalar)):
        """v, rho, E += dt (dv, drho, dE) for particle i (Heun's predictor)."""
        v[i] = v[i] + dt * dv[i]
        rho[i] = rho[i] + dt * drho[i]
        E[i] = E[i] + dt * dE[i]

    @wp.func
    def particle_bad(i: int, x: wp.array(dtype=vec3), v: wp.array(dtype=vec3), rho: wp.array(dtype=scalar),
                     E: wp.array(dtype=scalar), p: wp.array(dtype=scalar), table: wp.array2d(dtype=scalar),
                     mat: wp.array(dtype=int), lo: vec3, hi: vec3, v_max2: scalar):
        """True if particle i has a non-finite field, rho <= 0, (stiffened / ideal gas) an internal energy
        below the EOS's floor e = p_inf / rho (where p + p_inf = 0, c = 0: the EOS clamps p there and would
        hide it), a position outside [lo, hi] [m] (``Model.guard_box``) or a speed squared above v_max2
        [m^2/s^2] (``Model.speed_limit``; inf: none)."""
        xi = x[i]
        ok = wp.isfinite(xi) and wp.isfinite(v[i]) and wp.isfinite(rho[i]) and wp.isfinite(E[i]) and wp.isfinite(p[i])
        if wp.dot(v[i], v[i]) > v_max2:
            ok = False
        for a in range(dim):
            if xi[a] < lo[a] or xi[a] > hi[a]:
                ok = False
        if wp.static(STIFFENED in features.eos_families):
            k = mat[i]
            if int(table[k, KIND]) == STIFFENED:
                e = E[i] - scalar(0.5) * wp.dot(v[i], v[i])
                if e * rho[i] < table[k, PINF] * scalar(1.0 - 1.0e-12):
                    ok = False
        return not ok or rho[i] <= scalar(0.0)

    @wp.func
    def step_dt(dt_min: wp.array(dtype=scalar), ctrlf: wp.array(dtype=wp.float64)):
        """The step's dt = min(CFL step dt_min[0], dt_max, t_limit - t) [s] in float64 (as the host computed it
        before), and whether it is positive and finite (with a positive CFL step). Reads only; ``finish_dt``
        acts on it."""
        cfl_dt = wp.float64(dt_min[0])
        d = wp.min(wp.min(cfl_dt, ctrlf[F_DT_MAX]), ctrlf[F_T_LIMIT] - ctrlf[F_T])
        return d, cfl_dt > wp.float64(0.0) and d > wp.float64(0.0) and wp.isfinite(d)

    @wp.func
    def finish_dt(dt_min: wp.array(dtype=scalar), ctrl: wp.array(dtype=int), ctrlf: wp.array(dtype=wp.float64),
                  dt: wp.array(dtype=scalar)):
        """dt of ``step_dt`` into ctrlf[F_DT] and dt[0]; halts the step if it is not positive and finite
        (HALT_DT, the CFL step in F_DT); flags a collapse (dt below min_dt_fraction x the first step's, and not
        shortened by t_limit) for ``end_step``. Returns True if the step goes on."""
        if ctrl[CTRL_HALT] != 0:
            return False
        d, ok = step_dt(dt_min, ctrlf)
        ctrlf[F_DT] = d
        if not ok:
            ctrlf[F_DT] = wp.float64(dt_min[0])
            ctrl[CTRL_HALT] = HALT_DT
            return False
        dt[0] = scalar(d)
        first = ctrlf[F_DT_FIRST]
        if ctrlf[F_DT_FRACTION] > wp.float64(0.0) and first > wp.float64(0.0):
            if d < ctrlf[F_DT_FRACTION] * first and d < ctrlf[F_T_LIMIT] - ctrlf[F_T]:
                ctrl[CTRL_COLLAPSE] = 1
        return True

    @wp.kernel(module=module)
    def heun_predict(n: int, dt_min: wp.array(dtype=scalar), period: vec3,
                     dv: wp.array(dtype=vec3), drho: wp.array(dtype=scalar), dE: wp.array(dtype=scalar),
                     # outputs (in place), the saved start of the step, the step's dt and its control block
                     x: wp.array(dtype=vec3), v: wp.array(dtype=vec3), rho: wp.array(dtype=scalar),
                     E: wp.array(dtype=scalar), x0: wp.array(dtype=vec3), v0: wp.array(dtype=vec3),
                     rho0: wp.array(dtype=scalar), E0: wp.array(dtype=scalar), dt_dev: wp.array(dtype=scalar),
                     ctrl: wp.array(dtype=int), ctrlf: wp.array(dtype=wp.float64)):
        """Heun (SSP-RK2) stage 1: y0 saved, y1 = y0 + dt f(y0) with the step's dt from stage 1's CFL step
        (``step_dt``, in every thread; thread 0 stores it and makes its halts and flags, ``finish_dt``, instead
        of a one-thread node of its own before this pass); a halted step only saves y0. Launched over
        max(n, 1) threads, so that an empty state (a rank without particles) still gets its dt."""
        i = wp.tid()
        if i == 0:
            finish_dt(dt_min, ctrl, ctrlf, dt_dev)
        if i >= n:
            return
        copy_state(i, x, v, rho, E, x0, v0, rho0, E0)
        d, ok = step_dt(dt_min, ctrlf)
        # every thread the same test as thread 0's halt, whether or not it saw it
        if ctrl[CTRL_HALT] != 0 or not ok:
            return
        dt = scalar(d)
        x[i] = wrap_position(x[i] + dt * v[i], period)
        euler_update(i, dt, dv, drho, dE, v, rho, E)

    @wp.kernel(module=module)
    def heun_correct(dt_dev: wp.array(dtype=scalar), ctrl: wp.array(dtype=int), period: vec3,
                     dv: wp.array(dtype=vec3), drho: wp.array(dtype=scalar), dE: wp.array(dtype=scalar),
                     x0: wp.array(dtype=vec3), v0: wp.array(dtype=vec3), rho0: wp.array(dtype=scalar),
                     E0: wp.array(dtype=scalar), p: wp.array(dtype=scalar), table: wp.array2d(dtype=scalar),
                     mat: wp.array(dtype=int), lo: vec3, hi: vec3, v_max2: scalar,
                     # outputs (in place)
                     x: wp.array(dtype=vec3), v: wp.array(dtype=vec3), rho: wp.array(dtype=scalar),
                     E: wp.array(dtype=scalar), first_bad: wp.array(dtype=int)):
        """Heun stage 2: y = (y0 + y1 + dt f(y1)) / 2; x = x0 + dt (v0 + v1) / 2 (safe across periodic wraps).
        The new state is checked in the same pass (``particle_bad``, the smallest bad index into first_bad[0], as
        ``find_nonfinite`` would: a pass over the particles less per step). A halted step puts y0 back (so a
        step halted at its second stage is undone exactly)."""
        i = wp.tid()
        if ctrl[CTRL_HALT] != 0:
            copy_state(i, x0, v0, rho0, E0, x, v, rho, E)
            return
        dt = dt_dev[0]
        half = scalar(0.5)
        x[i] = wrap_position(x0[i] + (half * dt) * (v0[i] + v[i]), period)
        v[i] = half * (v0[i] + v[i] + dt * dv[i])
        rho[i] = half * (rho0[i] + rho[i] + dt * drho[i])
        E[i] = half * (E0[i] + E[i] + dt * dE[i])
        if particle_bad(i, x, v, rho, E, p, table, mat, lo, hi, v_max2):
            wp.atomic_min(first_bad, 0, i)

    @wp.kernel(module=module)
    def leapfrog_open(n: int, dt_dev: wp.array(dtype=scalar), ctrl: wp.array(dtype=int), period: vec3,
                      inv_width: vec3, table: wp.array2d(dtype=scalar), mat: wp.array(dtype=int),
                      m: wp.array(dtype=scalar), dv: wp.array(dtype=vec3), drho: wp.array(dtype=scalar),
                      dE: wp.array(dtype=scalar),
                      # outputs (in place), the saved start of the step and its derivatives f0
                      x: wp.array(dtype=vec3), v: wp.array(dtype=vec3), rho: wp.array(dtype=scalar),
                      E: wp.array(dtype=scalar), x0: wp.array(dtype=vec3), v0: wp.array(dtype=vec3),
                      rho0: wp.array(dtype=scalar), E0: wp.array(dtype=scalar), dv0: wp.array(dtype=vec3),
                      drho0: wp.array(dtype=scalar), dE0: wp.array(dtype=scalar),
                      # outputs: the EOS at the predicted state and the neighbour grid's cell coordinates
                      p: wp.array(dtype=scalar), c: wp.array(dtype=scalar), D: wp.array(dtype=scalar),
                      d_max: wp.array(dtype=scalar), xs: wp.array(dtype=vec3), cells: CellGrid,
                      cell: wp.array(dtype=int), slot: wp.array(dtype=int),
                      # elastic media: the deviatoric stress (in place), its saved start and rates
                      S: wp.array(dtype=svec), S0: wp.array(dtype=svec), dS: wp.array(dtype=svec),
                      dS0: wp.array(dtype=svec)):
        """Leapfrog (kick-drift-kick) opening with f0 = the previous step's evaluation: y0 and f0 saved;
        kick and drift x = x0 + dt (v0 + dt/2 dv0) (the step's final position), and v, rho, E predicted to
        the step's end by y0 + dt (THETA f0 + (1 - THETA) f_-1) for the one evaluation there (f_-1 the step
        before's, still in the saved f0 arrays; ``LEAPFROG_THETA``). The same kernel then runs that
        evaluation's EOS (``eos_particle``, the largest D into d_max by ``block_max_into``) and writes the
        cell coordinates xs = x / w, binned into the cells (``NeighborGrid.build_cells``): one pass over the
        particles instead of three, one graph node instead of three. Elastic media: S predicted alike from
        the Jaumann rates (M14) of the previous evaluations, then the radial return (M2). A step halted
        before it opens (ctrl[CTRL_OPENED] = 0, ``leapfrog_begin``) leaves everything but the cell coordinates
        as it is. A block launch."""
        b, lane = wp.tid()
        i = b * wp.block_dim() + lane
        di = scalar(0.0)
        if i < n:
            if ctrl[CTRL_HALT] == 0:
                # (y0, f0) saved; f_-1, which the saved f0 arrays held, now in the f arrays (the evaluation's f1
                # replaces it there: a step halted before its evaluation still holds it, for leapfrog_close)
                exchange_step(i, x, v, rho, E, dv, drho, dE, S, dS, x0, v0, rho0, E0, dv0, drho0, dE0, S0, dS0)
                th = scalar(wp.static(LEAPFROG_THETA))
                th1 = scalar(wp.static(1.0 - LEAPFROG_THETA))
                dt = dt_dev[0]
                f0_v = dv0[i]
                x[i] = wrap_position(x[i] + dt * (v[i] + (scalar(0.5) * dt) * f0_v), period)
                v[i] = v[i] + dt * (th * f0_v + th1 * dv[i])
                rho[i] = rho[i] + dt * (th * drho0[i] + th1 * drho[i])
                E[i] = E[i] + dt * (th * dE0[i] + th1 * dE[i])
                if wp.static(elastic):
                    s_pred = st.to_mat(S[i]) + dt * st.to_mat(th * dS0[i] + th1 * dS[i])
                    S[i] = st.from_mat(st.radial_return(s_pred, flow_stress(table, mat[i])))
                di = eos_particle(i, table, mat, m, rho, v, E, p, c, D)
            xsi = wp.cw_mul(x[i], inv_width)
            xs[i] = xsi
            bin_particle(cells, i, xsi, cell, slot)
        block_max_into(di, lane, d_max)

    @wp.kernel(module=module)
    def leapfrog_close(dt_dev: wp.array(dtype=scalar), ctrl: wp.array(dtype=int), ctrlf: wp.array(dtype=wp.float64),
                       dt_min: wp.array(dtype=scalar),
                       x0: wp.array(dtype=vec3), v0: wp.array(dtype=vec3), rho0: wp.array(dtype=scalar),
                       E0: wp.array(dtype=scalar), dv0: wp.array(dtype=vec3), drho0: wp.array(dtype=scalar),
                       dE0: wp.array(dtype=scalar), p: wp.array(dtype=scalar), table: wp.array2d(dtype=scalar),
                       mat: wp.array(dtype=int), lo: vec3, hi: vec3, v_max2: scalar,
                       # outputs (in place): the state and, for a halted step, the derivatives put back
                       x: wp.array(dtype=vec3), v: wp.array(dtype=vec3), rho: wp.array(dtype=scalar),
                       E: wp.array(dtype=scalar), dv: wp.array(dtype=vec3), drho: wp.array(dtype=scalar),
                       dE: wp.array(dtype=scalar), first_bad: wp.array(dtype=int), ell_next: wp.array(dtype=scalar),
                       ell: wp.array(dtype=scalar), S: wp.array(dtype=svec), S0: wp.array(dtype=svec),
                       dS: wp.array(dtype=svec), dS0: wp.array(dtype=svec), grad_u: wp.array(dtype=mat33),
                       # shifting (features.shifting): its coefficient, the gradient pass's fields, the bodies
                       shift_a: scalar, alpha: scalar, period: vec3, D: wp.array(dtype=scalar),
                       c: wp.array(dtype=scalar), grad_c: wp.array(dtype=vec3), grad_p: wp.array(dtype=vec3),
                       grad_v: wp.array(dtype=mat33), body: wp.array(dtype=int)):
        """Leapfrog closing kick: y = y0 + dt (f0 + f1) / 2 for v, rho, E with f1 the evaluation at the
        step's end (x stays where the drift put it); f1 is the next step's f0. The new state is checked in
        the same pass (``particle_bad``, the smallest bad index into first_bad[0], as ``find_nonfinite``),
        and CSPH's lagged kernel moment moves from ell_next into ell for the next evaluation (a copy that
        would otherwise be a graph node of its own). Elastic media: dS1 = the Jaumann rate (M14) of the
        predicted S with this evaluation's velocity gradient, S = S0 + dt (dS0 + dS1) / 2 and the radial
        return (M2); dS1 is kept as the next step's dS0. A step halted inside its evaluation (before its contact
        pass: HALT_GRID) puts y0, f0, f_-1 and the kept step limit (ctrlf[F_DT_KEPT]) back, so its retake on
        grown cells is the step it would have been; one halted before it opened is left alone.
        With features.shifting a fluid particle then moves by dr = -A h |v| dt grad_c (A = shift_a, h = alpha D;
        Lind et al. 2012's form: the shift scales with the step's advection, so a fluid at rest keeps its
        arrangement) and takes v + grad_v dr, rho + grad_p . dr / c^2 and its specific internal energy along
        (SolverConfig.shifting); body particles stay where ``body_place`` puts them."""
        i = wp.tid()
        if wp.static(lagged_moments):
            ell[i] = ell_next[i]
        if ctrl[CTRL_HALT] != 0:
            if ctrl[CTRL_OPENED] != 0:  # halted inside its evaluation: undone (one halted before it opened is a no-op)
                # (y0, f0) back, and f_-1 (where leapfrog_open left it: the halt came before the contact pass) into
                # the saved f0 arrays, as before the step
                exchange_step(i, x0, v0, rho0, E0, dv0, drho0, dE0, S0, dS0, x, v, rho, E, dv, drho, dE, S, dS)
                if i == 0:  # the kept step limit, which leapfrog_begin had reset for this step's evaluation
                    dt_min[0] = scalar(ctrlf[F_DT_KEPT])
            return
        h = scalar(0.5) * dt_dev[0]
        v[i] = v0[i] + h * (dv0[i] + dv[i])
        rho[i] = rho0[i] + h * (drho0[i] + drho[i])
        E[i] = E0[i] + h * (dE0[i] + dE[i])
        if wp.static(shifting):
            fluid = True
            if wp.static(bounded):
                fluid = body[i] < 0
            if fluid:
                vi = v[i]
                dr = -(shift_a * alpha * D[i] * wp.length(vi) * dt_dev[0]) * grad_c[i]
                x[i] = wrap_position(x[i] + dr, period)
                vs = vi + grad_v[i] * dr
                rho[i] = rho[i] + wp.dot(grad_p[i], dr) / (c[i] * c[i])
                E[i] = E[i] + scalar(0.5) * (wp.dot(vs, vs) - wp.dot(vi, vi))
                v[i] = vs
        if wp.static(elastic):
            k = mat[i]
            rate = st.jaumann_rate(st.to_mat(S[i]), grad_u[i], table[k, SHEAR])
            s_new = st.to_mat(S0[i]) + h * (st.to_mat(dS0[i]) + rate)
            S[i] = st.from_mat(st.radial_return(s_new, flow_stress(table, k)))
            dS[i] = st.from_mat(rate)
        if particle_bad(i, x, v, rho, E, p, table, mat, lo, hi, v_max2):
            wp.atomic_min(first_bad, 0, i)

    @wp.kernel(module=module)
    def find_nonfinite(x: wp.array(dtype=vec3), v: wp.array(dtype=vec3), rho: wp.array(dtype=scalar),
                       E: wp.array(dtype=scalar), p: wp.array(dtype=scalar), table: wp.array2d(dtype=scalar),
                       mat: wp.array(dtype=int), lo: vec3, hi: vec3, v_max2: scalar,
                       # outputs
                       first_bad: wp.array(dtype=int)):
        """Smallest index of a bad particle (``particle_bad``) into first_bad[0]."""
        i = wp.tid()
        if particle_bad(i, x, v, rho, E, p, table, mat, lo, hi, v_max2):
            wp.atomic_min(first_bad, 0, i)

    @wp.kernel(module=module)
    def gather(order: wp.array(dtype=int), src: wp.array(dtype=Any),
               # outputs
               dst: wp.array(dtype=Any)):
        """dst[i] = src[order[i]] for any carried per-particle array on reordering (the lagged kernel
        moment, the deviatoric stress, body ids, normals and offsets): one generic kernel."""
        i = wp.tid()
        dst[i] = src[order[i]]

    # every carried dtype's overload declared with the module: one added at the first reorder changes the
    # module's hash, and Warp then compiles all of it again mid-run (10-20 s each time on CPU and CUDA)
    for t in (scalar, vec3, wp.int32, svec):
        wp.overload(gather, {"order": wp.array(dtype=int), "src": wp.array(dtype=t), "dst": wp.array(dtype=t)})

    @wp.kernel(module=module)
    def stress_predict(dt_dev: wp.array(dtype=scalar), ctrl: wp.array(dtype=int), table: wp.array2d(dtype=scalar),
                       mat: wp.array(dtype=int), grad_u: wp.array(dtype=mat33),
                       # outputs (in place) and the saved start of the step
                       S: wp.array(dtype=svec), S0: wp.array(dtype=svec)):
        """Heun stage 1 of the deviatoric stress: S1 = S0 + dt dS/dt (M14), then the radial return (M2)."""
        i = wp.tid()
        S0[i] = S[i]
        if ctrl[CTRL_HALT] != 0:
            return
        dt = dt_dev[0]
        k = mat[i]
        s = st.to_mat(S[i])
        s = s + dt * st.jaumann_rate(s, grad_u[i], table[k, SHEAR])
        S[i] = st.from_mat(st.radial_return(s, flow_stress(table, k)))

    @wp.kernel(module=module)
    def stress_rate(table: wp.array2d(dtype=scalar), mat: wp.array(dtype=int), grad_u: wp.array(dtype=mat33),
                    S: wp.array(dtype=svec),
                    # outputs
                    dS: wp.array(dtype=svec)):
        """dS/dt by M14 (the Jaumann rate) of S with the latest evaluation's velocity gradient: the leapfrog's
        kept stress derivative after an evaluation outside a step (``SolverCSPH.rhs``)."""
        i = wp.tid()
        dS[i] = st.from_mat(st.jaumann_rate(st.to_mat(S[i]), grad_u[i], table[mat[i], SHEAR]))

    @wp.kernel(module=module)
    def stress_correct(dt_dev: wp.array(dtype=scalar), ctrl: wp.array(dtype=int), table: wp.array2d(dtype=scalar),
                       mat: wp.array(dtype=int), grad_u: wp.array(dtype=mat33), S0: wp.array(dtype=svec),
                       # outputs (in place)
                       S: wp.array(dtype=svec)):
        """Heun stage 2: S = (S0 + S1 + dt dS/dt(S1)) / 2, then the radial return (M2); a halted step puts S0 back."""
        i = wp.tid()
        if ctrl[CTRL_HALT] != 0:
            S[i] = S0[i]
            return
        dt = dt_dev[0]
        k = mat[i]
        s1 = st.to_mat(S[i])
        s = scalar(0.5) * (st.to_mat(S0[i]) + s1 + dt * st.jaumann_rate(s1, grad_u[i], table[k, SHEAR]))
        S[i] = st.from_mat(st.radial_return(s, flow_stress(table, k)))

    @wp.kernel(module=module)
    def body_assign(ctrl: wp.array(dtype=int), force_src: wp.array(dtype=vec3), torque_src: wp.array(dtype=vec3),
                    force: wp.array(dtype=vec3), torque: wp.array(dtype=vec3)):
        """force, torque = the sources, per body (clears or copies a stage's sums); a halted step keeps them,
        so the no-op steps that end a captured batch leave the last step's sums."""
        b = wp.tid()
        if ctrl[CTRL_HALT] != 0:
            return
        force[b] = force_src[b]
        torque[b] = torque_src[b]

    @wp.kernel(module=module)
    def body_sums(ctrl: wp.array(dtype=int), body: wp.array(dtype=int), x: wp.array(dtype=vec3),
                  m: wp.array(dtype=scalar), center: wp.array(dtype=vec3), period: vec3,
                  # outputs: per-body sums, and dv of body particles zeroed (their motion is the body's)
                  dv: wp.array(dtype=vec3), force: wp.array(dtype=vec3), torque: wp.array(dtype=vec3)):
        """Contact force [N] and torque about the body centre [N m] of every body from the reactions its
        particles collected in the contact pass (in 2D per unit depth: N/m, N); nothing in a halted step."""
        i = wp.tid()
        b = body[i]
        if b < 0 or ctrl[CTRL_HALT] != 0:
            return
        fi = m[i] * dv[i]
        wp.atomic_add(force, b, fi)
        wp.atomic_add(torque, b, wp.cross(min_image(x[i] - center[b], period), fi))
        dv[i] = vec3(scalar(0.0), scalar(0.0), scalar(0.0))

    @wp.kernel(module=module)
    def body_place(body: wp.array(dtype=int), offset: wp.array(dtype=vec3), normal0: wp.array(dtype=vec3),
                   center: wp.array(dtype=vec3), rot: wp.array(dtype=mat33), vel: wp.array(dtype=vec3),
                   omega: wp.array(dtype=vec3), period: vec3,
                   # outputs
                   x: wp.array(dtype=vec3), v: wp.array(dtype=vec3), normal: wp.array(dtype=vec3)):
        """Rigid placement of body particles: x = X + R offset, v = V + omega x (R offset), normal = R n0."""
        i = wp.tid()
        b = body[i]
        if b < 0:
            return
        arm = rot[b] * offset[i]
        x[i] = wrap_position(center[b] + arm, period)
        v[i] = vel[b] + wp.cross(omega[b], arm)
        normal[i] = rot[b] * normal0[i]

    # ------------------------------------------------------------ step control on the device (step_many)
    @wp.func
    def end_step(n: int, first_bad: wp.array(dtype=int), ctrl: wp.array(dtype=int), ctrlf: wp.array(dtype=wp.float64)):
        """End of a step that was not halted: t += dt, one more step; then halt on a non-finite state (the step's
        last pass, ``heun_correct`` or ``leapfrog_close``, checked it), a collapsed dt, or t >= t_stop."""
        d = ctrlf[F_DT]
        ctrlf[F_T] = ctrlf[F_T] + d
        ctrl[CTRL_STEPS] = ctrl[CTRL_STEPS] + 1
        if ctrlf[F_DT_FIRST] <= wp.float64(0.0):
            ctrlf[F_DT_FIRST] = d
        if first_bad[0] < n:
            ctrl[CTRL_BAD] = first_bad[0]
            ctrl[CTRL_HALT] = HALT_NONFINITE
        elif ctrl[CTRL_COLLAPSE] != 0:
            ctrl[CTRL_HALT] = HALT_COLLAPSE
        elif ctrlf[F_T] >= ctrlf[F_T_STOP]:
            ctrl[CTRL_HALT] = HALT_STOP

    @wp.func
    def end_open_step(n: int, first_bad: wp.array(dtype=int), ctrl: wp.array(dtype=int),
                      ctrlf: wp.array(dtype=wp.float64)):
        """The end of the step before (``end_step``) if one of this batch opened and was not halted: made by the
        next step's first kernel (``step_begin``, ``leapfrog_begin``) or, for a batch's last step, by
        ``batch_end``, instead of a one-thread node of its own (~4.5 us of a 0.78 ms step at 1M particles, H100:
        docs/benchmarks.md)."""
        if ctrl[CTRL_OPENED] != 0 and ctrl[CTRL_HALT] == 0:
            end_step(n, first_bad, ctrl, ctrlf)

    @wp.func
    def begin_step(n: int, ctrl: wp.array(dtype=int), ctrlf: wp.array(dtype=wp.float64),
                   first_bad: wp.array(dtype=int)):
        """Start of a step: no bad particle found yet; the step's largest D restarts (unless halted)."""
        first_bad[0] = n
        if ctrl[CTRL_HALT] == 0:
            ctrlf[F_D_STEP] = wp.float64(0.0)
            ctrl[CTRL_COLLAPSE] = 0

    @wp.kernel(module=module)
    def step_begin(n: int,
                   # outputs
                   ctrl: wp.array(dtype=int), ctrlf: wp.array(dtype=wp.float64), first_bad: wp.array(dtype=int)):
        """Start of a Heun step (one thread): the end of the step before it (``end_open_step``), ``begin_step``,
        and whether this one opened."""
        end_open_step(n, first_bad, ctrl, ctrlf)
        begin_step(n, ctrl, ctrlf, first_bad)
        ctrl[CTRL_OPENED] = wp.where(ctrl[CTRL_HALT] == 0, 1, 0)

    @wp.kernel(module=module)
    def leapfrog_begin(n: int,
                       # outputs
                       dt_min: wp.array(dtype=scalar), ctrl: wp.array(dtype=int), ctrlf: wp.array(dtype=wp.float64),
                       first_bad: wp.array(dtype=int), dt: wp.array(dtype=scalar), d_max: wp.array(dtype=scalar)):
        """Start of a leapfrog step (one thread, one graph node for five): the end of the step before it
        (``end_open_step``), ``begin_step``, dt from the kept evaluation's step limit (``finish_dt``), and the two
        reductions of the step's evaluation restarted: dt_min = inf (only if the step goes on: a halted step's
        contact pass writes none, and the kept limit must open the next batch) and d_max = 0."""
        end_open_step(n, first_bad, ctrl, ctrlf)
        begin_step(n, ctrl, ctrlf, first_bad)
        ctrlf[F_DT_KEPT] = wp.float64(dt_min[0])
        if finish_dt(dt_min, ctrl, ctrlf, dt):
            dt_min[0] = scalar(wp.inf)
        d_max[0] = scalar(0.0)
        # whether this step saves and advances the state (a step halted before it opens must leave the saved
        # f0 alone: it is the next step's f_-1) and so whether a halt inside it is undone by leapfrog_close
        ctrl[CTRL_OPENED] = wp.where(ctrl[CTRL_HALT] == 0, 1, 0)

    @wp.kernel(module=module)
    def batch_end(n: int, first_bad: wp.array(dtype=int),
                  # outputs
                  ctrl: wp.array(dtype=int), ctrlf: wp.array(dtype=wp.float64)):
        """After a batch of steps (one thread, once per batch, either integrator): the end of its last step, which
        the next step's first kernel would otherwise have made (``end_open_step``), and no step open any more."""
        end_open_step(n, first_bad, ctrl, ctrlf)
        ctrl[CTRL_OPENED] = 0

    ns = SimpleNamespace(step_begin=step_begin, batch_end=batch_end,
                         leapfrog_begin=leapfrog_begin,
                         gather=gather, body_sums=body_sums, body_assign=body_assign,
                         body_place=body_place, stress_predict=stress_predict, stress_correct=stress_correct,
                         stress_rate=stress_rate,
                         svec=svec, sgrad=sgrad, init_energy=init_energy, eos_update=eos_update, contact=contact, gradient=gradient, moments=moments_pass, mat33=mat33,
                         heun_predict=heun_predict, heun_correct=heun_correct, leapfrog_open=leapfrog_open,
                         leapfrog_close=leapfrog_close,
                         find_nonfinite=find_nonfinite, module=module,
                         arrangement_k=arrangement_k if local_k else None)
    _CACHE[features.key] = ns
    return ns
