#!/usr/bin/env bash
# The held-out family (docs/DATA.md, "World families"): for final reporting only.
# Usage: scripts/generate_heldout.sh [THREADS] [SYSTEM ...]
exec "$(dirname "$0")/generate_family.sh" heldout "$@"
