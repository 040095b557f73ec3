#!/usr/bin/env bash
# All tests: installs what is missing and builds (scripts/setup.sh), runs the full CTest suite,
# then builds the core library's tests with AddressSanitizer + UBSan and runs them, then runs the
# libFuzzer targets (clang) over their corpus for 8 s each (scripts/fuzz.sh).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
export OPENBLAS_NUM_THREADS=1
ctest --test-dir build --output-on-failure -j2
cmake -S . -B build-asan -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DMPCMPNET_CORE_ONLY=ON \
  -DMPCMPNET_SANITIZE=ON -DMPCMPNET_BUILD_BENCH=OFF
cmake --build build-asan -j2 --target mpcmpnet_core_tests
ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1 \
  ctest --test-dir build-asan --output-on-failure -j2
scripts/fuzz.sh 8
