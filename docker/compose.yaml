# armplan behind nginx: N replicas of the service, one published port.
#
#   docker compose -f docker/compose.yaml -p armplan up --build --scale armplan=3
#   curl -sS http://127.0.0.1:8080/v1/plan -H 'Content-Type: application/json' --data @examples/seed-direct.json
#
# Plans are pure functions of their request and the replicas share no state, so any replica can
# answer any request and nginx may retry a failed one on another (see docker/nginx.conf, which the
# scale-out test, tests/scaleout, runs for real on loopback).
# tests/deploy (ctest deploy_compose) validates this file against the Compose Specification's JSON
# schema and checks what the schema cannot: the references between the services and files.
# (No top-level "name": Debian 12's docker-compose and the schema CI uses predate it; -p names the
# project.)

services:
  armplan:
    build:
      context: ..
      dockerfile: docker/Dockerfile
    image: armplan:latest
    # The server's own variables (armplan-server --help; the image sets ARMPLAN_HOST=0.0.0.0 and
    # ARMPLAN_PORT=8080). One worker process plans on one core: give each replica as many workers as
    # the cores it should use, and no more replicas x workers than the machine has cores.
    environment:
      ARMPLAN_WORKERS: ${ARMPLAN_WORKERS:-1}
      ARMPLAN_QUEUE: ${ARMPLAN_QUEUE:-64}
      ARMPLAN_DEFAULT_TIME_LIMIT_MS: "10000"
      ARMPLAN_MAX_TIME_LIMIT_MS: "30000"
      # A stopped replica finishes the plans it admitted: at most the largest time limit plus the
      # 2 s a worker is given beyond it; stop_grace_period below leaves it that long and more.
      ARMPLAN_DRAIN_TIMEOUT_MS: "35000"
      ARMPLAN_LOG_FORMAT: json
    # No published port (nginx is the way in), so that --scale can start any number of replicas;
    # nginx reaches them on the compose network as "armplan:8080".
    expose:
      - "8080"
    # Readiness, not just liveness: /readyz is 503 while no worker is alive and while the replica
    # drains, so nginx starts only once the replicas can plan (depends_on below).
    healthcheck:
      test: ["CMD", "curl", "-fsS", "--max-time", "2", "-o", "/dev/null", "http://127.0.0.1:8080/readyz"]
      interval: 5s
      timeout: 3s
      retries: 3
      start_period: 10s
    stop_signal: SIGTERM
    stop_grace_period: 45s
    read_only: true
    init: false          # the server is PID 1 itself: it takes SIGTERM and reaps its workers
    restart: unless-stopped

  nginx:
    build:
      context: .
      dockerfile: nginx.Dockerfile
    # One port for all replicas. nginx finds them by the service name: Docker's embedded DNS
    # (127.0.0.11) answers "armplan" with one address per running replica. Free nginx 1.22 (Debian
    # 12's) has no re-resolving "server ... resolve" in an upstream block; docker/nginx.conf keeps
    # the upstream block all the same (keepalive to the replicas, and max_fails/fail_timeout that
    # remember a failed replica, so proxy_next_upstream retries on another one) instead of
    # "resolver 127.0.0.11 valid=5s" with a variable in proxy_pass (re-resolved every 5 s, but with
    # neither keepalive nor any memory of failures). It resolves "armplan" once, when it starts:
    #   - hence depends_on ... service_healthy: nginx starts after the replicas are ready;
    #   - after a later --scale, or replicas recreated with new addresses, reload it:
    #       docker compose -f docker/compose.yaml -p armplan exec nginx nginx -s reload
    #     (until then a replica that went away costs a failed connect, retried on another replica).
    ports:
      - "${ARMPLAN_PUBLISH_PORT:-8080}:8080"
    volumes:
      - ./nginx.conf:/etc/nginx/nginx.conf:ro
    depends_on:
      armplan:
        condition: service_healthy
    healthcheck:
      test: ["CMD", "curl", "-fsS", "--max-time", "2", "-o", "/dev/null", "http://127.0.0.1:8080/healthz"]
      interval: 10s
      timeout: 3s
      retries: 3
      start_period: 5s
    restart: unless-stopped
