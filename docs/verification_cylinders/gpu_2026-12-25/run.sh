#!/usr/bin/env bash
# issue 6 (2026-12-25, twenty-ninth session): cylinder-array runs side by side on one GPU (MUSCL zeta 1, real
# sound speed, leapfrog, muscl_floor 0.05, float64, 80 across, paraffin), each its own process; CASES (default
# "d e f g") picks them:
#  a. d/s 0.5 to t_visc 1.0 with the table's k: does the flow rate keep drifting after t_visc 0.5 (K +1.0 % there)?
#  b. d/s 0.3 to t_visc 0.5 with muscl_k='arrangement' (each particle's k from its neighbours as they are):
#     does a k that follows the near-body arrangement stop the drift of U (table k: -3.2 % by K, U drifting)?
#  c. d/s 0.5 to t_visc 0.5 with muscl_k='arrangement'
#  d, e. d/s 0.5 / 0.3 to t_visc 0.5 with muscl_gradient='linear' (L^-1 gradients: ~40 % less growth of MUSCL's
#     scheme viscosity with the particles' disorder on the shear layer, docs/verification.md)
#  f, g. d/s 0.5 / 0.3 to t_visc 0.5 with particle shifting, A = 5 (SolverConfig.shifting: the arrangement kept
#     regular; on the jittered shear layer it took half of MUSCL's excess k away over one run)
#  h, i. d/s 0.5 / 0.3 to t_visc 0.5 with near_body='fade' (the near-body first-order flag fading with the distance
#     to the nearest body particle: at 40 across on the CPU no jump, half the rise; docs/verification.md)
#  j, k, l. d/s 0.5 to t_visc 0.5 with the table's k and the switch at c0 / 100, / 10, / 3 (the c0 scan: does the
#     rise of K scale with the near-body layer's CSPH k Z D, which grows with c0?)
#  m, n. d/s 0.5 at c0 and c0 / 3 with the Wendland C2 kernel at alpha 0.8 (at 40 across, c0 / 3, on the CPU it held
#     K steady where the cubic spline rose +1.0 point over the last quarter)
#  o, p. d/s 0.5 / 0.3 at c0 with the Wendland C2 kernel at alpha 0.8 and near_body='fade' (thirty-second session:
#     at 40 across, c0 / 3, on the CPU the fade took the Wendland's near-body over-correction from -26.2 to -15.9 %)
#  q, r. d/s 0.5 at c0 with muscl_k='floor' (the correction without MUSCL's own table part, which over-states MUSCL's
#     dissipation on a resolved flow; 40 across, c0 / 3, CPU: cubic -7.2 -> -2.4 %, Wendland -26.2 -> -19.5 %):
#     q the Wendland kernel at alpha 0.8 with the fade, r the cubic spline with the switch
#  s, t. the same at d/s 0.3
# (Run on 2026-12-25, thirtieth session, on one H200: d e f g, two at a time; g cut after 17 samples.)
# (Run on 2026-12-25, thirty-first session, on one H200 (GPU-31b5a2eb): h i k j together, LIMIT=530, all finished;
# then l alone, 47 s; then m n together on another H200 (GPU-fe9e4ec0), LIMIT=460, both finished.)
# (As run on 2026-12-25: only c, alone, to t_visc 0.3 with a 170 s limit: it did not finish, no result: the
# arrangement pass's two compiles took 63 s and the rest (at most 107 s) did not reach 236 000 steps: slower
# than 0.45 ms per step.)
# A case cut by LIMIT (seconds per case, default 540) keeps its samples in its log ("sample k/20 t= F= U=" lines).
# Usage (after the Warp staging): bash docs/verification_cylinders/gpu_2026-12-25/run.sh OUT
set -u
OUT=$1; mkdir -p $OUT
export WARP_CACHE_PATH=/tmp/warp-kernel-cache PYTHONUNBUFFERED=1
nvidia-smi --query-gpu=name,memory.total,driver_version,uuid --format=csv > $OUT/gpu.txt 2>&1; date -u >> $OUT/gpu.txt
A="--device cuda --n 80 --zeta 1 --c0-factor 1 --integrator leapfrog --muscl-floor 0.05 --viscous-form normalised"
L=${LIMIT:-540}
declare -A ARGS=([a]="--d-over-s 0.5 --t-visc 1.0 --muscl-k table"
                 [b]="--d-over-s 0.3 --t-visc 0.5 --muscl-k arrangement"
                 [c]="--d-over-s 0.5 --t-visc 0.5 --muscl-k arrangement"
                 [d]="--d-over-s 0.5 --t-visc 0.5 --muscl-gradient linear"
                 [e]="--d-over-s 0.3 --t-visc 0.5 --muscl-gradient linear"
                 [f]="--d-over-s 0.5 --t-visc 0.5 --shifting 5" [g]="--d-over-s 0.3 --t-visc 0.5 --shifting 5"
                 [h]="--d-over-s 0.5 --t-visc 0.5 --near-body fade" [i]="--d-over-s 0.3 --t-visc 0.5 --near-body fade"
                 [j]="--d-over-s 0.5 --t-visc 0.5 --c0-factor 0.01" [k]="--d-over-s 0.5 --t-visc 0.5 --c0-factor 0.1"
                 [l]="--d-over-s 0.5 --t-visc 0.5 --c0-factor 0.333"
                 [m]="--d-over-s 0.5 --t-visc 0.5 --kernel wendland --alpha 0.8"
                 [n]="--d-over-s 0.5 --t-visc 0.5 --kernel wendland --alpha 0.8 --c0-factor 0.333"
                 [o]="--d-over-s 0.5 --t-visc 0.5 --kernel wendland --alpha 0.8 --near-body fade"
                 [p]="--d-over-s 0.3 --t-visc 0.5 --kernel wendland --alpha 0.8 --near-body fade"
                 [q]="--d-over-s 0.5 --t-visc 0.5 --kernel wendland --alpha 0.8 --near-body fade --muscl-k floor"
                 [r]="--d-over-s 0.5 --t-visc 0.5 --muscl-k floor"
                 [s]="--d-over-s 0.3 --t-visc 0.5 --kernel wendland --alpha 0.8 --near-body fade --muscl-k floor"
                 [t]="--d-over-s 0.3 --t-visc 0.5 --muscl-k floor")
for k in ${CASES:-d e f g}; do
  timeout $L python apps/cylinder_array.py $A ${ARGS[$k]} --out $OUT/$k > $OUT/$k.log 2>&1 &
done
wait
date -u >> $OUT/gpu.txt
cd $OUT && grep -h "^cylinder_array" *.log | tee $OUT/summary.log
tar czf cyl_all.tgz ${CASES:-d e f g} *.log && rm -rf ${CASES:-d e f g} ?.log
