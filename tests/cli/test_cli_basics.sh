#!/usr/bin/env bash
# Drives the real anacal-cli binary: version, info, config dump, psf render, exit codes.
set -u
source "$(dirname "$0")/cli_test_lib.sh"

check version 0 "$cli" --version
expect_grep version-text '^anacal-cli [0-9]+\.[0-9]+\.[0-9]+ \(git [0-9a-f]+' "$work/out"

check info 0 "$cli" info --local
for key in product git_revision grpc protobuf fftw cfitsio cpus config_sha256 shear_convention; do
  expect_grep "info-$key" "^$key " "$work/out"
done
expect_grep info-grpc-version '^grpc +1\.51' "$work/out"
expect_grep info-protobuf-version '^protobuf +3\.21' "$work/out"
expect_grep info-cfitsio-version '^cfitsio +4\.2' "$work/out"
expect_grep info-config 'snr_min: 12' "$work/out"

check info-json 0 "$cli" info --local --format json
expect_grep info-json-sha '"config_sha256": "[0-9a-f]{64}"' "$work/out"

check dump 0 "$cli" config dump
cp "$work/out" "$work/dump.yaml"
expect_grep dump-sha '^# sha256: [0-9a-f]{64}$' "$work/dump.yaml"
expect_grep dump-preset '^preset: anacal071' "$work/dump.yaml"
# The dump loads back and gives the same SHA-256.
check dump-reload 0 "$cli" config dump --config "$work/dump.yaml"
sha_of() { grep -E '^# sha256: ' "$1"; }
if [[ -n $(sha_of "$work/out") && $(sha_of "$work/out") == $(sha_of "$work/dump.yaml") ]]; then passed=$((passed + 1)); else
  failed=$((failed + 1)); echo "FAIL dump-reload-sha: $(sha_of "$work/out") vs $(sha_of "$work/dump.yaml")"; fi
check dump-set 0 "$cli" config dump --set snr_min=10 --no-comments
expect_grep dump-set-value 'snr_min: 10' "$work/out"
expect_grep dump-set-sha '^# sha256: [0-9a-f]{64}$' "$work/out"
if [[ $(sha_of "$work/out") == $(sha_of "$work/dump.yaml") ]]; then failed=$((failed + 1)); echo "FAIL: --set did not change the SHA-256"; else passed=$((passed + 1)); fi
check dump-paper 0 "$cli" config dump --set preset=paper_table1
expect_grep dump-paper-units 'threshold_units: sigma' "$work/out"
# --preset NAME is --set preset=NAME; a later --set still wins over the preset's values.
check dump-preset-option 0 "$cli" config dump --preset paper_table1 --set c0=5 --no-comments
expect_grep dump-preset-option-units 'threshold_units: sigma' "$work/out"
expect_grep dump-preset-option-set 'c0: 5' "$work/out"
check dump-unknown-key 3 "$cli" config dump --set snr_mni=10
expect_grep dump-unknown-key-msg 'snr_mni' "$work/err"
check dump-bad-range 3 "$cli" config dump --set npix=-4
expect_grep dump-bad-range-msg 'npix' "$work/err"
check dump-missing-config 2 "$cli" config dump --config "$work/nope.yaml"

check usage-no-command 2 "$cli"
check usage-unknown-command 2 "$cli" frobnicate
check usage-bad-option 2 "$cli" psf render --size 64 --wat -o "$work/x.fits"

check render 0 "$cli" psf render --fwhm 0.8 --beta 2.5 --size 64 --pixel-scale 0.2 -o "$work/psf.fits"
[[ -f $work/psf.fits ]] && passed=$((passed + 1)) || { failed=$((failed + 1)); echo "FAIL render: no file"; }
check render-exists 2 "$cli" psf render -o "$work/psf.fits"
expect_grep render-exists-msg 'psf.fits' "$work/err"
check render-overwrite 0 "$cli" psf render --offset 0.3,-0.2 --no-pixel --normalize -o "$work/psf.fits" --overwrite
check render-bad-beta 3 "$cli" psf render --beta 0.5 -o "$work/b.fits"
expect_grep render-bad-beta-msg 'beta' "$work/err"
check render-bad-fwhm 3 "$cli" psf render --fwhm -1 -o "$work/b.fits"
check render-bad-size 3 "$cli" psf render --size 1 -o "$work/b.fits"
check render-no-dir 3 "$cli" psf render -o "$work/missing/dir/psf.fits"
expect_no_temp_files
if [[ -n ${FITSVERIFY:-} && -x ${FITSVERIFY:-} ]]; then
  check fitsverify 0 "$FITSVERIFY" -q "$work/psf.fits"
  expect_grep fitsverify-ok 'verification OK' "$work/out"
fi

finish
