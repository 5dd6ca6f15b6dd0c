# Voluntary disruptions (node drains, upgrades) take at most one pod at a time; each one drains
# (deployment.yaml) while the others serve, and clients retry a 503 on another pod.
apiVersion: policy/v1
kind: PodDisruptionBudget
metadata:
  name: armplan
  labels:
    app.kubernetes.io/name: armplan
spec:
  maxUnavailable: 1
  selector:
    matchLabels:
      app.kubernetes.io/name: armplan
