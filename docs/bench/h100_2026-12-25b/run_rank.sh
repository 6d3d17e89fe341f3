#!/usr/bin/env bash
# issue 9 (2026-12-25): cell lists ordered by per-particle rank (rank_cells) against the per-cell insertion sort (oldref/,
# HEAD before it), CSPH leapfrog 1M and 16M, 3D then 2D, alternating new / old on one machine
set -u
OUT=$1; mkdir -p $OUT
export WARP_CACHE_PATH=/tmp/warp-kernel-cache PYTHONUNBUFFERED=1
nvidia-smi --query-gpu=name,memory.total,driver_version --format=csv > $OUT/gpu.txt 2>&1; date -u >> $OUT/gpu.txt
B="--device cuda --sizes 1M 16M --scheme csph --integrator leapfrog --repeats 3 --no-baselines --kernel-steps 20 --json"
for d in 3 2; do
  for v in new old; do
    s=$SECONDS
    if [ $v = new ]; then timeout 80 python -m warp_csph bench --dims $d $B > $OUT/${v}${d}.jsonl 2> $OUT/${v}${d}.err
    else (cd oldref && PYTHONPATH=/tmp/site:$PWD timeout 80 python -m warp_csph bench --dims $d $B > $OUT/${v}${d}.jsonl 2> $OUT/${v}${d}.err); fi
    echo "$v dims $d exit $? after $((SECONDS-s)) s" >> $OUT/gpu.txt
    python3 - $OUT/${v}${d}.jsonl $v <<'PY'
import json, sys
rs = [json.loads(l) for l in open(sys.argv[1]) if l.startswith("{")]
for r in rs:
    k = {n.split("__")[-1]: round(ms, 4) for n, (ms, c) in r["kernels_ms"].items() if "cells" in n}
    print(sys.argv[2], r["dim"], r["particles"], "%.4f ns/particle-step" % (r["step_ms"] * 1e6 / r["particles"]), k, flush=True)
if len(rs) == 2:
    print(sys.argv[2], "1M/16M %.4f" % ((rs[0]["step_ms"] / rs[0]["particles"]) / (rs[1]["step_ms"] / rs[1]["particles"])))
PY
  done
done
date -u >> $OUT/gpu.txt; cat $OUT/gpu.txt
