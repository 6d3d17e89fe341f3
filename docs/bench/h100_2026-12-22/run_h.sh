#!/usr/bin/env bash
# call 4: the 2D leapfrog bench of b6ef099 and 7f96284 with this Warp (is the 13 % slower 2D step Warp 1.20 or ours?), then n = 24 spheres
OUT=$1
export PYTHONPATH=/tmp/site:$PWD WARP_CACHE_PATH=/tmp/warp-kernel-cache PYTHONUNBUFFERED=1
mkdir -p $OUT/r; R=$OUT/r
date -u > $R/t0.txt
B="--device cuda --dims 2 --sizes 1M 4M 16M --scheme csph muscl --integrator leapfrog --repeats 2 --no-baselines --json"
for v in old_b6 old_7f; do
  (cd .dev2/$v && PYTHONPATH=/tmp/site:$PWD timeout 60 python -m warp_csph bench $B > $R/b2_$v.jsonl 2> $R/b2_$v.err)
  echo "$v $?" >> $R/t0.txt; date -u >> $R/t0.txt
done
timeout 40 python -m warp_csph bench $B > $R/b2_head.jsonl 2> $R/b2_head.err
echo "head $?" >> $R/t0.txt; date -u >> $R/t0.txt
L=${SPH_LIMIT:-440}
FS="python apps/falling_sphere.py --device cuda --progress --set c0_factor=0.005"
j() { name=$1; shift; (timeout $L $FS "$@" --out $R/$name > $R/$name.log 2>&1; echo "$name exit $? $(date -u)" >> $R/t0.txt) & }
j s24_muscl_z1 --n 24 --scheme muscl --zeta 1
j s24_muscl_z0 --n 24 --scheme muscl --zeta 0
wait
rm -f $R/*/*.png
tar czf $OUT/r.tgz -C $OUT r && rm -rf $R
