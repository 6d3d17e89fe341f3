#!/usr/bin/env bash
# issue 9 (2026-12-25): the captured reordering: bitwise check against the eager one, then run_k.sh (the step kernel by kernel)
set -u
OUT=$1; mkdir -p $OUT
export WARP_CACHE_PATH=/tmp/warp-kernel-cache PYTHONUNBUFFERED=1
s=$SECONDS; timeout 200 python docs/bench/h100_2026-12-25b/check_reorder_graph.py cuda > $OUT/check.log 2>&1
echo "check exit $? after $((SECONDS-s)) s" >> $OUT/check.log
grep -v "^Module\|^   \|^Warp" $OUT/check.log
bash docs/bench/h100_2026-12-25b/run_k.sh $OUT/k
