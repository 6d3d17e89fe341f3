"""Issue 9 trial (prepared 2026-12-25, not run on a GPU): is the solver's neighbour walk latency-bound per candidate?

The fifteenth run (docs/benchmarks.md) left the contact pass's 1M excess as the drain of its last wave, half a thread
lifetime, and the ninth run found the pass's rate set by the walks in flight (halving the resident threads halved it):
each thread waits on a chain of dependent loads per candidate (ids[slot] -> x[j] -> the distance test -> v, p, rho, c,
D of j). Unrolling the candidate loop by U issues U candidates' id and position loads before any of their tests, so a
thread waits ~U times less per candidate at the same arithmetic. Prediction: if latency-bound, the unrolled walk is
10-30 % cheaper per particle at every size and its 1M / 16M ratio falls with the lifetime; if bandwidth-bound, no change.
The pair physics and the summation order are those of lanes.py's solver walk (``acoustic_pair``), so the sums agree
bitwise with it. Prints ms per pass and ns per particle (best of 3 x 20 back-to-back launches) and the largest
relative difference from the plain walk.
Usage (repository root on PYTHONPATH): python docs/bench/h100_2026-12-25b/unroll.py DEVICE DIM SIZES...
"""
import importlib.util
import sys
from pathlib import Path

import numpy as np
import warp as wp

from warp_csph.neighbors import CellGrid, NeighborGrid, query_box, query_rows, row_span
from warp_csph.neighbors import min_image as solver_min_image

_spec = importlib.util.spec_from_file_location("lanes", Path(__file__).resolve().parent.parent / "h100_2026-12-25" / "lanes.py")
lanes = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(lanes)
acoustic_pair = lanes.acoustic_pair


@wp.func
def candidate(i: int, s: int, xi: wp.vec3, vi: wp.vec3, pi: float, zi: float, d: wp.vec3, r_max2: float, h: float,
              dim: int, v: wp.array(dtype=wp.vec3), p: wp.array(dtype=float), rho: wp.array(dtype=float),
              c: wp.array(dtype=float), D: wp.array(dtype=float)):
    """One candidate's terms (zero outside the support or for i itself)."""
    mom = wp.vec3(); en = float(0.0); dv = float(0.0)
    if s != i and wp.dot(d, d) < r_max2:
        mom, en, dv = acoustic_pair(d, vi, pi, zi, s, h, dim, v, p, rho, c, D)
    return mom, en, dv


@wp.kernel
def walk_unroll2(dim: int, period: wp.vec3, h: float, grid: CellGrid, xs: wp.array(dtype=wp.vec3),
                 x: wp.array(dtype=wp.vec3), v: wp.array(dtype=wp.vec3), p: wp.array(dtype=float),
                 rho: wp.array(dtype=float), c: wp.array(dtype=float), D: wp.array(dtype=float),
                 acc: wp.array(dtype=wp.vec3), dE: wp.array(dtype=float), drho: wp.array(dtype=float)):
    i = grid.ids[wp.tid()]
    xi = x[i]; vi = v[i]; pi = p[i]; zi = rho[i] * c[i]
    mom = wp.vec3(); en = float(0.0); dv = float(0.0)
    r_max2 = 4.0 * h * h
    lo, hi = query_box(grid, xs[i])
    for q in range(query_rows(lo, hi)):
        a, b = row_span(grid, lo, hi, q)
        sl = a
        while sl + 1 < b:
            s0 = grid.ids[sl]
            s1 = grid.ids[sl + 1]
            d0 = solver_min_image(x[s0] - xi, period)
            d1 = solver_min_image(x[s1] - xi, period)
            m0, e0, v0 = candidate(i, s0, xi, vi, pi, zi, d0, r_max2, h, dim, v, p, rho, c, D)
            m1, e1, v1 = candidate(i, s1, xi, vi, pi, zi, d1, r_max2, h, dim, v, p, rho, c, D)
            mom += m0
            en += e0
            dv += v0
            mom += m1
            en += e1
            dv += v1
            sl += 2
        if sl < b:
            s0 = grid.ids[sl]
            d0 = solver_min_image(x[s0] - xi, period)
            m0, e0, v0 = candidate(i, s0, xi, vi, pi, zi, d0, r_max2, h, dim, v, p, rho, c, D)
            mom += m0
            en += e0
            dv += v0
    acc[i] = mom; dE[i] = en; drho[i] = dv


def main():
    device = sys.argv[1]; dim = int(sys.argv[2])
    sizes = [int(float(s[:-1]) * {"k": 1e3, "M": 1 << 20}[s[-1]]) if s[-1] in "kM" else int(s) for s in sys.argv[3:]]
    wp.init()
    for n_target in sizes:
        s = lanes.build(dim, n_target)
        N = s["N"]
        A = lambda a, dt=float: wp.array(a, dtype=dt, device=device)
        x = A(s["x"], wp.vec3); v = A(s["v"], wp.vec3)
        p, rho, c, D = (A(s[k]) for k in ("p", "rho", "c", "D"))
        per = wp.vec3(s["L"], s["L"], s["L"] if dim == 3 else 0.0)
        grid = NeighborGrid([s["L"]] * dim + [0.0] * (3 - dim), [True] * dim + [False] * (3 - dim), dim,
                            scalar=wp.float32, device=device)
        grid.set_width(2.0 * s["h"], N)
        grid.build(x)
        dt_min = wp.full(1, 1.0e30, dtype=float, device=device)
        ref = None
        for name in ("solverwalk", "unroll2"):
            acc = wp.zeros(N, dtype=wp.vec3, device=device); dE = wp.zeros(N, dtype=float, device=device)
            drho = wp.zeros(N, dtype=float, device=device)
            args = [dim, per, float(s["h"]), grid.cells, grid.xs, x, v, p, rho, c, D, acc, dE, drho]
            if name == "solverwalk":
                run = lambda args=args: wp.launch(lanes.solver_walk, dim=N, inputs=args + [dt_min, 0], device=device)
            else:
                run = lambda args=args: wp.launch(walk_unroll2, dim=N, inputs=args, device=device)
            best = lanes.back_to_back(run, device, 20 if device != "cpu" else 2)
            out = np.concatenate([acc.numpy(), dE.numpy()[:, None], drho.numpy()[:, None]], 1)
            ref = out if ref is None else ref
            err = np.abs(out - ref).max() / (np.abs(ref).max() + 1e-30)
            print(f"dim {dim} N {N:9d} {name:12s} {best * 1e3:9.4f} ms {best * 1e9 / N:9.4f} ns/particle  "
                  f"rel.diff {err:.2e}", flush=True)


if __name__ == "__main__":
    main()
