#!/usr/bin/env bash
# A world family (docs/DATA.md, "World families"), drawn by the standard rules from the
# family's own seed, and its problems solved by the expert at the standard budget, in
# data/FAMILY/:
# - heldout (ids 100-119), validation (ids 200-219): test problems, for reference costs;
#   nothing trains on them, and the held-out family is for final reporting only;
# - training (ids 1000-1199): training problems, problem-major (stop any time: every world has
#   as many as the others, give or take one).
# Resumable: rerun to continue.
# Usage: scripts/generate_family.sh FAMILY [THREADS] [SYSTEM ...]
set -euo pipefail
cd "$(dirname "$0")/.."
family=${1:?usage: scripts/generate_family.sh heldout|validation [THREADS] [SYSTEM ...]}
shift
threads=${1:-2}
shift || true
systems=("$@")
role=test
case "$family" in
  heldout) last=119 ;;
  validation) last=219 ;;
  training) last=1199 role=train ;;
  *) echo "scripts/generate_family.sh: unknown family '$family' (heldout, validation, training)" >&2; exit 2 ;;
esac
B=${MPCMPNET:-build/mpcmpnet}  # MPCMPNET: another binary, e.g. a copy that rebuilds cannot touch
[ ${#systems[@]} -gt 0 ] || mapfile -t systems < <($B systems --names)
for s in "${systems[@]}"; do
  [ -f "data/$family/worlds/$s/world_$last.json" ] ||
    $B worlds generate --system "$s" --family "$family" --out "data/$family/worlds/$s"
  # The cart-pole's expert solves about half of its random problems: 20 per world keep about 10.
  n=10
  [ "$s" = cartpole ] && n=20
  [ "$role" = train ] && n=20
  $B data generate --system "$s" --worlds "data/$family/worlds/$s" --split "$family" --role "$role" \
    --problems-per-world "$n" --out "data/$family/$s" --threads "$threads"
done
