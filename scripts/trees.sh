#!/usr/bin/env bash
# The search-tree pictures of docs/RESULTS.md: plans that carry their final tree (plan
# --save-tree) under results/paper/trees, drawn by `mpcmpnet report` ("Search trees").
# Usage: scripts/trees.sh [build/mpcmpnet]
set -euo pipefail
bin=${1:-build/mpcmpnet}
out=results/paper/trees
mkdir -p "$out"
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
for sys in car acrobot; do
  "$bin" problems generate --world data/worlds/$sys/world_00.json --count 1 --seed 1 --out "$tmp/$sys.jsonl" >/dev/null
  for planner in sst mpnet-tree; do
    OPENBLAS_NUM_THREADS=1 "$bin" plan --world data/worlds/$sys/world_00.json --problems "$tmp/$sys.jsonl" --id 0 \
      --planner $planner --seed 1 --time-limit 60 --save-tree --out "$out/${sys}_${planner}.json"
  done
done
