"""Issue 9 trial (2026-12-25): does splitting a particle's neighbour walk over L threads ("lanes", one per group of
rows of cells) shrink the 1M intercept of a one-thread-per-particle pair pass at equal throughput?

A minimal CSPH-like acoustic contact pass (the issue's "What is possible"): read x, v, p, rho, c, D of each neighbour,
solve the acoustic Riemann problem along e_ij, accumulate momentum, energy and continuity sums; float32; data sorted
by cell; its own walk visits 3 rows of 3 support-wide cells in 2D (9 rows in 3D) cell by cell, thread = particle.
Variants: lanes = 1 (one thread per particle, as main), lanes = L with atomics into zeroed sums (the same code on
CPU and CUDA), lanes = L with a shared-tile reduction (CUDA only, --tiles), and the same physics over the solver's
own walk (warp_csph.neighbors: slots of the cell lists, half cells in 2D, merged row spans, the ids indirection), with
and without the contact pass's per-particle step-limit atomic, with that limit reduced per block, and on support-wide
cells in 2D.
Prints ms per pass and ns per particle, from back-to-back launches and (CUDA) event-timed after an L2 flush.
Usage (repository root on PYTHONPATH): python docs/bench/h100_2026-12-25/lanes.py DEVICE DIM SIZES... [--tiles]
Ran on one H100 on 2026-12-25 with the one-lane, atomic and tile variants only (lanes.log; 9 lanes in 3D, which
this copy no longer runs); the solver-walk variant and the L2-flushed timing were added after that run and have
run on the CPU only (equal sums to 1e-6); the pair's physics has since been factored into acoustic_pair, unchanged:
docs/benchmarks.md, fourteenth run. The back-to-back timing is a function (``back_to_back``, unchanged) since the
fifteenth run's unroll.py uses it too.
"""
import sys
import time

import numpy as np
import warp as wp

from warp_csph.neighbors import CellGrid, NeighborGrid, query_box, query_rows, row_span
from warp_csph.neighbors import min_image as solver_min_image

P = 32  # particles per warp of one lane


def build(dim, n_target, seed=0):
    n = int(round(n_target ** (1.0 / dim)))
    dx = 1.0
    g = np.stack(np.meshgrid(*[np.arange(n)] * dim, indexing="ij"), -1).reshape(-1, dim).astype(np.float64)
    rng = np.random.default_rng(seed)
    x = (g + 0.5 + 0.05 * rng.standard_normal(g.shape)) * dx
    L = n * dx
    x = np.mod(x, L)
    h = 1.2 * dx
    width = 1.05 * 2 * h
    nc = int(L // width)
    width = L / nc
    c = np.floor(x / width).astype(np.int64) % nc
    key = c[:, 0]
    for a in range(1, dim):
        key = key * nc + c[:, a]
    order = np.argsort(key, kind="stable")
    x = x[order]; key = key[order]
    ncell = nc ** dim
    start = np.searchsorted(key, np.arange(ncell + 1)).astype(np.int32)
    x3 = np.zeros((len(x), 3), np.float32); x3[:, :dim] = x
    N = len(x)
    v = (1e-3 * rng.standard_normal((N, 3))).astype(np.float32); v[:, dim:] = 0
    p = (1e5 * (1 + 1e-3 * rng.standard_normal(N))).astype(np.float32)
    rho = (1000 * (1 + 1e-4 * rng.standard_normal(N))).astype(np.float32)
    cs = np.full(N, 1480.0, np.float32)
    D = np.full(N, dx, np.float32)
    return dict(N=N, x=x3, v=v, p=p, rho=rho, c=cs, D=D, start=start, nc=nc, L=L, width=width, h=h)


@wp.func
def min_image(d: wp.vec3, period: wp.vec3):
    return d - wp.vec3(period[0] * wp.round(d[0] / period[0]), period[1] * wp.round(d[1] / period[1]),
                       wp.where(period[2] > 0.0, period[2] * wp.round(d[2] / wp.max(period[2], 1e-30)), 0.0))


@wp.func
def grad_w(r: float, h: float, dim: int):
    q = r / h
    s = wp.where(dim == 2, 10.0 / (7.0 * 3.14159265 * h * h), 1.0 / (3.14159265 * h * h * h))
    g = float(0.0)
    if q < 1.0:
        g = s * (-3.0 * q + 2.25 * q * q) / h
    elif q < 2.0:
        g = s * (-0.75 * (2.0 - q) * (2.0 - q)) / h
    return g


@wp.func
def acoustic_pair(d: wp.vec3, vi: wp.vec3, pi: float, zi: float, s: int, h: float, dim: int, v: wp.array(dtype=wp.vec3),
                  p: wp.array(dtype=float), rho: wp.array(dtype=float), c: wp.array(dtype=float),
                  D: wp.array(dtype=float)):
    """One pair within the support (offset d = x_j - x_i): the acoustic P*, U* along e_ij and the pair's momentum,
    energy and continuity terms."""
    r = wp.sqrt(wp.dot(d, d))
    e = d / r
    ul = wp.dot(vi, e)
    ur = wp.dot(v[s], e)
    zj = rho[s] * c[s]
    ps = (zj * pi + zi * p[s] + zi * zj * (ul - ur)) / (zi + zj)
    us = (zi * ul + zj * ur + pi - p[s]) / (zi + zj)
    w = grad_w(r, h, dim) * D[s] * D[s]
    return (-2.0 * ps * w) * e, -2.0 * ps * us * w, 2.0 * (us - ul) * w


@wp.func
def walk_rows(i: int, q0: int, q1: int, dim: int, nc: int, width: float, period: wp.vec3, h: float,
              start: wp.array(dtype=int), x: wp.array(dtype=wp.vec3), v: wp.array(dtype=wp.vec3),
              p: wp.array(dtype=float), rho: wp.array(dtype=float), c: wp.array(dtype=float),
              D: wp.array(dtype=float)):
    xi = x[i]; vi = v[i]; pi = p[i]; zi = rho[i] * c[i]
    ci0 = int(xi[0] / width); ci1 = int(xi[1] / width); ci2 = int(0)
    if dim == 3:
        ci2 = int(xi[2] / width)
    mom = wp.vec3(); en = float(0.0); dv = float(0.0)
    r_max2 = 4.0 * h * h
    for q in range(q0, q1):
        # row q: offsets in the slower axes; the fastest axis' three cells are contiguous unless they wrap
        a = q % 3 - 1
        b = q / 3 - 1
        for cx in range(-1, 2):
            # the slow axis is axis 0 in the key (key = c0 * nc + c1 [* nc + c2]); rows run along the last axis
            k0 = (ci0 + a + nc) % nc
            kk = int(0)
            if dim == 2:
                kk = k0 * nc + (ci1 + cx + nc) % nc
            else:
                kk = (k0 * nc + (ci1 + b + nc) % nc) * nc + (ci2 + cx + nc) % nc
            for s in range(start[kk], start[kk + 1]):
                if s == i:
                    continue
                d = min_image(x[s] - xi, period)
                if wp.dot(d, d) >= r_max2:
                    continue
                dm, de, dd = acoustic_pair(d, vi, pi, zi, s, h, dim, v, p, rho, c, D)
                mom += dm
                en += de
                dv += dd
    return mom, en, dv


@wp.kernel
def one_lane(dim: int, nc: int, width: float, period: wp.vec3, h: float, start: wp.array(dtype=int),
             x: wp.array(dtype=wp.vec3), v: wp.array(dtype=wp.vec3), p: wp.array(dtype=float),
             rho: wp.array(dtype=float), c: wp.array(dtype=float), D: wp.array(dtype=float),
             acc: wp.array(dtype=wp.vec3), dE: wp.array(dtype=float), drho: wp.array(dtype=float)):
    i = wp.tid()
    nrow = wp.where(dim == 2, 3, 9)
    mom, en, dv = walk_rows(i, 0, nrow, dim, nc, width, period, h, start, x, v, p, rho, c, D)
    acc[i] = mom; dE[i] = en; drho[i] = dv


@wp.kernel
def lanes_atomic(n: int, lanes: int, dim: int, nc: int, width: float, period: wp.vec3, h: float,
                 start: wp.array(dtype=int), x: wp.array(dtype=wp.vec3), v: wp.array(dtype=wp.vec3),
                 p: wp.array(dtype=float), rho: wp.array(dtype=float), c: wp.array(dtype=float),
                 D: wp.array(dtype=float), acc: wp.array(dtype=wp.vec3), dE: wp.array(dtype=float),
                 drho: wp.array(dtype=float)):
    t = wp.tid()
    grp = t / (P * lanes)
    lane = (t / P) % lanes
    i = grp * P + t % P
    if i >= n:
        return
    nrow = wp.where(dim == 2, 3, 9)
    per = nrow / lanes
    mom, en, dv = walk_rows(i, lane * per, lane * per + per, dim, nc, width, period, h, start, x, v, p, rho, c, D)
    wp.atomic_add(acc, i, mom); wp.atomic_add(dE, i, en); wp.atomic_add(drho, i, dv)


@wp.func
def solver_pairs(tid: int, dim: int, period: wp.vec3, h: float, grid: CellGrid, xs: wp.array(dtype=wp.vec3),
                 x: wp.array(dtype=wp.vec3), v: wp.array(dtype=wp.vec3), p: wp.array(dtype=float),
                 rho: wp.array(dtype=float), c: wp.array(dtype=float), D: wp.array(dtype=float),
                 acc: wp.array(dtype=wp.vec3), dE: wp.array(dtype=float), drho: wp.array(dtype=float)):
    """The same pair physics over the solver's walk: thread = slot of the cell lists (half cells in 2D),
    i = ids[slot], rows of cells as contiguous spans (neighbors.query_box / row_span), j = ids[s]; returns a
    stand-in for the contact pass's step limit (D_i / (c_i + |dv| ...))."""
    i = grid.ids[tid]
    xi = x[i]; vi = v[i]; pi = p[i]; zi = rho[i] * c[i]
    mom = wp.vec3(); en = float(0.0); dv = float(0.0)
    r_max2 = 4.0 * h * h
    lo, hi = query_box(grid, xs[i])
    for q in range(query_rows(lo, hi)):
        a, b = row_span(grid, lo, hi, q)
        for sl in range(a, b):
            s = grid.ids[sl]
            if s == i:
                continue
            d = solver_min_image(x[s] - xi, period)
            if wp.dot(d, d) >= r_max2:
                continue
            dm, de, dd = acoustic_pair(d, vi, pi, zi, s, h, dim, v, p, rho, c, D)
            mom += dm
            en += de
            dv += dd
    acc[i] = mom; dE[i] = en; drho[i] = dv
    return 0.3 * D[i] / (c[i] + wp.abs(dv) * D[i])


@wp.kernel
def solver_walk(dim: int, period: wp.vec3, h: float, grid: CellGrid, xs: wp.array(dtype=wp.vec3),
                x: wp.array(dtype=wp.vec3), v: wp.array(dtype=wp.vec3), p: wp.array(dtype=float),
                rho: wp.array(dtype=float), c: wp.array(dtype=float), D: wp.array(dtype=float),
                acc: wp.array(dtype=wp.vec3), dE: wp.array(dtype=float), drho: wp.array(dtype=float),
                dt_min: wp.array(dtype=float), dt_mode: int):
    """dt_mode 0: no step limit; 1: one float atomic_min per particle on one address (the contact pass's, line
    ~671 of passes.py)."""
    tid = wp.tid()
    dt = solver_pairs(tid, dim, period, h, grid, xs, x, v, p, rho, c, D, acc, dE, drho)
    if dt_mode == 1:
        wp.atomic_min(dt_min, 0, dt)


@wp.kernel
def solver_walk_blockdt(n: int, dim: int, period: wp.vec3, h: float, grid: CellGrid, xs: wp.array(dtype=wp.vec3),
                        x: wp.array(dtype=wp.vec3), v: wp.array(dtype=wp.vec3), p: wp.array(dtype=float),
                        rho: wp.array(dtype=float), c: wp.array(dtype=float), D: wp.array(dtype=float),
                        acc: wp.array(dtype=wp.vec3), dE: wp.array(dtype=float), drho: wp.array(dtype=float),
                        dt_min: wp.array(dtype=float)):
    """The step limit reduced per block (wp.tile_min) and one atomic per block, as passes.block_max_into."""
    b, lane = wp.tid()
    tid = b * wp.block_dim() + lane
    dt = float(1.0e30)
    if tid < n:
        dt = solver_pairs(tid, dim, period, h, grid, xs, x, v, p, rho, c, D, acc, dE, drho)
    best = wp.tile_min(wp.tile(dt))
    if lane == 0:
        wp.atomic_min(dt_min, 0, best[0])


def make_tiled(lanes):
    @wp.kernel
    def lanes_tile(n: int, dim: int, nc: int, width: float, period: wp.vec3, h: float, start: wp.array(dtype=int),
                   x: wp.array(dtype=wp.vec3), v: wp.array(dtype=wp.vec3), p: wp.array(dtype=float),
                   rho: wp.array(dtype=float), c: wp.array(dtype=float), D: wp.array(dtype=float),
                   acc: wp.array(dtype=wp.vec3), dE: wp.array(dtype=float), drho: wp.array(dtype=float)):
        b, t = wp.tid()
        lane = t / P
        k = t - lane * P
        i = b * P + k
        nrow = wp.where(dim == 2, 3, 9)
        per = nrow / wp.static(lanes)
        mom = wp.vec3(); en = float(0.0); dv = float(0.0)
        if i < n:
            mom, en, dv = walk_rows(i, lane * per, lane * per + per, dim, nc, width, period, h, start, x, v, p, rho, c, D)
        tm = wp.tile_zeros(shape=(wp.static(lanes), P), dtype=wp.vec3, storage="shared")
        te = wp.tile_zeros(shape=(wp.static(lanes), P), dtype=float, storage="shared")
        td = wp.tile_zeros(shape=(wp.static(lanes), P), dtype=float, storage="shared")
        tm[lane, k] = mom; te[lane, k] = en; td[lane, k] = dv
        sm = wp.tile_sum(tm, axis=0); se = wp.tile_sum(te, axis=0); sd = wp.tile_sum(td, axis=0)
        if lane == 0 and i < n:
            acc[i] = sm[k]; dE[i] = se[k]; drho[i] = sd[k]
    return lanes_tile


def back_to_back(run, device, reps: int) -> float:
    """Seconds per call of ``run``: one warm-up call, then the best of 3 loops of ``reps`` back-to-back calls."""
    run(); wp.synchronize_device(device)
    best = 1e30
    for _ in range(3):
        t0 = time.perf_counter()
        for _ in range(reps):
            run()
        wp.synchronize_device(device)
        best = min(best, (time.perf_counter() - t0) / reps)
    return best


def main():
    device = sys.argv[1]; dim = int(sys.argv[2])
    sizes = [int(float(s[:-1]) * {"k": 1e3, "M": 1 << 20}[s[-1]]) if s[-1] in "kM" else int(s)
             for s in sys.argv[3:] if not s.startswith("--")]
    wp.init()
    flush = wp.zeros(1 << 26, dtype=wp.float32, device=device) if device != "cpu" else None  # 256 MB
    tiles = "--tiles" in sys.argv
    for n_target in sizes:
        s = build(dim, n_target)
        N = s["N"]
        A = lambda a, dt=float: wp.array(a, dtype=dt, device=device)
        x = A(s["x"], wp.vec3); v = A(s["v"], wp.vec3)
        p, rho, c, D = (A(s[k]) for k in ("p", "rho", "c", "D"))
        start = wp.array(s["start"], dtype=int, device=device)
        per = wp.vec3(s["L"], s["L"], s["L"] if dim == 3 else 0.0)
        common = [dim, s["nc"], float(s["width"]), per, float(s["h"]), start, x, v, p, rho, c, D]
        ref = None
        grid = NeighborGrid([s["L"]] * dim + [0.0] * (3 - dim), [True] * dim + [False] * (3 - dim), dim, scalar=wp.float32,
                            device=device)
        grid.set_width(2.0 * s["h"], N)
        grid.build(x)
        grid1 = None
        if dim == 2:
            grid1 = NeighborGrid([s["L"]] * 2 + [0.0], [True, True, False], 2, scalar=wp.float32, device=device, subdiv=1)
            grid1.set_width(2.0 * s["h"], N)
            grid1.build(x)
        dt_min = wp.full(1, 1.0e30, dtype=float, device=device)
        variants = [("lanes1", None), ("solverwalk", 0), ("solverdt", 1), ("solverbdt", None)]
        if grid1 is not None:
            variants.append(("solversub1", 0))
        for lanes in ((3,) if dim == 2 else (3,)):
            variants.append((f"atomic{lanes}", lanes))
            if device != "cpu" and tiles:
                variants.append((f"tile{lanes}", lanes))
        for name, lanes in variants:
            acc = wp.zeros(N, dtype=wp.vec3, device=device); dE = wp.zeros(N, dtype=float, device=device)
            drho = wp.zeros(N, dtype=float, device=device)
            if name == "lanes1":
                run = lambda: wp.launch(one_lane, dim=N, inputs=common + [acc, dE, drho], device=device)
            elif name in ("solverwalk", "solverdt", "solversub1"):
                g = grid1 if name == "solversub1" else grid
                run = lambda g=g, mode=lanes: wp.launch(solver_walk, dim=N, inputs=[dim, per, float(s["h"]), g.cells, g.xs, x, v,
                                                                                  p, rho, c, D, acc, dE, drho, dt_min, mode],
                                                        device=device)
            elif name == "solverbdt":
                bd = 256 if device != "cpu" else 1  # a tiled launch on the CPU has one thread per block
                run = lambda bd=bd: wp.launch_tiled(solver_walk_blockdt, dim=[(N + bd - 1) // bd], block_dim=bd,
                                              inputs=[N, dim, per, float(s["h"]), grid.cells, grid.xs, x, v, p, rho, c, D,
                                                      acc, dE, drho, dt_min], device=device)
            elif name.startswith("atomic"):
                ntot = ((N + P - 1) // P) * P * lanes

                def run(lanes=lanes, ntot=ntot):
                    acc.zero_(); dE.zero_(); drho.zero_()
                    wp.launch(lanes_atomic, dim=ntot, inputs=[N, lanes, *common, acc, dE, drho], device=device)
            else:
                kern = make_tiled(lanes)
                run = lambda kern=kern, lanes=lanes: wp.launch_tiled(kern, dim=[(N + P - 1) // P], inputs=[N] + common + [acc, dE, drho],
                                                                     block_dim=P * lanes, device=device)
            reps = 20 if device != "cpu" else 2
            best = back_to_back(run, device, reps)
            best_flush = 1e30
            if device != "cpu":
                # the pass alone after the L2 (50 MB) is flushed, as in a solver step whose other kernels touch
                # ~170 B per particle: events around each launch
                for _ in range(reps):
                    flush.zero_()
                    e0 = wp.Event(device, enable_timing=True); e1 = wp.Event(device, enable_timing=True)
                    wp.record_event(e0)
                    run()
                    wp.record_event(e1)
                    wp.synchronize_device(device)
                    best_flush = min(best_flush, wp.get_event_elapsed_time(e0, e1) * 1e-3)
            out = np.concatenate([acc.numpy(), dE.numpy()[:, None], drho.numpy()[:, None]], 1)
            if ref is None:
                ref = out
            err = np.abs(out - ref).max() / (np.abs(ref).max() + 1e-30)
            flushed = (f"L2 flushed {best_flush * 1e3:9.4f} ms {best_flush * 1e9 / N:8.4f} ns" if best_flush < 1e30
                       else "L2 flushed n/a")
            print(f"dim {dim} N {N:9d} {name:10s} {best * 1e3:9.4f} ms {best * 1e9 / N:8.4f} ns/particle  {flushed}  "
                  f"rel.diff {err:.2e}", flush=True)


if __name__ == "__main__":
    main()
