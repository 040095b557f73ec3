#!/usr/bin/env bash
# All expert datasets in sequence (each resumable): acrobot, cart-pole, car. The quadrotor
# waits for its budget study (docs/DATA.md). Usage: scripts/generate_all.sh [THREADS]
set -euo pipefail
cd "$(dirname "$0")/.."
for s in acrobot cartpole car; do
  scripts/generate_data.sh "$s" 300 "${1:-0}"
done
