"""Steady Poiseuille (channel_flow), MUSCL zeta 1 at a raised c0: eta_eff / eta per kernel and correction k."""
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
rec = dict(c0=c0, ny=ny, config=sys.argv[4], eta_ratio=eta_eff / p.eta, steps=sim.step_count if hasattr(sim, "step_count") else None,
           wall_s=time.perf_counter() - t0, k_num=sim.solver.k_num, k_first=sim.solver.k_first)
print(json.dumps(rec)); open(out, "a").write(json.dumps(rec) + "\n")
