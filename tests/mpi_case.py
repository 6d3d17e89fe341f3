"""Driver of tests/test_mpi.py: one small run, on one process or under ``mpiexec -n R`` (then distributed by
``warp_csph.distributed``); rank 0 saves the final fields in original particle order, the conservation totals
at the start and the end, and the migration count to an .npz file.

    python tests/mpi_case.py CASE STEPS OUT.npz
"""

import sys

import numpy as np

from warp_csph import distributed, scenes
from warp_csph.config import SolverConfig
from warp_csph.logging_setup import quiet_warp
from warp_csph.materials import ideal_gas
from warp_csph.scene import Domain, ParticleSet, Scene
from warp_csph.simulation import Simulation

FIELDS = ("x", "v", "rho", "E", "p", "pid")


def advect_scene(n: int = 120) -> Scene:
    """A sound wave rho = 1 + 0.2 sin(2 pi x) [kg/m^3], p = rho^1.4 [Pa] in a gas (gamma 1.4) moving at 2 m/s
    (Mach 1.7) through the periodic box [0, 1) m: every particle crosses slab boundaries and the wrap."""
    dx = 1.0 / n
    x = (np.arange(n) + 0.5) * dx
    rho = 1.0 + 0.2 * np.sin(2.0 * np.pi * x)
    scene = Scene(name="advect", dim=1, domain=Domain(lo=(0.0,), hi=(1.0,), periodic=(True,)),
                  materials={"gas": ideal_gas(1.4)}, end_time=1.0, params={})
    scene.add(ParticleSet("gas", x=x, v=2.0, rho=rho, p=rho**1.4, m=rho * dx))
    return scene


CASES = {  # name: (scene builder, solver options)
    "shock_csph": (lambda: scenes.get("shock_tube").build(scenes.get("shock_tube").params(n=100)), {"scheme": "csph"}),
    "shock_muscl": (lambda: scenes.get("shock_tube").build(scenes.get("shock_tube").params(n=100)), {"scheme": "muscl"}),
    "shear_csph": (lambda: scenes.get("shear_layer").build(scenes.get("shear_layer").params(nx=32, ny=8)),
                   {"scheme": "csph"}),
    "shear_muscl": (lambda: scenes.get("shear_layer").build(scenes.get("shear_layer").params(nx=32, ny=8)),
                    {"scheme": "muscl"}),
    "advect": (advect_scene, {"scheme": "csph"}),
    "piston_muscl": (lambda: scenes.get("elastic_piston").build(scenes.get("elastic_piston").params(n=100)),
                     {"scheme": "muscl"}),
}
for _name in ("shock_csph", "shock_muscl", "shear_csph", "shear_muscl", "advect", "piston_muscl"):  # the same under the leapfrog
    CASES[_name + "_lf"] = (CASES[_name][0], dict(CASES[_name][1], integrator="leapfrog"))


def main(case: str, steps: int, out: str):
    quiet_warp()
    build, opts = CASES[case]
    sim = distributed.maybe_distribute(Simulation(build(), SolverConfig(precision="f64", **opts), device="cpu"),
                                       rebalance_every=7)
    t0 = sim.totals()
    initial = {k: sim.field(k) for k in FIELDS}
    sim.run(steps=steps)
    t1 = sim.totals()
    final = {k: sim.field(k) for k in FIELDS}
    sv = sim.solver
    comm = getattr(sim, "comm", None)
    migrated = comm.allreduce(sv.migrated) if comm is not None else 0
    counts = comm.allgather(sim.state.n) if comm is not None else [sim.state.n]
    if getattr(sim, "is_root", True):
        np.savez(out, t=sim.t, steps=sim.step_count, migrated=migrated, counts=np.array(counts),
                 **{f"initial_{k}": v for k, v in initial.items()}, **{f"final_{k}": v for k, v in final.items()},
                 **{f"start_{k}": np.asarray(v) for k, v in t0.items()}, **{f"end_{k}": np.asarray(v) for k, v in t1.items()})


if __name__ == "__main__":
    main(sys.argv[1], int(sys.argv[2]), sys.argv[3])
