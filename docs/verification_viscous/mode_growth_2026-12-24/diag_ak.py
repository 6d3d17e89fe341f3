"""Paraffin alone, 120 um, D = 2 um, zeta 1, arrangement k, to 8 us: python diag_ak.py U0 SCHEME [CONTINUITY]
(contact by default, or average / normalised); prints the instantaneous eta, the v_y spread per column, max |v_x|
the mean pressure and the arrangement k weighted by the fitted profile's (dU/dx)^2 (k_w) every 0.8 us."""
import sys, numpy as np
import warp as wp
wp.config.quiet = True
from warp_csph import Simulation, SolverConfig, scenes
from warp_csph.calibration import _fit_periodic
from warp_csph.scenes.shear_layer import periodic_erf, wrap_x
D = 2e-6; L = 120e-6; U0 = float(sys.argv[1])
p = scenes.get("shear_layer").params(material_left="paraffin_liquid", material_right="paraffin_liquid", D=D,
                                     nx=int(round(L / D)), t_end=8e-6, U0=U0)
sim = Simulation(scenes.get("shear_layer").build(p), SolverConfig(scheme=sys.argv[2], zeta=1.0, csph_k="arrangement", muscl_k="arrangement", continuity=sys.argv[3] if len(sys.argv) > 3 else "contact"), device="cpu")
m = p.materials()[0]; guess = max(p.delta0, 2 * D); prev = None
for t_k in np.linspace(0.8, 8.0, 10) * 1e-6:
    sim.run(t_end=t_k)
    x = wrap_x(sim.field("x")[:, 0], p); vy = sim.field("vy"); vx = sim.field("vx")
    guess = _fit_periodic(x, vy, U0, L, guess)
    eta = (guess**2 - prev[1]**2) / (4 * (sim.t - prev[0])) * m.rho0 / m.eta - 1 if prev else float("nan")
    prev = (sim.t, guess)
    col = np.floor(x / D).astype(int)
    spread = max(np.ptp(vy[col == c]) for c in np.unique(col))
    g = periodic_erf(x + 1e-3 * guess, guess, L, U0) - periodic_erf(x - 1e-3 * guess, guess, L, U0)
    kw = float((sim.solver.k_local.numpy() * g**2).sum() / (g**2).sum())
    print(f"t={sim.t*1e6:5.2f} eta_inst={eta:+.3f} spread/U0={spread/U0:.2e} max|vx|/U0={np.abs(vx).max()/U0:.2e} p_mean={sim.field('p').mean():.3e} k_w={kw:.5f}", flush=True)
