#!/usr/bin/env bash
# GPU benchmark run (issue 9): 3D and 2D periodic water boxes at 1M, 4M and 16M particles, float32, with the
# plain-WCSPH and Warp-example baselines. Runs on the GPU machine after Warp has been staged:
#
#   bash .dev2/install.sh && export PYTHONPATH=/tmp/site:$PWD && bash apps/gpu_bench.sh $OUT
#
# Needs only python3 with numpy and Warp on PYTHONPATH (warp_csph is imported from the checkout, not installed).
# Writes $OUT/bench.jsonl (one JSON object per case, flushed as each case ends, so a timeout keeps the finished
# cases), $OUT/bench.log (machine, versions, stderr, exit codes, the Markdown table) and $OUT/nvidia-smi.txt.
# A first tiny run of every case kind compiles all kernels into the cache (BENCH_LIMIT_COMPILE seconds), then
# each dimension runs under its own time limit (BENCH_LIMIT_3D / BENCH_LIMIT_2D seconds), so the whole run stays
# under ~8 minutes. BENCH_STEPS: timed steps per case (default 20); BENCH_SIZES (default "1M 4M 16M");
# BENCH_SCHEMES (default "csph muscl"); BENCH_DEVICE (default cuda; BENCH_DEVICE=cpu BENCH_SIZES=512 is a
# dry run on a laptop).
set -uo pipefail
OUT=${1:?usage: bash apps/gpu_bench.sh OUTDIR}
mkdir -p "$OUT"
PY=${PYTHON:-python3}
LOG="$OUT/bench.log"
JSON="$OUT/bench.jsonl"
STEPS=${BENCH_STEPS:-20}
SIZES=${BENCH_SIZES:-"1M 4M 16M"}
SCHEMES=${BENCH_SCHEMES:-"csph muscl"}
DEVICE=${BENCH_DEVICE:-cuda}
export WARP_CACHE_PATH=${WARP_CACHE_PATH:-/tmp/warp-kernel-cache}
: > "$JSON"
{
  echo "# gpu_bench.sh $(date -u +%Y-%m-%dT%H:%M:%SZ) on $(hostname): device=$DEVICE steps=$STEPS sizes=$SIZES schemes=$SCHEMES"
  nvidia-smi --query-gpu=name,memory.total,clocks.max.sm,clocks.max.mem,driver_version --format=csv 2>&1 || true
  $PY -c "import sys, numpy, warp; print('python', sys.version.split()[0], 'numpy', numpy.__version__, 'warp', warp.__version__)"
  $PY -c "import warp_csph.bench, sys; bad = [m for m in ('matplotlib', 'tqdm', 'h5py', 'viser') if m in sys.modules]; print('heavy imports:', bad or 'none')"
} > "$LOG" 2>&1
nvidia-smi > "$OUT/nvidia-smi.txt" 2>&1 || true

# compile every kernel once (tiny boxes, one step, both dimensions, all schemes, both baselines)
start=$SECONDS
# shellcheck disable=SC2086
timeout --kill-after=10 "${BENCH_LIMIT_COMPILE:-150}" $PY -m warp_csph.bench --device "$DEVICE" --dims 3 2 \
    --sizes 4096 --scheme $SCHEMES --precision f32 --steps 1 --warmup 0 --phase-steps 1 --json \
    > "$OUT/compile_run.jsonl" 2>> "$LOG"
echo "# compile run: exit $? after $((SECONDS - start)) s" >> "$LOG"

run_dim() {  # dim, time limit [s]
  local start=$SECONDS
  # shellcheck disable=SC2086
  timeout --kill-after=10 "$2" $PY -m warp_csph.bench --device "$DEVICE" --dims "$1" --sizes $SIZES \
      --scheme $SCHEMES --precision f32 --steps "$STEPS" --json >> "$JSON" 2>> "$LOG"
  echo "# dim $1: exit $? after $((SECONDS - start)) s (limit $2 s)" >> "$LOG"
}
run_dim 3 "${BENCH_LIMIT_3D:-200}"
run_dim 2 "${BENCH_LIMIT_2D:-150}"

$PY - "$JSON" >> "$LOG" 2>&1 <<'PYEOF'
import json, sys
from warp_csph import bench
recs = [json.loads(line) for line in open(sys.argv[1]) if line.startswith("{")]
print(f"\n{len(recs)} cases\n")
print(bench.table(recs))
if recs:
    r = recs[0]
    print(f"\ndevice {r['device']} ({r['device_name']}), warp {r['warp']}, {r['date']}")
PYEOF
tail -n 20 "$LOG"
