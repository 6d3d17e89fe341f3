"""Steady Poiseuille (channel_flow, t = 0.8 H^2 / nu), MUSCL, leapfrog, zeta 1 unless CONFIG says, at a raised c0:
eta_eff / eta = rho g H^2 / (12 u_mean) / eta, one JSON line appended to OUT (issue 6, thirty-second session).

    PYTHONPATH=. python docs/verification_cylinders/floor_k_2026-12-25/poiseuille_c0.py C0 NY OUT.jsonl CONFIG_JSON

CONFIG_JSON: SolverConfig fields, plus "nx" (columns, 8; 12 for the Wendland kernel's support) and "zeta"."""
import json, sys, time
import numpy as np
import warp as wp
from warp_csph import scenes
from warp_csph.config import SolverConfig
from warp_csph.simulation import Simulation
wp.config.quiet = True
c0, ny, out = float(sys.argv[1]), int(sys.argv[2]), sys.argv[3]
cfg = json.loads(sys.argv[4])
entry = scenes.get("channel_flow")
p = entry.params(ny=ny, nx=cfg.pop("nx", 8), mode="poiseuille", c0=c0, t_visc=0.8)
t0 = time.perf_counter()
sim = Simulation(entry.build(p), SolverConfig(scheme="muscl", zeta=cfg.pop("zeta", 1.0), integrator="leapfrog", **cfg), device="cpu")
sim.run()
fluid = sim.field("body") < 0
eta_eff = p.rho * p.g * p.gap**2 / (12.0 * float(np.mean(sim.field("u")[fluid])))
rec = dict(c0=c0, ny=ny, config=sys.argv[4], eta_ratio=eta_eff / p.eta, steps=sim.step_count,
           wall_s=time.perf_counter() - t0, k_num=sim.solver.k_num, k_first=sim.solver.k_first)
print(json.dumps(rec)); open(out, "a").write(json.dumps(rec) + "\n")
