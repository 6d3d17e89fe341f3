#!/usr/bin/env bash
# call B: 3D leapfrog 1M / 4M / 16M with two lanes and one; 2D repeat of lanes 2 for run-to-run spread
OUT=$1
export PYTHONPATH=/tmp/site:$PWD
B3="--device cuda --dims 3 --sizes 4M 1M 16M --scheme csph muscl --integrator leapfrog --repeats 3 --no-baselines --json"
LANES=2 timeout 200 python .dev2/variant.py $B3 > $OUT/b3_lanes2.jsonl 2> $OUT/b3_lanes2.err
date -u >> $OUT/t0.txt
LANES=1 timeout 200 python .dev2/variant.py $B3 > $OUT/b3_lanes1.jsonl 2> $OUT/b3_lanes1.err
date -u >> $OUT/t0.txt
