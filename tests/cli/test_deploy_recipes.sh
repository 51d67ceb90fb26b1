#!/usr/bin/env bash
# The deploy/ recipes, run as far as this machine allows: the Slurm array script without Slurm
# (task variables set by hand; a file list with per-image PSF and noise columns; the shards cover
# the list, their catalogues equal direct `measure` runs, a rerun skips them, a bad line fails the
# task), the node-pool driver against a real anacald on a Unix socket with the same list, and the
# container's entrypoint script run directly (ANACAL_PREFIX points at the build).
set -u
source "$(dirname "$0")/cli_test_lib.sh"
deploy=$(cd "$(dirname "$0")/../../deploy" && pwd)
anacald=${ANACALD:-$(dirname "$cli")/../../server/anacald}

mkdir -p "$work/data" "$work/cat" "$work/direct"
for s in 0 1 2; do
  "$cli" -q simulate constant-shear --local --size 128 --seed "$s" --threads 1 -o "$work/data/img$s.fits" \
    --psf-out "$work/data/psf$s.fits" --noise-image-out "$work/data/noise$s.fits" || fail "simulate $s"
done
cat > "$work/files.txt" <<LIST
# image  psf  noise
$work/data/img0.fits  $work/data/psf0.fits  $work/data/noise0.fits

$work/data/img1.fits  -  $work/data/noise1.fits
$work/data/img2.fits
LIST
for t in 0 1; do
  check "array-task-$t" 0 env SLURM_ARRAY_TASK_ID=$t SLURM_ARRAY_TASK_COUNT=2 SLURM_CPUS_PER_TASK=1 ANACAL_CLI="$cli" \
    "$deploy/slurm/measure-array.sh" "$work/files.txt" "$work/cat" --psf-fwhm 0.8
done
expect_grep array-task-1-count "task 1/2 measured 1, failed 0" "$work/out"
"$cli" -q measure --local "$work/data/img0.fits" --psf "$work/data/psf0.fits" --noise-image "$work/data/noise0.fits" \
  --threads 1 -o "$work/direct/img0_anacal.fits"
"$cli" -q measure --local "$work/data/img1.fits" --noise-image "$work/data/noise1.fits" --psf-fwhm 0.8 --threads 1 \
  -o "$work/direct/img1_anacal.fits"
"$cli" -q measure --local "$work/data/img2.fits" --psf-fwhm 0.8 --threads 1 -o "$work/direct/img2_anacal.fits"
same_tables='
import sys
from astropy.io import fits
a, b = (fits.getdata(p, "CATALOG") for p in sys.argv[1:3])
assert len(a) > 0 and a.tobytes() == b.tobytes(), (len(a), len(b))
for key in ("PSFSHA", "NOISESHA", "RENOISE"):
    ha, hb = fits.getheader(sys.argv[1], "CATALOG"), fits.getheader(sys.argv[2], "CATALOG")
    assert ha.get(key) == hb.get(key), (key, ha.get(key), hb.get(key))
'
for s in 0 1 2; do
  if "$py" -c "$same_tables" "$work/cat/img${s}_anacal.fits" "$work/direct/img${s}_anacal.fits" >"$work/py" 2>&1; then pass; else
    fail "array catalogue img$s differs from the direct run"; cat "$work/py"; fi
done
check array-rerun 0 env SLURM_ARRAY_TASK_ID=0 SLURM_ARRAY_TASK_COUNT=2 ANACAL_CLI="$cli" \
  "$deploy/slurm/measure-array.sh" "$work/files.txt" "$work/cat"
expect_grep array-rerun-skips "skip .*img0.fits" "$work/out"
echo "$work/data/img0.fits a b c" > "$work/bad.txt"
check array-bad-line 1 env SLURM_ARRAY_TASK_ID=0 SLURM_ARRAY_TASK_COUNT=1 ANACAL_CLI="$cli" \
  "$deploy/slurm/measure-array.sh" "$work/bad.txt" "$work/cat2"
expect_grep array-bad-line-msg "more than IMAGE \[PSF \[NOISE\]\]" "$work/err"
check array-outside 2 env SLURM_ARRAY_TASK_ID=5 SLURM_ARRAY_TASK_COUNT=2 ANACAL_CLI="$cli" \
  "$deploy/slurm/measure-array.sh" "$work/files.txt" "$work/cat"

# The node-pool driver: the same list through a daemon on a Unix socket (catalogues written by it).
if [[ -x $anacald ]]; then
  mkdir -p "$work/pool"
  "$anacald" --listen "unix:$work/pool.sock" --allowed-root "$work" --threads 1 --spool-dir "$work/spool" \
    --results-dir "$work/results" --log-level warn 2>"$work/daemon.log" &
  daemon=$!
  for _ in $(seq 100); do "$cli" --server "unix:$work/pool.sock" health >/dev/null 2>&1 && break; sleep 0.1; done
  check node-pool 0 env PYTHONPATH="$(dirname "$cli")/../../python" "$py" "$deploy/slurm/node_pool_driver.py" \
    --list "$work/files.txt" --out "$work/pool" "unix:$work/pool.sock"
  kill $daemon; wait $daemon 2>/dev/null
  # img2 has no PSF file: the daemon's default PSF (Moffat 0.8) is the CLI's --psf-fwhm 0.8.
  for s in 0 1 2; do
    if "$py" -c "$same_tables" "$work/pool/img${s}_anacal.fits" "$work/direct/img${s}_anacal.fits" >"$work/py" 2>&1; then pass; else
      fail "node-pool catalogue img$s differs from the direct run"; cat "$work/py"; fi
  done
fi

# The entrypoint, outside the image: no arguments would start anacald; a program name runs it.
mkdir -p "$work/prefix/bin"
ln -s "$(cd "$(dirname "$cli")" && pwd)/anacal-cli" "$work/prefix/bin/anacal-cli"
[[ -x $anacald ]] && ln -s "$(cd "$(dirname "$anacald")" && pwd)/anacald" "$work/prefix/bin/anacald"
check entry-cli 0 env ANACAL_PREFIX="$work/prefix" "$deploy/entrypoint.sh" anacal-cli --version
expect_grep entry-cli-version '^anacal-cli [0-9]' "$work/out"
if [[ -x $anacald ]]; then
  check entry-flags 0 env ANACAL_PREFIX="$work/prefix" "$deploy/entrypoint.sh" --version
  expect_grep entry-flags-anacald 'anacald' "$work/out"
fi
check entry-other 0 env ANACAL_PREFIX="$work/prefix" "$deploy/entrypoint.sh" echo hello
expect_grep entry-other-out '^hello$' "$work/out"
finish
