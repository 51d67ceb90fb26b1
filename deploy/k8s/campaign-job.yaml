# A measurement campaign without a daemon: an Indexed Job, each pod measures its shard of
# files.txt (every COUNT-th line starting at JOB_COMPLETION_INDEX) with `anacal-cli measure
# --local`, skipping catalogues that already exist, so a retried pod resumes where it stopped.
apiVersion: batch/v1
kind: Job
metadata:
  name: anacal-campaign
  labels:
    app.kubernetes.io/name: anacal-campaign
spec:
  completionMode: Indexed
  completions: 4
  parallelism: 4
  backoffLimit: 8
  template:
    metadata:
      labels:
        app.kubernetes.io/name: anacal-campaign
    spec:
      restartPolicy: Never
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        fsGroup: 10001
      containers:
        - name: measure
          image: anacal/anacald:0.1
          imagePullPolicy: IfNotPresent
          command: ["/bin/bash", "-c"]
          args:
            - |
              set -euo pipefail
              i=0
              # read without IFS= trims blanks around each path
              while read -r image; do
                [[ -z "$image" || "$image" == \#* ]] && continue
                if (( i % SHARD_COUNT == JOB_COMPLETION_INDEX )); then
                  out="/results/$(basename "${image%.fits}")_anacal.fits"
                  if [[ -s "$out" ]]; then
                    echo "skip $out (exists)"
                  else
                    /opt/anacal/bin/anacal-cli measure --local "$image" -o "$out" --threads 0
                  fi
                fi
                i=$((i + 1))
              done < /etc/anacal/files.txt
          env:
            - name: SHARD_COUNT
              value: "4"   # = spec.completions
          resources:
            requests:
              cpu: "2"
              memory: 4Gi
            limits:
              cpu: "2"
              memory: 8Gi
          volumeMounts:
            - name: config
              mountPath: /etc/anacal
              readOnly: true
            - name: data
              mountPath: /data
              readOnly: true
            - name: results
              mountPath: /results
      volumes:
        - name: config
          configMap:
            name: anacald-config
        - name: data
          persistentVolumeClaim:
            claimName: anacal-data
        - name: results
          persistentVolumeClaim:
            claimName: anacal-results
