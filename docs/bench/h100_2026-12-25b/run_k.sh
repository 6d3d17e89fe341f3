#!/usr/bin/env bash
# issue 9 (2026-12-25, twenty-seventh session): the whole step kernel by kernel (bench --kernel-steps 20: CUDA events
# around every launch of 20 eager steps, one reordering among them), 2D and 3D leapfrog, CSPH and MUSCL, 1M / 4M / 16M
set -u
OUT=$1; mkdir -p $OUT
export WARP_CACHE_PATH=/tmp/warp-kernel-cache PYTHONUNBUFFERED=1
nvidia-smi --query-gpu=name,memory.total,driver_version --format=csv > $OUT/gpu.txt 2>&1
git rev-parse --short HEAD >> $OUT/gpu.txt 2>&1; date -u >> $OUT/gpu.txt
B="--device cuda --sizes 1M 4M 16M --scheme csph muscl --integrator leapfrog --repeats 3 --no-baselines --kernel-steps 20 --json"
for d in 2 3; do
  s=$SECONDS; timeout 240 python -m warp_csph bench --dims $d $B > $OUT/k${d}.jsonl 2> $OUT/k${d}.err
  echo "dims $d exit $? after $((SECONDS-s)) s" >> $OUT/gpu.txt
done
date -u >> $OUT/gpu.txt; cat $OUT/gpu.txt; tail -3 $OUT/k*.err
python3 - $OUT/k2.jsonl $OUT/k3.jsonl <<'PY'
import json, sys
for f in sys.argv[1:]:
    for line in open(f):
        try: r = json.loads(line)
        except Exception: continue
        k = r["kernels_ms"]; n = r["particles"]
        print(r["dim"], r["scheme"], n, "step %.4f ms, kernels %.4f ms, launches %.1f" % (r["step_ms"], r["kernels_sum_ms"] or 0, sum(c for _, c in k.values())))
        for name, (ms, c) in list(k.items())[:12]:
            print("   %-60s %9.4f ms %5.2f /step %.4f ns" % (name[:60], ms, c, ms * 1e6 / n))
PY
