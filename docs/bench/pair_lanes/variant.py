"""Run warp-csph bench with PAIR_LANES_CUDA from the environment (LANES, default the code's)."""
import os, sys
from warp_csph import solver as S
if "LANES" in os.environ:
    S.PAIR_LANES_CUDA = int(os.environ["LANES"])
from warp_csph.bench import main
sys.exit(main(sys.argv[1:]))
