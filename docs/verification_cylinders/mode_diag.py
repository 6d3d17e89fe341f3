"""Where does the real-c0 MUSCL mode grow? Cylinder array d/s 0.5, n 20, real c0, MUSCL zeta 0, leapfrog: the
fluid velocities every 4000 steps and their difference from the field at step 60 000 (docs/verification.md, walls).

    PYTHONPATH=. python docs/verification_cylinders/mode_diag.py STEPS [MUSCL_FLOOR]
"""
import sys, json, time
import numpy as np
import warp as wp
wp.config.quiet = True
from warp_csph import scenes
from warp_csph.config import SolverConfig
from warp_csph.simulation import Simulation
entry = scenes.get("cylinder_array")
p = entry.params(n=20, d_over_s=0.5, c0_factor=1.0, t_visc=1.0)
sim = Simulation(entry.build(p), SolverConfig(scheme="muscl", zeta=0.0, integrator="leapfrog",
                                                muscl_floor=float(sys.argv[2]) if len(sys.argv) > 2 else 0.0), device="cpu")
f = sim.field("body") < 0
x0 = sim.field("x")[f][:, :2]
xb = sim.field("x")[~f][:, :2]; cen = xb.mean(axis=0)
steps = int(sys.argv[1]) if len(sys.argv) > 1 else 120000
ref = None
t = time.time()
while sim.step_count < steps:
    sim.run(steps=4000)
    v = sim.field("v")[f][:, :2]; x = sim.field("x")[f][:, :2]
    if sim.step_count >= 60000 and ref is None:
        ref = v.copy()
    rec = {"step": sim.step_count, "ke": float(0.5 * np.sum(sim.field("m")[f] * np.sum(v * v, axis=1))),
           "vy_rms": float(np.sqrt(np.mean(v[:, 1] ** 2))), "vx_mean": float(v[:, 0].mean())}
    if ref is not None:
        dv = np.linalg.norm(v - ref, axis=1)
        r = np.linalg.norm(x - cen, axis=1)
        k = np.argsort(dv)[-10:]
        rec.update(dv_max=float(dv.max()), dv_rms=float(np.sqrt(np.mean(dv**2))), r_top=(r[k] / (p.d / 2)).round(2).tolist())
        d = np.linalg.norm(x - x0, axis=1)
        rec["disp_max_over_dx"] = float(d.max() / (p.s / p.n))
    print(json.dumps(rec), round(time.time() - t), flush=True)
