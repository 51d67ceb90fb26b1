#!/usr/bin/env bash
# Measuring a 4096x4096 field through anacald (upload included) vs `anacal-cli measure --local`.
# Usage: bench/remote_measure_bench.sh BUILD_DIR [REPEATS]   (prints wall-clock seconds per run)
set -eu
build=${1:?build dir}; repeats=${2:-3}
cli=$build/client/cli/anacal-cli; anacald=$build/server/anacald
ref=${ANACAL_SHARED_DIR:-/work/shared}/reference/fpfs/isolated_exp
work=$(mktemp -d); trap 'kill $daemon 2>/dev/null; rm -rf "$work"' EXIT
/usr/bin/python3 -c "
from astropy.io import fits
import numpy as np
h = fits.open('$ref/image.fits')[0]
fits.PrimaryHDU(np.tile(h.data, (4, 4)), h.header).writeto('$work/field4096.fits')"
"$anacald" --listen 127.0.0.1:0 --port-file "$work/port" --allowed-root "$work" --spool-dir "$work/spool" \
  --log-level warn 2>"$work/daemon.log" &
daemon=$!
for _ in $(seq 100); do [[ -s $work/port ]] && break; sleep 0.1; done
export ANACAL_SERVER=127.0.0.1:$(cat "$work/port")
opts=(--psf-fwhm 0.8 --noise-seed 1 --threads 0 -q --overwrite)
run() {  # run LABEL ARGS...: wall-clock seconds
  local label=$1 t0 t1; shift
  t0=$(date +%s.%N); "$cli" measure "$work/field4096.fits" "$@" "${opts[@]}"; t1=$(date +%s.%N)
  echo "$label $(echo "$t1 - $t0" | bc) s"
}
for i in $(seq "$repeats"); do
  run local --local -o "$work/local.fits"
  run remote-upload -o "$work/remote.fits"
  run remote-server-path --server-path -o "$work/sp.fits"
done
