"""Plot the scheme-viscosity calibration of assets/scheme_viscosity.json (``warp-csph calibrate --sweep``):
(a) eta_num against D for liquid lead, (b) against Z = rho c at D = 4 nm (water, glycerin, lead, and a
made-up lead with 4x the sound speed), one line k Z D per (scheme, alpha), all at layer resolution
delta = 8 D with the physical viscosity off; (c) k against the layer resolution r = delta / D, physical
viscosity off (open) and on (filled), with the square-lattice linear theory for CSPH
(calibration.lattice_prediction). ``--dim 3``: the simple cubic lattice's entries (``calibrate --sweep --dim 3``,
lead and water at D = 4 nm only).

    python apps/plot_scheme_viscosity.py --out docs/verification_viscous/scheme_viscosity.png
    python apps/plot_scheme_viscosity.py --dim 3 --out docs/verification_viscous/scheme_viscosity_3d.png
"""

import argparse
import json

import numpy as np

from warp_csph.calibration import TABLE, lattice_prediction


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--table", default=str(TABLE))
    ap.add_argument("--out", default="scheme_viscosity.png")
    ap.add_argument("--dim", type=int, default=2, choices=(2, 3))
    args = ap.parse_args(argv)
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    data = json.loads(open(args.table).read())
    # the 3D sweep has one particle size: no eta_num-against-D panel
    fig, ax = plt.subplots(1, 3, figsize=(16, 4.8))
    if args.dim == 3:
        ax[0].set_visible(False)
    runs = [r for r in data["runs"] if r.get("kind") == "Z-D" and r.get("dim", 2) == args.dim]
    for fit in (e for e in data["entries"] if e.get("dim", 2) == args.dim):
        mine = [r for r in runs if r["scheme"] == fit["scheme"] and r["alpha"] == fit["alpha"]]
        label = f"{fit['scheme']} alpha={fit['alpha']}: k = {fit['k']:.4g}"
        lead = sorted((r for r in mine if r["material"] == "lead_liquid" and r["c0_scale"] == 1.0), key=lambda r: r["D"])
        d = np.array([r["D"] for r in lead])
        line = ax[0].loglog(d * 1e9, fit["k"] * lead[0]["Z"] * d, "-", label=label)[0]
        ax[0].errorbar(d * 1e9, [r["eta_eff"] for r in lead], yerr=[r["eta_err"] for r in lead], fmt="o",
                       color=line.get_color())
        at4 = sorted((r for r in mine if abs(r["D"] - 4e-9) < 1e-12), key=lambda r: r["Z"])
        z = np.array([r["Z"] for r in at4])
        ax[1].loglog(z, fit["k"] * z * 4e-9, "-", color=line.get_color(), label=label)
        ax[1].errorbar(z, [r["eta_eff"] for r in at4], yerr=[r["eta_err"] for r in at4], fmt="s",
                       color=line.get_color())
        curve = fit.get("k_by_resolution")
        if curve:
            ax[2].loglog(curve["r"], curve["k_inviscid"], "o--", mfc="none", color=line.get_color(),
                         label=f"{fit['scheme']} alpha={fit['alpha']}, eta_phys = 0")
            ax[2].loglog(curve["r"], curve["k_viscous"], "o-", color=line.get_color(),
                         label=f"{fit['scheme']} alpha={fit['alpha']}, lead eta_phys on")
        if fit["scheme"] == "csph":
            ax[2].axhline(lattice_prediction(fit["alpha"], fit["kernel"], dim=args.dim)["k"], color=line.get_color(),
                          lw=0.6, ls=":")
    ax[0].set_xlabel("D [nm]")
    ax[0].set_ylabel("eta_num [Pa s]")
    ax[0].set_title("(a) liquid lead, delta = 8 D, eta_phys = 0", fontsize=9)
    ax[1].set_xlabel("Z = rho c [kg m^-2 s^-1] (water, glycerin, lead, lead c0 x 4)")
    ax[1].set_ylabel("eta_num [Pa s]")
    ax[1].set_title("(b) D = 4 nm, delta = 8 D, eta_phys = 0", fontsize=9)
    ax[2].set_xlabel("layer resolution r = delta / D")
    ax[2].set_ylabel("k = eta_num / (Z D)")
    ax[2].set_title("(c) lead, D = 4 nm (dotted: CSPH lattice theory)", fontsize=9)
    for a in ax:
        a.legend(fontsize=7)
        a.grid(True, which="both", alpha=0.3)
    lattice = "2D square" if args.dim == 2 else "3D simple cubic"
    fig.suptitle(f"scheme viscosity, Stokes' first problem ({lattice} lattice, cubic spline), {data['made']}, "
                 f"{data['device']}", fontsize=10)
    fig.tight_layout()
    fig.savefig(args.out, dpi=90)
    print(f"written {args.out}")


if __name__ == "__main__":
    main()
