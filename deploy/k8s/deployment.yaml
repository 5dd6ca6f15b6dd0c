# armplan-server pods. The image: docker build -f docker/Dockerfile -t REGISTRY/armplan:0.1.0 .
# (push it, and put its name below).
apiVersion: apps/v1
kind: Deployment
metadata:
  name: armplan
  labels:
    app.kubernetes.io/name: armplan
spec:
  replicas: 3                      # the HPA (hpa.yaml) moves it between 3 and 12
  revisionHistoryLimit: 5
  selector:
    matchLabels:
      app.kubernetes.io/name: armplan
  strategy:
    type: RollingUpdate
    rollingUpdate:
      maxSurge: 1
      maxUnavailable: 0            # a rollout never drops below the current capacity
  template:
    metadata:
      labels:
        app.kubernetes.io/name: armplan
    spec:
      # Stopping a pod: preStop sleeps 5 s while the endpoints controller takes the pod out of the
      # Service and the proxies follow (requests still routed to it are served, not refused); then
      # SIGTERM reaches the server (PID 1, exec-form ENTRYPOINT), which answers 503 on /readyz and
      # to new plans, finishes the plans it admitted within ARMPLAN_DRAIN_TIMEOUT_MS (35 s,
      # configmap.yaml) and exits 0. The grace period covers both, 5 + 35 s, with 10 s to spare;
      # only past it would the kubelet SIGKILL the pod.
      terminationGracePeriodSeconds: 50
      automountServiceAccountToken: false   # the server never talks to the API server
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001           # the image's USER (docker/Dockerfile)
        runAsGroup: 10001
        seccompProfile:
          type: RuntimeDefault
      containers:
        - name: armplan
          image: armplan:0.1.0
          imagePullPolicy: IfNotPresent
          ports:
            - name: http
              containerPort: 8080
              protocol: TCP
          envFrom:
            - configMapRef:
                name: armplan
          # Workers per pod (ARMPLAN_WORKERS, configmap.yaml) = the CPU request: each worker is one
          # core while it solves. The limit equals the request, so a pod is never throttled below
          # what its workers need nor allowed to take cores its neighbours were promised. Memory,
          # measured (docs/deployment.md, "Memory"): server ~17 MiB, a worker ~14 MiB after the seed's
          # plans and <= 50 MiB at the peak of a K = 1000 plan among 28 obstacles; a worker above
          # 32 MiB after a plan gives it back (--worker-memory-mib); the idle spare worker ~12 MiB
          # (--spare-after-ms). The request covers the server, 2 workers, the spare and their peaks; the limit leaves room for one plan at the contract's largest
          # (400 000 clearance rows, all posed: ~450 MiB with MUMPS), which screening makes rare.
          resources:
            requests:
              cpu: "2"
              memory: 256Mi
            limits:
              cpu: "2"
              memory: 512Mi
          # Liveness: the HTTP server answers at all. It does not depend on the workers (a dead
          # worker is replaced by the server itself), so a busy pod is never restarted for being busy.
          livenessProbe:
            httpGet:
              path: /healthz
              port: http
            initialDelaySeconds: 2
            periodSeconds: 10
            timeoutSeconds: 2
            failureThreshold: 3
          # Readiness: /readyz is 503 while no worker is alive and while the pod drains, which takes
          # it out of the Service's endpoints.
          readinessProbe:
            httpGet:
              path: /readyz
              port: http
            periodSeconds: 5
            timeoutSeconds: 2
            failureThreshold: 2
          lifecycle:
            preStop:
              exec:
                command: ["/bin/sleep", "5"]
          # The server writes no file (docker/check-image checks the container's writable layer stays empty
          # while it plans and drains).
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            capabilities:
              drop: ["ALL"]
