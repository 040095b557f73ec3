#!/usr/bin/env bash
# The held-out family (docs/DATA.md, "The held-out family"): 20 worlds per system drawn by the
# standard rules from their own seed (ids 100-119), and their test problems solved by the
# expert at the standard budget for reference costs. For final reporting only: nothing trains,
# tunes or selects on them. Resumable: rerun to continue.
# Usage: scripts/generate_heldout.sh [THREADS] [SYSTEM ...]
set -euo pipefail
cd "$(dirname "$0")/.."
threads=${1:-2}
shift || true
systems=("$@")
[ ${#systems[@]} -gt 0 ] || systems=(acrobot car cartpole quadrotor)
B=build/mpcmpnet
for s in "${systems[@]}"; do
  [ -f "data/heldout/worlds/$s/world_119.json" ] ||
    $B worlds generate --system "$s" --family heldout --out "data/heldout/worlds/$s"
  # The cart-pole's expert solves about half of its random problems: 20 per world keep about 10.
  n=10
  [ "$s" = cartpole ] && n=20
  $B data generate --system "$s" --worlds "data/heldout/worlds/$s" --split heldout --role test \
    --problems-per-world "$n" --out "data/heldout/$s" --threads "$threads"
done
