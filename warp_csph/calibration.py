"""Measuring the scheme viscosity (method.md §6): Stokes' first problem, fitted erf profiles.

``measure_viscosity`` runs the ``shear_layer`` scene, takes profile snapshots U_y(x) at several times,
fits each side's diffusion length delta_k (U = U_c + (U_side - U_c) erf(|x| / delta)), then a line
delta_k^2 = 4 nu (t_k + t0) gives the effective kinematic viscosity nu with its standard error and the
time offset t0. eta_eff = rho0 nu; with the physical viscosity switched off it *is* eta_num.

``sweep`` measures eta_num over particle sizes D, alphas and impedances Z = rho c and fits
k in eta_num = k Z D per (scheme, kernel, alpha); ``write_table`` stores the fits in
``assets/scheme_viscosity.json``, which ``lookup_k`` reads for the correction (M18).
"""

import datetime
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


def measure_viscosity(params, config: SolverConfig | None = None, device="cpu", snapshots: int = 5) -> dict:
    """Fit eta_eff on each side of a ``shear_layer`` run (see module docstring). Returns a dict with
    eta_eff, eta_err (one standard error), t0 [s], eta_phys per side, and run facts (steps, wall_s)."""
    entry = scenes.get("shear_layer")
    config = config or SolverConfig()
    sim = Simulation(entry.build(params), config, device=device)
    left, right = params.materials()
    two_sided = left.name != right.name or left.eta != right.eta
    times, deltas = [], []
    start = time.perf_counter()
    for k in range(1, snapshots + 1):
        sim.run(t_end=params.t_end * (0.2 + 0.8 * k / snapshots))
        x, vy = sim.field("x")[:, 0], sim.field("vy")
        keep = np.abs(x) < 0.25 * params.nx * params.D
        deltas.append(_fit_profile(x[keep], vy[keep], params.U0, two_sided)[1:])
        times.append(sim.t)
    wall = time.perf_counter() - start
    t, d2 = np.array(times), np.array(deltas) ** 2
    out = {"scheme": config.scheme, "kernel": config.kernel, "alpha": config.alpha, "zeta": config.zeta,
           "moment_correction": config.moment_correction, "D": params.D, "steps": sim.step_count, "wall_s": wall,
           "device": str(sim.device), "n_particles": sim.n_particles, "sides": {}}
    for s, (name, mat) in enumerate((("left", left), ("right", right))):
        A = np.stack([t, np.ones_like(t)], axis=1)
        coef, res, *_ = np.linalg.lstsq(A, d2[:, s], rcond=None)
        dof = max(len(t) - 2, 1)
        sigma2 = float(np.sum((A @ coef - d2[:, s]) ** 2)) / dof
        cov = sigma2 * np.linalg.inv(A.T @ A)
        nu, nu_err = coef[0] / 4.0, np.sqrt(cov[0, 0]) / 4.0
        out["sides"][name] = {"material": mat.name, "eta_phys": mat.eta, "eta_eff": float(nu * mat.rho0),
                              "eta_err": float(nu_err * mat.rho0), "t0": float(coef[1] / coef[0]),
                              "Z": mat.rho0 * mat.c0}
    return out


def eta_num(result: dict, side: str = "left") -> tuple:
    """(eta_num, error) = eta_eff - eta_phys of a zeta = 0 measurement."""
    s = result["sides"][side]
    return s["eta_eff"] - s["eta_phys"], s["eta_err"]


def sweep(schemes=("csph", "muscl"), kernel="cubic", alphas=(0.6, 0.8), sizes=(2e-9, 4e-9, 8e-9),
          materials=("lead_liquid", "water"), device="cpu", nx=64, log=print) -> dict:
    """eta_num with the physical viscosity off, over scheme x alpha x D x material; fits k per (scheme, alpha)."""
    rows = []
    for scheme in schemes:
        for alpha in alphas:
            # the periodic y axis must hold 3 kernel supports 3 x 4 alpha D
            ny = max(8, int(np.ceil(12 * alpha)) + 1)
            for mat in materials:
                for D in sizes:
                    m = scenes.get("shear_layer").params(material_left=mat, material_right=mat, D=D, nx=nx, ny=ny,
                                                        eta_left=0.0, eta_right=0.0)
                    # run long enough for the layer to cover ~nx/8 particles with k ~ 0.05
                    mt = m.materials()[0]
                    t_end = (nx * D / 8) ** 2 / (4 * 0.05 * mt.c0 * D)
                    m = replace(m, t_end=t_end)
                    r = measure_viscosity(m, SolverConfig(scheme=scheme, kernel=kernel, alpha=alpha), device)
                    en, err = eta_num(r)
                    row = {"scheme": scheme, "kernel": kernel, "alpha": alpha, "material": mat, "D": D,
                           "Z": mt.rho0 * mt.c0, "eta_num": en, "eta_err": err, "k": en / (mt.rho0 * mt.c0 * D),
                           "wall_s": r["wall_s"], "steps": r["steps"], "device": r["device"]}
                    rows.append(row)
                    log(f"{scheme:5s} alpha={alpha} {mat:12s} D={D:.2e} eta_num={en:.4g} ± {err:.2g} Pa s  k={row['k']:.4f}")
    fits = []
    for scheme in schemes:
        for alpha in alphas:
            sel = [r for r in rows if r["scheme"] == scheme and r["alpha"] == alpha]
            zd = np.array([r["Z"] * r["D"] for r in sel])
            en = np.array([r["eta_num"] for r in sel])
            k = float(np.sum(zd * en) / np.sum(zd * zd))
            resid = en - k * zd
            k_err = float(np.sqrt(np.sum(resid**2) / max(len(sel) - 1, 1) / np.sum(zd * zd)))
            fits.append({"scheme": scheme, "kernel": kernel, "alpha": alpha, "dim": 2, "moment_correction": True,
                         "k": k, "k_err": k_err, "n_runs": len(sel)})
            log(f"fit {scheme} alpha={alpha}: k = {k:.5f} ± {k_err:.5f}")
    return {"rows": rows, "fits": fits}


def write_table(result: dict, path=TABLE) -> None:
    """Store the fitted k values with how they were made."""
    data = {"about": "k in eta_num = k Z D (Z = rho c, D particle size), fitted by warp_csph.calibration.sweep "
                     "from Stokes' first problem (shear_layer scene, physical viscosity off, 2D square lattice, "
                     "5 erf-profile snapshots per run, delta^2 = 4 nu (t + t0) line fit).",
            "made": datetime.date.today().isoformat(), "version": __version__, "device": result["rows"][0]["device"],
            "entries": result["fits"], "runs": result["rows"]}
    path.write_text(json.dumps(data, indent=1))


def lookup_k(scheme: str, kernel: str, alpha: float, dim: int, moment_correction: bool, path=TABLE) -> float:
    """k for a configuration from the table: linear in alpha between tabulated values (clamped at the ends);
    entries of the same ``dim`` are preferred, else the table's (2D) values are used."""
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
    a = [e["alpha"] for e in entries]
    k = [e["k"] for e in entries]
    return float(np.interp(alpha, a, k))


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
    ap.add_argument("--sweep", action="store_true", help="sweep D, alpha and Z and fit k per (scheme, alpha)")
    ap.add_argument("--write-table", action="store_true", help="with --sweep: write assets/scheme_viscosity.json")
    ap.add_argument("--json", action="store_true")
    ap.set_defaults(func=_cmd)


def _cmd(args) -> int:
    if args.sweep:
        result = sweep(kernel=args.kernel, device=args.device)
        if args.write_table:
            write_table(result)
            print(f"table written to {TABLE}")
        if args.json:
            print(json.dumps(result))
        return 0
    p = scenes.get("shear_layer").params(material_left=args.material, material_right=args.material, D=args.D,
                                         nx=args.nx, t_end=args.t_end, eta_left=args.eta_phys, eta_right=args.eta_phys)
    r = measure_viscosity(p, SolverConfig(scheme=args.scheme, kernel=args.kernel, alpha=args.alpha, zeta=args.zeta,
                                                       eta_num_k=args.eta_num_k),
                          args.device)
    s = r["sides"]["left"]
    en = s["eta_eff"] - s["eta_phys"]
    print(f"{args.material}: eta_eff = {s['eta_eff']:.5g} ± {s['eta_err']:.2g} Pa s, eta_phys = {s['eta_phys']:.5g}, "
          f"eta_eff - eta_phys = {en:.5g} Pa s, k = {en / (s['Z'] * args.D):.5f}, t0 = {s['t0']:.3g} s "
          f"({r['steps']} steps, {r['wall_s']:.1f} s on {r['device']})")
    if args.json:
        print(json.dumps(r))
    return 0
