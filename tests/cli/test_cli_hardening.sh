#!/usr/bin/env bash
# Bad inputs found by a tester (issue 12), each refused with a clear message and the documented exit
# code, never a hang, a destroyed input or a silent NaN:
#   * a FIFO or /dev/zero as the image or noise image (hung for ever): exit 3 at once
#   * -o naming the image, PSF or noise image (also via a symlink / hard link) with --overwrite
#     (replaced the input with the catalogue, exit 0): exit 3, input intact; simulate outputs that
#     collide, profile outputs naming a catalogue
#   * extreme finite pixels (NaN moments with w > 0, g = NaN): rows flagged and zero-weighted
#   * no usable detection (printed "g1 = -nan"): "no usable detections", exit 0, valid catalogue
#   * --noise-variance 0 / --pixel-scale 0 (silently replaced by header values), NaN, 1e-320
#     (also in simulate, psf, profile, shear, fit, covariance and validate: were exit 2 or accepted),
#     -o '', an over-long path (was INTERNAL, exit 1): exit 3 naming the option or path
#   * a missing output directory: found before measuring
# Every command runs under `timeout 20`, so a regression to a hang fails instead of blocking.
set -u
source "$(dirname "$0")/cli_test_lib.sh"
ref=${ANACAL_REFERENCE_DIR:?}/fpfs/isolated_exp
t="timeout 20"

cp "$ref/image.fits" "$work/field.fits"
cp "$ref/psf.fits" "$work/psf.fits"
cp "$ref/noise.fits" "$work/noise.fits"
opts=(--local --psf "$work/psf.fits" --threads 2)

# --- FIFOs and devices ----------------------------------------------------------------------------
mkfifo "$work/fifo.fits"
check fifo-image 3 $t "$cli" measure "$work/fifo.fits" "${opts[@]}" --no-renoise -o "$work/x.fits"
expect_grep fifo-image-msg 'fifo\.fits.*FIFO.*regular files' "$work/err"
check zero-image 3 $t "$cli" measure /dev/zero "${opts[@]}" --no-renoise -o "$work/x.fits"
expect_grep zero-image-msg '/dev/zero.*character device' "$work/err"
check fifo-noise 3 $t "$cli" measure "$work/field.fits" "${opts[@]}" --noise-image "$work/fifo.fits" -o "$work/x.fits"
expect_grep fifo-noise-msg 'noise image .*fifo\.fits.*FIFO' "$work/err"
check zero-noise 3 $t "$cli" measure "$work/field.fits" "${opts[@]}" --noise-image /dev/zero -o "$work/x.fits"
check fifo-psf 3 $t "$cli" measure "$work/field.fits" --local --psf "$work/fifo.fits" --no-renoise -o "$work/x.fits"
check zero-dry-run 3 $t "$cli" measure /dev/zero "${opts[@]}" --no-renoise --dry-run

# --- outputs that are inputs ----------------------------------------------------------------------
sum_before=$(sha256sum "$work/field.fits" "$work/psf.fits" "$work/noise.fits")
check out-is-image 3 $t "$cli" measure "$work/field.fits" "${opts[@]}" --no-renoise -o "$work/field.fits" --overwrite
expect_grep out-is-image-msg 'field\.fits: the output is the input .*field\.fits' "$work/err"
check out-is-psf 3 $t "$cli" measure "$work/field.fits" "${opts[@]}" --no-renoise -o "$work/psf.fits" --overwrite
check out-is-noise 3 $t "$cli" measure "$work/field.fits" "${opts[@]}" --noise-image "$work/noise.fits" \
  -o "$work/noise.fits" --overwrite
ln -s "$work/field.fits" "$work/link.fits"
check out-symlink 3 $t "$cli" measure "$work/field.fits" "${opts[@]}" --no-renoise -o "$work/link.fits" --overwrite
ln "$work/field.fits" "$work/hard.fits"
check out-hardlink 3 $t "$cli" measure "$work/field.fits" "${opts[@]}" --no-renoise -o "$work/hard.fits" --overwrite
check out-is-image-ecsv 3 $t "$cli" measure "$work/field.fits" "${opts[@]}" --no-renoise -o "$work/field.fits" \
  --format ecsv --overwrite
[[ $(sha256sum "$work/field.fits" "$work/psf.fits" "$work/noise.fits") == "$sum_before" ]] && pass ||
  fail "an input was modified by a refused measurement"
cp "$ref/image.fits" "$work/field.fits"; cp "$ref/psf.fits" "$work/psf.fits"; cp "$ref/noise.fits" "$work/noise.fits"

check sim-truth-is-image 3 $t "$cli" simulate cluster --local --mass 5e14 --size 200 --seed 4 -o "$work/s.fits" \
  --truth-out "$work/./s.fits"
expect_grep sim-collide-msg 'same file as the output' "$work/err"
check sim-noise-is-psf 3 $t "$cli" simulate cluster --local --mass 5e14 --size 200 --seed 4 -o "$work/s.fits" \
  --noise-image-out "$work/n.fits" --psf-out "$work/n.fits"
[[ ! -e $work/s.fits ]] && pass || fail "sim-collide: an image was written"

# A catalogue to feed profile / shear below.
check measure-ok 0 $t "$cli" measure "$work/field.fits" "${opts[@]}" --no-renoise -o "$work/cat.fits"
cat_sum=$(sha256sum <"$work/cat.fits")
check profile-out-is-cat 3 $t "$cli" profile "$work/cat.fits" --center 512,512 --bins linear:1:100:3 \
  -o "$work/cat.fits" --overwrite --errors none
check profile-model-is-cat 3 $t "$cli" profile "$work/cat.fits" --center 512,512 --bins linear:1:100:3 \
  -o "$work/p.csv" --model-out "$work/cat.fits" --overwrite --errors none
[[ $(sha256sum <"$work/cat.fits") == "$cat_sum" ]] && pass || fail "profile replaced its catalogue"
check profile-scale-0 3 $t "$cli" profile "$work/cat.fits" --center 512,512 --bins linear:1:100:3 --pixel-scale 0 \
  -o "$work/p0.csv" --errors none
expect_grep profile-scale-0-msg '--pixel-scale: must be > 0' "$work/err"

# --- numbers and paths ----------------------------------------------------------------------------
for bad in "--noise-variance 0" "--noise-variance nan" "--noise-variance 1e-320" "--noise-variance -1" \
           "--pixel-scale 0" "--pixel-scale inf" "--psf-fwhm 0"; do
  read -r option value <<<"$bad"
  check "number $bad" 3 $t "$cli" measure "$work/field.fits" --local --no-renoise $bad -o "$work/x.fits"
  expect_grep "number $bad msg" "${option}: must be" "$work/err"
done
# The other commands' numeric options follow the same rule (they were on CLI11's checks: exit 2,
# NaN and subnormal values accepted, `--psf-beta`/`--halo-x` unchecked): exit 3, the option named,
# nothing written.
sim_cluster=(simulate cluster --local --size 64 -o "$work/n.fits")
sim_shear=(simulate constant-shear --local --size 64 -o "$work/n.fits")
sim_cat=(simulate catalog --local --catalog "$work/none.csv" --nx 8 --ny 8 -o "$work/n.fits")
for bad in "--mass -1" "--mass nan" "--mass 1e-320" "--concentration 0" "--z-lens 0" "--z-source inf" \
           "--halo-x nan" "--size 10" "--size nan" "--pixel-scale 0" "--psf-fwhm nan" "--psf-beta nan" \
           "--noise-sigma -1" "--noise-sigma nan" "--density nan" "--spacing 0" "--fixed-hlr 1e-320" \
           "--fixed-mag inf" "--threads 5000"; do
  read -r option value <<<"$bad"
  check "simulate cluster $bad" 3 $t "$cli" "${sim_cluster[@]}" $bad
  expect_grep "simulate cluster $bad msg" "^anacal-cli: error: ${option}: must be" "$work/err"
done
for bad in "--g nan" "--g 1" "--kappa -0.1" "--kappa nan"; do
  read -r option value <<<"$bad"
  check "simulate constant-shear $bad" 3 $t "$cli" "${sim_shear[@]}" $bad
  expect_grep "simulate constant-shear $bad msg" "${option}: must be" "$work/err"
done
for bad in "--nx 0" "--pixel-scale nan" "--pixel-scale 0" "--psf-fwhm 0" "--psf-beta inf" "--noise-sigma 1e-320"; do
  read -r option value <<<"$bad"
  check "simulate catalog $bad" 3 $t "$cli" "${sim_cat[@]}" $bad
  expect_grep "simulate catalog $bad msg" "${option}: must be" "$work/err"
done
for bad in "--size 1" "--fwhm 0" "--beta nan" "--pixel-scale nan" "--offset nan,0"; do
  read -r option value <<<"$bad"
  check "psf render $bad" 3 $t "$cli" psf render -o "$work/n.fits" $bad
  expect_grep "psf render $bad msg" "${option}: must be" "$work/err"
done
check profile-z-lens-0 3 $t "$cli" profile "$work/cat.fits" --center 512,512 --bins linear:1:100:3 --z-lens 0 \
  -o "$work/n.csv" --errors none
expect_grep profile-z-lens-0-msg '--z-lens: must be > 0' "$work/err"
check profile-sectors-0 3 $t "$cli" profile "$work/cat.fits" --center 512,512 --bins linear:1:100:3 --sectors 0 \
  -o "$work/n.csv" --errors none
check shear-groups-1 3 $t "$cli" shear "$work/cat.fits" --jackknife-groups 1
expect_grep shear-groups-1-msg '--jackknife-groups: must be in \[2, 100000\]' "$work/err"
: >"$work/empty.csv"  # exists (--profile is checked first); never read
fit=(fit profile --local --profile "$work/empty.csv" --z-lens 0.25 --z-source 1)
for bad in "--z-lens nan" "--z-source 1e-320" "--rmin-mpc -1" "--threads -1"; do
  read -r option value <<<"$bad"
  check "fit profile $bad" 3 $t "$cli" "${fit[@]}" $bad
  expect_grep "fit profile $bad msg" "${option}: must be" "$work/err"
done
check fit-catalog-scale-0 3 $t "$cli" fit catalog --local "$work/cat.fits" --center 512,512 --z-lens 0.25 --z-source 1 \
  --pixel-scale 0 --optimize-only
expect_grep fit-catalog-scale-0-msg '--pixel-scale: must be > 0' "$work/err"
cov=(covariance --local --richness-bin 20,30 -o "$work/n.csv")
for bad in "--z-source 0" "--area nan" "--n-source -1" "--sigma-gamma inf" "--n-clusters 0" "--richness-bin nan,3"; do
  read -r option value <<<"$bad"
  check "covariance $bad" 3 $t "$cli" "${cov[@]}" $bad
  expect_grep "covariance $bad msg" "${option}: must be" "$work/err"
done
check validate-noise-nan 3 $t "$cli" validate constant-shear --local --noise-sigma nan
expect_grep validate-noise-nan-msg '--noise-sigma: must be' "$work/err"
check validate-groups-1 3 $t "$cli" validate constant-shear --local --groups 1
# A subnormal kappa ran the whole validation (exit 0).
check validate-kappa-subnormal 3 $t "$cli" validate constant-shear --local --groups 2 --kappa 0,1e-320
expect_grep validate-kappa-subnormal-msg '--kappa: must be a normal number' "$work/err"
check validate-cluster-rmin-nan 3 $t "$cli" validate cluster --local --rmin-mpc 0.1,nan
expect_grep validate-cluster-rmin-nan-msg '--rmin-mpc: must be a finite number' "$work/err"
# The global --deadline: NaN was taken as a deadline, 1e-320 was a usage error with a 300-digit bound.
for bad in "--deadline nan" "--deadline 1e-320" "--deadline 0"; do
  check "global $bad" 3 $t "$cli" $bad --server 127.0.0.1:1 health
  expect_grep "global $bad msg" "^anacal-cli: error: --deadline: must be" "$work/err"
done
check validate-cluster-density-nan 3 $t "$cli" validate cluster --local --density nan
expect_grep validate-cluster-density-nan-msg '--density: must be' "$work/err"
check measure-threads 3 $t "$cli" measure "$work/field.fits" --local --no-renoise --threads 5000 -o "$work/n.fits"
expect_grep measure-threads-msg '--threads: must be in \[0, 1024\]' "$work/err"
# Text that is not a number stays a usage error (exit 2), as everywhere.
check simulate-mass-text 2 $t "$cli" "${sim_cluster[@]}" --mass abc
[[ -e "$work/n.fits" || -e "$work/n.csv" ]] && fail "a refused number left an output" || pass
check set-subnormal 3 $t "$cli" measure "$work/field.fits" "${opts[@]}" --no-renoise \
  --set observation.noise_variance=1e-320 -o "$work/x.fits"
expect_grep set-subnormal-msg 'observation\.noise_variance.*subnormal' "$work/err"
check empty-output 3 $t "$cli" measure "$work/field.fits" "${opts[@]}" --no-renoise -o ''
expect_grep empty-output-msg 'output: empty path' "$work/err"
long=$work/$(printf 'd%.0s' {1..300})/x.fits
check long-image 3 $t "$cli" measure "$long" "${opts[@]}" --no-renoise -o "$work/x.fits"
check long-output 3 $t "$cli" measure "$work/field.fits" "${opts[@]}" --no-renoise -o "$long"
expect_grep long-output-msg 'bad output path' "$work/err"
deep=$work; while (( ${#deep} < 5000 )); do deep+=/$(printf 'e%.0s' {1..200}); done
check deep-output 3 $t "$cli" measure "$work/field.fits" "${opts[@]}" --no-renoise -o "$deep/x.fits"
check deep-sim-output 3 $t "$cli" simulate cluster --local --mass 5e14 --size 200 -o "$deep/x.fits"
# The output directory is checked before the image is read (here: an image that is not FITS).
echo "not a FITS file" >"$work/text.fits"
check missing-dir 3 $t "$cli" measure "$work/text.fits" "${opts[@]}" --no-renoise -o "$work/no/such/x.fits"
expect_grep missing-dir-msg "output directory .* does not exist" "$work/err"

# --- extreme pixels and no usable detection -------------------------------------------------------
"$py" - "$work" <<'PY'
import sys, numpy as np
from astropy.io import fits
d = sys.argv[1]
with fits.open(f'{d}/field.fits') as f:
    data = f[0].data.astype(np.float64)
    hdr = f[0].header
data = data[:256, :256].copy()
data[100:103, 100:103] = 1e306
data[103, 100:103] = -1e306
fits.PrimaryHDU(data, hdr).writeto(f'{d}/extreme.fits')
blank = np.zeros((256, 256))
fits.PrimaryHDU(blank, hdr).writeto(f'{d}/blank.fits')
PY
check extreme 0 $t "$cli" measure "$work/extreme.fits" "${opts[@]}" --no-renoise -o "$work/extreme_cat.fits"
expect_grep extreme-warning 'non-finite moments.*flagged' "$work/err"
if grep -qi 'nan' "$work/err"; then fail "extreme: NaN in the summary"; sed 's/^/  /' "$work/err"; else pass; fi
pycheck extreme-rows "
import numpy as np
from astropy.table import Table
t = Table.read('$work/extreme_cat.fits')
flag = np.asarray(t['fpfs_flag'])
assert flag.sum() >= 1, flag
for c in t.colnames:
    if c in ('ra', 'dec'):  # NaN by design: the image has no celestial WCS (WCSUSED = none)
        assert np.all(np.isnan(np.asarray(t[c]))) and t.meta['WCSUSED'] == 'none', c
        continue
    assert np.all(np.isfinite(np.asarray(t[c], float))), c
assert np.all(np.asarray(t['fpfs_w'])[flag == 1] == 0)
assert np.all(np.asarray(t['fpfs_dw_dg1'])[flag == 1] == 0)"
check extreme-shear 0 $t "$cli" shear "$work/extreme_cat.fits" --format json
if grep -qi 'nan' "$work/out"; then fail "extreme-shear: NaN"; else pass; fi

check blank 0 $t "$cli" measure "$work/blank.fits" "${opts[@]}" --no-renoise --noise-variance 0.1 -o "$work/blank_cat.fits"
expect_grep blank-summary 'no usable detections' "$work/err"
if grep -qi 'nan' "$work/err"; then fail "blank: NaN printed"; else pass; fi
pycheck blank-catalogue "
from astropy.table import Table
t = Table.read('$work/blank_cat.fits')
assert len(t) == 0 and 'fpfs_w' in t.colnames, t"
check blank-shear 0 $t "$cli" shear "$work/blank_cat.fits"
expect_grep blank-shear-msg 'no usable detections' "$work/out"
if grep -qi 'nan' "$work/out"; then fail "blank-shear: NaN printed"; else pass; fi

# A PSF file name with a quote and a newline is used as given (it was cut at the quote when the
# name travelled as quoted settings text).
odd="$work/it's a
psf.fits"
cp "$ref/psf.fits" "$odd"
check psf-quote 0 $t "$cli" measure "$ref/image.fits" --local --no-renoise --psf "$odd" -o "$work/quote_cat.fits"
check psf-plain 0 $t "$cli" measure "$ref/image.fits" --local --no-renoise --psf "$ref/psf.fits" -o "$work/plain_cat.fits"
pycheck psf-quote-same "
from astropy.io import fits
import numpy as np
a = fits.getdata('$work/quote_cat.fits', 1); b = fits.getdata('$work/plain_cat.fits', 1)
assert len(a) == len(b) > 100 and np.array_equal(a['fpfs_e1'], b['fpfs_e1'])"

expect_no_temp_files
finish
