#!/usr/bin/env bash
# GPU benchmark run (issue 9): 3D and 2D periodic boxes at 1M, 4M and 16M particles, float32, with the
# plain-WCSPH and Warp-example baselines. Runs on the GPU machine after Warp has been staged:
#
#   bash .dev2/install.sh && export PYTHONPATH=/tmp/site:$PWD && bash apps/gpu_bench.sh $OUT
#
# Needs only python3 with numpy and Warp on PYTHONPATH (warp_csph is imported from the checkout, not installed).
# Writes into OUTDIR (at most 6 files, so that the device tool brings them all back):
#   bench.jsonl         one JSON object per case, flushed as each case ends (a timeout keeps the finished cases):
#                       inviscid water (csph + muscl, loops graph/eager/step for csph), then the extra cases
#                       (viscous water, the elastic aluminium box, the other hash-cell subdivision per dimension)
#   bench_before.jsonl  with BENCH_BEFORE=DIR: the same cases timed with an older checkout's harness and solver
#                       (DIR/warp_csph, DIR/assets; apps/bench_checkout.py), first, on the same card
#   bench.log           machine, versions, nvidia-smi, stderr, exit codes, the Markdown tables
# A first tiny run of every case kind compiles all kernels into the cache (BENCH_LIMIT_COMPILE seconds), then
# each part runs under its own time limit (BENCH_LIMIT_3D / _2D / _EXTRA seconds), all of them within
# BENCH_DEADLINE seconds (default 420; later parts are cut short or skipped). BENCH_STEPS: timed steps per case (default 20); BENCH_SIZES (default "1M 4M 16M");
# BENCH_SCHEMES (default "csph muscl"); BENCH_EXTRA=0 skips the extra cases; BENCH_DEVICE (default cuda;
# BENCH_DEVICE=cpu BENCH_SIZES=512 is a dry run on a laptop).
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
BEFORE=${BENCH_BEFORE:-}
export WARP_CACHE_PATH=${WARP_CACHE_PATH:-/tmp/warp-kernel-cache}
export PYTHONUNBUFFERED=1
: > "$JSON"
small=$(echo "$SIZES" | awk '{print $1}')
large=$(echo "$SIZES" | awk '{print $NF}')
ORDERED="$large $(echo "$SIZES" | awk '{$NF=""; print}')"  # largest first: a part cut short keeps it
{
  echo "# gpu_bench.sh $(date -u +%Y-%m-%dT%H:%M:%SZ) on $(hostname): device=$DEVICE steps=$STEPS sizes=$SIZES schemes=$SCHEMES before=${BEFORE:-none}"
  nvidia-smi --query-gpu=name,memory.total,clocks.max.sm,clocks.max.mem,driver_version --format=csv 2>&1 || true
  $PY -c "import sys, numpy, warp; print('python', sys.version.split()[0], 'numpy', numpy.__version__, 'warp', warp.__version__)"
  $PY -c "import warp_csph.bench, sys; bad = [m for m in ('matplotlib', 'tqdm', 'h5py', 'viser') if m in sys.modules]; print('heavy imports:', bad or 'none')"
  nvidia-smi 2>&1 || true
} > "$LOG" 2>&1

T0=$SECONDS
DEADLINE=${BENCH_DEADLINE:-420}  # seconds for the whole script: later parts get what is left (or are skipped)
limit_for() {  # a part's own limit, cut to what is left before the deadline (0: skip)
  local left=$((DEADLINE - (SECONDS - T0)))
  if [ "$left" -lt 15 ]; then echo 0; elif [ "$1" -lt "$left" ]; then echo "$1"; else echo "$left"; fi
}

bench() {  # label, time limit [s], output file, then the bench arguments
  local label=$1 limit start=$SECONDS out=$3
  limit=$(limit_for "$2")
  shift 3
  if [ "$limit" = 0 ]; then echo "# $label: skipped (deadline)" >> "$LOG"; return; fi
  timeout --kill-after=5 "$limit" $PY -m warp_csph.bench --device "$DEVICE" --precision f32 --json "$@" \
      >> "$out" 2>> "$LOG"
  echo "# $label: exit $? after $((SECONDS - start)) s (limit $limit s)" >> "$LOG"
}

before() {  # label, time limit [s], then the bench arguments: an older checkout on the same card
  local label=$1 limit start=$SECONDS
  limit=$(limit_for "$2")
  shift 2
  if [ -z "$BEFORE" ]; then return; fi
  if [ "$limit" = 0 ]; then echo "# before $label: skipped (deadline)" >> "$LOG"; return; fi
  timeout --kill-after=5 "$limit" $PY apps/bench_checkout.py "$BEFORE" --device "$DEVICE" --precision f32 \
      --steps "$STEPS" --json "$@" >> "$OUT/bench_before.jsonl" 2>> "$LOG"
  echo "# before $label: exit $? after $((SECONDS - start)) s (limit $limit s)" >> "$LOG"
}
[ -n "$BEFORE" ] && : > "$OUT/bench_before.jsonl"

# compile the csph kernels once (tiny boxes, one step, both dimensions, both baselines and all three loops; the
# later parts compile their own kernels within their limits). Parts in order of priority: with a short
# BENCH_DEADLINE the tail is skipped.
bench "compile csph" "${BENCH_LIMIT_COMPILE:-90}" /dev/null --dims 3 2 --sizes 4096 --scheme csph \
    --material water --loop graph eager step --steps 1 --warmup 1 --phase-steps 1

# the table: inviscid water, csph with all three loops (graph first, with both baselines)
bench "3D csph" "${BENCH_LIMIT_3D:-90}" "$JSON" --dims 3 --sizes $ORDERED --scheme csph --steps "$STEPS" \
    --loop graph eager step
bench "2D csph" "${BENCH_LIMIT_2D:-60}" "$JSON" --dims 2 --sizes $ORDERED --scheme csph --steps "$STEPS" \
    --loop graph eager step

# before: the older checkout on the same cases (its own kernels, harness and neighbour grid)
before "3D water" 60 --material water --dims 3 --sizes $large $small --scheme csph
before "2D water" 40 --material water --dims 2 --sizes $large $small --scheme csph

# muscl (graph; the baselines are the csph cases')
case " $SCHEMES " in *" muscl "*)
  bench "3D muscl" "${BENCH_LIMIT_3D:-90}" "$JSON" --dims 3 --sizes $ORDERED --scheme muscl --steps "$STEPS" --no-baselines
  bench "2D muscl" "${BENCH_LIMIT_2D:-60}" "$JSON" --dims 2 --sizes $ORDERED --scheme muscl --steps "$STEPS" --no-baselines ;;
esac

if [ "${BENCH_EXTRA:-1}" != 0 ]; then
  # the elastic box (stress path), the other hash-cell subdivision per dimension (baselines too), viscous water
  bench "elastic" "${BENCH_LIMIT_EXTRA:-60}" "$JSON" --dims 3 2 --sizes $small $large --scheme csph \
      --steps "$STEPS" --material aluminium --no-baselines
  limit=$(limit_for "${BENCH_LIMIT_EXTRA:-60}")
  if [ "$limit" != 0 ]; then
    start=$SECONDS
    timeout --kill-after=5 "$limit" $PY -c "
import sys
from warp_csph.neighbors import NeighborGrid
NeighborGrid.SUBDIV = {d: 3 - s for d, s in NeighborGrid.SUBDIV.items()}  # the other subdivision (1 <-> 2)
from warp_csph import bench
sys.exit(bench.main(sys.argv[1:]))" --device "$DEVICE" --precision f32 --json --dims 3 2 --sizes $large \
        --scheme csph --steps "$STEPS" >> "$JSON" 2>> "$LOG"
    echo "# subdiv swapped: exit $? after $((SECONDS - start)) s (limit $limit s)" >> "$LOG"
  fi
  bench "viscous" "${BENCH_LIMIT_EXTRA:-60}" "$JSON" --dims 3 2 --sizes $large --scheme csph --steps "$STEPS" \
      --material water_viscous --no-baselines
  before "3D viscous" 40 --material water_viscous --dims 3 --sizes $large --scheme csph --no-baselines
fi
echo "# total $((SECONDS - T0)) s" >> "$LOG"

$PY - "$JSON" "$OUT/bench_before.jsonl" >> "$LOG" 2>&1 <<'PYEOF'
import json, os, sys
from warp_csph import bench
for path in sys.argv[1:]:
    if not os.path.exists(path):
        continue
    recs = [json.loads(line) for line in open(path) if line.startswith("{")]
    print(f"\n{path}: {len(recs)} cases\n")
    print(bench.table(recs))
    for r in recs:
        if r.get("loop_ms"):
            print(r["dim"], r.get("material"), r["scheme"], r["particles"], "subdiv", r.get("subdiv"),
                  "loops ms", {k: round(v, 3) for k, v in r["loop_ms"].items()}, r.get("loop_modes"),
                  "syncs/step", r.get("syncs_per_step"), "captures", r.get("captures_timed"),
                  "graph_error", r.get("graph_error"))
    if recs:
        r = recs[0]
        print(f"\ndevice {r['device']} ({r['device_name']}), warp {r['warp']}, {r['date']}, copy {r.get('copy_GBps')} GB/s")
PYEOF
tail -n 5 "$LOG"
