"""Issue 6 (2026-12-25, thirtieth session): does particle-scale velocity noise grow through a real-c0 cylinder run
while K rises? At each of the 20 drag samples: K / K_SA - 1, and the fluid's high-passed velocity (v_i minus the mean
of the fluid velocities within 1.6 dx, periodic cell) as an rms over U, for the particles within 3 dx of the body
surface and for the rest; the density's spread std(rho) / rho0; the near-body fluid count and mean radius offset;
the number of fluid particles the gradient pass flags first order (a body particle within their support:
``first_order``, whose pairs take CSPH's k in the correction; recorded from the thirtieth session's second round on).
With FROZEN = 1 every particle is put back at its starting position after every step (no reordering): the
velocities, densities and energies evolve, the arrangement does not (an Eulerian run of the same fluxes; at
Re = 0.005 the advection it leaves out is 0.5 % of the viscous term); FROZEN = near / far puts back only the fluid
particles that started within / beyond 3 dx of the body surface (thirty-first session). FLOOR is muscl_floor
(0.05), REORDER reorder_every (20; 0 when frozen), LIMITER SolverConfig.limiter (minmod), CONFIG a JSON object of
further SolverConfig fields (e.g. '{"scheme": "csph"}' with FLOOR 0). Also per sample (thirty-first session): the
density's high-passed spread (rho minus the mean of the fluid densities within 1.6 dx) over rho0.

    PYTHONPATH=. python docs/verification_cylinders/noise_2026-12-25/noise_diag.py N D_OVER_S ZETA INTEGRATOR \
        C0_FACTOR DEVICE OUT.jsonl [FROZEN [MUSCL_K [NEAR_BODY [FLOOR [REORDER [LIMITER [CONFIG]]]]]]]
"""
import json
import sys
import time

import numpy as np
import warp as wp
from scipy.spatial import cKDTree

from warp_csph import scenes
from warp_csph.config import SolverConfig
from warp_csph.scenes import cylinder_array as ca
from warp_csph.simulation import Simulation

wp.config.quiet = True
n, dos, zeta, integ, c0f, device, out = (int(sys.argv[1]), float(sys.argv[2]), float(sys.argv[3]), sys.argv[4],
                                         float(sys.argv[5]), sys.argv[6], sys.argv[7])
frozen = sys.argv[8] if len(sys.argv) > 8 else "0"
muscl_k = sys.argv[9] if len(sys.argv) > 9 else "table"
near_body = sys.argv[10] if len(sys.argv) > 10 else "switch"
floor = float(sys.argv[11]) if len(sys.argv) > 11 else 0.05
reorder = int(sys.argv[12]) if len(sys.argv) > 12 else (20 if frozen == "0" else 0)
limiter = sys.argv[13] if len(sys.argv) > 13 else "minmod"
config = dict(scheme="muscl", zeta=zeta, integrator=integ, muscl_floor=floor, viscous_form="normalised",
              muscl_k=muscl_k, near_body=near_body, limiter=limiter, reorder_every=reorder)
config.update(json.loads(sys.argv[14]) if len(sys.argv) > 14 else {})
if frozen not in ("0", "1", "near", "far"):
    raise ValueError(f"noise_diag: FROZEN = {frozen!r}, expected 0, 1, near or far")
if frozen != "0" and reorder != 0:
    raise ValueError(f"noise_diag: FROZEN = {frozen!r} needs REORDER = 0 (got {reorder}): it puts back by index")
entry = scenes.get("cylinder_array")
p = entry.params(liquid="paraffin", n=n, d_over_s=dos, c0_factor=c0f, t_visc=0.5)
sim = Simulation(entry.build(p), SolverConfig(**config), device=device)
x_start = wp.clone(sim.state.x)
eta, k_sa, dx, rho0 = p.liquid_material().eta, ca.sangani_acrivos(p.solid_fraction), p.s / p.n, p.liquid_material().rho0
fluid = sim.field("body") < 0
x0 = x_start.numpy()
start_gap = np.hypot(x0[:, 0] - 0.5 * p.s, x0[:, 1] - 0.5 * p.s) - 0.5 * p.d
held = {"near": fluid & (start_gap < 3.0 * dx), "far": fluid & (start_gap >= 3.0 * dx)}.get(frozen)


def put_back(sim):
    if held is None:
        wp.copy(sim.state.x, x_start)
        return
    x = sim.state.x.numpy()
    x[held] = x0[held]
    sim.state.x.assign(x)


start = time.perf_counter()
with open(out, "w") as fh:
    def on_sample(k, row):
        t, f, u = row
        x = np.mod(sim.field("x")[fluid][:, :2], p.s)
        v = sim.field("v")[fluid][:, :2]
        rho = sim.field("rho")[fluid]
        tree = cKDTree(x, boxsize=p.s)
        nbrs = tree.query_ball_point(x, 1.6 * dx)
        hp = np.linalg.norm(v - np.array([v[j].mean(axis=0) for j in nbrs]), axis=1) / u
        rho_hp = rho - np.array([rho[j].mean() for j in nbrs])
        gap = np.hypot(x[:, 0] - 0.5 * p.s, x[:, 1] - 0.5 * p.s) - 0.5 * p.d
        near = gap < 3.0 * dx
        rec = {"sample": k, "t": t, "F": f, "U": u, "K_err": f / (eta * u) / k_sa - 1.0,
               "noise_near": float(np.sqrt(np.mean(hp[near] ** 2))),
               "noise_bulk": float(np.sqrt(np.mean(hp[~near] ** 2))),
               "rho_spread": float(np.std(rho) / rho0), "rho_noise": float(np.std(rho_hp) / rho0),
               "near_count": int(near.sum()), "first_gap_dx": float(np.sort(gap)[: int(np.pi * p.d / dx)].mean() / dx),
               "flagged": float(sim.solver.first_order.numpy().sum()), "steps": sim.step_count,
               "wall_s": time.perf_counter() - start}
        fh.write(json.dumps(rec) + "\n"); fh.flush()
        print(" ".join(f"{a}={b:.4g}" if isinstance(b, float) else f"{a}={b}" for a, b in rec.items()), flush=True)
    if frozen != "0":
        run = sim.run
        sim.run = lambda t_end: run(t_end=t_end, callback=put_back, every=1)
    ca.drag_history(sim, p, samples=20, on_sample=on_sample)
