#!/usr/bin/env bash
# tests/package/consumer_test.sh BUILD_DIR SOURCE_DIR WORK_DIR: installs BUILD_DIR's libraries and
# headers (component development) and its programs (runtime) into WORK_DIR/prefix, builds
# tests/package/consumer against that prefix alone, and runs it on the seed scenario: a plan that
# holds, its response and figures written, and a client made.
set -euo pipefail
build=$1 source=$2 work=$3
rm -rf "$work"
mkdir -p "$work/out"
for component in development runtime; do
  cmake --install "$build" --prefix "$work/prefix" --component "$component" >/dev/null
done
test -f "$work/prefix/lib/cmake/armplan/armplanConfig.cmake" -o -f "$work/prefix/lib/x86_64-linux-gnu/cmake/armplan/armplanConfig.cmake"
# The consumer must not see the source tree: it is configured from a copy, with the prefix only.
cp -r "$source/tests/package/consumer" "$work/consumer"
cmake -S "$work/consumer" -B "$work/build" -DCMAKE_BUILD_TYPE=Release -DCMAKE_PREFIX_PATH="$work/prefix" >/dev/null
cmake --build "$work/build" -j "$(nproc)" >/dev/null
if grep -rq -- "$source/\(solver\|api\|clients\)" "$work/build/CMakeFiles/armplan_consumer.dir/flags.make"; then
  echo "the consumer was compiled with include paths into the source tree" >&2
  exit 1
fi
"$work/build/armplan_consumer" "$source/examples/seed-direct.json" "$work/out"
test -s "$work/out/response.json"
test -s "$work/out/path.svg"
echo "consumer built and ran against $work/prefix"
