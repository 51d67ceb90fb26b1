#!/usr/bin/env bash
# anacal-cli against a real anacald on 127.0.0.1:0: health, info, measure through the server
# (upload and --server-path) with results identical to --local, exit codes of gRPC failures,
# --progress json, and Ctrl-C (exit 130, the server keeps serving).
set -u
source "$(dirname "$0")/cli_test_lib.sh"
ref=${ANACAL_REFERENCE_DIR:?}/fpfs/isolated_exp
anacald=${ANACALD:-$(dirname "$cli")/../../server/anacald}
[[ -x $anacald ]] || { echo "anacald not built ($anacald)"; exit 77; }

mkdir -p "$work/root" "$work/here"
cp "$ref/image.fits" "$work/root/field.fits"
cp "$ref/psf.fits" "$work/root/psf.fits"
"$anacald" --listen 127.0.0.1:0 --port-file "$work/port" --allowed-root "$work/root" --threads 2 \
  --spool-dir "$work/spool" --log-level warn 2>"$work/daemon.log" &
daemon=$!
trap 'kill $daemon 2>/dev/null; wait $daemon 2>/dev/null; rm -rf "$work"' EXIT
for _ in $(seq 100); do [[ -s $work/port ]] && break; sleep 0.1; done
export ANACAL_SERVER=127.0.0.1:$(cat "$work/port")

check health 0 "$cli" health
expect_grep health-serving 'SERVING' "$work/out"
check health-service 0 "$cli" health --service anacal.v1.MeasurementService
check health-unknown 4 "$cli" health --service no.such.Service
check info-remote 0 "$cli" info
expect_grep info-client '^client +anacal-cli ' "$work/out"
expect_grep info-server '^api_version +anacal.v1' "$work/out"
check info-remote-json 0 "$cli" info --format json
expect_grep info-json-limits '"max_pixels"' "$work/out"
check unavailable 4 "$cli" --server 127.0.0.1:1 info
check unavailable-health 4 "$cli" --server 127.0.0.1:1 health

opts=(--no-renoise --psf-fwhm 0.8 --threads 2)
check local 0 "$cli" measure "$work/root/field.fits" --local "${opts[@]}" -o "$work/here/local.fits"
check remote-upload 0 "$cli" measure "$work/root/field.fits" "${opts[@]}" -o "$work/here/upload.fits" --progress log
expect_grep remote-summary '230 detections, 147 with w > 0.*server 127\.0\.0\.1' "$work/err"
expect_grep remote-upload-progress 'progress: upload' "$work/err"
check remote-server-path 0 "$cli" measure "$work/root/field.fits" --server-path "${opts[@]}" -o "$work/here/sp.fits" \
  --progress json
expect_grep progress-json '^\{"event":"progress","stage":"measure"' "$work/err"
pycheck progress-json-parses "
import json
n = 0
for line in open('$work/err'):
    if line.startswith('{'):
        json.loads(line); n += 1
assert n >= 1, n"
# Dry runs check and estimate without measuring or writing, locally and on the server.
check dry-local 0 "$cli" measure "$work/root/field.fits" --local "${opts[@]}" --dry-run -o "$work/here/dry.fits"
expect_grep dry-local-line '1024x1024, dry run: settings valid, 2 threads, estimated peak memory .* MB \(image 8\.4' "$work/out"
check dry-remote 0 "$cli" measure "$work/root/field.fits" --server-path "${opts[@]}" --dry-run -o "$work/here/dry.fits"
expect_grep dry-remote-line '1024x1024, dry run on 127\.0\.0\.1:[0-9]+: inputs and settings valid' "$work/out"
[[ ! -e $work/here/dry.fits ]] && pass || fail "dry run wrote $work/here/dry.fits"
# --shear-frame and --ignore-wcs reach the server (MeasureImageRequest.wcs): the reference field has
# no celestial WCS, so the sky frame is refused there as with --local; --ignore-wcs measures.
check remote-sky-frame-no-wcs 3 "$cli" measure "$work/root/field.fits" "${opts[@]}" --shear-frame sky -o "$work/here/sky.fits"
expect_grep remote-sky-frame-msg 'needs a celestial WCS' "$work/err"
check remote-ignore-wcs 0 "$cli" -q measure "$work/root/field.fits" "${opts[@]}" --ignore-wcs -o "$work/here/ign.fits"
pycheck remote-ignore-wcs-header "
from astropy.io import fits
assert fits.getheader('$work/here/ign.fits', 'CATALOG')['WCSUSED'].startswith('ignored')"
# The default name beside the image and the overwrite rule, as with --local.
cp "$work/root/field.fits" "$work/here/img.fits"
check remote-default-name 0 "$cli" measure "$work/here/img.fits" "${opts[@]}"
[[ -f $work/here/img_anacal.fits ]] && pass || fail "remote-default-name: img_anacal.fits missing"
check remote-no-overwrite 2 "$cli" measure "$work/here/img.fits" "${opts[@]}"
check remote-overwrite 0 "$cli" measure "$work/here/img.fits" "${opts[@]}" --overwrite
pycheck identical-to-local "
from astropy.io import fits
import numpy as np
a = fits.open('$work/here/local.fits')['CATALOG']
for other in ('upload', 'sp', '../here/img_anacal'):
    b = fits.open('$work/here/%s.fits' % other)['CATALOG']
    assert len(a.data) == 230 and a.columns.names == b.columns.names, other
    for c in a.columns.names:
        assert np.array_equal(a.data[c], b.data[c], equal_nan=a.data[c].dtype.kind == 'f'), (other, c)
    for k in ('CONFSHA', 'IMAGESHA', 'PSF', 'NOISEVAR', 'PIXSCALE', 'SNR_MIN'):
        assert a.header[k] == b.header[k], (other, k)
    assert b.header['IMAGE'] in ('field.fits', 'img.fits'), b.header['IMAGE']
"
if [[ -n ${FITSVERIFY:-} ]]; then expect_ok fitsverify "$FITSVERIFY" -q "$work/here/upload.fits"; fi

# Mask and variance planes of the image's file (ImageSource.mask_hdu / mask_bits / weight_hdu):
# --planes lsst through an upload and a server path equals --local; other files stay local-only.
"$py" - "$work/root" "$ref/image.fits" "$ref/../mask/mask.fits" <<'EOF2'
import sys, warnings
import numpy as np
from astropy.io import fits
warnings.simplefilter("ignore")
root, img, mask = sys.argv[1:]
image = fits.getdata(img).astype(float)
planes = np.where(fits.getdata(mask) > 0, 1 << 3, 0).astype(np.int32) | np.where(image > 3, 1 << 5, 0).astype(np.int32)
h = fits.Header(); h["MP_CR"] = 3; h["MP_DETECTED"] = 5
fits.HDUList([fits.PrimaryHDU(), fits.ImageHDU(image, name="IMAGE"), fits.ImageHDU(planes, header=h, name="MASK"),
              fits.ImageHDU(np.full(image.shape, 0.3549), name="VARIANCE")]).writeto(f"{root}/lsst.fits")
EOF2
popts=(--no-renoise --psf-fwhm 0.8 --threads 2 --pixel-scale 0.2 --planes lsst)
check planes-local 0 "$cli" measure "$work/root/lsst.fits" --local "${popts[@]}" -o "$work/here/planes_local.fits"
check planes-upload 0 "$cli" measure "$work/root/lsst.fits" "${popts[@]}" -o "$work/here/planes_upload.fits"
check planes-server-path-names 1 "$cli" measure "$work/root/lsst.fits" --server-path "${popts[@]}" -o "$work/here/x.fits"
expect_grep planes-server-path-names-msg 'with --server-path give --mask-bits as a number' "$work/err"
check planes-server-path 0 "$cli" measure "$work/root/lsst.fits" --server-path "${popts[@]}" --mask-bits 8 \
  -o "$work/here/planes_sp.fits"
# Files of their own (MeasureImageRequest.mask / variance / star_catalog), uploaded or server paths.
cp "$ref/../mask/mask.fits" "$ref/../stars/stars.fits" "$work/root/"
"$py" -c "
import numpy as np; from astropy.io import fits
fits.PrimaryHDU(np.full((1024, 1024), 0.3549)).writeto('$work/root/variance.fits')"
fopts=(--no-renoise --psf-fwhm 0.8 --threads 2 --mask "$work/root/mask.fits" --star-catalog "$work/root/stars.fits"
       --variance "$work/root/variance.fits")
check files-local 0 "$cli" measure "$work/root/field.fits" --local "${fopts[@]}" -o "$work/here/files_local.fits"
check files-upload 0 "$cli" measure "$work/root/field.fits" "${fopts[@]}" -o "$work/here/files_upload.fits"
check files-server-path 0 "$cli" measure "$work/root/field.fits" --server-path "${fopts[@]}" -o "$work/here/files_sp.fits"
check files-outside-root 3 "$cli" measure "$work/root/field.fits" --server-path --no-renoise --psf-fwhm 0.8 \
  --mask "$ref/../mask/mask.fits" -o "$work/here/x.fits"
pycheck files-identical-to-local "
from astropy.io import fits
import numpy as np
a = fits.open('$work/here/files_local.fits')['CATALOG']
assert a.header['NMASKPIX'] == 47794 and a.header['NSTARDSC'] == 15 and a.header['VARMED'] == 0.3549
for other in ('files_upload', 'files_sp'):
    b = fits.open('$work/here/%s.fits' % other)['CATALOG']
    assert len(a.data) == len(b.data) and a.columns.names == b.columns.names, other
    for c in a.columns.names:
        assert np.array_equal(a.data[c], b.data[c], equal_nan=a.data[c].dtype.kind == 'f'), (other, c)
    for k in ('NMASKPIX', 'NSTARPIX', 'NMASKED', 'MASKSHA', 'STARSHA', 'VARSHA', 'VARMED', 'NOISEVAR'):
        assert a.header[k] == b.header[k], (other, k, a.header[k], b.header[k])
h = fits.open('$work/here/files_upload.fits')['CATALOG'].header
assert (h['MASK'], h['STARCAT'], h['VARPLANE']) == ('mask.fits', 'stars.fits', 'variance.fits'), h['MASK']
"
pycheck planes-identical-to-local "
from astropy.io import fits
import numpy as np
a = fits.open('$work/here/planes_local.fits')['CATALOG']
assert a.header['NMASKPIX'] == 47794 and a.header['MASKBITS'] == '0x8', a.header['MASKBITS']
for other in ('planes_upload', 'planes_sp'):
    b = fits.open('$work/here/%s.fits' % other)['CATALOG']
    assert len(a.data) == len(b.data) and a.columns.names == b.columns.names, other
    for c in a.columns.names:
        assert np.array_equal(a.data[c], b.data[c], equal_nan=a.data[c].dtype.kind == 'f'), (other, c)
    for k in ('NMASKPIX', 'MASKBITS', 'MASKHDU', 'VARHDU', 'VARMED', 'NOISESRC', 'NOISEVAR'):
        assert a.header[k] == b.header[k], (other, k, a.header[k], b.header[k])
assert fits.open('$work/here/planes_upload.fits')['CATALOG'].header['MASK'] == 'lsst.fits'
"

# ECSV to stdout, the same text as --local apart from the DATE card.
check local-ecsv 0 "$cli" -q measure "$work/root/field.fits" --local "${opts[@]}" -o - --format ecsv
grep -v -e DATE -e GITSHA "$work/out" >"$work/local.ecsv"
check remote-ecsv 0 "$cli" -q measure "$work/root/field.fits" "${opts[@]}" -o - --format ecsv
grep -v -e DATE -e GITSHA "$work/out" >"$work/remote.ecsv"
expect_ok ecsv-identical cmp "$work/local.ecsv" "$work/remote.ecsv"

# A PSF image is uploaded too; the columns match --local (CONFSHA names the file path, so differs).
check remote-psf-image 0 "$cli" -q measure "$work/root/field.fits" --psf "$work/root/psf.fits" --no-renoise -o "$work/here/p.fits"
check local-psf-image 0 "$cli" -q measure "$work/root/field.fits" --local --psf "$work/root/psf.fits" --no-renoise -o "$work/here/lp.fits"
pycheck psf-image-identical "
from astropy.io import fits
import numpy as np
a = fits.open('$work/here/lp.fits')['CATALOG'].data; b = fits.open('$work/here/p.fits')['CATALOG'].data
assert all(np.array_equal(a[c], b[c], equal_nan=a[c].dtype.kind == 'f') for c in a.columns.names)"

# gRPC failures -> exit codes (docs/cli.md).
check outside-roots 3 "$cli" measure /etc/hostname --server-path "${opts[@]}" -o "$work/here/x.fits"
expect_grep outside-roots-msg 'PERMISSION_DENIED' "$work/err"
check missing-server-path 3 "$cli" measure "$work/root/nope.fits" --server-path "${opts[@]}" -o "$work/here/x.fits"
expect_grep missing-msg 'NOT_FOUND' "$work/err"
check missing-local-file 3 "$cli" measure "$work/nope.fits" "${opts[@]}" -o "$work/here/x.fits"
check bad-setting 3 "$cli" measure "$work/root/field.fits" --server-path --set snr_min=-1 -o "$work/here/x.fits"
expect_grep bad-setting-msg 'INVALID_ARGUMENT.*snr_min' "$work/err"
echo "not a fits file" >"$work/here/text.fits"
check not-fits 3 "$cli" measure "$work/here/text.fits" "${opts[@]}" -o "$work/here/x.fits"
expect_grep not-fits-msg 'INVALID_ARGUMENT' "$work/err"
check deadline 1 "$cli" --deadline 0.001 measure "$work/root/field.fits" --server-path "${opts[@]}" -o "$work/here/x.fits"
expect_grep deadline-msg 'DEADLINE_EXCEEDED' "$work/err"
[[ ! -e $work/here/x.fits ]] && pass || fail "a failed measurement left $work/here/x.fits"
if ls -a "$work/here" | grep -q '\.tmp'; then fail "temporary files left in here/"; else pass; fi

# Ctrl-C: a 3072x3072 mosaic on one thread runs long enough to be interrupted mid-measurement.
"$py" -c "
from astropy.io import fits
import numpy as np
h = fits.open('$work/root/field.fits')[0]
fits.PrimaryHDU(np.tile(h.data, (3, 3)), h.header).writeto('$work/root/big.fits')"
"$cli" measure "$work/root/big.fits" --server-path --no-renoise --threads 1 -o "$work/here/big.fits" --progress log \
  >"$work/int.out" 2>"$work/int.err" &
client=$!
for _ in $(seq 200); do grep -q 'progress: measure' "$work/int.err" && break; sleep 0.05; done
kill -INT $client
wait $client; rc=$?
[[ $rc == 130 ]] && pass || { fail "sigint: exit $rc, expected 130"; sed 's/^/  /' "$work/int.err"; }
expect_grep sigint-msg 'CANCELLED|interrupted' "$work/int.err"
[[ ! -e $work/here/big.fits ]] && pass || fail "an interrupted measurement left big.fits"
check health-after-cancel 0 "$cli" health
check measure-after-cancel 0 "$cli" -q measure "$work/root/field.fits" --server-path "${opts[@]}" -o "$work/here/after.fits"
finish
