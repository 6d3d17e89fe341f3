"""MUSCL's scheme viscosity against the particles' disorder (twenty-ninth session, 2026-12-25, CPU, float64):
``calibration.layer_run`` on the shear layer (lead_liquid, D = 4 nm, smooth start delta = 8 D, alpha 0.6), the
square lattice jittered by a uniform offset in [-J D, J D] per axis (seed S).
Usage: python muscl_jitter.py J S ZETA FLOOR MUSCL_K MUSCL_GRADIENT ETA [INTEGRATOR SHIFTING]
  ETA 0: physical viscosity off, the printed k = eta_eff / (Z D) is MUSCL's (the table's protocol; the table's
  viscous form); ETA -1: the material's viscosity on (the normalised viscous pair, as the cylinder runs), the printed
  ratio = eta_eff / eta. INTEGRATOR (default heun) and SHIFTING (SolverConfig.shifting, default 0; leapfrog only).
  One JSON line per run."""
import json
import sys
import time

import warp as wp

from warp_csph import SolverConfig, calibration

wp.config.quiet = True
jit, seed, zeta, floor = float(sys.argv[1]), int(sys.argv[2]), float(sys.argv[3]), float(sys.argv[4])
muscl_k, muscl_gradient, eta = sys.argv[5], sys.argv[6], float(sys.argv[7])
integrator = sys.argv[8] if len(sys.argv) > 8 else "heun"
shifting = float(sys.argv[9]) if len(sys.argv) > 9 else 0.0
form = calibration.TABLE_VISCOUS_FORM if eta == 0 else "normalised"
cfg = SolverConfig(scheme="muscl", alpha=0.6, viscous_form=form, muscl_floor=floor, zeta=zeta, muscl_k=muscl_k,
                   muscl_gradient=muscl_gradient, integrator=integrator, shifting=shifting)
t0 = time.time()
r = calibration.layer_run("lead_liquid", 4e-9, 8.0, scheme="muscl", jitter=jit, seed=seed, config=cfg, eta=eta)
out = {"jitter": jit, "seed": seed, "zeta": zeta, "floor": floor, "muscl_k": muscl_k, "muscl_gradient": muscl_gradient,
       "eta": eta, "integrator": integrator, "shifting": shifting, "steps": r["steps"], "wall_s": time.time() - t0}
if eta == 0:
    out.update(k=r["eta_eff"] / (r["Z"] * r["D"]), k_err=r["eta_err"] / (r["Z"] * r["D"]))
else:
    out.update(ratio=r["eta_eff"] / r["eta_phys"], ratio_err=r["eta_err"] / r["eta_phys"])
print(json.dumps(out))
