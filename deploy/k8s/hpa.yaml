# Scales on CPU. Utilisation is measured against the CPU request, and the request equals the
# workers (configmap.yaml), so 70% means the pods' workers are busy 70% of the time on average:
# past that, requests start to queue (and past the queue, 429), so more pods are added.
apiVersion: autoscaling/v2
kind: HorizontalPodAutoscaler
metadata:
  name: armplan
  labels:
    app.kubernetes.io/name: armplan
spec:
  scaleTargetRef:
    apiVersion: apps/v1
    kind: Deployment
    name: armplan
  minReplicas: 3
  maxReplicas: 12
  metrics:
    - type: Resource
      resource:
        name: cpu
        target:
          type: Utilization
          averageUtilization: 70
  behavior:
    scaleDown:
      stabilizationWindowSeconds: 300   # load comes in bursts: keep capacity for 5 min
      policies:
        - type: Pods
          value: 1
          periodSeconds: 60
    scaleUp:
      stabilizationWindowSeconds: 0
      policies:
        - type: Percent
          value: 100
          periodSeconds: 30
