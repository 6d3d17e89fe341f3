"""Sod's shock tube side by side with PySPH (issue 3, "peers side by side").

Sod: gamma = 1.4, (rho, u, p) = (1, 0, 1) | (0.125, 0, 0.1), x0 = 0.5, t = 0.2, N particles of equal mass in
[0, 1]. Runs PySPH's GSPH, MPM, TSPH and MAGMA2 schemes through PySPH's own example
(pysph/examples/gas_dynamics/sod_shocktube.py on shocktube_setup.py), moved from [-0.5, 0.5], x0 = 0,
t = 0.15 to [0, 1], x0 = 0.5, t = 0.2 and otherwise unchanged (its 'constant_mass' setup, hdx = 1.2,
fixed dt = 1e-4, mirror walls with 2 layers, each scheme's own constants), one thread, no OpenMP; then
warp_csph's CSPH and MUSCL at the same N on Warp's CPU device. Each run's density error is

    L1 = sum_i |rho_i - rho_exact(x_i)| V_i,   V_i = m_i / rho_i,   over the particles with x_i in [0, 1]

(the norm of warp_csph/scenes/shock_tube.py `errors`; the tube's length is 1), against
warp_csph.exact_riemann.sample. Wall time is time.perf_counter around the time loop only: PySPH's
app.solve() (its setup, which compiles or loads the generated Cython, is timed apart) and warp_csph's
sim.run(), the latter on a second run so that Warp's kernels are already compiled and loaded.

Prints a Markdown table (method, N, rho L1, wall s) and writes a log-log error-vs-wall-time plot.
Needs pysph (see docs/peers.md for the separate venv):

    PYTHONPATH=. /work/peers-venv/bin/python apps/peers_sod.py [--n 396] [--plot docs/peers_sod.png] [--out-md F]
"""

from __future__ import annotations

import argparse
import contextlib
import io
import os
import platform
import shutil
import sys
import tempfile
import time
from dataclasses import dataclass, field

import numpy as np

GAMMA = 1.4
LEFT = (1.0, 0.0, 1.0)      # rho, u, p for x < x0
RIGHT = (0.125, 0.0, 0.1)   # rho, u, p for x > x0
X0, X_MIN, X_MAX, T_END = 0.5, 0.0, 1.0, 0.2

PYSPH_SCHEMES = ("gsph", "mpm", "tsph", "magma2")
WARP_SCHEMES = ("csph", "muscl")


@dataclass
class Row:
    method: str
    n: int
    rho_l1: float
    wall: float
    notes: dict = field(default_factory=dict)


def rho_l1(x, rho, m, t) -> float:
    """sum |rho_i - rho_exact(x_i)| m_i / rho_i over the particles in [X_MIN, X_MAX], divided by the length."""
    from warp_csph import exact_riemann

    x, rho, m = (np.asarray(a, dtype=np.float64) for a in (x, rho, m))
    inside = (x >= X_MIN) & (x <= X_MAX)
    exact = exact_riemann.sample(x[inside], t, X0, LEFT, RIGHT, GAMMA)[0]
    return float(np.sum(np.abs(rho[inside] - exact) * m[inside] / rho[inside]) / (X_MAX - X_MIN))


def n_left(n: int) -> int:
    """Particles left of x0 for n equal-mass particles in [X_MIN, X_MAX] (352 of 396 for Sod)."""
    ml, mr = LEFT[0] * (X0 - X_MIN), RIGHT[0] * (X_MAX - X0)
    return max(1, int(round(n * ml / (ml + mr))))


def _pysph_app_class():
    from pysph.examples.gas_dynamics.sod_shocktube import SodShockTube

    class PeersSod(SodShockTube):
        """PySPH's SodShockTube example on [0, 1] with x0 = 0.5 and t = 0.2; everything else as it is."""

        def initialize(self):
            super().initialize()
            self.xmin, self.xmax, self.x0 = X_MIN, X_MAX, X0

        def consume_user_options(self):
            super().consume_user_options()
            self.tf = T_END  # read by the example's configure_scheme

    return PeersSod


def run_pysph(scheme: str, n: int, repeat: int = 1) -> Row:
    """One PySPH scheme on the example's setup; output files go to a temporary folder that is removed."""
    from pysph.sph import equation

    app_cls = _pysph_app_class()
    best, setup_times = None, []
    for _ in range(repeat):
        # PySPH names equation groups from a process-wide counter, so a second app in one process generates
        # differently named (same) code and recompiles it; restarting the counter makes each run generate the
        # code a fresh process would, which PySPH's compile cache (~/.pysph/source) then finds.
        equation.group_counter = equation._counter()
        tmp = tempfile.mkdtemp(prefix=f"peers_sod_{scheme}_")
        try:
            argv = ["--scheme", scheme, "--nl", str(n_left(n)), "--no-openmp", "-d", tmp, "--disable-output",
                    "-q", "-v", "none"]
            with contextlib.redirect_stdout(io.StringIO()):
                app = app_cls(fname="sod", output_dir=tmp)
                t0 = time.perf_counter()
                app.setup(argv)
                t1 = time.perf_counter()
                app.solve()
                t2 = time.perf_counter()
            pa = app.particles[0]
            real = pa.get_number_of_particles(real=True)
            x, rho, m = pa.x[:real], pa.rho[:real], pa.m[:real]
            n_in = int(np.count_nonzero((pa.x[:real] >= X_MIN) & (pa.x[:real] <= X_MAX)))
            row = Row(f"PySPH {scheme.upper()}", n_in, rho_l1(x, rho, m, app.solver.t), t2 - t1,
                      {"steps": int(app.solver.count), "t": float(app.solver.t), "particles": int(real)})
            setup_times.append(t1 - t0)
            if best is None or row.wall < best.wall:
                best = row
        finally:
            shutil.rmtree(tmp, ignore_errors=True)
    best.notes["setup_s"] = setup_times[0]
    return best


def run_warp(scheme: str, n: int, repeat: int = 1) -> Row:
    """warp_csph on Warp's CPU device: a first (cold) run, then `repeat` warm runs; the fastest warm one counts."""
    from warp_csph import Simulation, SolverConfig, scenes
    from warp_csph.logging_setup import quiet_warp

    quiet_warp()
    entry = scenes.get("shock_tube")
    params = entry.params(n=n)
    cold, best = None, None
    for k in range(1 + repeat):
        t0 = time.perf_counter()
        sim = Simulation(entry.build(params), SolverConfig(scheme=scheme), device="cpu")
        t1 = time.perf_counter()
        sim.run()
        t2 = time.perf_counter()
        if k == 0:
            cold = (t1 - t0, t2 - t1)
            continue
        err = entry.errors(sim, params)["rho_L1"]
        x = sim.field("x")[:, 0]
        check = rho_l1(x, sim.field("rho"), sim.field("m"), sim.t)
        if not np.isclose(err, check, rtol=1e-9, atol=0.0):
            raise RuntimeError(f"warp_csph errors() {err} and this script's norm {check} disagree")
        row = Row(f"warp_csph {scheme.upper()}", n, err, t2 - t1,
                  {"steps": int(sim.step_count), "t": float(sim.t), "particles": int(sim.n_particles),
                   "cold_build_s": cold[0], "cold_run_s": cold[1]})
        if best is None or row.wall < best.wall:
            best = row
    return best


def versions() -> dict:
    out = {"python": platform.python_version(), "machine": platform.machine(), "cpus": os.cpu_count()}
    for mod in ("pysph", "warp", "numpy"):
        try:
            out[mod] = __import__(mod).__version__
        except Exception:  # noqa: BLE001 - a missing peer is reported, not fatal
            out[mod] = None
    return out


def markdown(rows: list[Row], info: dict) -> str:
    lines = ["| method | N | rho L1 | wall s |", "|---|---|---|---|"]
    lines += [f"| {r.method} | {r.n} | {r.rho_l1:.3e} | {r.wall:.2f} |" for r in rows]
    lines.append("")
    lines.append(f"PySPH {info['pysph']}, Warp {info['warp']}, NumPy {info['numpy']}, Python {info['python']}, "
                 f"{info['cpus']} CPUs ({info['machine']}); one thread each (PySPH without OpenMP, Warp's CPU device).")
    lines.append("")
    for r in rows:
        extra = ", ".join(f"{k} {v:.2f}" if isinstance(v, float) else f"{k} {v}" for k, v in r.notes.items())
        lines.append(f"- {r.method}: {extra}")
    return "\n".join(lines) + "\n"


def plot(rows: list[Row], path: str, n: int) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.0, 4.2), dpi=120)
    for k, r in enumerate(sorted(rows, key=lambda r: r.rho_l1)):
        marker = "s" if r.method.startswith("warp_csph") else "o"
        ax.loglog([r.wall], [r.rho_l1], marker, markersize=8, label=r.method)
        ax.annotate(r.method, (r.wall, r.rho_l1), textcoords="offset points", xytext=(7, -11 if k % 2 == 0 else 5),
                    fontsize=8)  # labels alternate below/above so that neighbours in error do not overlap
    ax.set_xlabel("wall time [s] (time loop, 1 thread)")
    ax.set_ylabel(r"density L1 error on [0, 1]")
    ax.set_title(f"Sod shock tube, t = {T_END}, N = {n} equal-mass particles")
    ax.grid(True, which="both", alpha=0.3)
    walls = [r.wall for r in rows]
    errs = [r.rho_l1 for r in rows]
    ax.set_xlim(min(walls) / 1.6, max(walls) * 2.5)
    ax.set_ylim(min(errs) / 1.6, max(errs) * 1.6)
    fig.tight_layout()
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    fig.savefig(path)
    plt.close(fig)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=int, default=396, help="equal-mass particles in [0, 1] (default 396)")
    ap.add_argument("--plot", default="docs/peers_sod.png", help="PNG to write (default docs/peers_sod.png)")
    ap.add_argument("--out-md", default=None, help="also write the Markdown table to this file")
    ap.add_argument("--pysph-schemes", nargs="*", default=list(PYSPH_SCHEMES), choices=PYSPH_SCHEMES)
    ap.add_argument("--warp-schemes", nargs="*", default=list(WARP_SCHEMES), choices=WARP_SCHEMES)
    ap.add_argument("--repeat", type=int, default=1, help="timed runs per method; the fastest counts (default 1)")
    args = ap.parse_args(argv)
    if args.n < 10:
        ap.error("--n must be >= 10")
    os.environ.setdefault("OMP_NUM_THREADS", "1")

    rows: list[Row] = []
    if args.pysph_schemes:
        try:
            import pysph  # noqa: F401
        except ImportError as exc:
            print(f"pysph is not importable ({exc}); skipping the PySPH rows (see docs/peers.md)", file=sys.stderr)
        else:
            for scheme in args.pysph_schemes:
                print(f"running PySPH {scheme} ...", file=sys.stderr, flush=True)
                rows.append(run_pysph(scheme, args.n, args.repeat))
    for scheme in args.warp_schemes:
        print(f"running warp_csph {scheme} ...", file=sys.stderr, flush=True)
        rows.append(run_warp(scheme, args.n, args.repeat))
    if not rows:
        print("nothing ran", file=sys.stderr)
        return 1

    text = markdown(rows, versions())
    print(text, end="")
    if args.out_md:
        with open(args.out_md, "w") as fh:
            fh.write(text)
    if args.plot:
        plot(rows, args.plot, args.n)
        print(f"\nplot: {args.plot}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
