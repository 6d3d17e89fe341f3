#!/usr/bin/env bash
# call A: lanes correctness, 2D leapfrog linearity (two lanes / one lane / 7f96284 in .old: before the leapfrog predictor)
OUT=$1
# staged in .dev2/ beside install.sh (cp docs/bench/pair_lanes/*.py docs/bench/pair_lanes/*.sh .dev2/); the working tree
# has pair_lanes.patch applied and .old/ holds 7f96284 (git archive 7f96284 warp_csph assets | tar x -C .old)
export PYTHONPATH=/tmp/site:$PWD
nvidia-smi --query-gpu=name,driver_version,clocks.max.sm --format=csv > $OUT/gpu.txt 2>&1
date -u > $OUT/t0.txt
timeout 150 python .dev2/det_lanes.py > $OUT/det.jsonl 2> $OUT/det.err
date -u >> $OUT/t0.txt
B="--device cuda --dims 2 --sizes 4M 1M 16M --scheme csph muscl --integrator leapfrog --repeats 3 --no-baselines --json"
LANES=2 timeout 150 python .dev2/variant.py $B > $OUT/b2_lanes2.jsonl 2> $OUT/b2_lanes2.err
date -u >> $OUT/t0.txt
LANES=1 timeout 120 python .dev2/variant.py $B > $OUT/b2_lanes1.jsonl 2> $OUT/b2_lanes1.err
date -u >> $OUT/t0.txt
(cd .old && PYTHONPATH=/tmp/site:$PWD timeout 150 python -m warp_csph bench $B > $OUT/b2_old.jsonl 2> $OUT/b2_old.err)
date -u >> $OUT/t0.txt
