#!/usr/bin/env bash
# The whole `anacal-cli measure --local` command on a simulated "held-out-like" field (issue 16
# items 1 and 4): float32 image, int16 + BSCALE noise image, the simulator's PSF image.
# Usage: bench/measure_command_bench.sh BUILD_DIR [REPEATS] [SIZE] [THREADS]
#   (defaults 5, 4096, 2). The field is made once per SIZE in ${ANACAL_BENCH_DIR:-/tmp/anacal-measure-bench}
#   and reused. Each run prints the stage timings of `anacal-cli -v measure`, the wall clock,
#   the CPU time (user + sys) and the peak RSS from /usr/bin/time -v; then the medians and the
#   load average. The catalogue of the first run is kept as DIR/catalogue-SIZE.fits for cmp checks.
#   ANACAL_BENCH_PREFIX: a command put before anacal-cli (e.g. a wrapper that disables transparent
#   huge pages with prctl(PR_SET_THP_DISABLE), to see what the huge-page advice buys).
set -eu
build=${1:?build dir}; repeats=${2:-5}; size=${3:-4096}; threads=${4:-2}
cli=$build/client/cli/anacal-cli
dir=${ANACAL_BENCH_DIR:-/tmp/anacal-measure-bench}
mkdir -p "$dir"
image=$dir/field$size.fits noise=$dir/noise$size-int16.fits psf=$dir/psf$size.fits
if [[ ! -s $image || ! -s $noise || ! -s $psf ]]; then
  # Seed 1, the simulator's default CatSim-like population (238 sources/arcmin^2), 0.2" pixels.
  "$cli" simulate constant-shear --g 0.02 --component 1 --sign + --local --size "$size" --seed 1 --dtype float32 --threads "$threads" --overwrite \
    -o "$image" --noise-image-out "$dir/noise$size-float.fits" --psf-out "$psf" -q
  # The noise image as int16 with BSCALE (a quantisation step of sigma/3000, +-55 sigma range).
  /usr/bin/python3 - "$dir/noise$size-float.fits" "$noise" <<'EOF'
import sys
import numpy as np
from astropy.io import fits
with fits.open(sys.argv[1]) as f:
    data = f[0].data.astype(np.float64)
    header = f[0].header
bscale = float(np.std(data)) / 3000.0
q = np.clip(np.round(data / bscale), -32768, 32767).astype(np.int16)
hdu = fits.PrimaryHDU(q)
hdu.header['BSCALE'] = bscale
hdu.header['BZERO'] = 0.0
for key in ('PIXSCALE', 'NOISEVAR'):
    if key in header:
        hdu.header[key] = header[key]
hdu.writeto(sys.argv[2], overwrite=True)
EOF
  rm -f "$dir/noise$size-float.fits"
fi
stages=() walls=() cpus=() rss=()
for i in $(seq "$repeats"); do
  out=$dir/run.fits
  log=$(/usr/bin/time -v ${ANACAL_BENCH_PREFIX:-} "$cli" -v measure "$image" --local --psf "$psf" --noise-image "$noise" --threads "$threads" \
    --overwrite -o "$out" 2>&1)
  [[ $i == 1 ]] && cp "$out" "$dir/catalogue-$size.fits"
  t=$(grep -o 'timings: .*' <<<"$log" | head -1)
  wall=$(grep 'Elapsed (wall clock)' <<<"$log" | awk '{print $NF}' | awk -F: '{print ($1 * 60 + $2)}')
  user=$(grep 'User time' <<<"$log" | awk '{print $NF}')
  sys=$(grep 'System time' <<<"$log" | awk '{print $NF}')
  maxrss=$(grep 'Maximum resident' <<<"$log" | awk '{print $NF}')
  cpu=$(echo "$user + $sys" | bc)
  echo "run $i: wall $wall s, cpu $cpu s, peak RSS $((maxrss / 1024)) MiB; $t"
  walls+=("$wall") cpus+=("$cpu") rss+=("$maxrss")
done
median() { printf '%s\n' "$@" | sort -g | awk '{a[NR] = $1} END {print (NR % 2 ? a[(NR + 1) / 2] : (a[NR / 2] + a[NR / 2 + 1]) / 2)}'; }
detections=$(grep -o '[0-9]* detections' <<<"$log" | head -1)
echo "size $size, $threads threads, $detections, $repeats runs: median wall $(median "${walls[@]}") s, CPU $(median "${cpus[@]}") s, peak RSS $(($(median "${rss[@]}") / 1024)) MiB (float64 image $((size * size * 8 / 1048576)) MiB)"
echo "load average: $(uptime | sed 's/.*load average: //')"
