#!/usr/bin/env bash
# All expert datasets, each resumable, in rounds so that every system gets a test set and a
# first training set early (cart-pole 100, car 50 training problems per world), then grows them
# to TARGET (default 300) per world. The quadrotor waits for its budget study (docs/DATA.md).
# Usage: scripts/generate_all.sh [THREADS] [TARGET]
set -euo pipefail
cd "$(dirname "$0")/.."
threads=${1:-0}; target=${2:-300}
for step in cartpole:100 car:50 acrobot:"$target" car:150 cartpole:"$target" car:"$target"; do
  scripts/generate_data.sh "${step%%:*}" "${step#*:}" "$threads"
done
