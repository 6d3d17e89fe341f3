#!/usr/bin/env bash
# GPU production runs (issues 6 and 7) in one call, after Warp has been staged (see apps/gpu_bench.sh):
#
#   bash .dev2/install.sh && export PYTHONPATH=/tmp/site:$PWD && bash apps/gpu_production.sh $OUT
#
# Each job runs under its own time limit, all within PROD_DEADLINE seconds (default 540; later jobs are
# skipped). Everything a job writes goes to /tmp/prod/<job>; at the end the folder is packed into
# OUTDIR/production.tgz (the device tool brings back few files) next to OUTDIR/production.log.
# PROD_JOBS picks jobs (default: all, in this order of priority):
#   tin        tin jets, 2D, 256 / lambda, k a0 = 0.25 and 1, CSPH and MUSCL (float32)
#   shaped     shaped-charge liner, 16 particles through the liner, CSPH and MUSCL
#   cyl        cylinder array at the liquid's real sound speed, d/s = 0.5, 20 across, MUSCL, zeta 0 and 1
#   sphscan    settling sphere, 16 per diameter, MUSCL, side by side: one run per zeta:c0_factor pair of SPHSCAN
#              (default "1:0.005 0:0.005 1:0.01": the sound-speed scan that separates the scheme viscosity from
#              the curved body's discretization error, docs/verification_sphere.md)
#   egg3d      tin jets, 3D egg crate, 64 / lambda, k a0 = 1, MUSCL
#   rotcyl     rotating elastic cylinder, 20 particles per radius
#   sphere     settling sphere in glycerin, 24 per diameter, MUSCL zeta 1 (~480 000 particles, ~10 500 Heun steps;
#              cut at 24 of 40 samples in 420 s beside a second run, 2026-12-22: run it alone, with a full call)
#   visc       paraffin | glycerin shear layer at D = 0.5 and 0.25 um, U0 = 0.01 m/s, zeta = 1 (issue 4)
#   t8         paraffin | glycerin over the talk's t = 1-8 us at D = 1 um, U0 = 1 m/s, CSPH and MUSCL (MUSCL: 137 s alone
#              on an H200 at U0 = 0.01, 2026-12-24)
#   t8ak       the same with csph_k='arrangement', CSPH (MUSCL's k is the t8 case's)
#   t8fine     the same at D = 0.5 um, U0 = 0.01 m/s, MUSCL (286 000 steps, 317 s alone on an H200, 2026-12-24)
#   t8n        the talk's window at D = 1 um, U0 = 1 m/s with continuity='normalised', CSPH (arrangement k) and MUSCL
#   t8u1fine   the talk's window at D = 0.5 um, U0 = 1 m/s, MUSCL (the t8 case's second resolution; 332 s alone on an
#              H200, 2026-12-24)
#   t8csfine   the talk's window at D = 0.5 um, U0 = 0.01 m/s, CSPH (the t8_u001 case's second resolution; 204 s alone on
#              an H200, 2026-12-24)
#   t8w        the talk's window with the Wendland kernel at alpha 0.8 (cases *_wendland_zeta1), D = 1 um, U0 = 1 m/s:
#              CSPH with the table k and MUSCL (H100, 2026-12-25, side by side with t8wak and t8wfine: 278 / 454 s)
#   t8wak      the same, CSPH with the arrangement k (the registered case; 402 s beside three runs, 2026-12-25)
#   t8wfine    the Wendland window at D = 0.5 um, U0 = 0.01 m/s, CSPH, table k (518 s beside three runs, 2026-12-25)
#   dbmach     column collapse at twice the sound speed (mach_factor 20), MUSCL, n = 60 / 80 / 120, zeta 0 and 1: does the
#              converged front depend on c0? (no, for zeta 0: docs/verification.md, "The sound speed"; run on an H100
#              2026-12-25, the six runs side by side as here, 160-273 s each)
#   sph12      settling sphere, 12 per diameter, CSPH, zeta 0 and 1 (run on the CPU instead, 2026-12-24)
#   sphghost   settling sphere, 16 per diameter, wall_contact='ghost', side by side: CSPH zeta 0 and 1, MUSCL zeta 1
#              (the no-slip wall pairs solve M6 against the ghost: docs/verification_sphere.md; 170 s on an H100,
#              2026-12-24)
set -uo pipefail
OUT=${1:?usage: bash apps/gpu_production.sh OUTDIR}
mkdir -p "$OUT" /tmp/prod
PY=${PYTHON:-python3}
LOG="$OUT/production.log"
JOBS=${PROD_JOBS:-"tin shaped cyl visc t8 t8ak t8n sphere sphscan egg3d rotcyl t8fine t8u1fine t8csfine sph12 sphghost t8w t8wak t8wfine dbmach"}
export WARP_CACHE_PATH=${WARP_CACHE_PATH:-/tmp/warp-kernel-cache}
export PYTHONUNBUFFERED=1
T0=$SECONDS
DEADLINE=${PROD_DEADLINE:-540}
{
  echo "# gpu_production.sh $(date -u +%Y-%m-%dT%H:%M:%SZ) on $(hostname): jobs=$JOBS deadline=$DEADLINE s"
  nvidia-smi --query-gpu=name,memory.total,driver_version --format=csv 2>&1 || true
  $PY -c "import sys, numpy, warp; print('python', sys.version.split()[0], 'numpy', numpy.__version__, 'warp', warp.__version__)"
} > "$LOG" 2>&1

job() {  # name, limit [s], command...
  local name=$1 want=$2 left start=$SECONDS
  shift 2
  case " $JOBS " in *" $name "*) ;; *) return ;; esac
  left=$((DEADLINE - (SECONDS - T0)))
  if [ "$left" -lt 20 ]; then echo "# $name: skipped (deadline)" >> "$LOG"; return; fi
  [ "$want" -gt "$left" ] && want=$left
  mkdir -p "/tmp/prod/$name"
  echo "# $name: $* (limit $want s)" >> "$LOG"
  timeout --kill-after=5 "$want" "$@" >> "$LOG" 2>&1
  echo "# $name: exit $? after $((SECONDS - start)) s" >> "$LOG"
}

job tin 200 $PY apps/tin_jets.py --device cuda --precision f32 --n-lambda 256 --ka0 0.25 1.0 --schemes csph muscl \
    --out /tmp/prod/tin
job shaped 200 $PY apps/tin_jets.py --device cuda --precision f32 --no-tin --shaped-charge --n-thick 16 --color speed \
    --out /tmp/prod/shaped
job cyl 150 $PY apps/cylinder_array.py --device cuda --n 20 --d-over-s 0.5 --c0-factor 1 --zeta 0 1 \
    --out /tmp/prod/cyl
job visc 260 $PY -m warp_csph verify shear_paraffin_glycerin_u001_zeta1 --resolutions 960 1920 --schemes csph muscl \
    --device cuda --report /tmp/prod/visc
job t8 400 $PY -m warp_csph verify shear_paraffin_glycerin_t8_zeta1 --resolutions 1080 --schemes csph muscl --device cuda \
    --json --report /tmp/prod/t8
job t8ak 200 $PY -m warp_csph verify shear_paraffin_glycerin_t8_ak_zeta1 --resolutions 1080 --schemes csph --device cuda \
    --json --report /tmp/prod/t8ak
job t8n 420 $PY -m warp_csph verify shear_paraffin_glycerin_t8_ak_zeta1 --resolutions 1080 --schemes csph muscl \
    --continuity normalised --device cuda --json --report /tmp/prod/t8n
job sphere 540 $PY apps/falling_sphere.py --device cuda --n 24 --scheme muscl --zeta 1 --set c0_factor=0.005 --progress \
    --out /tmp/prod/sphere/settling_n24_muscl
sphscan() {
  local zc
  for zc in ${SPHSCAN:-1:0.005 0:0.005 1:0.01}; do
    $PY apps/falling_sphere.py --device cuda --n 16 --scheme muscl --zeta "${zc%%:*}" --set "c0_factor=${zc#*:}" \
      --progress --out "/tmp/prod/sphscan/z${zc%%:*}_c${zc#*:}" > "/tmp/prod/sphscan_z${zc%%:*}_c${zc#*:}.log" 2>&1 &
  done
  wait
}
export -f sphscan  # timeout runs programs, not functions
export PY
job sphscan 540 bash -c sphscan
job egg3d 120 $PY apps/tin_jets.py --device cuda --precision f32 --dim 3 --n-lambda 64 --ka0 1.0 --schemes muscl \
    --out /tmp/prod/egg3d
job rotcyl 120 $PY apps/rotating_cylinder.py --device cuda --n-radius 20 --out /tmp/prod/rotcyl
job t8fine 540 $PY -m warp_csph verify shear_paraffin_glycerin_t8_u001_zeta1 --resolutions 2160 --schemes muscl \
    --device cuda --json --report /tmp/prod/t8fine
job t8u1fine 540 $PY -m warp_csph verify shear_paraffin_glycerin_t8_zeta1 --resolutions 2160 --schemes muscl \
    --device cuda --json --report /tmp/prod/t8u1fine
job t8csfine 300 $PY -m warp_csph verify shear_paraffin_glycerin_t8_u001_zeta1 --resolutions 2160 --schemes csph \
    --device cuda --json --report /tmp/prod/t8csfine
job t8w 540 $PY -m warp_csph verify shear_paraffin_glycerin_t8_wendland_zeta1 --resolutions 1080 --schemes csph muscl \
    --device cuda --json --report /tmp/prod/t8w
job t8wak 300 $PY -m warp_csph verify shear_paraffin_glycerin_t8_ak_wendland_zeta1 --resolutions 1080 --schemes csph \
    --device cuda --json --report /tmp/prod/t8wak
job t8wfine 560 $PY -m warp_csph verify shear_paraffin_glycerin_t8_u001_wendland_zeta1 --resolutions 2160 --schemes csph \
    --device cuda --json --report /tmp/prod/t8wfine
dbmach() {
  local n z
  for n in 60 80 120; do
    for z in 0 1; do
      $PY apps/dam_break.py --device cuda --n $n --zeta $z --mach-factor 20 --out "/tmp/prod/dbmach/n${n}_z$z" \
        > "/tmp/prod/dbmach_n${n}_z$z.log" 2>&1 &
    done
  done
  wait
}
export -f dbmach
job dbmach 400 bash -c dbmach
job sph12 240 $PY apps/falling_sphere.py --device cuda --n 12 --scheme csph --zeta 0 1 --progress \
    --out /tmp/prod/sph12
sphghost() {
  local sz
  for sz in csph:0 csph:1 muscl:1; do
    $PY apps/falling_sphere.py --device cuda --n 16 --scheme "${sz%%:*}" --zeta "${sz#*:}" --wall-contact ghost \
      --progress --out "/tmp/prod/sphghost/${sz%%:*}_z${sz#*:}" > "/tmp/prod/sphghost_${sz%%:*}_z${sz#*:}.log" 2>&1 &
  done
  wait
}
export -f sphghost
job sphghost 560 bash -c sphghost
echo "# total $((SECONDS - T0)) s" >> "$LOG"
tar czf "$OUT/production.tgz" -C /tmp/prod .
ls -la "$OUT" >> "$LOG"
tail -n 30 "$LOG"
