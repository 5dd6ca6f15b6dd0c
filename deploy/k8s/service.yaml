# One address for all ready pods; the readiness probe decides which pods are behind it.
apiVersion: v1
kind: Service
metadata:
  name: armplan
  labels:
    app.kubernetes.io/name: armplan
spec:
  type: ClusterIP
  selector:
    app.kubernetes.io/name: armplan
  ports:
    - name: http
      port: 80
      targetPort: http
      protocol: TCP
