#!/usr/bin/env bash
# anacal-cli measure / shear on the reference data: defaults, outputs, errors and exit codes.
set -u
source "$(dirname "$0")/cli_test_lib.sh"
ref=${ANACAL_REFERENCE_DIR:?}/fpfs

cp "$ref/isolated_exp/image.fits" "$work/field.fits"
# Pixel scale (PIXSCALE) and noise variance (NOISEVAR) come from the header; the PSF from --psf.
check measure-default 0 "$cli" measure "$work/field.fits" --local --psf "$ref/isolated_exp/psf.fits" \
  --noise-image "$ref/isolated_exp/noise.fits" --threads 2
[[ -f $work/field_anacal.fits ]] && passed=$((passed + 1)) || { failed=$((failed + 1)); echo "FAIL: no field_anacal.fits"; }
expect_grep measure-summary '232 detections, 150 with w > 0' "$work/err"
check measure-no-overwrite 2 "$cli" measure "$work/field.fits" --local --psf "$ref/isolated_exp/psf.fits" --no-renoise
expect_grep measure-no-overwrite-msg 'field_anacal.fits' "$work/err"
check shear 0 "$cli" shear "$work/field_anacal.fits" --format json
expect_grep shear-g1 '"g1": 0\.00875916' "$work/out"
expect_grep shear-err '"g1_err": [0-9]' "$work/out"
check measure-ecsv-stdout 0 "$cli" -q measure "$work/field.fits" --local --psf "$ref/isolated_exp/psf.fits" --no-renoise -o - --format ecsv
expect_grep ecsv-header '^# %ECSV 1.0' "$work/out"
check measure-seeded 0 "$cli" measure "$work/field.fits" --local --noise-seed 7 -o "$work/seeded.fits"
expect_grep measure-psf-note 'configured model' "$work/err"

check missing-image 3 "$cli" measure "$work/nope.fits" --local -o "$work/x.fits"
check missing-local 4 "$cli" measure "$work/field.fits" -o "$work/x.fits"
# A noise image of another shape.
check psf-as-noise 3 "$cli" measure "$work/field.fits" --local --noise-image "$ref/isolated_exp/psf.fits" -o "$work/x.fits"
expect_grep psf-as-noise-msg 'noise image is 64x64' "$work/err"
check conflicting 2 "$cli" measure "$work/field.fits" --local --no-renoise --noise-seed 3 -o "$work/x.fits"
check bad-variance 3 "$cli" measure "$work/field.fits" --local --noise-variance -1 -o "$work/x.fits"
check tiny-image 3 "$cli" measure "$ref/isolated_exp/psf.fits" --local --pixel-scale 0.2 --noise-variance 0.1 --no-renoise -o "$work/x.fits"
check not-a-catalogue 3 "$cli" shear "$ref/isolated_exp/psf.fits"
expect_no_temp_files
if [[ -n ${FITSVERIFY:-} && -x ${FITSVERIFY:-} ]]; then
  check fitsverify 0 "$FITSVERIFY" -q "$work/field_anacal.fits"
fi

finish
