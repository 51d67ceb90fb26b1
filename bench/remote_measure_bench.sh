#!/usr/bin/env bash
# Measuring a 4096x4096 field through anacald (upload included) vs `anacal-cli measure --local`.
# Usage: bench/remote_measure_bench.sh BUILD_DIR [REPEATS]   (prints wall-clock seconds per run)
# Two set-ups: "shared" runs client and server on all CPUs (they compete for them); "split" pins
# the server (and the --local run it is compared with) to CPU 1 and the client to CPU 0, as when
# the client runs on its own machine. "split" needs at least two CPUs.
set -eu
build=${1:?build dir}; repeats=${2:-3}
cli=$build/client/cli/anacal-cli; anacald=$build/server/anacald
ref=${ANACAL_REFERENCE_DIR:-$(cd "$(dirname "$0")/.." && pwd)/tests/data/reference}/fpfs/isolated_exp
work=$(mktemp -d); daemon=
trap '[[ -n $daemon ]] && kill $daemon 2>/dev/null; rm -rf "$work"' EXIT
/usr/bin/python3 -c "
from astropy.io import fits
import numpy as np
h = fits.open('$ref/image.fits')[0]
fits.PrimaryHDU(np.tile(h.data, (4, 4)), h.header).writeto('$work/field4096.fits')"
opts=(--psf-fwhm 0.8 --noise-seed 1 --threads 0 -q --overwrite)
start_daemon() {  # start_daemon [taskset prefix...]
  rm -f "$work/port"
  "$@" "$anacald" --listen 127.0.0.1:0 --port-file "$work/port" --allowed-root "$work" --spool-dir "$work/spool" \
    --log-level warn 2>"$work/daemon.log" &
  daemon=$!
  for _ in $(seq 100); do [[ -s $work/port ]] && break; sleep 0.1; done
  export ANACAL_SERVER=127.0.0.1:$(cat "$work/port")
}
stop_daemon() { kill "$daemon"; wait "$daemon" 2>/dev/null || true; daemon=; }
run() {  # run LABEL PREFIX... -- ARGS...: wall-clock seconds
  local label=$1 t0 t1 prefix=(); shift
  while [[ $1 != -- ]]; do prefix+=("$1"); shift; done; shift
  t0=$(date +%s.%N); "${prefix[@]}" "$cli" measure "$work/field4096.fits" "$@" "${opts[@]}"; t1=$(date +%s.%N)
  echo "$label $(echo "$t1 - $t0" | bc) s"
}
start_daemon env
for i in $(seq "$repeats"); do
  run shared-local env -- --local -o "$work/local.fits"
  run shared-upload env -- -o "$work/remote.fits"
  run shared-server-path env -- --server-path -o "$work/sp.fits"
done
stop_daemon
if [[ $(nproc) -ge 2 ]]; then
  start_daemon taskset -c 1
  for i in $(seq "$repeats"); do
    run split-local taskset -c 1 -- --local -o "$work/local.fits"
    run split-upload taskset -c 0 -- -o "$work/remote.fits"
    run split-server-path taskset -c 0 -- --server-path -o "$work/sp.fits"
  done
  stop_daemon
fi
