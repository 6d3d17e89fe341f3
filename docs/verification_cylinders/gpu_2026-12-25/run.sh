#!/usr/bin/env bash
# issue 6 (2026-12-25, twenty-ninth session): three cylinder-array runs side by side on one GPU (MUSCL zeta 1, real
# sound speed, leapfrog, muscl_floor 0.05, float64, 80 across, paraffin), each its own process:
#  a. d/s 0.5 to t_visc 1.0 with the table's k: does the flow rate keep drifting after t_visc 0.5 (K +1.0 % there)?
#  b. d/s 0.3 to t_visc 0.5 with muscl_k='arrangement' (each particle's k from its neighbours as they are):
#     does a k that follows the near-body arrangement stop the drift of U (table k: -3.2 % by K, U drifting)?
#  c. d/s 0.5 to t_visc 0.5 with muscl_k='arrangement'
# Usage (after the Warp staging): bash docs/verification_cylinders/gpu_2026-12-25/run.sh OUT
set -u
OUT=$1; mkdir -p $OUT
export WARP_CACHE_PATH=/tmp/warp-kernel-cache PYTHONUNBUFFERED=1
nvidia-smi --query-gpu=name,memory.total,driver_version,uuid --format=csv > $OUT/gpu.txt 2>&1; date -u >> $OUT/gpu.txt
A="--device cuda --n 80 --zeta 1 --c0-factor 1 --integrator leapfrog --muscl-floor 0.05 --viscous-form normalised"
L=${LIMIT:-540}
timeout $L python apps/cylinder_array.py $A --d-over-s 0.5 --t-visc 1.0 --muscl-k table --out $OUT/a > $OUT/a.log 2>&1 &
timeout $L python apps/cylinder_array.py $A --d-over-s 0.3 --t-visc 0.5 --muscl-k arrangement --out $OUT/b > $OUT/b.log 2>&1 &
timeout $L python apps/cylinder_array.py $A --d-over-s 0.5 --t-visc 0.5 --muscl-k arrangement --out $OUT/c > $OUT/c.log 2>&1 &
wait
date -u >> $OUT/gpu.txt
grep -h "^cylinder_array" $OUT/a.log $OUT/b.log $OUT/c.log | tee $OUT/summary.log
cd $OUT && tar czf cyl_all.tgz a b c *.log && rm -rf a b c a.log b.log c.log
