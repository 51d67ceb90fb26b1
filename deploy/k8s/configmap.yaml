apiVersion: v1
kind: ConfigMap
metadata:
  name: anacald-config
  labels:
    app.kubernetes.io/name: anacald
data:
  anacald.yaml: |
    # Inside the pod network: all interfaces; put TLS in front (or set tls_cert/tls_key) for
    # anything that leaves the cluster.
    listen:
      - 0.0.0.0:50051
    allow_insecure_remote: true
    threads: 0
    max_queued: 64
    allowed_roots:
      - /data
    spool_dir: /var/lib/anacald/spool
    results_dir: /var/lib/anacald/results
    max_pixels: 100000000
    max_upload_bytes: 2GiB
    max_spool_bytes: 8GiB
    max_message_bytes: 8MiB
    exit_timeout: 60
    log_format: json
    log_level: info
  # The campaign Job's file list: one image path per line (below /data).
  files.txt: |
    /data/campaign/field_0000.fits
    /data/campaign/field_0001.fits
    /data/campaign/field_0002.fits
    /data/campaign/field_0003.fits
