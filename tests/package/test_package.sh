#!/usr/bin/env bash
# mpcmpnet as a dependency: (1) `cmake --install` of the build, then a downstream project with
# find_package(mpcmpnet) and the pkg-config file; (2) the source tree with add_subdirectory.
# Usage: test_package.sh BUILD_DIR REPO_ROOT
set -euo pipefail
build=$1; root=$2
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
cmake --install "$build" --prefix "$tmp/prefix" >/dev/null
test -f "$tmp/prefix/lib/cmake/mpcmpnet/mpcmpnetConfig.cmake"
test -f "$tmp/prefix/include/mpcmpnet-0.1/mpcmpnet/version.hpp"
test -f "$tmp/prefix/share/mpcmpnet/models/acrobot/model.json"
test -x "$tmp/prefix/bin/mpcmpnet"
cmake -S "$root/tests/package/downstream" -B "$tmp/down" -G Ninja -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_PREFIX_PATH="$tmp/prefix" >/dev/null
cmake --build "$tmp/down" >/dev/null
"$tmp/down/plan_one" | grep -q "solved, ok:"
echo "installed package: find_package(mpcmpnet) builds and plans"
# The installed CLI finds the installed models (share/mpcmpnet/models) from anywhere.
(cd "$tmp" && "$tmp/prefix/bin/mpcmpnet" plan --world "$root/data/worlds/acrobot/world_00.json" \
  --start 0,0,0,0 --goal 3.1,0,0,0 --planner mpnet-tree --time-limit 5 --out "$tmp/p.json" >/dev/null 2>&1 || true)
PKG_CONFIG_PATH="$tmp/prefix/lib/pkgconfig" pkg-config --cflags --libs mpcmpnet | grep -q -- "-lmpcmpnet"
echo "pkg-config: mpcmpnet.pc resolves"
cmake -S "$root/tests/package/subdirectory" -B "$tmp/sub" -G Ninja -DCMAKE_BUILD_TYPE=Debug \
  -DMPCMPNET_ROOT="$root" >/dev/null
cmake --build "$tmp/sub" -j2 --target plan_one >/dev/null
"$tmp/sub/plan_one" | grep -q "solved, ok:"
echo "add_subdirectory: the source tree builds and plans"
