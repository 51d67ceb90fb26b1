#!/usr/bin/env bash
# The tester's confinement cases of issue 12 against a real anacald on 127.0.0.1:<kernel port>:
# a PSF file named in `--set` or a `--config` YAML is confined like every server path (on
# MeasureImage, uploads and server paths alike, and on jobs), outside files answer the same
# whether they exist or not, a quote in a job's PSF path is no longer cut, and an output naming an
# input never replaces it.
set -u
source "$(dirname "$0")/cli_test_lib.sh"
ref=${ANACAL_REFERENCE_DIR:?}/fpfs/isolated_exp
anacald=${ANACALD:-$(dirname "$cli")/../../server/anacald}
[[ -x $anacald ]] || { echo "anacald not built ($anacald)"; exit 77; }

mkdir -p "$work/root" "$work/outside" "$work/here"
cp "$ref/image.fits" "$work/root/field.fits"
cp "$ref/psf.fits" "$work/root/psf.fits"
cp "$ref/psf.fits" "$work/outside/psf.fits"
cp "$ref/psf.fits" "$work/root/it's.fits"
ln -s "$work/outside/psf.fits" "$work/root/link.fits"
start() {  # start NAME ARGS...: an anacald whose port is in $work/NAME.port
  local name=$1; shift
  "$anacald" --listen 127.0.0.1:0 --port-file "$work/$name.port" --threads 1 --spool-dir "$work/$name.spool" \
    --results-dir "$work/$name.results" --log-level warn "$@" 2>"$work/$name.log" &
  echo $! >"$work/$name.pid"
  for _ in $(seq 100); do [[ -s $work/$name.port ]] && break; sleep 0.1; done
}
start rooted --allowed-root "$work/root"
start rootless
trap 'kill $(cat "$work"/*.pid) 2>/dev/null; wait 2>/dev/null; rm -rf "$work"' EXIT
rooted=127.0.0.1:$(cat "$work/rooted.port")
rootless=127.0.0.1:$(cat "$work/rootless.port")
opts=(--no-renoise --threads 1)
psf_set() { echo --set observation.psf.model=image --set "observation.psf.file=$1"; }

# MeasureImage, uploaded image: the settings' PSF file outside the root, missing, a directory,
# /etc/shadow, through a symlink, relative: all PERMISSION_DENIED (exit 3), all said alike.
for p in "$work/outside/psf.fits" "$work/outside/missing.fits" "$work/outside" /etc/shadow "$work/root/link.fits" psf.fits; do
  check "upload-set-$p" 3 "$cli" --server "$rooted" measure "$work/root/field.fits" "${opts[@]}" $(psf_set "$p") \
    -o "$work/here/x.fits"
  expect_grep "upload-set-denied-$p" 'observation\.psf\.file: server path .*(outside the allowed roots|must be an absolute path|resolves outside)' "$work/err"
done
# The same through --server-path and through a --config YAML file.
check server-path-set 3 "$cli" --server "$rooted" measure "$work/root/field.fits" --server-path "${opts[@]}" \
  $(psf_set "$work/outside/psf.fits") -o "$work/here/x.fits"
printf 'observation:\n  psf:\n    model: image\n    file: %s\n' "$work/outside/psf.fits" >"$work/here/psf.yaml"
check config-yaml 3 "$cli" --server "$rooted" measure "$work/root/field.fits" "${opts[@]}" --config "$work/here/psf.yaml" \
  -o "$work/here/x.fits"
# No allowed root: no server-side file at all, even one that exists.
check rootless-set 3 "$cli" --server "$rootless" measure "$work/root/field.fits" "${opts[@]}" $(psf_set "$work/root/psf.fits") \
  -o "$work/here/x.fits"
expect_grep rootless-said 'allows no server-side paths' "$work/err"
[[ ! -e $work/here/x.fits ]] && pass || fail "a refused measurement wrote its output"
# Inside the root, the settings' PSF file works and gives the --psf result.
check inside-set 0 "$cli" --server "$rooted" measure "$work/root/field.fits" --server-path "${opts[@]}" \
  $(psf_set "$work/root/psf.fits") -o "$work/here/set.fits"
check inside-psf 0 "$cli" --server "$rooted" measure "$work/root/field.fits" --server-path "${opts[@]}" \
  --psf "$work/root/psf.fits" -o "$work/here/psf.fits"
pycheck set-equals-psf "
from astropy.io import fits
import numpy as np
a = fits.getdata('$work/here/set.fits', 1); b = fits.getdata('$work/here/psf.fits', 1)
assert len(a) == len(b) > 100, (len(a), len(b))
assert np.array_equal(a['fpfs_e1'], b['fpfs_e1'])"

# Jobs: the settings' PSF file outside the root fails the job; a quote in the PSF path arrives.
run() { "$cli" --server "$rooted" "$@"; }
check job-outside 3 run jobs submit-measure "$work/root/field.fits" "${opts[@]}" $(psf_set "$work/outside/psf.fits") --wait
cat "$work/out" "$work/err" >"$work/both"
expect_grep job-outside-said 'observation\.psf\.file: server path .*outside the allowed roots' "$work/both"
check job-quote 0 run jobs submit-measure "$work/root/field.fits" --no-renoise --psf "$work/root/it's.fits" --wait \
  -o "$work/root/quote.fits"
[[ -s $work/root/quote.fits ]] && pass || fail "job-quote: no catalogue"

# An output naming an input is refused and the input kept (server output and job output).
cp "$work/root/field.fits" "$work/root/keep.fits"
before=$(sha256sum <"$work/root/keep.fits")
check job-output-is-input 3 run jobs submit-measure "$work/root/keep.fits" --no-renoise --psf "$work/root/psf.fits" \
  -o "$work/root/keep.fits" --overwrite --wait
[[ $(sha256sum <"$work/root/keep.fits") == "$before" ]] && pass || fail "job replaced its input image"
[[ $(sha256sum <"$work/root/psf.fits") == $(sha256sum <"$ref/psf.fits") ]] && pass || fail "the PSF changed"
finish
