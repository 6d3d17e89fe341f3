#!/usr/bin/env bash
# call 2 (13th session): lanes correctness (2D+3D, leapfrog+heun), 2D and 3D leapfrog 1M / 16M with two lanes and one
OUT=$1
export PYTHONPATH=/tmp/site:$PWD WARP_CACHE_PATH=/tmp/warp-kernel-cache PYTHONUNBUFFERED=1
nvidia-smi --query-gpu=name,driver_version,clocks.max.sm --format=csv > $OUT/gpu.txt 2>&1
date -u > $OUT/t0.txt
timeout 130 python .dev2/det_lanes.py > $OUT/det.jsonl 2> $OUT/det.err
echo "det $?" >> $OUT/t0.txt; date -u >> $OUT/t0.txt
B="--device cuda --dims 2 --sizes 1M 4M 16M --scheme csph muscl --integrator leapfrog --repeats 2 --no-baselines --json"
LANES=2 timeout 70 python .dev2/variant.py $B > $OUT/b2_lanes2.jsonl 2> $OUT/b2_lanes2.err
echo "b2l2 $?" >> $OUT/t0.txt; date -u >> $OUT/t0.txt
LANES=1 timeout 60 python .dev2/variant.py $B > $OUT/b2_lanes1.jsonl 2> $OUT/b2_lanes1.err
echo "b2l1 $?" >> $OUT/t0.txt; date -u >> $OUT/t0.txt
B3="--device cuda --dims 3 --sizes 1M 4M 16M --scheme csph muscl --integrator leapfrog --repeats 2 --no-baselines --json"
LANES=2 timeout 130 python .dev2/variant.py $B3 > $OUT/b3_lanes2.jsonl 2> $OUT/b3_lanes2.err
echo "b3l2 $?" >> $OUT/t0.txt; date -u >> $OUT/t0.txt
LANES=1 timeout 110 python .dev2/variant.py $B3 > $OUT/b3_lanes1.jsonl 2> $OUT/b3_lanes1.err
echo "b3l1 $?" >> $OUT/t0.txt; date -u >> $OUT/t0.txt
