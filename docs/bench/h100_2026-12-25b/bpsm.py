"""Issue 9 trial (prepared 2026-12-25, not run): `warp-csph bench` with the pair passes launched grid-stride on BPSM
blocks per SM (environment; 0 or unset: one thread per particle, as main), by wrapping SolverCSPH.pair_launch
(the ninth run's max_blocks.patch without editing the solver). docs/benchmarks.md, fifteenth run, lever (b).
Usage (repository root on PYTHONPATH): BPSM=8 python docs/bench/h100_2026-12-25b/bpsm.py --device cuda ...
"""
import os
import sys

import warp as wp

from warp_csph import solver
from warp_csph.bench import main

BPSM = int(os.environ.get("BPSM", "0"))


def pair_launch(self, kernel, n: int, args: list):
    dev = wp.get_device(self.model.device)
    blocks = BPSM * dev.sm_count if dev.is_cuda else 0
    wp.launch(kernel, n, args, device=dev, block_dim=solver.PAIR_BLOCK_CUDA if dev.is_cuda else 256, max_blocks=blocks)


if BPSM > 0:
    solver.SolverCSPH.pair_launch = pair_launch
sys.exit(main(sys.argv[1:]))
