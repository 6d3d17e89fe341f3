#!/usr/bin/env bash
# one call (~310 s): lanes correctness (2D), 2D leapfrog 1M / 16M with two lanes and one, then (unless SPHERE=0, ~190 s
# without it) the n = 12 settling sphere (MUSCL, zeta 1 and 0). Staged beside install.sh in .dev2/ with det_lanes.py, variant.py
OUT=$1
export PYTHONPATH=/tmp/site:$PWD WARP_CACHE_PATH=/tmp/warp-kernel-cache PYTHONUNBUFFERED=1
nvidia-smi --query-gpu=name,driver_version,clocks.max.sm --format=csv > $OUT/gpu.txt 2>&1
date -u > $OUT/t0.txt
timeout 60 python .dev2/det_lanes.py --quick > $OUT/det.jsonl 2> $OUT/det.err
date -u >> $OUT/t0.txt
B="--device cuda --dims 2 --sizes 1M 16M --scheme csph muscl --integrator leapfrog --repeats 2 --no-baselines --json"
LANES=2 timeout 55 python .dev2/variant.py $B > $OUT/b2_lanes2.jsonl 2> $OUT/b2_lanes2.err
date -u >> $OUT/t0.txt
LANES=1 timeout 45 python .dev2/variant.py $B > $OUT/b2_lanes1.jsonl 2> $OUT/b2_lanes1.err
date -u >> $OUT/t0.txt
[ "${SPHERE:-1}" = 0 ] && exit 0
for z in 1 0; do
  (timeout 120 python apps/falling_sphere.py --device cuda --n 12 --scheme muscl --zeta $z --set c0_factor=0.005 \
      --out $OUT/sph12_z$z > $OUT/sph12_z$z.log 2>&1; echo "z$z exit $? $(date -u)" >> $OUT/t0.txt) &
done
wait
