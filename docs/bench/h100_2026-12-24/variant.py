"""Run warp-csph bench with solver.PAIR_BLOCKS_PER_SM_CUDA from the environment (BPSM; default the code's)."""
import os
import sys

from warp_csph import solver

if "BPSM" in os.environ:
    solver.PAIR_BLOCKS_PER_SM_CUDA = int(os.environ["BPSM"])
from warp_csph.bench import main

sys.exit(main(sys.argv[1:]))
