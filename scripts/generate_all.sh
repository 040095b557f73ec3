#!/usr/bin/env bash
# All expert datasets, each resumable, in rounds so that every system gets a test set and a
# first training set early (cart-pole 100, car 50 training problems per world), then grows them
# to TARGET (default 300) per world. The quadrotor's expert costs ~20x more per problem
# (docs/DATA.md): it gets smaller test sets (5 per seen, 10 per unseen world) and 30 training
# problems per world first.
# Usage: scripts/generate_all.sh [THREADS] [TARGET]
set -euo pipefail
cd "$(dirname "$0")/.."
threads=${1:-0}; target=${2:-300}
for step in cartpole:100 car:50 acrobot:"$target" quadrotor:30 car:150 cartpole:"$target" \
  car:"$target"; do
  if [ "${step%%:*}" = quadrotor ]; then
    TEST_SEEN=5 TEST_UNSEEN=10 scripts/generate_data.sh quadrotor "${step#*:}" "$threads"
  else
    scripts/generate_data.sh "${step%%:*}" "${step#*:}" "$threads"
  fi
done
