"""Measuring the scheme viscosity (method.md §6): Stokes' first problem, fitted erf profiles.

``measure_viscosity`` runs the ``shear_layer`` scene, takes profile snapshots U_y(x) at several times and
fits each side's diffusion length delta_k (one material: the box's exact periodic profile, an image sum;
two: U = U_c + (U_side - U_c) erf(|x| / delta) near the interface), then a line delta_k^2 = 4 nu (t_k + t0)
gives the effective kinematic viscosity nu with its standard error and the time offset t0. eta_eff = rho0 nu;
with the physical viscosity switched off it *is* eta_num.

What the calibration found (docs/verification.md, viscous section):
- CSPH's eta_num is M6's dissipation -Z/2 (U_j^R - U_i^R) summed over the lattice, a constant viscosity
  k Z D with k independent of the layer's width (``lattice_prediction`` gives it to 0.1 %);
- the discrete viscous operator (viscosity.py) turns eta into g eta, g = 0.966 on the square lattice at
  alpha = 0.6 (its isotropic-moment derivation is 3 % off there), so the correction must be fed eta_num / g:
  ``lookup_k`` returns k_correction = k / g;
- MUSCL's eta_num falls with the layer's resolution delta / D (higher order where the limiter is idle):
  the table holds k(delta / D), and ``lookup_k(..., layer_resolution=)`` reads it off.

``sweep`` measures all of that over particle sizes D, alphas, impedances Z = rho c (real and made-up
materials) and layer resolutions, ``write_table`` stores it in ``assets/scheme_viscosity.json``;
``self_calibrate`` does the same for one run's material, D, scheme and resolution.
"""

import datetime
import functools
import json
import time
from dataclasses import replace

import numpy as np

from . import __version__, scenes
from .config import SolverConfig
from .materials import ASSETS
from .simulation import Simulation

TABLE = ASSETS / "scheme_viscosity.json"


def _fit_profile(x, vy, u0, two_sided: bool):
    """Least-squares (u_c, delta_left, delta_right) of U = u_c + (±U0 - u_c) erf(|x| / delta)."""
    from scipy.optimize import least_squares
    from scipy.special import erf

    left = x < 0

    def model(par):
        uc, dl, dr = par
        return np.where(left, uc + (-u0 - uc) * erf(-x / dl), uc + (u0 - uc) * erf(x / dr))

    scale = np.abs(x).max() / 4
    start = np.array([0.0, scale, scale])
    if two_sided:
        res = least_squares(lambda q: model(q) - vy, start, bounds=([-abs(u0), 1e-30, 1e-30], [abs(u0), np.inf, np.inf]),
                            x_scale=[abs(u0), scale, scale])
        return res.x
    res = least_squares(lambda q: model([0.0, q[0], q[0]]) - vy, start[1:2], bounds=([1e-30], [np.inf]), x_scale=[scale])
    return np.array([0.0, res.x[0], res.x[0]])


def _fit_periodic(x, vy, u0, L, guess):
    """Least-squares diffusion length delta of the periodic one-material profile (shear_layer.periodic_erf)
    over the whole box."""
    from scipy.optimize import least_squares

    from .scenes.shear_layer import periodic_erf

    res = least_squares(lambda q: periodic_erf(x, q[0], L, u0) - vy, [guess], bounds=([1e-30], [np.inf]),
                        x_scale=[guess])
    return float(res.x[0])


def snapshot_times(t_end: float, snapshots: int = 5) -> list:
    """The default fit times t_end (0.2 + 0.8 k / n), k = 1..n."""
    return [t_end * (0.2 + 0.8 * k / snapshots) for k in range(1, snapshots + 1)]


def measure_viscosity(params, config: SolverConfig | None = None, device="cpu", snapshots: int = 5, times=None,
                      keep_profiles: bool = False) -> dict:
    """Fit eta_eff on each side of a ``shear_layer`` run (see module docstring). Returns a dict with
    eta_eff, eta_err (one standard error), t0 [s], eta_phys per side, the snapshot times, diffusion
    lengths and fitted interface velocities u_c (0 for one material), the smallest box-to-layer ratio
    L / delta, and run facts (steps, wall_s); with ``keep_profiles`` also the (x, v_y) of every snapshot.

    One material: each snapshot is fitted with the box's exact periodic profile (image sum) over the whole
    box. Two materials (no closed-form periodic solution): a two-sided erf over the half of each side nearest
    the interface, valid while each layer stays far from the mirror interface (side length / delta >~ 6;
    ``side_over_delta`` per side).
    """
    entry = scenes.get("shear_layer")
    config = config or SolverConfig()
    sim = Simulation(entry.build(params), config, device=device)
    left, right = params.materials()
    two_sided = left.name != right.name or left.eta != right.eta
    from .scenes.shear_layer import central_mask, wrap_x

    L = params.nx * params.D
    times_req = list(times) if times is not None else snapshot_times(params.t_end, snapshots)
    times_out, deltas, profiles, u_c = [], [], [], []
    guess = max(params.delta0, 2.0 * params.D)
    start = time.perf_counter()
    for t_k in times_req:
        sim.run(t_end=t_k)
        x, vy = wrap_x(sim.field("x")[:, 0], params), sim.field("vy")
        if two_sided:
            keep = central_mask(x, params)
            fit = _fit_profile(x[keep], vy[keep], params.U0, True)
            u_c.append(float(fit[0]))
            deltas.append(fit[1:])
        else:
            guess = _fit_periodic(x, vy, params.U0, L, guess)
            u_c.append(0.0)
            deltas.append([guess, guess])
        times_out.append(sim.t)
        if keep_profiles:
            profiles.append((sim.t, x.copy(), vy.copy()))
    wall = time.perf_counter() - start
    t, d2 = np.array(times_out), np.array(deltas) ** 2
    out = {"scheme": config.scheme, "kernel": config.kernel, "alpha": config.alpha, "zeta": config.zeta,
           "moment_correction": config.moment_correction, "D": params.D, "steps": sim.step_count, "wall_s": wall,
           "device": str(sim.device), "n_particles": sim.n_particles, "fit": "two-sided erf, central half of each side" if two_sided
           else "periodic image sum, whole box", "times": t.tolist(), "u_c": u_c, "k_num": sim.solver.k_num,
           "L_over_delta": float(L / np.sqrt(d2.max())), "sides": {}}
    if keep_profiles:
        out["profiles"] = profiles
    lo, hi = params.x_range
    for s, (name, mat) in enumerate((("left", left), ("right", right))):
        A = np.stack([t, np.ones_like(t)], axis=1)
        coef, *_ = np.linalg.lstsq(A, d2[:, s], rcond=None)
        dof = max(len(t) - 2, 1)
        sigma2 = float(np.sum((A @ coef - d2[:, s]) ** 2)) / dof
        cov = sigma2 * np.linalg.inv(A.T @ A)
        nu, nu_err = coef[0] / 4.0, np.sqrt(cov[0, 0]) / 4.0
        out["sides"][name] = {"material": mat.name, "eta_phys": mat.eta, "eta_eff": float(nu * mat.rho0),
                              "eta_err": float(nu_err * mat.rho0), "t0": float(coef[1] / coef[0]),
                              "Z": mat.rho0 * mat.c0, "delta": np.sqrt(d2[:, s]).tolist(),
                              "side_over_delta": float((-lo if s == 0 else hi) / np.sqrt(d2[:, s].max()))}
    return out


def eta_num(result: dict, side: str = "left") -> tuple:
    """(eta_num, error) = eta_eff - eta_phys of a zeta = 0 measurement."""
    s = result["sides"][side]
    return s["eta_eff"] - s["eta_phys"], s["eta_err"]


def column_profile(x, vy, D):
    """Mean v_y per lattice column (x binned at spacing D): (x_c, u_c), sorted in x."""
    key = np.round(np.asarray(x) / D).astype(np.int64)
    cols, inv = np.unique(key, return_inverse=True)
    u = np.bincount(inv, weights=vy) / np.bincount(inv)
    xc = np.bincount(inv, weights=x) / np.bincount(inv)
    order = np.argsort(xc)
    return xc[order], u[order]


def similarity_errors(profiles, params, t_ref: float, width: float = 2.0) -> dict:
    """Self-similarity of Stokes' layer (method.md §6): each snapshot (t, x, v_y) mapped to xi = x sqrt(t_ref / t).

    mutual: the largest mean |U(xi, t_a) - U(xi, t_b)| / U0 over snapshot pairs; physical: the largest mean
    |U(xi, t) - U_exact(xi, t_ref)| / U0, U_exact the similarity profile with the physical viscosities
    (one erf per side about U_c). Both over the columns within ``width`` physical diffusion lengths
    sqrt(4 nu t_ref) of the interface on each side (the box must keep its mirror layer farther away)."""
    from .scenes.shear_layer import exact_profile

    left, right = params.materials()
    nu = (left.eta / left.rho0, right.eta / right.rho0)
    d_ref = [np.sqrt(4.0 * n * t_ref) for n in nu]
    grid = np.concatenate([np.linspace(-width * d_ref[0], 0.0, 41)[:-1], np.linspace(0.0, width * d_ref[1], 41)[1:]])
    exact = exact_profile(grid, t_ref, params, nu_left=nu[0], nu_right=nu[1])
    curves = []
    for t, x, vy in profiles:
        xc, uc = column_profile(x, vy, params.D)
        curves.append(np.interp(grid, xc * np.sqrt(t_ref / t), uc))
    u0 = abs(params.U0)
    mutual = max((float(np.mean(np.abs(a - b))) / u0 for i, a in enumerate(curves) for b in curves[i + 1:]),
                 default=0.0)
    physical = max(float(np.mean(np.abs(c - exact))) / u0 for c in curves)
    return {"mutual": mutual, "physical": physical, "t_ref": t_ref, "width": width}


def _dshape_np(kernel: str, q):
    """f'(q) of sph_kernel's 2D/3D shapes in numpy (support q < 2)."""
    q = np.asarray(q, dtype=float)
    if kernel == "cubic":
        t = np.clip(2.0 - q, 0.0, None)
        return np.where(q < 1.0, -3.0 * q + 2.25 * q * q, -0.75 * t * t)
    if kernel == "wendland":
        t = np.clip(1.0 - 0.5 * q, 0.0, None)
        return -5.0 * q * t**3
    raise ValueError(f"kernel must be 'cubic' or 'wendland', got {kernel!r}")


def lattice_prediction(alpha: float, kernel: str = "cubic", form: str = "consistent", kD: float = 0.0,
                       angle: float = 0.0, dim: int = 2) -> dict:
    """Linear theory of the shear layer on the square (dim 3: simple cubic) lattice: what the calibration
    should measure.

    A shear mode U_y = exp(i k x) decays at rate k^2 eta(k) / rho. Summing the pair terms of the contact pass
    (pair weight w_j = V_j G_j divided by the kernel moment ell = sum_j w_j r_j / dim, as the moment correction
    does) over the lattice neighbours j at x_j, r_j < 4 alpha D:
      Riemann dissipation of M6 (P* has -Z/2 (U_j^R - U_i^R)):
          eta_R(k) = Z sum_j w_j e_y^2 (1 - cos k x_j) / k^2          -> k_R = eta_R / (Z D)
      viscous pair (eta / r)(a dU + b (dU.e) e) (viscosity.py):
          eta_V(k) = eta 2 sum_j (w_j / r_j)(a + b e_y^2)(1 - cos k x_j) / k^2 -> gain g = eta_V / eta
    kD = 0 gives the long-wave limit; ``angle`` [deg] turns the 2D lattice against the shear (45: the
    'diagonal' arrangement of the shear_layer scene). Returns {"k": k_R, "gain": g, "k_correction": k_R / g,
    "neighbours": n}.
    """
    from .sph_kernel import _SIGMA
    from .viscosity import viscous_coefficients

    if dim not in (2, 3) or (dim == 3 and angle != 0.0):
        raise ValueError(f"lattice_prediction: dim must be 2 or 3 (angle only in 2D), got dim={dim!r}, angle={angle!r}")
    a, b = viscous_coefficients(form, dim)
    pts, r, w = _lattice_neighbours(alpha, kernel, dim)
    th = np.deg2rad(angle)
    x = np.cos(th) * pts[:, 0] - np.sin(th) * pts[:, 1]
    y = np.sin(th) * pts[:, 0] + np.cos(th) * pts[:, 1]
    ey2 = (y / r) ** 2
    c = 0.5 * (x * x) if kD == 0.0 else (1.0 - np.cos(kD * x)) / kD**2
    k_r = float(np.sum(w * ey2 * c))
    gain = float(2.0 * np.sum(w / r * (a + b * ey2) * c))
    return {"k": k_r, "gain": gain, "k_correction": k_r / gain, "neighbours": int(len(r))}


def _lattice_neighbours(alpha: float, kernel: str, dim: int) -> tuple:
    """(offsets (n, dim), distances, pair weights w_j = V_j G_j / ell) of one particle's neighbours on the square
    (simple cubic) lattice of spacing D = 1, h = 2 alpha D, the weights divided by the kernel moment as the moment
    correction does."""
    from .sph_kernel import _SIGMA

    D, h = 1.0, 2.0 * alpha
    n = int(np.ceil(2 * h)) + 1
    idx = np.meshgrid(*(np.arange(-n, n + 1),) * dim, indexing="ij")
    pts = np.stack([q.ravel() * D for q in idx], axis=1).astype(np.float64)
    r = np.linalg.norm(pts, axis=1)
    sel = (r > 0) & (r < 2 * h)
    pts, r = pts[sel], r[sel]
    w = D**dim * (-_SIGMA[kernel][dim - 1] * _dshape_np(kernel, r / h) / h) / h**dim
    return pts, r, w / (np.sum(w * r) / dim)


@functools.lru_cache(maxsize=None)
def reconstruction_gain(limiter: str = "minmod", alpha: float = 0.6, kernel: str = "cubic", dim: int = 2,
                        floor: float = 0.0, layer_resolution: float = 32.0) -> float:
    """How much more the per-pair correction of ``SolverConfig(muscl_k='reconstruction')`` removes than MUSCL's M6
    dissipates, in a smooth shear layer on the lattice: the rule's gain. No run divides by it (a constant does not
    hold at a slope kink such as a viscosity jump); it is why muscl_k='arrangement' weighs each pair by its kept
    fraction in the particle's own sums instead (docs/verification.md).

    An erf layer U_y = erf(x / delta), delta = ``layer_resolution`` D, on the square (dim 3: simple cubic) lattice;
    each pair's velocity states from M15's L^-1-normalised gradient and M16 with ``limiter`` (and the floor,
    ``SolverConfig.muscl_floor``), its kept fraction phi_ij as ``passes.kept_fraction`` takes it (without its
    regularisation, which only acts on jumps below passes.KEPT_JUMP_FLOOR of the largest: the layer's far tails, whose
    share of both sums is negligible). M6 dissipates Z/2 phi_ij (dv . e) e per pair; the rule removes the viscous pair
    of M18 with eta_num = k phi_ij Z D, k the lattice's CSPH k (``lattice_prediction``). For CSPH (phi = 1) the two
    agree in the long-wave limit; MUSCL's phi grows with the pair's offset along the shear (minmod keeps
    ~ |x| D U'' / U'), which M6 (oblique pairs only, weight e_y^2) and the viscous pair (every pair, a + b e_y^2)
    weigh differently, so the rule removes a lattice constant more: the ratio of the energy the two take out of the
    layer (sum_i v_i . a_i), 1.059 for minmod at alpha 0.6 in 2D (1.035 at delta = 2 D, 1.048 at 3.2 D). The same
    for the consistent and the normalised pair (both sides scale with the pair). dim 1 has no shear: 1."""
    from scipy.special import erf

    from .reconstruct import reconstruct_host
    from .viscosity import viscous_coefficients

    if dim == 1:
        return 1.0
    a, b = viscous_coefficients("consistent", dim)
    k = lattice_prediction(alpha, kernel, "consistent", dim=dim)["k_correction"]
    pts, r, w = _lattice_neighbours(alpha, kernel, dim)
    ox, ey2 = pts[:, 0], (pts[:, 1] / r) ** 2
    n = int(16 * layer_resolution)  # +-8 delta: the layer's ends are flat
    v = erf((np.arange(n) - 0.5 * n + 0.5) / layer_resolution)
    nb = np.clip(np.arange(n)[:, None] + np.rint(ox).astype(int)[None, :], 0, n - 1)
    dv = v[nb] - v[:, None]
    g = np.sum((w / r) * dv * ox, axis=1) / np.sum((w / r) * ox * ox)
    v_l, v_r = reconstruct_host(limiter, np.broadcast_to(v[:, None], dv.shape), v[nb], g[:, None] * ox, g[nb] * ox)
    moving = dv != 0.0
    phi = np.ones_like(dv)
    phi[moving] = np.clip((v_r - v_l)[moving] / dv[moving], 0.0, 1.0)
    phi = 1.0 - (1.0 - floor) * (1.0 - phi)
    dissipated = np.sum(w * 0.5 * phi * dv * ey2, axis=1)
    removed = np.sum(w * k * phi / r * (a + b * ey2) * dv, axis=1)
    return float(np.sum(removed * v) / np.sum(dissipated * v))


RESOLUTIONS = (2.0, 4.0, 8.0, 16.0)  # layer resolutions r = delta / D of the k(r) curves
# the table's k_correction = k / g is defined through the consistent pair (gain g); lookup_k rescales it for others
TABLE_VISCOUS_FORM = "consistent"
REF_RESOLUTION = 8.0                 # the headline k is measured at delta = 8 D


def _k_prior(scheme: str, alpha: float, r: float) -> float:
    """A rough k (only to size a measurement window)."""
    if scheme == "csph":
        return 0.15 * (alpha / 0.6) ** 1.4
    return 0.005 * (REF_RESOLUTION / r) ** 1.2 * (alpha / 0.6)


def layer_run(material: str, D: float, r: float, scheme: str = "csph", alpha: float = 0.6, kernel: str = "cubic",
              eta: float = 0.0, c0_scale: float = 1.0, device="cpu", growth: float = 0.5, max_steps: int = 3000,
              config: SolverConfig | None = None, arrangement: str = "square", jitter: float = 0.0,
              seed: int = 0, dim: int = 2) -> dict:
    """eta_eff of a layer at resolution r = delta / D: smooth periodic start of diffusion length delta0 = r D
    (``shear_layer.delta0``), box L = 7 delta0, until delta^2 has grown by ~``growth`` (capped at ``max_steps``
    acoustic steps 0.3 D / c), fitted with the periodic profile. eta: the physical viscosity [Pa s] (0: off;
    -1: the material's). arrangement, jitter, seed: the particle arrangement (``shear_layer.positions``); dim 3:
    the simple cubic lattice (as many rows in z as in y)."""
    ny = max(8, int(np.ceil(12 * alpha)) + 1)  # the periodic y axis holds 3 kernel supports 3 x 4 alpha D
    nx = max(16, 2 * int(np.ceil(3.5 * r)))
    p = scenes.get("shear_layer").params(material_left=material, material_right=material, D=D, nx=nx, ny=ny,
                                        eta_left=eta, eta_right=eta, delta0=r * D, c0_scale=c0_scale,
                                        arrangement=arrangement, jitter=jitter, seed=seed, dim=dim, nz=ny)
    mat = p.materials()[0]
    z = mat.rho0 * mat.c0
    eta_prior = 0.97 * mat.eta + _k_prior(scheme, alpha, r) * z * D
    t_end = min(growth * (r * D) ** 2 * mat.rho0 / (4.0 * eta_prior), max_steps * 0.3 * D / mat.c0)
    cfg = config or SolverConfig(scheme=scheme, kernel=kernel, alpha=alpha, viscous_form=TABLE_VISCOUS_FORM)
    res = measure_viscosity(replace(p, t_end=t_end), cfg, device)
    side = res["sides"]["left"]
    return {"scheme": cfg.scheme, "kernel": cfg.kernel, "alpha": cfg.alpha, "material": material, "c0_scale": c0_scale,
            "D": D, "r": r, "Z": z, "eta_phys": mat.eta, "eta_eff": side["eta_eff"], "eta_err": side["eta_err"],
            "delta_end_over_D": side["delta"][-1] / D, "t_end": t_end, "wall_s": res["wall_s"], "steps": res["steps"],
            "n_particles": res["n_particles"], "device": res["device"], "arrangement": arrangement, "jitter": jitter,
            "seed": seed, "dim": dim}


def step_run(material: str, D: float, scheme: str, alpha: float = 0.6, kernel: str = "cubic", r_end: float = 8.0,
             device="cpu", dim: int = 2) -> dict:
    """The talk's protocol: eta_num from a step start (physical viscosity off), run until the layer is ~r_end D
    wide; for MUSCL the result averages a scale-dependent eta_num over the layer's history."""
    ny = max(8, int(np.ceil(12 * alpha)) + 1)
    nx = max(16, 2 * int(np.ceil(3.5 * r_end)))
    p = scenes.get("shear_layer").params(material_left=material, material_right=material, D=D, nx=nx, ny=ny,
                                        eta_left=0.0, eta_right=0.0, dim=dim, nz=ny)
    mat = p.materials()[0]
    z = mat.rho0 * mat.c0
    k0 = _k_prior(scheme, alpha, r_end / 2)
    t_end = (r_end * D) ** 2 * mat.rho0 / (4.0 * k0 * z * D)
    res = measure_viscosity(replace(p, t_end=t_end), SolverConfig(scheme=scheme, kernel=kernel, alpha=alpha,
                                                                  viscous_form=TABLE_VISCOUS_FORM), device)
    side = res["sides"]["left"]
    return {"scheme": scheme, "kernel": kernel, "alpha": alpha, "material": material, "c0_scale": 1.0, "D": D,
            "r": "step", "Z": z, "eta_phys": 0.0, "eta_eff": side["eta_eff"], "eta_err": side["eta_err"],
            "delta_end_over_D": side["delta"][-1] / D, "t_end": t_end, "wall_s": res["wall_s"], "steps": res["steps"],
            "n_particles": res["n_particles"], "device": res["device"], "dim": dim}


def _fit_k(rows) -> tuple:
    """k of eta_num = k Z D through the origin, its standard error, and the largest relative deviation."""
    zd = np.array([r["Z"] * r["D"] for r in rows])
    en = np.array([r["eta_eff"] - r["eta_phys"] for r in rows])
    k = float(np.sum(zd * en) / np.sum(zd * zd))
    resid = en - k * zd
    k_err = float(np.sqrt(np.sum(resid**2) / max(len(rows) - 1, 1) / np.sum(zd * zd)))
    return k, k_err, float(np.max(np.abs(resid / (k * zd))))


def sweep(schemes=("csph", "muscl"), kernel="cubic", alphas=(0.6, 0.8), sizes=(2e-9, 4e-9, 8e-9),
          materials=(("lead_liquid", 1.0), ("water", 1.0), ("glycerin", 1.0), ("lead_liquid", 4.0)),
          resolutions=RESOLUTIONS, ref_material="lead_liquid", ref_D=4e-9, device="cpu", log=print, dim=2) -> dict:
    """Scheme-viscosity calibration (method.md §6), per (scheme, alpha), on the 2D square or (dim 3) the simple
    cubic lattice:

    - eta_num = k Z D at the reference layer resolution r = 8 over materials (c0_scale: made-up materials of
      scaled sound speed) x sizes, physical viscosity off: the fitted k and how linear eta_num is in Z D;
    - the k(r) curve on ``ref_material`` at ``ref_D``, with the physical viscosity off and on
      (k_viscous = (eta_eff - g eta_phys) / (Z D));
    - the gain g = d eta_eff / d eta_phys of the discrete viscous operator (CSPH, linear: from the viscous and
      inviscid runs at r = 8), which the correction needs: the operator turns eta into g eta, so it must be
      fed eta_num / g to remove eta_num: k_correction = k / g;
    - the talk's step-start protocol on the reference case.
    """
    if "muscl" in schemes and "csph" not in schemes:
        raise ValueError(f"sweep: schemes {schemes!r}: MUSCL's fit needs CSPH's viscous-operator gain; add 'csph'")
    rows = []

    def add(row, kind):
        row["kind"] = kind
        rows.append(row)
        en = row["eta_eff"] - row["eta_phys"]
        log(f"{row['scheme']:5s} alpha={row['alpha']} {kind:10s} {row['material']:12s} x{row['c0_scale']:g} "
            f"D={row['D']:.1e} r={row['r']} eta_phys={row['eta_phys']:.3g} eta_eff={row['eta_eff']:.5g} "
            f"± {row['eta_err']:.1g} k={en / (row['Z'] * row['D']):.5f} delta_end/D={row['delta_end_over_D']:.1f} "
            f"({row['steps']} steps, {row['wall_s']:.1f} s)")

    for scheme in schemes:
        for alpha in alphas:
            for mat, scale in materials:
                for D in sizes:
                    add(layer_run(mat, D, REF_RESOLUTION, scheme, alpha, kernel, 0.0, scale, device, dim=dim), "Z-D")
            for r in resolutions:
                for eta in (0.0, -1.0):
                    add(layer_run(ref_material, ref_D, r, scheme, alpha, kernel, eta, 1.0, device, dim=dim),
                        "inviscid" if eta == 0.0 else "viscous")
            add(step_run(ref_material, ref_D, scheme, alpha, kernel, device=device, dim=dim), "step")
    fits = []
    for alpha in alphas:
        # the viscous operator's gain, from CSPH (linear, so the inviscid run's eta_num subtracts exactly)
        sel = {kind: [r for r in rows if r["scheme"] == "csph" and r["alpha"] == alpha and r["kind"] == kind
                      and r["r"] == REF_RESOLUTION] for kind in ("viscous", "inviscid")}
        gain = ((sel["viscous"][0]["eta_eff"] - sel["inviscid"][0]["eta_eff"]) / sel["viscous"][0]["eta_phys"]
                if sel["viscous"] and sel["inviscid"] else 1.0)
        for scheme in schemes:
            mine = [r for r in rows if r["scheme"] == scheme and r["alpha"] == alpha]
            k, k_err, dev = _fit_k([r for r in mine if r["kind"] == "Z-D"])
            curve = {"r": list(resolutions), "k_inviscid": [], "k_viscous": []}
            for res in resolutions:
                for kind, key in (("inviscid", "k_inviscid"), ("viscous", "k_viscous")):
                    rr = [r for r in mine if r["kind"] == kind and r["r"] == res][0]
                    curve[key].append((rr["eta_eff"] - gain * rr["eta_phys"]) / (rr["Z"] * rr["D"]))
            step = [r for r in mine if r["kind"] == "step"]
            k_step = step[0]["eta_eff"] / (step[0]["Z"] * step[0]["D"]) if step else None
            # CSPH's eta_num does not depend on the layer (a linear, second-order operator): k / g. MUSCL's
            # falls with the layer's resolution: the viscous curve at the reference resolution, divided by g
            k_ref = k if scheme == "csph" else float(np.interp(REF_RESOLUTION, curve["r"], curve["k_viscous"]))
            fits.append({"scheme": scheme, "kernel": kernel, "alpha": alpha, "dim": dim, "moment_correction": True,
                         "viscous_form": "consistent", "k": k, "k_err": k_err, "k_max_rel_dev": dev,
                         "n_runs": sum(r["kind"] == "Z-D" for r in mine), "r_ref": REF_RESOLUTION, "gain": gain,
                         "k_correction": k_ref / gain, "k_step": k_step, "k_by_resolution": curve})
            log(f"fit {scheme} alpha={alpha}: k = {k:.5f} ± {k_err:.5f} (max dev {dev:.2%}), gain {gain:.4f}, "
                f"k_correction {k_ref / gain:.5f}, step protocol k {k_step}; k(r) inviscid "
                f"{['%.4g' % v for v in curve['k_inviscid']]}, viscous {['%.4g' % v for v in curve['k_viscous']]}")
    return {"rows": rows, "fits": fits}


def _entry_key(e: dict) -> tuple:
    return e["scheme"], e["kernel"], e["alpha"], e.get("dim", 2), e["moment_correction"]


def write_table(result: dict, path=TABLE) -> None:
    """Store the fitted k values with how they were made. Entries of the table for other (scheme, kernel,
    alpha, dim, moment correction) are kept, with their runs: a 3D sweep adds to the 2D table."""
    new = {_entry_key(e) for e in result["fits"]}
    old = json.loads(path.read_text()) if path.exists() else {"entries": [], "runs": []}
    kept = [e for e in old["entries"] if _entry_key(e) not in new]
    redone = {k[:4] for k in new}  # runs are recorded per (scheme, kernel, alpha, dim)
    runs = [r for r in old["runs"] if (r["scheme"], r["kernel"], r["alpha"], r.get("dim", 2)) not in redone]
    data = {"about": "Scheme viscosity eta_num = k Z D (Z = rho c, D particle size) from Stokes' first problem "
                     "(warp_csph.calibration.sweep; shear_layer scene, 2D square lattice (dim 2) or simple cubic "
                     "lattice (dim 3), periodic box, each snapshot "
                     "fitted with the box's exact periodic profile, delta^2 = 4 nu (t + t0) line fit over 5 snapshots). "
                     "k: physical viscosity off, layer resolution delta = r_ref D (smooth start), fitted over "
                     "materials x sizes. gain: d eta_eff / d eta_phys of the discrete viscous operator. "
                     "k_correction = k / gain (CSPH) or k_viscous(r_ref) / gain (MUSCL): the k the correction "
                     "(M18) uses. k_by_resolution: k at layer resolutions r = delta / D, physical viscosity off "
                     "(k_inviscid) and on (k_viscous = (eta_eff - gain eta_phys) / (Z D)). k_step: the step-start "
                     "protocol (layer grown to ~8 D). 'made' and 'device' per entry where given.",
            "made": datetime.date.today().isoformat(), "version": __version__, "device": result["rows"][0]["device"],
            "entries": kept + [dict(e, made=datetime.date.today().isoformat(), device=result["rows"][0]["device"])
                               for e in result["fits"]],
            "runs": runs + result["rows"]}
    path.write_text(json.dumps(data, indent=1))


def table_entry(scheme: str, kernel: str, alpha: float, dim: int, moment_correction: bool, path=TABLE) -> tuple:
    """The two table entries bracketing alpha (the same entry twice at or beyond the ends) and the weight."""
    if not path.exists():
        raise ValueError(f"no scheme-viscosity table at {path}: run 'warp-csph calibrate --sweep --write-table' "
                         f"or give SolverConfig(eta_num_k=...)")
    entries = [e for e in json.loads(path.read_text())["entries"]
               if e["scheme"] == scheme and e["kernel"] == kernel and e["moment_correction"] == moment_correction]
    # k measured in this dimension if the table has it, else (documented) the 2D measurement
    same_dim = [e for e in entries if e.get("dim") == dim]
    entries = same_dim or entries
    if not entries:
        raise ValueError(f"scheme-viscosity table {path} has no entry for scheme={scheme!r}, kernel={kernel!r}, "
                         f"moment_correction={moment_correction}; give SolverConfig(eta_num_k=...)")
    entries.sort(key=lambda e: e["alpha"])
    if alpha <= entries[0]["alpha"]:
        return entries[0], entries[0], 0.0
    if alpha >= entries[-1]["alpha"]:
        return entries[-1], entries[-1], 0.0
    for lo, hi in zip(entries, entries[1:]):
        if lo["alpha"] <= alpha <= hi["alpha"]:
            return lo, hi, (alpha - lo["alpha"]) / (hi["alpha"] - lo["alpha"])
    raise AssertionError("unreachable")


def _entry_k_correction(e: dict, layer_resolution) -> float:
    if layer_resolution is None or e["scheme"] == "csph" or "k_by_resolution" not in e:
        return e.get("k_correction", e["k"])
    curve = e["k_by_resolution"]
    r, k = np.log(curve["r"]), np.log(np.maximum(curve["k_viscous"], 1e-12))
    return float(np.exp(np.interp(np.log(layer_resolution), r, k))) / e.get("gain", 1.0)


@functools.lru_cache(maxsize=None)  # a solver start asks for it up to four times (the pair and each table k)
def viscous_gain(alpha: float, kernel: str, viscous_form: str, dim: int) -> float:
    """What viscous_form 'normalised' divides the consistent viscous pair by: its long-wave gain on the particle
    lattice (``lattice_prediction``: 0.9672 on the square, 0.9784 on the cubic lattice at alpha 0.6); 1 for
    every other form and in 1D (no shear)."""
    if viscous_form != "normalised" or dim == 1:
        return 1.0
    return lattice_prediction(alpha, kernel, "consistent", dim=dim)["gain"]


def lookup_k(scheme: str, kernel: str, alpha: float, dim: int, moment_correction: bool, path=TABLE,
             layer_resolution: float | None = None, viscous_form: str = SolverConfig.viscous_form) -> float:
    """k the correction (M18) uses for a configuration: the table's k_correction (eta_num's k divided by the
    viscous operator's gain), linear in alpha between tabulated values (clamped at the ends); entries of the
    same ``dim`` are preferred, else the table's (2D) values are used. With ``layer_resolution`` (delta / D of
    the layer being corrected) MUSCL's k is read off its measured k(r) curve (log-log, clamped at the ends);
    CSPH's does not depend on it. The table was measured through the consistent pair; for viscous_form
    'normalised' (that pair divided by its gain g, ``viscous_gain``) the k returned is g times the table's."""
    lo, hi, w = table_entry(scheme, kernel, alpha, dim, moment_correction, path)
    k = (1.0 - w) * _entry_k_correction(lo, layer_resolution) + w * _entry_k_correction(hi, layer_resolution)
    return k * viscous_gain(alpha, kernel, viscous_form, dim)


def eta_num_coefficient(scheme: str, kernel: str, alpha: float, dim: int = 2, moment_correction: bool = True,
                        path=TABLE) -> float:
    """The measured k of eta_num = k Z D (layer resolution r_ref, physical viscosity off), linear in alpha."""
    lo, hi, w = table_entry(scheme, kernel, alpha, dim, moment_correction, path)
    return (1.0 - w) * lo["k"] + w * hi["k"]


def self_calibrate(material: str, D: float, r: float, scheme: str = "csph", alpha: float = 0.6, kernel: str = "cubic",
                   device="cpu", dim: int = 2, viscous_form: str = SolverConfig.viscous_form) -> dict:
    """Per-run calibration: k of the correction for exactly this material, D, scheme, alpha and kernel at the
    layer resolution r = delta / D the run will have. Three short smooth-start runs (``layer_run``, the consistent
    pair): CSPH with the physical viscosity off and on gives the viscous operator's gain g (CSPH is linear, so the
    difference is the viscous operator alone); the scheme with the viscosity on gives eta_num = eta_eff - g eta_phys.
    Returns {"k": eta_num / (Z D), "gain": g, "k_correction": k / g times viscous_gain for ``viscous_form`` (the
    pair the run will use), "runs": [...]}; give k_correction as SolverConfig(eta_num_k=...). dim 3: on the
    simple cubic lattice."""
    inv = layer_run(material, D, r, "csph", alpha, kernel, 0.0, device=device, dim=dim)
    vis = layer_run(material, D, r, "csph", alpha, kernel, -1.0, device=device, dim=dim)
    if vis["eta_phys"] <= 0.0:
        raise ValueError(f"self_calibrate needs a viscous material, {material!r} has eta = 0")
    gain = (vis["eta_eff"] - inv["eta_eff"]) / vis["eta_phys"]
    own = vis if scheme == "csph" else layer_run(material, D, r, scheme, alpha, kernel, -1.0, device=device, dim=dim)
    k = (own["eta_eff"] - gain * own["eta_phys"]) / (own["Z"] * D)
    return {"material": material, "D": D, "r": r, "scheme": scheme, "alpha": alpha, "kernel": kernel, "k": k,
            "gain": gain, "k_correction": k / gain * viscous_gain(alpha, kernel, viscous_form, dim),
            "runs": [inv, vis] + ([] if scheme == "csph" else [own])}


def add_cli(sub) -> None:
    """The ``calibrate`` subcommand."""
    ap = sub.add_parser("calibrate", help="measure the scheme viscosity on Stokes' first problem")
    ap.add_argument("--material", default="lead_liquid")
    ap.add_argument("--D", type=float, default=4e-9, help="particle size [m]")
    ap.add_argument("--nx", type=int, default=100)
    ap.add_argument("--t-end", type=float, default=2e-9)
    ap.add_argument("--eta-phys", type=float, default=-1.0, help="override the physical viscosity [Pa s] (0: off)")
    ap.add_argument("--scheme", default="csph", choices=("csph", "muscl"))
    ap.add_argument("--kernel", default="cubic", choices=("cubic", "wendland"))
    ap.add_argument("--alpha", type=float, default=0.6)
    ap.add_argument("--zeta", type=float, default=0.0)
    ap.add_argument("--eta-num-k", type=float, default=None, help="k of eta_num = k Z D (default: the table)")
    ap.add_argument("--device", default="cpu")
    ap.add_argument("--resolution", type=float, default=None,
                    help="layer resolution r = delta / D: start from the smooth layer delta = r D and measure there "
                         "(default: the step start, run to --t-end)")
    ap.add_argument("--self", dest="self_cal", action="store_true",
                    help="per-run calibration at --resolution: the viscous operator's gain and this scheme's eta_num "
                         "for --material, --D, --alpha; prints the k to give as SolverConfig(eta_num_k=...)")
    ap.add_argument("--sweep", action="store_true", help="sweep D, alpha and Z and fit k per (scheme, alpha)")
    ap.add_argument("--dim", type=int, default=2, choices=(2, 3),
                    help="the shear layer's lattice: 2 square, 3 simple cubic (with --sweep a reduced sweep: "
                         "D = 4 nm, lead and water, r = 2, 4, 8)")
    ap.add_argument("--alphas", type=float, nargs="+", default=(0.6, 0.8), help="with --sweep")
    ap.add_argument("--schemes", nargs="+", default=("csph", "muscl"), choices=("csph", "muscl"),
                    help="with --sweep (MUSCL's fit needs CSPH's gain at the same alpha: keep csph)")
    ap.add_argument("--write-table", action="store_true", help="with --sweep: write assets/scheme_viscosity.json")
    ap.add_argument("--json", action="store_true")
    ap.set_defaults(func=_cmd)


def _report(line: str | None, record, as_json: bool) -> int:
    """Print the one-line summary (if any), then the full record as JSON when asked."""
    if line:
        print(line)
    if as_json:
        print(json.dumps(record))
    return 0


def _cmd(args) -> int:
    if args.sweep:
        reduced = {} if args.dim == 2 else {"sizes": (4e-9,), "materials": (("lead_liquid", 1.0), ("water", 1.0)),
                                            "resolutions": (2.0, 4.0, 8.0)}
        result = sweep(schemes=tuple(args.schemes), kernel=args.kernel, alphas=tuple(args.alphas), device=args.device,
                       dim=args.dim, **reduced)
        if args.write_table:
            write_table(result)
        return _report(f"table written to {TABLE}" if args.write_table else None, result, args.json)
    if args.self_cal:
        r = self_calibrate(args.material, args.D, args.resolution or REF_RESOLUTION, args.scheme, args.alpha,
                           args.kernel, args.device, args.dim)
        return _report(f"{args.material} D={args.D:g} {args.scheme} alpha={args.alpha} at delta = {r['r']:g} D: "
                       f"k = {r['k']:.5f}, viscous-operator gain {r['gain']:.4f}, correction k = "
                       f"{r['k_correction']:.5f} (SolverConfig(eta_num_k={r['k_correction']:.5f}))", r, args.json)
    config = SolverConfig(scheme=args.scheme, kernel=args.kernel, alpha=args.alpha, zeta=args.zeta,
                          eta_num_k=args.eta_num_k)
    if args.resolution is not None:
        row = layer_run(args.material, args.D, args.resolution, args.scheme, args.alpha, args.kernel, args.eta_phys,
                        device=args.device, config=config, dim=args.dim)
        where = f"at delta = {args.resolution:g} D"
        fit, runs = row, row
    else:
        p = scenes.get("shear_layer").params(material_left=args.material, material_right=args.material, D=args.D,
                                             nx=args.nx, t_end=args.t_end, eta_left=args.eta_phys,
                                             eta_right=args.eta_phys, dim=args.dim)
        runs = measure_viscosity(p, config, args.device)
        fit = runs["sides"]["left"]
        where = f"t0 = {fit['t0']:.3g} s"
    en = fit["eta_eff"] - fit["eta_phys"]
    return _report(f"{args.material} ({where}): eta_eff = {fit['eta_eff']:.5g} ± {fit['eta_err']:.2g} Pa s, "
                   f"eta_phys = {fit['eta_phys']:.5g}, eta_eff - eta_phys = {en:.5g} Pa s, "
                   f"k = {en / (fit['Z'] * args.D):.5f} ({runs['steps']} steps, {runs['wall_s']:.1f} s on "
                   f"{runs['device']})", runs, args.json)
