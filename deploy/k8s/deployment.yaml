# N replicas behind the headless Service (service.yaml). Clients connect with
#   Client("dns:///anacald-headless.<namespace>.svc.cluster.local:50051", load_balancing="round_robin")
# so that every pod gets work (a ClusterIP Service would pin one HTTP/2 connection to one pod).
apiVersion: apps/v1
kind: Deployment
metadata:
  name: anacald
  labels:
    app.kubernetes.io/name: anacald
spec:
  replicas: 3
  selector:
    matchLabels:
      app.kubernetes.io/name: anacald
  template:
    metadata:
      labels:
        app.kubernetes.io/name: anacald
    spec:
      # > exit_timeout (60 s): a draining pod finishes its in-flight measurements.
      terminationGracePeriodSeconds: 90
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        fsGroup: 10001
        seccompProfile:
          type: RuntimeDefault
      containers:
        - name: anacald
          image: anacal/anacald:0.1   # docker build --target anacald
          imagePullPolicy: IfNotPresent
          args: ["--config", "/etc/anacal/anacald.yaml"]
          ports:
            - name: grpc
              containerPort: 50051
              protocol: TCP
          env:
            # The worker threads = the CPU request (rounded up to whole CPUs); anacald would also
            # find the limit's quota itself (cgroup cpu.max), but the request is what is reserved.
            - name: ANACALD_THREADS
              valueFrom:
                resourceFieldRef:
                  containerName: anacald
                  resource: requests.cpu
                  divisor: "1"
          resources:
            requests:
              cpu: "2"
              memory: 4Gi
            limits:
              cpu: "2"
              memory: 8Gi
          # Native gRPC probes (Kubernetes >= 1.24) on anacald's grpc.health.v1 service: SERVING
          # once the PSF and settings are loaded, NOT_SERVING while it drains. The start-up probe
          # gives a slow start (a large PSF grid) 2 minutes; readiness tolerates 3 missed checks
          # (a busy pod answers health on its own thread, but a GC pause or a full node should not
          # take it out of the Service); liveness restarts only a pod that stopped answering.
          startupProbe:
            grpc:
              port: 50051
            periodSeconds: 2
            timeoutSeconds: 5
            failureThreshold: 60
          readinessProbe:
            grpc:
              port: 50051
            periodSeconds: 5
            timeoutSeconds: 5
            successThreshold: 1
            failureThreshold: 3
          livenessProbe:
            grpc:
              port: 50051
            periodSeconds: 20
            timeoutSeconds: 10
            failureThreshold: 3
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            capabilities:
              drop: ["ALL"]
          volumeMounts:
            - name: config
              mountPath: /etc/anacal
              readOnly: true
            - name: data
              mountPath: /data
              readOnly: true
            - name: state
              mountPath: /var/lib/anacald
            - name: tmp
              mountPath: /tmp
      volumes:
        - name: config
          configMap:
            name: anacald-config
            items:
              - key: anacald.yaml
                path: anacald.yaml
        - name: data
          persistentVolumeClaim:
            claimName: anacal-data
        - name: state
          emptyDir:
            sizeLimit: 10Gi
        - name: tmp
          emptyDir: {}
