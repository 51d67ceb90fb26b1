#!/bin/sh
# The container's entrypoint: one image, either program.
#   docker run IMAGE                        anacald with the image's config, on 0.0.0.0:50051
#   docker run IMAGE --threads 4 ...        anacald with these flags (any first argument "-...")
#   docker run IMAGE anacal-cli measure --local /data/img.fits -o /data/img_anacal.fits
#   docker run IMAGE anacald --help | python3 -c 'import anacal_client' | sh
# Shifter / podman-hpc call programs directly (`shifter --image=... anacal-cli ...`) and never run
# this script. ANACAL_PREFIX (default /opt/anacal) is where bin/ is; set it to try the script
# outside the image.
set -eu
prefix=${ANACAL_PREFIX:-/opt/anacal}
if [ $# -eq 0 ]; then
  # The container is the network boundary: listen on all interfaces. Anything beyond loopback
  # port-forwarding needs TLS (--tls-cert/--tls-key, deploy/README.md).
  exec "$prefix/bin/anacald" --config "${ANACALD_CONFIG:-/etc/anacal/anacald.yaml}" --listen 0.0.0.0:50051 \
    --allow-insecure-remote
fi
case "$1" in
  -*) exec "$prefix/bin/anacald" "$@" ;;
  anacald | anacal-cli)
    program=$1
    shift
    exec "$prefix/bin/$program" "$@"
    ;;
  *) exec "$@" ;;
esac
