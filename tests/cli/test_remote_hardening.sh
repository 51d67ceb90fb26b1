#!/usr/bin/env bash
# Remote `measure` against a real anacald on 127.0.0.1:0, for the bad inputs of issue 12: the CLI
# refuses them before any upload, with the same exit code as --local:
#   * -o naming the image or the PSF, with --overwrite (the catalogue received replaced the input)
#   * a missing output directory (found only after the uploads)
#   * a FIFO as the image (must not hang: every command runs under `timeout 20`)
#   * --noise-variance 0 (was silently "use the header")
#   * a FITS file truncated after its first HDU (exit 0 locally, 3 remotely): 3 both ways
set -u
source "$(dirname "$0")/cli_test_lib.sh"
ref=${ANACAL_REFERENCE_DIR:?}/fpfs/isolated_exp
anacald=${ANACALD:-$(dirname "$cli")/../../server/anacald}
[[ -x $anacald ]] || { echo "anacald not built ($anacald)"; exit 77; }
t="timeout 20"

mkdir -p "$work/root" "$work/here"
cp "$ref/image.fits" "$work/here/field.fits"
cp "$ref/psf.fits" "$work/here/psf.fits"
"$anacald" --listen 127.0.0.1:0 --port-file "$work/port" --allowed-root "$work/root" --threads 2 \
  --spool-dir "$work/spool" --log-level warn 2>"$work/daemon.log" &
daemon=$!
trap 'kill $daemon 2>/dev/null; wait $daemon 2>/dev/null; rm -rf "$work"' EXIT
for _ in $(seq 100); do [[ -s $work/port ]] && break; sleep 0.1; done
export ANACAL_SERVER=127.0.0.1:$(cat "$work/port")

opts=(--no-renoise --psf-fwhm 0.8 --threads 2 --progress log)
sums=$(sha256sum "$work/here/field.fits" "$work/here/psf.fits")
check remote-out-is-image 3 $t "$cli" measure "$work/here/field.fits" "${opts[@]}" -o "$work/here/field.fits" --overwrite
expect_grep remote-out-is-image-msg 'the output is the input' "$work/err"
if grep -q 'progress: upload' "$work/err"; then fail "remote-out-is-image: uploaded before refusing"; else pass; fi
check remote-out-is-psf 3 $t "$cli" measure "$work/here/field.fits" --psf "$work/here/psf.fits" --no-renoise \
  --progress log -o "$work/here/psf.fits" --overwrite
ln -s "$work/here/field.fits" "$work/here/link.fits"
check remote-out-symlink 3 $t "$cli" measure "$work/here/field.fits" "${opts[@]}" -o "$work/here/link.fits" --overwrite
[[ $(sha256sum "$work/here/field.fits" "$work/here/psf.fits") == "$sums" ]] && pass || fail "an input was replaced"
cp "$ref/image.fits" "$work/here/field.fits"; cp "$ref/psf.fits" "$work/here/psf.fits"

check remote-missing-dir 3 $t "$cli" measure "$work/here/field.fits" "${opts[@]}" -o "$work/here/no/such/x.fits"
expect_grep remote-missing-dir-msg 'output directory .* does not exist' "$work/err"
if grep -q 'progress: upload' "$work/err"; then fail "remote-missing-dir: uploaded before refusing"; else pass; fi

mkfifo "$work/here/fifo.fits"
check remote-fifo 3 $t "$cli" measure "$work/here/fifo.fits" "${opts[@]}" -o "$work/here/x.fits"
expect_grep remote-fifo-msg 'FIFO' "$work/err"
check remote-zero-variance 3 $t "$cli" measure "$work/here/field.fits" "${opts[@]}" --noise-variance 0 -o "$work/here/x.fits"
expect_grep remote-zero-variance-msg '--noise-variance: must be > 0' "$work/err"
if grep -q 'progress: upload' "$work/err"; then fail "remote-zero-variance: uploaded before refusing"; else pass; fi

# An image HDU followed by a cut-off extension: the image itself reads, but the file is truncated.
"$py" - "$work/here" <<'PY'
import sys, numpy as np
from astropy.io import fits
d = sys.argv[1]
with fits.open(f'{d}/field.fits') as f:
    hdus = fits.HDUList([fits.PrimaryHDU(f[0].data, f[0].header), fits.ImageHDU(np.zeros((64, 64)), name='EXTRA')])
hdus.writeto(f'{d}/two.fits')
raw = open(f'{d}/two.fits', 'rb').read()
open(f'{d}/cut.fits', 'wb').write(raw[:len(raw) - 2880 - 1000])
PY
check truncated-local 3 $t "$cli" measure "$work/here/cut.fits" --local "${opts[@]}" -o "$work/here/cut_local.fits"
expect_grep truncated-local-msg 'truncated' "$work/err"
check truncated-remote 3 $t "$cli" measure "$work/here/cut.fits" "${opts[@]}" -o "$work/here/cut_remote.fits"
for f in x cut_local cut_remote; do [[ ! -e $work/here/$f.fits ]] && pass || fail "a refused measurement wrote $f.fits"; done
if ls -a "$work/here" | grep -q '\.tmp'; then fail "temporary files left in here/"; else pass; fi
finish
