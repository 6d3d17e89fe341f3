"""Issue 9 (2026-12-25): the captured reordering (SolverCSPH.reorder on CUDA) against the eager one, bitwise.

Runs each case twice from the same start, 60 steps with reordering every 5 steps (12 reorderings) in batches
of 7: once with the reordering captured (main), once with it launched eagerly (``reorder_graph_error`` set
beforehand, as after a failed capture); every State array must agree bitwise. Cases: 2D CSPH and MUSCL
(leapfrog and Heun), 3D MUSCL leapfrog, 2D aluminium (the deviatoric stress carried), each from a shuffled
storage order so that the first reordering permutes for real.
Usage (repository root on PYTHONPATH): python docs/bench/h100_2026-12-25b/check_reorder_graph.py [DEVICE]
"""
import sys

import numpy as np
import warp as wp

from warp_csph import bench
from warp_csph.config import SolverConfig
from warp_csph.simulation import Simulation

CASES = [(2, 160, "water", "csph", "leapfrog"), (2, 160, "water", "muscl", "leapfrog"),
         (2, 160, "water", "csph", "heun"), (3, 30, "water", "muscl", "leapfrog"),
         (2, 100, "aluminium", "muscl", "leapfrog")]


def run(device, dim, n, material, scheme, integrator, captured):
    sim = Simulation(bench.case_scene(dim, n, material),
                     SolverConfig(scheme=scheme, integrator=integrator, precision="f32", reorder_every=5),
                     device=device)
    st = sim.state
    perm = np.random.default_rng(1).permutation(st.n)
    for name in st.array_names():
        a = getattr(st, name)
        if a is not None and a.shape[0] == st.n:
            a.assign(a.numpy()[perm])
    if not captured:
        sim.solver.reorder_graph_error = "eager (check)"
    done = 0
    while done < 60:
        done += sim.solver.step_many(st, 7, check_every=7).steps
    wp.synchronize_device(device)
    out = {name: getattr(st, name).numpy().copy() for name in st.array_names() if getattr(st, name) is not None}
    return out, sim.solver


def main():
    device = sys.argv[1] if len(sys.argv) > 1 else "cuda"
    wp.init()
    bad = 0
    for case in CASES:
        a, sa = run(device, *case, captured=True)
        b, sb = run(device, *case, captured=False)
        diff = {k: float(np.max(np.abs(a[k].astype(np.float64) - b[k].astype(np.float64)))) for k in a
                if not np.array_equal(a[k], b[k])}
        ok = not diff
        bad += not ok
        print(case, "particles", a["x"].shape[0], "captured:", sa._reorder_graph is not None,
              "error:", sa.reorder_graph_error, "graph_mode:", sa.graph_mode, "captures:", sa.captures,
              "bitwise equal" if ok else f"DIFFER {diff}", flush=True)
    print("all equal" if bad == 0 else f"{bad} cases differ")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
