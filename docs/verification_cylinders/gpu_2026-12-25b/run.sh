#!/usr/bin/env bash
# issue 6 (2026-12-25, thirtieth session): why does K rise through the real-c0 cylinder runs? Neither L^-1
# gradients nor shifting held it (gpu_2026-12-25). Discriminators, all d/s 0.5, 80 across, MUSCL zeta 1, floor
# 0.05, normalised pair, paraffin, float64, side by side on one GPU (CASES picks them, default "A B C D"):
#  A, B, C. the leapfrog at c0 / 100, c0 / 10, c0 / 3: does the rise scale with the sound speed (the scheme
#     viscosity k Z D is proportional to c0; so are the steps per viscous time)?
#  D. Heun at c0 / 3, against C: is it the integrator (the leapfrog damps stably only to half Heun's step)?
#  E. Heun at the real c0 (394 000 steps of two evaluations: ~5 min alone)
# A case cut by LIMIT (seconds, default 380) keeps its samples in its log.
# Usage (after the Warp staging): bash docs/verification_cylinders/gpu_2026-12-25b/run.sh OUT
set -u
OUT=$1; mkdir -p $OUT
export WARP_CACHE_PATH=/tmp/warp-kernel-cache PYTHONUNBUFFERED=1
nvidia-smi --query-gpu=name,memory.total,driver_version,uuid --format=csv > $OUT/gpu.txt 2>&1; date -u >> $OUT/gpu.txt
A="--device cuda --n 80 --zeta 1 --d-over-s 0.5 --t-visc 0.5 --muscl-floor 0.05 --viscous-form normalised"
L=${LIMIT:-380}
declare -A ARGS=([A]="--c0-factor 0.01 --integrator leapfrog" [B]="--c0-factor 0.1 --integrator leapfrog"
                 [C]="--c0-factor 0.3333333333 --integrator leapfrog" [D]="--c0-factor 0.3333333333 --integrator heun"
                 [E]="--c0-factor 1 --integrator heun")
for k in ${CASES:-A B C D}; do
  timeout $L python apps/cylinder_array.py $A ${ARGS[$k]} --out $OUT/$k > $OUT/$k.log 2>&1 &
done
wait
date -u >> $OUT/gpu.txt
cd $OUT && grep -h "^cylinder_array" *.log | tee $OUT/summary.log
tar czf cyl_all.tgz ${CASES:-A B C D} *.log && rm -rf ${CASES:-A B C D} ?.log
