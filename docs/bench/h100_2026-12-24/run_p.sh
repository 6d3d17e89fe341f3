#!/usr/bin/env bash
# 19th session, call 2: 2D leapfrog 1M / 4M / 16M, CSPH and MUSCL, pair passes at 0 (one thread per particle),
# 16, 8, 4 and 2 blocks of 128 threads per SM (grid-stride)
OUT=$1
export PYTHONPATH=/tmp/site:$PWD WARP_CACHE_PATH=/tmp/warp-kernel-cache PYTHONUNBUFFERED=1
D=docs/bench/h100_2026-12-24
nvidia-smi --query-gpu=name,driver_version,clocks.max.sm --format=csv > $OUT/gpu.txt 2>&1
date -u > $OUT/t0.txt
B="--device cuda --dims 2 --sizes 1M 4M 16M --scheme csph muscl --integrator leapfrog --repeats 2 --no-baselines --json"
for b in 0 4 8 2 16; do
  BPSM=$b timeout ${T:-75} python $D/variant.py $B > $OUT/b2_bpsm$b.jsonl 2> $OUT/b2_bpsm$b.err
  echo "b2 bpsm$b $?" >> $OUT/t0.txt; date -u >> $OUT/t0.txt
done
