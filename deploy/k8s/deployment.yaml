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
          image: anacal/anacald:0.1
          imagePullPolicy: IfNotPresent
          args: ["--config", "/etc/anacal/anacald.yaml"]
          ports:
            - name: grpc
              containerPort: 50051
              protocol: TCP
          env:
            # threads = 0 uses the CPUs of the affinity mask; keep it equal to the CPU request.
            - name: ANACALD_THREADS
              value: "2"
          resources:
            requests:
              cpu: "2"
              memory: 4Gi
            limits:
              cpu: "2"
              memory: 8Gi
          readinessProbe:
            exec:
              command: ["/opt/anacal/bin/anacal-cli", "--server", "127.0.0.1:50051", "health"]
            initialDelaySeconds: 5
            periodSeconds: 10
            timeoutSeconds: 5
            failureThreshold: 1
          livenessProbe:
            exec:
              command: ["/opt/anacal/bin/anacal-cli", "--server", "127.0.0.1:50051", "health"]
            initialDelaySeconds: 30
            periodSeconds: 30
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
