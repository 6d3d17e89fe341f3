#!/usr/bin/env bash
# Cylinder array at the liquid's real sound speed on a GPU (issue 6), after Warp has been staged
# (apps/gpu_bench.sh): times 1000 steps of each case first, then runs, in order, the cases whose predicted
# wall time (steps to the end time x measured time per step) fits in what is left of CYL_DEADLINE seconds.
#
#   bash .dev2/install.sh && export PYTHONPATH=/tmp/site:$PWD && CYL_CASES="0.5:80:1 0.3:80:1" bash apps/gpu_cylinders.sh $OUT
#
# CYL_CASES: d/s:n:zeta triples (MUSCL, paraffin, float64). Each case writes OUT/cyl_<d/s>_<n>_<zeta>/.
# CYL_INTEGRATOR (heun | leapfrog, default heun), CYL_TVISC (end time in s^2 / nu, default 0.5), CYL_FLOOR
# (SolverConfig.muscl_floor, default 0; 0.05 keeps uncorrected MUSCL steady at the real c0: docs/verification.md),
# CYL_FORM (SolverConfig.viscous_form of the run, default normalised; the probe uses the default), CYL_BODY
# (the scene's body_particles, default the scene's).
set -uo pipefail
OUT=${1:?usage: bash apps/gpu_cylinders.sh OUTDIR}
mkdir -p "$OUT"
PY=${PYTHON:-python3}
CASES=${CYL_CASES:-"0.5:80:1 0.3:80:1 0.5:20:1 0.5:20:0"}
DEADLINE=${CYL_DEADLINE:-540}
INTEG=${CYL_INTEGRATOR:-heun}
TVISC=${CYL_TVISC:-0.5}
FLOOR=${CYL_FLOOR:-0}
FORM=${CYL_FORM:-normalised}
BODY=${CYL_BODY:+--body-particles $CYL_BODY}
export WARP_CACHE_PATH=${WARP_CACHE_PATH:-/tmp/warp-kernel-cache} PYTHONUNBUFFERED=1
LOG="$OUT/cylinders.log"
T0=$SECONDS
nvidia-smi --query-gpu=name,memory.total,driver_version --format=csv > "$LOG" 2>&1 || true
for c in $CASES; do
  IFS=: read -r dos n zeta <<< "$c"
  left=$((DEADLINE - (SECONDS - T0)))
  need=$($PY - "$dos" "$n" "$zeta" "${CYL_DEVICE:-cuda}" "$INTEG" "$TVISC" "$FLOOR" <<'PY' 2>> "$LOG"
import sys, time
import warp as wp
wp.config.quiet = True
from warp_csph import Simulation, SolverConfig, scenes
dos, n, zeta = float(sys.argv[1]), int(sys.argv[2]), float(sys.argv[3])
entry = scenes.get("cylinder_array")
p = entry.params(n=n, d_over_s=dos, c0_factor=1.0, t_visc=float(sys.argv[6]))
sim = Simulation(entry.build(p), SolverConfig(scheme="muscl", zeta=zeta, integrator=sys.argv[5],
                                                  muscl_floor=float(sys.argv[7])),
                 device=sys.argv[4])
sim.run(steps=200)
wp.synchronize()
t = time.perf_counter()
sim.run(steps=1000)
wp.synchronize()
per = (time.perf_counter() - t) / 1000
steps = sim.scene.end_time / (sim.t / sim.step_count)
print(f"probe d/s={dos} n={n} zeta={zeta}: {sim.n_particles} particles, {per * 1e6:.1f} us/step, "
      f"~{steps:.3g} steps to t_end -> {steps * per:.0f} s", file=sys.stderr)
print(int(steps * per * 1.1 + 30))
PY
  )
  need=$(echo "$need" | tail -n 1)  # Warp's start-up banner may precede it
  if [ -z "$need" ] || [ "$need" -gt "$left" ]; then echo "# $c: skipped (needs ${need:-?} s, $left s left)" >> "$LOG"; continue; fi
  echo "# $c: run (predicted $need s, $left s left)" >> "$LOG"
  timeout --kill-after=5 "$left" $PY apps/cylinder_array.py --device "${CYL_DEVICE:-cuda}" --n "$n" --d-over-s "$dos" --c0-factor 1 \
      --zeta "$zeta" --integrator "$INTEG" --t-visc "$TVISC" --muscl-floor "$FLOOR" --viscous-form "$FORM" $BODY --out "$OUT/cyl_${dos}_${n}_${zeta}" >> "$LOG" 2>&1
  echo "# $c: exit $? at $((SECONDS - T0)) s" >> "$LOG"
done
tail -n 20 "$LOG"
