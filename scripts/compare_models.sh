#!/usr/bin/env bash
# Model selection on the validation family (docs/NETWORKS.md, "Choosing a model"): each model
# folder given, and the planners without networks, under the suites' rule (anytime until ≤ 1.2 ×
# the expert's cost, or 10 s; seeds 1-2), on every problem of the 20 validation worlds. One
# bench folder per (model, planner) under OUT; rerun to resume. Prints a summary table.
# Usage: scripts/compare_models.sh SYSTEM OUT MODEL_DIR... [-- PLANNER...]
set -euo pipefail
cd "$(dirname "$0")/.."
system=${1:?usage: scripts/compare_models.sh SYSTEM OUT MODEL_DIR... [-- PLANNER...]}
out=${2:?usage: scripts/compare_models.sh SYSTEM OUT MODEL_DIR... [-- PLANNER...]}
shift 2
models=()
planners=(mpnet-tree mpnet-path)
while [ $# -gt 0 ]; do
  if [ "$1" = -- ]; then shift; planners=("$@"); break; fi
  models+=("$1"); shift
done
B=${MPCMPNET:-build/mpcmpnet}  # MPCMPNET: another binary, e.g. a copy that rebuilds cannot touch
V=(--worlds "data/validation/worlds/$system" --dataset "data/validation/$system" --role test
   --world-ids 200-219 --seeds 1,2 --anytime --stop-at-reference --reference-factor 1.2
   --time-limit 10 --jobs 1 --quiet)
for p in "${planners[@]}"; do
  for m in "${models[@]}"; do
    OPENBLAS_NUM_THREADS=1 $B bench "${V[@]}" --planners "$p" --params "$p={\"model\":\"$m\"}" \
      --out "$out/$(basename "$m")/$p" >/dev/null
  done
  OPENBLAS_NUM_THREADS=1 $B bench "${V[@]}" --planners "$p-nolearn" --out "$out/nolearn/$p" >/dev/null
done
python3 - "$out" <<'PY'
import json, pathlib, statistics, sys
root = pathlib.Path(sys.argv[1])
print(f"{'model':28s} {'planner':12s} {'runs':>5s} {'mean s':>8s} {'median s':>9s} {'reached':>8s} {'cost/ref':>9s} {'iterations':>10s}")
for rows in sorted(root.glob("*/*/rows.jsonl")):
    r = [json.loads(l) for l in open(rows)]
    t = [x["time_to_reference"] if x["time_to_reference"] is not None else 10.0 for x in r]
    c = [x["final_cost"] / x["reference_cost"] for x in r if x["success"]]
    print(f"{rows.parent.parent.name:28s} {rows.parent.name:12s} {len(r):5d} {statistics.mean(t):8.3f} {statistics.median(t):9.3f} "
          f"{sum(x['time_to_reference'] is not None for x in r) / len(r):8.1%} {statistics.mean(c):9.3f} {statistics.mean(x['iterations'] for x in r):10.0f}")
PY
