#!/usr/bin/env bash
# How the cost grows (issue 16 item 5): `anacal-cli simulate constant-shear` and the whole
# `anacal-cli measure --local` command against image side (1k ... 10k) and thread count (1, 2),
# and against source density (60, 120, 240 arcmin^-2 at 4096^2). Resumable: every (kind, side,
# density, threads) row is appended to the CSV once and skipped on a rerun; the simulated fields are
# cached in WORK. Run it on an idle machine, never in CI; plot with
#   /usr/bin/python3 bench/scaling_plot.py RESULTS.csv docs/benchmarks-scaling.png
# Usage: bench/scaling.sh BUILD_DIR RESULTS.csv [WORK_DIR]
#   SIDES="1024 2048 4096 8192 10000" DENSITIES="60 120 240" THREADS="1 2" REPEATS=3
set -euo pipefail
build=${1:?build dir}; csv=${2:?results csv}; work=${3:-${TMPDIR:-/tmp}/anacal-scaling}
cli=$build/client/cli/anacal-cli
sides=${SIDES:-1024 2048 4096 8192 10000}
densities=${DENSITIES:-60 120 240}
threads_list=${THREADS:-1 2}
repeats=${REPEATS:-3}
mkdir -p "$work"
[[ -s $csv ]] || echo "kind,side,density_arcmin2,threads,repeat,wall_s,user_s,sys_s,max_rss_kb,detections,commit,load1" > "$csv"
commit=$(git -C "$(dirname "$0")/.." rev-parse --short HEAD 2>/dev/null || echo unknown)

done_row() { grep -q "^$1,$2,$3,$4,$5," "$csv"; }
timed() {  # timed KIND SIDE DENSITY THREADS REPEAT DETECTIONS_CMD -- COMMAND...
  local kind=$1 side=$2 dens=$3 thr=$4 rep=$5 det_cmd=$6; shift 7
  done_row "$kind" "$side" "$dens" "$thr" "$rep" && return 0
  local load; load=$(cut -d' ' -f1 /proc/loadavg)
  /usr/bin/time -f "%e,%U,%S,%M" -o "$work/time.txt" "$@" >/dev/null
  local det; det=$(eval "$det_cmd")
  echo "$kind,$side,$dens,$thr,$rep,$(cat "$work/time.txt"),$det,$commit,$load" >> "$csv"
}
rows() { /usr/bin/python3 -c "from astropy.io import fits; print(fits.getheader('$1', 1)['NAXIS2'])"; }

cases=()
for s in $sides; do cases+=("$s 238.3"); done
for d in $densities; do cases+=("4096 $d"); done
for c in "${cases[@]}"; do
  read -r side dens <<< "$c"
  f=$work/field_${side}_${dens}
  for thr in $threads_list; do
    for rep in $(seq "$repeats"); do
      # Simulation: image, renoising noise image and PSF, float32, exact lensing of g1 = 0.02.
      timed simulate "$side" "$dens" "$thr" "$rep" "echo" -- \
        "$cli" -q simulate constant-shear --local --g 0.02 --size "$side" --density "$dens" --seed 1 \
        --threads "$thr" --dtype float32 -o "$f.fits" --noise-image-out "$f.noise.fits" --psf-out "$f.psf.fits" \
        --overwrite
      timed measure "$side" "$dens" "$thr" "$rep" "rows $work/cat.fits" -- \
        "$cli" -q measure "$f.fits" --local --psf "$f.psf.fits" --noise-image "$f.noise.fits" --threads "$thr" \
        -o "$work/cat.fits" --overwrite
    done
  done
done
echo "results: $csv"
