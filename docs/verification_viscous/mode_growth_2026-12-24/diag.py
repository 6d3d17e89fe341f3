import sys, json, numpy as np
import warp as wp
wp.config.quiet = True
from warp_csph import Simulation, SolverConfig, scenes
from warp_csph.calibration import _fit_periodic
from warp_csph.scenes.shear_layer import wrap_x
D = float(sys.argv[1]); muscl_k = sys.argv[2]; floor = float(sys.argv[3]); zeta = float(sys.argv[4])
scheme = sys.argv[5] if len(sys.argv) > 5 else "muscl"
L = 120e-6; t_end = 8e-6; U0 = 0.01
p = scenes.get("shear_layer").params(material_left="paraffin_liquid", material_right="paraffin_liquid", D=D,
                                     nx=int(round(L / D)), t_end=t_end, U0=U0)
kw = dict(scheme=scheme, zeta=zeta)
if scheme == "muscl":
    kw.update(muscl_k=muscl_k, muscl_floor=floor)
sim = Simulation(scenes.get("shear_layer").build(p), SolverConfig(**kw), device="cpu")
m = p.materials()[0]
guess = max(p.delta0, 2 * D); prev = None
for t_k in np.linspace(0.4, 8.0, 20) * 1e-6:
    sim.run(t_end=t_k)
    x = wrap_x(sim.field("x")[:, 0], p); vy = sim.field("vy"); vx = sim.field("vx"); rho = sim.field("rho")
    guess = _fit_periodic(x, vy, U0, L, guess)
    eta = (guess**2 - prev[1]**2) / (4 * (sim.t - prev[0])) * m.rho0 / m.eta - 1 if prev else float("nan")
    prev = (sim.t, guess)
    # column noise: vy spread across particles at the same column
    col = np.round(x / D).astype(int)
    spread = np.sqrt(np.mean([np.var(vy[col == c]) for c in np.unique(col)]))
    print(f"t={sim.t*1e6:5.2f}us steps={sim.step_count} delta/D={guess/D:6.2f} eta_inst={eta:+8.3f} "
          f"vy_spread/U0={spread/U0:.2e} max|vx|/U0={np.abs(vx).max()/U0:.2e} rho_std={np.std(rho)/m.rho0:.2e}", flush=True)
