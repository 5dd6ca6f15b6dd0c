# The server's settings, one environment variable each (armplan-server --help lists them; a flag
# would win over a variable, the Deployment passes none). tests/deploy checks every key against the
# built server's --help.
apiVersion: v1
kind: ConfigMap
metadata:
  name: armplan
  labels:
    app.kubernetes.io/name: armplan
data:
  ARMPLAN_HOST: "0.0.0.0"
  ARMPLAN_PORT: "8080"
  # Workers per pod = the pod's CPU request (deployment.yaml: requests.cpu "2"). One worker process
  # plans one request at a time on one core (Ipopt with MUMPS is single-threaded and not reentrant,
  # so the server plans in processes, never threads): fewer workers leave requested CPU idle, more
  # workers only time-share the same cores (each plan gets slower, none gets done sooner). The
  # server's own default, the number of cores the kernel reports, would be the node's, not the pod's.
  ARMPLAN_WORKERS: "2"
  # Plans that may wait for a worker before the pod answers 429 with Retry-After.
  ARMPLAN_QUEUE: "32"
  ARMPLAN_MAX_BODY_BYTES: "1048576"
  ARMPLAN_DEFAULT_TIME_LIMIT_MS: "10000"
  ARMPLAN_MAX_TIME_LIMIT_MS: "30000"
  # On SIGTERM the pod finishes what it admitted: a plan ends by its time limit (at most 30 s) plus
  # the 2 s a worker is given beyond it, so 35 s lets every admitted plan finish.
  # terminationGracePeriodSeconds (deployment.yaml) covers the preStop sleep plus this.
  ARMPLAN_DRAIN_TIMEOUT_MS: "35000"
  ARMPLAN_LOG_LEVEL: info
  ARMPLAN_LOG_FORMAT: json
