#!/usr/bin/env bash
# anacal-cli measure with masks, bright stars and variance planes (issue 15 items 2 and 5):
# the options and the LSST-style preset, the columns id/flags/mask_fraction and the header
# provenance, and every refusal of item 5 (exit 3 with a message naming the problem). Zero
# detections: exit 0, a warning and a valid empty catalogue; a shear is never printed as nan.
set -u
source "$(dirname "$0")/cli_test_lib.sh"
ref=${ANACAL_REFERENCE_DIR:?}/fpfs
img=$ref/isolated_exp/image.fits; psf=$ref/isolated_exp/psf.fits; noise=$ref/isolated_exp/noise.fits
base=(measure "$img" --local --psf "$psf" --noise-image "$noise" --pixel-scale 0.2 --threads 2)

# Inputs: an LSST-style multi-extension file (IMAGE, MASK with MP_* cards, VARIANCE), a mask of
# another shape, a bad variance plane, a star catalogue without r, a mask covering everything.
"$py" - "$work" "$img" "$ref/mask/mask.fits" <<'EOF'
import sys
import numpy as np
from astropy.io import fits
work, img, mask = sys.argv[1:]
image = fits.getdata(img).astype(float)
m = fits.getdata(mask).astype(np.int32)
planes = np.where(m > 0, 1 << 3, 0).astype(np.int32)          # CR where the reference mask is
planes[:, :] |= np.where(image > 3, 1 << 5, 0).astype(np.int32)  # DETECTED on sources: must not mask
import warnings; warnings.simplefilter("ignore")
h = fits.Header(); h["MP_BAD"] = 0; h["MP_SAT"] = 1; h["MP_CR"] = 3; h["MP_DETECTED"] = 5
var = np.full(image.shape, 0.3549)
var[m > 0] = 0.0  # zero variance on masked pixels only: allowed
fits.HDUList([fits.PrimaryHDU(), fits.ImageHDU(image, name="IMAGE"), fits.ImageHDU(planes, header=h, name="MASK"),
              fits.ImageHDU(var, name="VARIANCE")]).writeto(f"{work}/lsst.fits")
fits.PrimaryHDU(np.zeros((1024, 1000), np.uint8)).writeto(f"{work}/narrow_mask.fits")
bad = np.full(image.shape, 0.3549); bad[500, 400] = -1.0; bad[10, 10] = 0.0
fits.PrimaryHDU(bad).writeto(f"{work}/bad_variance.fits")
fits.BinTableHDU.from_columns([fits.Column(name="x", format="E", array=[1.0]), fits.Column(name="y", format="E", array=[2.0])],
                              name="STARS").writeto(f"{work}/no_r.fits")
fits.PrimaryHDU(np.ones((1024, 1024), np.uint8)).writeto(f"{work}/all.fits")
keep = np.ones((1024, 1024), np.uint8); keep[0:20, 0:20] = 0  # inside the detection bound
fits.PrimaryHDU(keep).writeto(f"{work}/nearly_all.fits")
EOF

# The reference pixel mask: summary line, columns after AnaCal's, header provenance.
check mask 0 "$cli" "${base[@]}" --noise-variance 0.3549 --mask "$ref/mask/mask.fits" -o "$work/mask.fits"
expect_grep mask-summary 'masked 47794 pixels \(4\.558%: mask plane 47794 with bits nonzero' "$work/err"
pycheck mask-columns "
from astropy.table import Table
from astropy.io import fits
t = Table.read('$work/mask.fits')
names = t.colnames
assert names[-3:] == ['id', 'flags', 'mask_fraction'], names[-3:]
assert names.index('id') > names.index('fpfs_snr')
assert list(t['id']) == list(range(len(t))) and t['id'].dtype.itemsize == 8 and t['id'].dtype.kind == 'i'
assert t['flags'].dtype.kind == 'i' and t['flags'].dtype.itemsize == 4
assert ((t['mask_fraction'] > 0) == ((t['flags'] & 2) > 0)).all()
assert (t['mask_fraction'] >= 0).all() and (t['mask_fraction'] <= 1).all() and (t['mask_fraction'] > 0).any()
h = fits.getheader('$work/mask.fits', 1)
assert h['MASK'] == 'mask.fits' and len(h['MASKSHA']) == 64 and h['MASKHDU'] == 0 and h['MASKBITS'] == 'nonzero'
assert h['NMASKPIX'] == 47794 and h['NMASKED'] == 47794 and h['NSTARPIX'] == 0 and h['NNANPIX'] == 0
assert h['FLAG1'] == 'EDGE' and h['FLAG2'] == 'MASKED' and h['FLAG4'] == 'NEARSTAR' and h['FLAG8'] == 'NONFINIT'
"
check stars 0 "$cli" "${base[@]}" --noise-variance 0.3549 --star-catalog "$ref/stars/stars.fits" -o "$work/stars.fits"
pycheck stars-header "
from astropy.io import fits
from astropy.table import Table
h = fits.getheader('$work/stars.fits', 1)
assert h['STARCAT'] == 'stars.fits' and h['NSTARS'] == 15 and h['NSTARDSC'] == 15 and h['NSTARPIX'] == 15436, repr(h)
assert ((Table.read('$work/stars.fits')['flags'] & 4) > 0).any()
"

# The LSST preset: IMAGE/MASK/VARIANCE by EXTNAME, bad-pixel bits (CR) but not DETECTED, the
# variance plane's median as the noise variance; equal to --mask with the reference mask.
check lsst 0 "$cli" measure "$work/lsst.fits" --local --psf "$psf" --noise-image "$noise" --pixel-scale 0.2 \
  --planes lsst -o "$work/lsst_anacal.fits"
expect_grep lsst-bits 'mask plane 47794 with bits 0xb\b' "$work/err"
expect_grep lsst-variance 'noise variance 0\.3549 = variance plane median' "$work/err"
pycheck lsst-equals-mask "
import numpy as np
from astropy.table import Table
from astropy.io import fits
a, b = Table.read('$work/lsst_anacal.fits'), Table.read('$work/mask.fits')
assert len(a) == len(b) and all(np.array_equal(a[c], b[c], equal_nan=a[c].dtype.kind == 'f') for c in b.colnames), 'catalogues differ'
h = fits.getheader('$work/lsst_anacal.fits', 1)
assert h['IMAGEHDU'] == 1 and h['MASKHDU'] == 2 and h['VARHDU'] == 3 and h['VARMED'] == 0.3549
assert h['NOISESRC'].startswith('variance plane median')
"
check mask-bits-names 0 "$cli" measure "$work/lsst.fits" --local --psf "$psf" --noise-image "$noise" --pixel-scale 0.2 \
  --hdu IMAGE --mask-hdu MASK --mask-bits CR,BAD --noise-variance 0.3549 -o "$work/names.fits"
expect_grep mask-bits-names-used 'with bits 0x9\b' "$work/err"
check mask-bits-unknown 3 "$cli" measure "$work/lsst.fits" --local --psf "$psf" --noise-image "$noise" --pixel-scale 0.2 \
  --hdu IMAGE --mask-hdu MASK --mask-bits STREAK --noise-variance 0.3549 -o "$work/x.fits"
expect_grep mask-bits-unknown-msg 'no mask plane STREAK .*CR=3' "$work/err"

# Item 5: each refusal is exit 3 with a message that names the problem.
check mask-shape 3 "$cli" "${base[@]}" --noise-variance 0.3549 --mask "$work/narrow_mask.fits" -o "$work/x.fits"
expect_grep mask-shape-msg 'the mask is 1000x1024 but the image is 1024x1024' "$work/err"
check variance-bad 3 "$cli" "${base[@]}" --variance "$work/bad_variance.fits" -o "$work/x.fits"
expect_grep variance-bad-msg '2 unmasked pixels that are not finite and > 0 \(the first at x = 10, y = 10: 0\)' "$work/err"
check variance-and-noise-variance 3 "$cli" "${base[@]}" --variance "$work/bad_variance.fits" --noise-variance 0.3 -o "$work/x.fits"
expect_grep variance-and-noise-variance-msg 'drop one' "$work/err"
check stars-no-r 3 "$cli" "${base[@]}" --noise-variance 0.3549 --star-catalog "$work/no_r.fits" -o "$work/x.fits"
expect_grep stars-no-r-msg 'needs columns x, y, r .*HDU STARS has columns x, y' "$work/err"
check all-masked 3 "$cli" "${base[@]}" --noise-variance 0.3549 --mask "$work/all.fits" -o "$work/x.fits"
expect_grep all-masked-msg 'every pixel of the 1024x1024 image is masked' "$work/err"
printf 'x,y,r\n10,10,3\n' >"$work/stars.csv"
check remote-csv-stars 3 "$cli" measure "$img" --psf "$psf" --star-catalog "$work/stars.csv" -o "$work/x.fits"
expect_grep remote-csv-stars-msg 'only FITS star catalogues are uploaded' "$work/err"
[[ -e $work/x.fits ]] && fail "a refused measurement wrote its output" || pass

# Zero detections: exit 0, a warning, a valid empty catalogue, and no nan printed as a shear.
check nearly-all-masked 0 "$cli" "${base[@]}" --noise-variance 0.3549 --mask "$work/nearly_all.fits" -o "$work/empty.fits"
expect_grep empty-warning 'warning: no detections: the catalogue is empty' "$work/err"
expect_grep empty-summary '0 detections, no usable detections \(none with w > 0\), no shear estimate' "$work/err"
if grep -qi 'nan' "$work/err"; then fail "nan printed: $(grep -i nan "$work/err")"; else pass; fi
pycheck empty-table "
from astropy.table import Table
t = Table.read('$work/empty.fits')
assert len(t) == 0 and 'mask_fraction' in t.colnames
"
check shear-empty 0 "$cli" shear "$work/empty.fits"
expect_grep shear-empty-msg 'no usable detections .*no shear estimate' "$work/out"
if grep -qi 'nan' "$work/out"; then fail "shear printed nan"; else pass; fi

# One usable row: a shear, but its jackknife error is said to be undefined, never nan.
"$py" -c "
import numpy as np; from astropy.io import fits
keep = np.ones((1024, 1024), np.uint8); keep[500:520, 500:520] = 0
fits.PrimaryHDU(keep).writeto('$work/one_source.fits')"
check one-source 0 "$cli" "${base[@]}" --noise-variance 0.3549 --mask "$work/one_source.fits" -o "$work/one.fits"
expect_grep one-source-summary '1 detections, 1 with w > 0, g1 = ' "$work/err"
check shear-one 0 "$cli" shear "$work/one.fits"
expect_grep shear-one-msg 'g1 = .* \+- undefined \(fewer than 2 jackknife groups' "$work/out"
if grep -qi 'nan' "$work/out"; then fail "shear printed nan: $(cat "$work/out")"; else pass; fi
check shear-one-json 0 "$cli" shear "$work/one.fits" --format json
expect_grep shear-one-json-null '"g1_err": null' "$work/out"

expect_no_temp_files
finish
