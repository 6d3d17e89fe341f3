"""Column collapse (issue 6, 'spreading liquid column'): the front Z = x / a against Martin & Moyce (1952) over
their whole data range, for several resolutions and zetas, with the error at every data point.

    python apps/dam_break.py --n 20 30 --zeta 0 1 --out docs/verification_dam_break_full/run      # CPU, ~6 min
    python apps/dam_break.py --device cuda --n 60 80 120 --zeta 0 1 --out OUT                    # H100, ~4 min
    python apps/dam_break.py --plot OUT/dam_break.json

Writes OUT/dam_break.json (per run: n, zeta, the tank's walls, Z(T), the signed error at each data point, the
largest and mean error, particles, steps, wall time, device; a run that diverges is kept with its status, the
step and the T it stopped at; the release delay that best fits the data, ``dam_break.release_offset``) and
OUT/dam_break.png (Z(T) against the data).
``--free-slip`` lets the water slide along the tank (scenes.dam_break.DamBreakParams.no_slip = False);
``--mach-factor`` sets the water's sound speed (DamBreakParams.mach_factor, default 10).
"""

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from apps.app_output import run_or_replot, save_axes  # noqa: E402


def run(args) -> dict:
    import warp as wp

    from warp_csph import SolverConfig, scenes
    from warp_csph.scenes import dam_break as db
    from warp_csph.simulation import DtCollapseError, Simulation
    from warp_csph.solver import NonFiniteError

    wp.config.quiet = True
    entry = scenes.get("dam_break")
    out = {"scheme": args.scheme, "precision": args.precision, "no_slip": not args.free_slip, "T_end": args.T_end,
           "mach_factor": args.mach_factor, "data": db.MARTIN_MOYCE.tolist(), "runs": []}
    for n in args.n:
        p = entry.params(n=n, T_end=args.T_end, no_slip=not args.free_slip, mach_factor=args.mach_factor)
        for zeta in args.zeta:
            start = time.perf_counter()
            sim = Simulation(entry.build(p), SolverConfig(scheme=args.scheme, precision=args.precision, zeta=zeta),
                             device=args.device)
            try:
                h = db.history(sim, p)
                status = "ok"
            except (NonFiniteError, DtCollapseError) as err:  # a diverged run is a result too: say where, go on
                h, status = None, f"stopped: {err}"
            wall = time.perf_counter() - start
            if h is None:
                out["runs"].append({"n": n, "zeta": zeta, "status": status, "n_particles": sim.n_particles,
                                    "steps": sim.step_count, "T_stop": sim.t / p.time_unit, "wall_s": wall,
                                    "device": str(sim.device)})
                print(f"n={n} zeta={zeta:g} {status}", flush=True)
                continue
            t_data, rel = db.point_errors(h)
            row = {"n": n, "zeta": zeta, "status": status, "history": h.tolist(), "T_data": t_data.tolist(), "Z_err": rel.tolist(),
                   **db.errors_from_history(h), **db.release_offset(h), "n_particles": sim.n_particles,
                   "steps": sim.step_count, "wall_s": wall,
                   "device": str(sim.device)}
            out["runs"].append(row)
            print(f"n={n} zeta={zeta:g} Z_err at T = " + " / ".join(f"{t:.2f}" for t in t_data) + ": "
                  + " / ".join(f"{100 * e:+.1f}" for e in rel) + f" %; largest {100 * row['Z_max_err']:+.2f} %, mean "
                  f"{100 * row['Z_mean_err']:+.2f} %; started {row['tau']:.3f} T late, largest "
                  f"{100 * row['Z_max_err_shifted']:+.2f} %; particles={sim.n_particles} steps={sim.step_count} "
                  f"wall={wall:.1f}s",
                  flush=True)
    return out


def plot(data: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    fig, ax = plt.subplots(figsize=(7, 4.5))
    d = np.asarray(data["data"])
    ax.plot(d[:, 0], d[:, 1], "ks", ms=5, label="Martin & Moyce (1952)")
    for r in (r for r in data["runs"] if r["status"] == "ok"):
        h = np.asarray(r["history"])
        ax.plot(h[:, 0], h[:, 1], "-", lw=1.2, label=f"n = {r['n']}, zeta = {r['zeta']:g}: largest {100 * r['Z_max_err']:+.1f} %")
    ax.set_xlabel("T = t sqrt(2 g / a)")
    ax.set_ylabel("Z = front / a")
    walls = "no-slip" if data["no_slip"] else "free-slip"
    ax.set_title(f"column collapse, n^2 = 2, {walls} tank, {data['scheme']}, {data['runs'][0]['device']}", fontsize=9)
    save_axes(fig, ax, path)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--device", default="cpu")
    ap.add_argument("--n", type=int, nargs="+", default=[20], help="particles across the column width")
    ap.add_argument("--zeta", type=float, nargs="+", default=[0.0, 1.0])
    ap.add_argument("--scheme", default="muscl", choices=("csph", "muscl"))
    ap.add_argument("--precision", default="f64", choices=("f32", "f64"))
    ap.add_argument("--T-end", type=float, default=5.5, help="end time in units of sqrt(a / (2 g)) (the data end at 5.32)")
    ap.add_argument("--free-slip", action="store_true", help="let the water slide along the tank's floor and walls")
    ap.add_argument("--mach-factor", type=float, default=10.0,
                    help="the water's c0 / sqrt(2 g H) (DamBreakParams.mach_factor; the front's Mach number ~1.4 / it)")
    ap.add_argument("--out", default="docs/verification_dam_break_full/run")
    ap.add_argument("--plot", default=None, help="only plot an existing dam_break.json")
    run_or_replot(ap.parse_args(argv), run, plot, "dam_break")


if __name__ == "__main__":
    main()
