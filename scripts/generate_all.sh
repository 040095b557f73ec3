#!/usr/bin/env bash
# All expert datasets, each resumable, in rounds so that every system gets a test set and a
# first training set early: round 1 grows cart-pole and car to 100 training problems per world,
# round 2 grows acrobot, cart-pole and car to TARGET (default 300). The quadrotor waits for its
# budget study (docs/DATA.md). Usage: scripts/generate_all.sh [THREADS] [TARGET]
set -euo pipefail
cd "$(dirname "$0")/.."
threads=${1:-0}; target=${2:-300}
for s in cartpole car; do scripts/generate_data.sh "$s" 100 "$threads"; done
for s in acrobot cartpole car; do scripts/generate_data.sh "$s" "$target" "$threads"; done
