#!/usr/bin/env bash
# bench/scaleout_table.sh [BUILD_DIR] [REQUESTS]: the scale-out figures of issue #5, on loopback.
#
# 1. Throughput and latency with 1, 2 and 3 armplan-server replicas (one worker each) behind nginx
#    (docker/nginx.conf, as the scale-out test runs it), at concurrency 8 and 32, with the seed's direct
#    request (examples/seed-direct.json: the default multi-start); REQUESTS per row after 6 warm-ups.
# 2. One replica of 3 killed with SIGKILL a third of the way into 3 x REQUESTS varied requests (the
#    scale-out test's pool) at concurrency 16, at a moment it holds a plan running and two waiting:
#    with the client's retries (4 attempts) and without (1 attempt: nginx's retry alone).
#
# Every answer is checked against the plan computed in-process (armplan_scaleout); "lost" is a request
# that got no plan. Needs nginx (scripts/setup) and a build with bench (the release preset).
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build/release}
requests=${2:-150}
run=("$build/bench/armplan_scaleout" --server "$build/server/armplan-server" --nginx-conf docker/nginx.conf)

echo "load average: $(cut -d' ' -f1-3 /proc/loadavg); $(nproc) cores"
echo
echo "| request | replicas | concurrency | plans/s | p50 ms | p99 ms | lost | wrong | nginx retried |"
echo "|---|---|---|---|---|---|---|---|---|"
for replicas in 1 2 3; do
  for c in 8 32; do
    "${run[@]}" --replicas "$replicas" --concurrency "$c" --requests "$requests" --warmup 6 \
      --request examples/seed-direct.json --row "seed direct"
  done
done
echo
echo "| scenario | replicas | concurrency | client attempts | requests | lost | wrong | cut off by the kill | nginx retried | client retried | in-flight all answered within s | plans/s before | plans/s after |"
echo "|---|---|---|---|---|---|---|---|---|---|---|---|---|"
for attempts in 4 1; do
  "${run[@]}" --replicas 3 --concurrency 16 --requests $((3 * requests)) --warmup 6 --pool 48 \
    --kill-after 0.33 --max-attempts "$attempts" --row "kill 1 of 3"
done
echo
echo "load average: $(cut -d' ' -f1-3 /proc/loadavg)"
