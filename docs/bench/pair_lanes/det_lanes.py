"""GPU check: the contact pass with two lanes per particle against one lane, and two-lane runs against each other."""
import sys, json
import numpy as np
import warp as wp
from warp_csph import solver as S
from warp_csph.bench import case_scene
from warp_csph.simulation import Simulation
from warp_csph.config import SolverConfig

def run(dim, n, scheme, lanes, steps, integrator):
    S.PAIR_LANES_CUDA = lanes
    scene = case_scene(dim, n)
    sim = Simulation(scene, SolverConfig(scheme=scheme, precision="f32", integrator=integrator), device="cuda")
    for _ in range(steps):
        sim.solver.step(sim.state)
    st = sim.state
    return {k: getattr(st, k).numpy().copy() for k in ("x", "v", "rho", "E")}

out = []
quick = "--quick" in sys.argv  # 2D leapfrog only, for a short call
for dim, n, steps in ((2, 500, 60),) if quick else ((2, 500, 60), (3, 64, 40)):
    for scheme in ("csph", "muscl"):
        for integ in ("leapfrog",) if quick else ("leapfrog", "heun"):
            a = run(dim, n, scheme, 2, steps, integ)
            b = run(dim, n, scheme, 2, steps, integ)
            c = run(dim, n, scheme, 1, steps, integ)
            c2 = run(dim, n, scheme, 1, steps, integ)
            rec = {"dim": dim, "n_axis": n, "N": int(a["x"].shape[0]), "steps": steps, "scheme": scheme, "integrator": integ,
                   "lanes2_bitwise": all(np.array_equal(a[k], b[k]) for k in a),
                   "lanes1_bitwise": all(np.array_equal(c[k], c2[k]) for k in c)}
            for k in ("v", "rho", "E"):
                scale = float(np.max(np.abs(c[k]))) or 1.0
                rec[f"max_rel_{k}_2v1"] = float(np.max(np.abs(a[k] - c[k]))) / scale
            vs = float(np.max(np.abs(c["v"] - run(dim, n, scheme, 1, 0, integ)["v"])))
            rec["v_change_scale"] = vs
            print(json.dumps(rec), flush=True)
