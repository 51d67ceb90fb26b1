# Headless: DNS returns every ready pod, and the client's round_robin policy balances calls.
apiVersion: v1
kind: Service
metadata:
  name: anacald-headless
  labels:
    app.kubernetes.io/name: anacald
spec:
  clusterIP: None
  selector:
    app.kubernetes.io/name: anacald
  ports:
    - name: grpc
      port: 50051
      targetPort: grpc
      protocol: TCP
