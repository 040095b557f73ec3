#!/usr/bin/env bash
# Expert datasets for one system, resumable: test problems of the seen worlds (20 each), of the
# unseen worlds (50 each), then training problems (PROBLEMS per seen world, default 300).
# Usage: scripts/generate_data.sh SYSTEM [PROBLEMS] [THREADS]
# TEST_SEEN / TEST_UNSEEN override the test-set sizes (the quadrotor's expert is ~20x costlier).
set -euo pipefail
cd "$(dirname "$0")/.."
system=$1; problems=${2:-300}; threads=${3:-0}
bin=${MPCMPNET:-build/mpcmpnet}  # MPCMPNET: another binary, e.g. a copy that rebuilds cannot touch
extra=()
[ "$threads" != 0 ] && extra+=(--threads "$threads")
$bin data generate --system "$system" --worlds "data/worlds/$system" --split seen --role test \
  --problems-per-world "${TEST_SEEN:-20}" --out "data/$system" "${extra[@]}"
$bin data generate --system "$system" --worlds "data/worlds/$system" --split unseen \
  --problems-per-world "${TEST_UNSEEN:-50}" --out "data/$system" "${extra[@]}"
$bin data generate --system "$system" --worlds "data/worlds/$system" --split seen --role train \
  --problems-per-world "$problems" --out "data/$system" "${extra[@]}"
$bin data stats --data "data/$system"
