"""Drag of a periodic square cylinder array in Stokes flow against Sangani & Acrivos (issue 6), with and
without the scheme-viscosity correction (zeta), at a given resolution, sound speed and device.

    python apps/cylinder_array.py --n 20 40 --d-over-s 0.5 0.3 --c0-factor 0.01 --out docs/verification_cylinders
    python apps/cylinder_array.py --device cuda --n 20 --c0-factor 1 --zeta 0 1 --out docs/verification_cylinders/gpu

Writes OUT/cylinder_array.json (per run: K = F / (eta U), its error, C_D and the exact C_D, the steadiness,
particles, steps, wall time, device, the drag history) and, where matplotlib is installed,
OUT/cylinder_array.png (K / K_exact against time).
"""

import argparse
import json
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from apps.app_output import save_axes  # noqa: E402
from warp_csph.config import (MUSCL_GRADIENTS, MUSCL_KS, NEAR_BODY, VISCOUS_FORMS, WALL_CONTACTS,  # noqa: E402
                              SolverConfig)
from warp_csph.geometry import BODY_PARTICLES  # noqa: E402
from warp_csph.sph_kernel import KERNEL_NAMES  # noqa: E402


def run_one(args, n, d_over_s, zeta) -> dict:
    """One case. A run that diverges (``NonFiniteError``: non-finite, runaway) gives a row with its status and the
    samples taken before, and the app goes on to the next case."""
    import numpy as np

    from warp_csph import Simulation, SolverConfig, scenes
    from warp_csph.scenes import cylinder_array as ca
    from warp_csph.solver import NonFiniteError

    entry = scenes.get("cylinder_array")
    body = {"body_particles": args.body_particles} if args.body_particles else {}  # else the scene's default
    p = entry.params(liquid=args.liquid, n=n, d_over_s=d_over_s, c0_factor=args.c0_factor, t_visc=args.t_visc, **body)
    sim = Simulation(entry.build(p), SolverConfig(scheme=args.scheme, zeta=zeta, precision=args.precision,
                                                    integrator=args.integrator, muscl_floor=args.muscl_floor,
                                                    viscous_form=args.viscous_form, wall_contact=args.wall_contact,
                                                    muscl_k=args.muscl_k, muscl_gradient=args.muscl_gradient,
                                                    shifting=args.shifting, near_body=args.near_body,
                                                    kernel=args.kernel, alpha=args.alpha),
                     device=args.device)
    taken = []

    def on_sample(k, row):
        taken.append(row)
        print(f"sample {k}/{args.samples} t={row[0]:.6e} s F={row[1]:.6e} N/m U={row[2]:.6e} m/s", flush=True)

    start = time.perf_counter()
    status = "ok"
    try:
        h = ca.drag_history(sim, p, samples=args.samples, on_sample=on_sample)
    except NonFiniteError as err:
        status, h = f"diverged: {err}", np.array(taken).reshape(-1, 3)
    wall = time.perf_counter() - start
    eta = p.liquid_material().eta
    drag = ca.drag_errors(h, p, eta) if status == "ok" else {}
    row = {"liquid": p.liquid, "d_over_s": d_over_s, "n": n, "zeta": zeta, "scheme": args.scheme,
           "integrator": args.integrator, "viscous_form": args.viscous_form, "wall_contact": args.wall_contact,
           "body_particles": p.body_particles, "muscl_floor": args.muscl_floor, "muscl_k": args.muscl_k,
           "muscl_gradient": args.muscl_gradient, "shifting": args.shifting,
           "near_body": args.near_body, "kernel": sim.config.kernel, "alpha": sim.config.alpha, "t_visc": args.t_visc,
           "c0_factor": args.c0_factor, "t_end": sim.scene.end_time, "particles": sim.n_particles,
           "steps": sim.step_count, "wall_s": wall,
           "device": str(sim.device), "precision": args.precision, "status": status, **drag,
           "K_exact": ca.sangani_acrivos(p.solid_fraction), "eta": eta,
           "history": {"t": h[:, 0].tolist(), "F": h[:, 1].tolist(), "U": h[:, 2].tolist()}}
    case = f"cylinder_array {p.liquid} d/s={d_over_s:g} n={n} zeta={zeta:g} {args.scheme}"
    if status != "ok":
        print(f"{case}: {status} ({len(h)} of {args.samples} samples kept) N={sim.n_particles} wall={wall:.1f}s",
              flush=True)
        return row
    print(f"{case}: K={row['K']:.3f} (exact {row['K_exact']:.3f}, {100 * row['K_err']:+.2f} %) C_D={row['C_D']:.0f} "
          f"({100 * row['C_D_err']:+.2f} % at Re {p.re:g}) N={sim.n_particles} steps={sim.step_count} wall={wall:.1f}s",
          flush=True)
    return row


def plot(rows, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    fig, ax = plt.subplots(figsize=(6, 4))
    for r in rows:
        h = r["history"]
        t, f, u = (np.array(h[k]) for k in ("t", "F", "U"))
        if len(t) == 0:
            continue
        ok = u > 0
        result = f"{100 * r['K_err']:+.1f} %" if r["status"] == "ok" else "diverged"
        ax.plot(t[ok] / r["t_end"], f[ok] / (r["eta"] * u[ok]) / r["K_exact"],
                label=f"d/s {r['d_over_s']:g}, n {r['n']}, zeta {r['zeta']:g}: {result}")
    ax.axhline(1.0, color="k", lw=0.8, ls=":")
    ax.set_xlabel("t / t_end")
    ax.set_ylabel("K / K (Sangani & Acrivos)")
    save_axes(fig, ax, path)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--device", default="cpu")
    ap.add_argument("--precision", default="f64", choices=("f32", "f64"))
    ap.add_argument("--scheme", default="muscl", choices=("csph", "muscl"))
    ap.add_argument("--liquid", default="paraffin", choices=("paraffin", "glycerin"))
    ap.add_argument("--n", type=int, nargs="+", default=[20])
    ap.add_argument("--d-over-s", type=float, nargs="+", default=[0.5])
    ap.add_argument("--zeta", type=float, nargs="+", default=[1.0])
    ap.add_argument("--integrator", default="heun", choices=("heun", "leapfrog"))
    ap.add_argument("--c0-factor", type=float, default=0.01)
    ap.add_argument("--viscous-form", default=SolverConfig.viscous_form, choices=VISCOUS_FORMS, help="SolverConfig.viscous_form")
    ap.add_argument("--body-particles", default=None, choices=BODY_PARTICLES,
                    help="cylinder_array body_particles (default: the scene's)")
    ap.add_argument("--wall-contact", default=SolverConfig.wall_contact, choices=WALL_CONTACTS,
                    help="SolverConfig.wall_contact")
    ap.add_argument("--muscl-floor", type=float, default=0.0, help="SolverConfig.muscl_floor (MUSCL only)")
    ap.add_argument("--muscl-k", default=SolverConfig.muscl_k, choices=MUSCL_KS,
                    help="SolverConfig.muscl_k (MUSCL only)")
    ap.add_argument("--muscl-gradient", default=SolverConfig.muscl_gradient, choices=MUSCL_GRADIENTS,
                    help="SolverConfig.muscl_gradient (MUSCL only)")
    ap.add_argument("--shifting", type=float, default=SolverConfig.shifting,
                    help="SolverConfig.shifting (MUSCL with the leapfrog only)")
    ap.add_argument("--near-body", default=SolverConfig.near_body, choices=NEAR_BODY,
                    help="SolverConfig.near_body (MUSCL next to bodies)")
    ap.add_argument("--kernel", default=SolverConfig.kernel, choices=KERNEL_NAMES, help="SolverConfig.kernel")
    ap.add_argument("--alpha", type=float, default=SolverConfig.alpha, help="SolverConfig.alpha: h = alpha (D_i + D_j)")
    ap.add_argument("--t-visc", type=float, default=0.5)
    ap.add_argument("--samples", type=int, default=20)
    ap.add_argument("--out", default="docs/verification_cylinders")
    args = ap.parse_args(argv)
    import warp as wp

    wp.config.quiet = True
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    rows = [run_one(args, n, dos, zeta) for dos in args.d_over_s for n in args.n for zeta in args.zeta]
    (out / "cylinder_array.json").write_text(json.dumps({"date": time.strftime("%Y-%m-%d"), "rows": rows}, indent=1))
    try:
        plot(rows, out / "cylinder_array.png")
    except ImportError:
        print("matplotlib not installed: no plot", file=sys.stderr)
    print(f"wrote {out / 'cylinder_array.json'}")


if __name__ == "__main__":
    main()
