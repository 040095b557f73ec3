#!/usr/bin/env bash
# Builds the libFuzzer targets (clang, ASan + UBSan, core library only) in ./build-fuzz and runs
# each on its seed corpus for SECONDS (default 8; seven targets), after replaying every kept
# regression input. New inputs go to a temporary folder, not into the repository.
# Usage: scripts/fuzz.sh [SECONDS] [TARGET…]   (targets: world problems plan record npy weights params)
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-8}
shift || true
targets=("$@")
[ ${#targets[@]} -gt 0 ] || targets=(world problems plan record npy weights params)
cmake -S . -B build-fuzz -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=clang++ \
  -DMPCMPNET_CORE_ONLY=ON -DMPCMPNET_FUZZ=ON -DMPCMPNET_BUILD_TESTS=OFF -DMPCMPNET_BUILD_BENCH=OFF \
  -DMPCMPNET_BUILD_CLI=OFF >/dev/null
cmake --build build-fuzz -j2 --target "${targets[@]/#/fuzz_}"
work=$(mktemp -d); trap 'rm -rf "$work"' EXIT
export ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1
for t in "${targets[@]}"; do
  bin=build-fuzz/fuzz/fuzz_$t
  if [ -d "fuzz/regressions/$t" ] && [ -n "$(ls -A "fuzz/regressions/$t")" ]; then
    "$bin" fuzz/regressions/$t/* >"$work/$t.regressions.log" 2>&1 ||
      { cat "$work/$t.regressions.log"; echo "fuzz $t: a kept regression input fails again"; exit 1; }
  fi
  mkdir -p "$work/$t"
  if ! "$bin" "$work/$t" "fuzz/corpus/$t" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 \
      -artifact_prefix="$work/" -print_final_stats=0 >"$work/$t.log" 2>&1; then
    tail -40 "$work/$t.log"
    for a in "$work"/crash-* "$work"/timeout-* "$work"/oom-* "$work"/leak-*; do
      [ -e "$a" ] && echo "fuzz $t: finding $(basename "$a"): $(head -c 200 "$a" | od -An -c | head -3)"
    done
    echo "fuzz $t: FAILED (keep the input under fuzz/regressions/$t once fixed)"
    exit 1
  fi
  echo "fuzz $t: clean, $(grep -o 'exec/s: [0-9]*' "$work/$t.log" | tail -1), $(ls "$work/$t" | wc -l) new inputs"
done
