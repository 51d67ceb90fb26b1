# docker compose -f deploy/compose.yaml up -d   (or podman-compose). A laptop or workstation pool.
services:
  anacald:
    image: anacal/anacald:0.1
    build:
      context: ..
      dockerfile: deploy/Dockerfile
      target: anacald
    command: ["--config", "/etc/anacal/anacald.yaml", "--listen", "0.0.0.0:50051", "--allow-insecure-remote"]
    volumes:
      - ./anacald.yaml:/etc/anacal/anacald.yaml:ro
      - /data:/data:ro
      - anacal-state:/var/lib/anacald
    ports:
      - "127.0.0.1:50051:50051"   # loopback only unless TLS is configured
    environment:
      ANACALD_LOG_FORMAT: json
    healthcheck:
      test: ["CMD", "/opt/anacal/bin/anacal-cli", "--server", "127.0.0.1:50051", "health"]
      interval: 30s
      timeout: 10s
      start_period: 60s
      retries: 3
    stop_signal: SIGTERM
    stop_grace_period: 90s        # > exit_timeout (60 s): in-flight measurements finish
    restart: unless-stopped
volumes:
  anacal-state: {}
