#!/usr/bin/env bash
# call 3 (13th session): settling / towed sphere on the GPU, jobs side by side on the one card, each with --progress
OUT=$1
export PYTHONPATH=/tmp/site:$PWD WARP_CACHE_PATH=/tmp/warp-kernel-cache PYTHONUNBUFFERED=1
L=${SPH_LIMIT:-560}
date -u > $OUT/t0.txt
FS="python apps/falling_sphere.py --device cuda --progress --set c0_factor=0.005"
j() { name=$1; shift; (timeout $L $FS "$@" --out $OUT/$name > $OUT/$name.log 2>&1; echo "$name exit $? $(date -u)" >> $OUT/t0.txt) & }
j s16_muscl_z1 --n 16 --scheme muscl --zeta 1
j s16_muscl_z0 --n 16 --scheme muscl --zeta 0
j s12_muscl_z1 --n 12 --scheme muscl --zeta 1
j s16_csph_z1 --n 16 --scheme csph --zeta 1
j t16_csph_z0 --n 16 --scheme csph --zeta 0 --set mode=towed --set t_visc=3
j t16_muscl_z0 --n 16 --scheme muscl --zeta 0 --set mode=towed --set t_visc=3
wait
