#!/usr/bin/env bash
# bench/load_table.sh [BUILD_DIR] [REQUESTS]: the load table of the HTTP-service issue. For 1 and
# 2 workers, starts armplan-server on an ephemeral port and drives it with armplan_load at
# concurrency 1, 2, 8 and 32 with the seed's direct request. Loopback only; bounded by REQUESTS.
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build/release}
requests=${2:-120}
request=examples/seed-direct.json
printf '%-8s %-11s %9s %10s %10s %10s %10s %10s %11s %6s %s\n' workers concurrency plans/s "p50 ms" "p90 ms" "p99 ms" \
  "solve p50" "queue p50" "overhead %" lost statuses
for workers in 1 2; do
  log=$(mktemp)
  "$build/server/armplan-server" --port 0 --workers "$workers" --queue 64 --log-format json --log-level info 2>"$log" &
  pid=$!
  port=""
  for _ in $(seq 100); do
    port=$(grep -o '"port":[0-9]*' "$log" | head -n1 | cut -d: -f2 || true)
    [[ -n $port ]] && break
    sleep 0.05
  done
  for c in 1 2 8 32; do
    "$build/bench/armplan_load" --url "http://127.0.0.1:$port" --request "$request" --concurrency "$c" \
      --requests "$requests" --warmup 4 --row "$workers"
  done
  kill -TERM "$pid"
  wait "$pid" || true
  rm -f "$log"
done
