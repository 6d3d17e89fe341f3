"""Plot eta_num against Z D from assets/scheme_viscosity.json (the calibrate sweep): one marker per run,
one line k Z D per (scheme, alpha).

    python apps/plot_scheme_viscosity.py --out docs/scheme_viscosity.png
"""

import argparse
import json

import numpy as np

from warp_csph.calibration import TABLE


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--table", default=str(TABLE))
    ap.add_argument("--out", default="scheme_viscosity.png")
    args = ap.parse_args(argv)
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    data = json.loads(open(args.table).read())
    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    markers = {"lead_liquid": "o", "water": "s", "glycerin": "^"}
    for fit in data["entries"]:
        runs = [r for r in data["runs"] if r["scheme"] == fit["scheme"] and r["alpha"] == fit["alpha"]]
        zd = np.array([r["Z"] * r["D"] for r in runs])
        line = ax.loglog(np.sort(zd), fit["k"] * np.sort(zd), "-",
                         label=f"{fit['scheme']} alpha={fit['alpha']}: k = {fit['k']:.4f}")[0]
        for r in runs:
            ax.loglog(r["Z"] * r["D"], r["eta_num"], markers.get(r["material"], "x"), color=line.get_color())
    ax.set_xlabel("Z D = rho c D [Pa s]")
    ax.set_ylabel("eta_num [Pa s]")
    ax.set_title(f"scheme viscosity (markers: o lead, s water), {data['made']}")
    ax.legend(fontsize=8)
    ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    fig.savefig(args.out, dpi=100)
    print(f"written {args.out}")


if __name__ == "__main__":
    main()
