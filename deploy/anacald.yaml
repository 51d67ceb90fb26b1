# anacald configuration (/etc/anacal/anacald.yaml). Keys are the flag names with '-' -> '_';
# every key can also come from the environment (ANACALD_<KEY>) or a flag, which win in that order.
# `anacald --help` lists them all.
listen:
  - 127.0.0.1:50051
  - unix:/run/anacald/anacald.sock
threads: 0                       # 0 = the CPUs of the affinity mask (Slurm/cgroup aware)
max_queued: 64                   # beyond: RESOURCE_EXHAUSTED
allowed_roots:                   # server-side paths only below these
  - /data
spool_dir: /var/lib/anacald/spool
results_dir: /var/lib/anacald/results
max_pixels: 100000000
max_upload_bytes: 2GiB
max_spool_bytes: 8GiB
max_message_bytes: 8MiB
upload_ttl: 3600
result_ttl: 86400
exit_timeout: 60                 # drain time after SIGTERM; stop timeouts must exceed it
log_format: json
log_level: info
# estimator_config: /etc/anacal/estimator.yaml   # `anacal-cli config dump` format
# set: ["snr_min=10"]
# Remote clients: TLS plus bearer tokens (file of SHA-256 hex digests, mode 0600).
# tls_cert: /etc/anacal/tls/server.crt
# tls_key: /etc/anacal/tls/server.key
# tls_client_ca: /etc/anacal/tls/clients-ca.crt
# token_file: /etc/anacal/tokens.sha256
