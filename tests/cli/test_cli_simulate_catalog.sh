#!/usr/bin/env bash
# Drives `anacal-cli simulate catalog`: a GalSim reference stamp through the CLI, the header,
# noise determinism, the image PSF, catalogue errors and exit codes.
set -u
source "$(dirname "$0")/cli_test_lib.sh"
ref=${ANACAL_REFERENCE_DIR:?ANACAL_REFERENCE_DIR must point at tests/data/reference}
sim() { "$cli" simulate catalog --local "$@"; }

# gal_009: e = (0.3, -0.1), g = (0.15, 0.10), mu = 1.3, centroid (31.87, 31.29), hlr 0.2".
cat >"$work/g9.csv" <<'EOF'
x,y,flux_disk,hlr_disk,e1_disk,e2_disk,g1,g2,mu
31.87,31.29,1000,0.2,0.3,-0.1,0.15,0.10,1.3
EOF
check ref-stamp 0 sim --catalog "$work/g9.csv" --nx 64 --ny 64 --no-noise --stamp full --dtype float64 -o "$work/g9.fits"
pycheck ref-stamp-pixels "
import numpy as np; from astropy.io import fits
a = fits.getdata('$work/g9.fits'); b = fits.getdata('$ref/galsim/stamps/gal_009_exp_hlr0.2.fits')
d = np.abs(a - b).max() / b.max(); print(d); assert d < 1e-10, d
h = fits.getheader('$work/g9.fits')
for k, v in [('SIMKIND', 'catalog'), ('METHOD', 'auto'), ('STAMP', 'full'), ('PSFMODEL', 'moffat'), ('NDRAWN', 1)]:
    assert h[k] == v, (k, h[k])
assert h['PSFFWHM'] == 0.8 and h['PSFBETA'] == 2.5 and h['GSFOLD'] == 0.005 and h['GSMINFFT'] == 128
assert h['NOISE'] is False and h['BITPIX'] == -64 and len(h['CATSHA']) == 64
"
check exists 2 sim --catalog "$work/g9.csv" --nx 64 --ny 64 --no-noise -o "$work/g9.fits"
expect_grep exists-msg 'g9.fits' "$work/err"
check not-local 4 "$cli" simulate catalog --catalog "$work/g9.csv" --nx 64 --ny 64 -o "$work/x.fits"

# Automatic stamps on a field; float32 by default; noise reproducible from the seed.
cat >"$work/field.csv" <<'EOF'
id,x,y,flux_disk,hlr_disk,e1_disk,e2_disk,flux_bulge,hlr_bulge,flux_point,g1,g2,mu
1,20.3,30.6,500,0.4,0.2,0.1,200,0.15,10,0.02,0.01,1.05
2,90.1,70.2,300,0.3,-0.1,0.2,0,0,0,0,0,1
3,-400,20,100,0.3,0,0,0,0,0,0,0,1
4,50,50,0,0,0,0,0,0,0,0,0,1
EOF
check field 0 sim --catalog "$work/field.csv" --nx 128 --ny 100 --noise-sigma 0.5 --seed 7 -o "$work/f1.fits"
expect_grep field-ignored 'ignoring columns id' "$work/err"
check field-again 0 sim --catalog "$work/field.csv" --nx 128 --ny 100 --noise-sigma 0.5 --seed 7 --threads 1 -o "$work/f2.fits"
check field-seed 0 sim --catalog "$work/field.csv" --nx 128 --ny 100 --noise-sigma 0.5 --seed 8 -o "$work/f3.fits"
check field-clean 0 sim --catalog "$work/field.csv" --nx 128 --ny 100 --no-noise -o "$work/f0.fits"
pycheck field-values "
import numpy as np; from astropy.io import fits
f1, f2, f3, f0 = (fits.getdata('$work/f%s.fits' % s) for s in '1230')
assert f1.dtype.itemsize == 4 and f1.shape == (100, 128)
assert (f1 == f2).all(), 'same seed, different threads'
assert not (f1 == f3).all(), 'different seeds'
r = (f1.astype(float) - f0)
assert abs(r.std() - 0.5) < 0.02 and abs(r.mean()) < 0.02, (r.std(), r.mean())
h = fits.getheader('$work/f1.fits')
assert h['NDRAWN'] == 2 and h['NOUTSIDE'] == 1 and h['NNOFLUX'] == 1 and h['SEED'] == 7 and h['NOISESIG'] == 0.5
assert abs(f0.sum() - (710 * 1.05 + 300)) < 0.01 * 1010, f0.sum()
"

# A PSF image (pixel response included) instead of the Moffat.
check psf-image 0 "$cli" psf render --size 128 -o "$work/psf.fits"
check with-psf-image 0 sim --catalog "$work/g9.csv" --nx 64 --ny 64 --no-noise --stamp full --psf "$work/psf.fits" -o "$work/g9i.fits"
pycheck psf-image-close "
import numpy as np; from astropy.io import fits
a = fits.getdata('$work/g9i.fits').astype(float); b = fits.getdata('$ref/galsim/stamps/gal_009_exp_hlr0.2.fits')
d = np.abs(a - b).max() / b.max(); print(d); assert d < 1e-4, d
assert fits.getheader('$work/g9i.fits')['PSFMODEL'] == 'image'
"
check psf-image-no-pixel 3 sim --catalog "$work/g9.csv" --nx 64 --ny 64 --psf "$work/psf.fits" --method no_pixel -o "$work/x.fits"
check psf-excludes 2 sim --catalog "$work/g9.csv" --nx 64 --ny 64 --psf "$work/psf.fits" --psf-fwhm 0.7 -o "$work/x.fits"

# Bad catalogues: exit 3 with the line and the column named; nothing written.
printf 'x,flux_disk\n1,2\n' >"$work/noy.csv"
check missing-y 3 sim --catalog "$work/noy.csv" --nx 8 --ny 8 -o "$work/x.fits"
expect_grep missing-y-msg "required column 'y'" "$work/err"
printf 'x,y,flux_disk,hlr_disk,e1_disk\n1,2,10,0.3,1.2\n' >"$work/bade.csv"
check bad-e 3 sim --catalog "$work/bade.csv" --nx 8 --ny 8 -o "$work/x.fits"
expect_grep bad-e-msg 'line 2: \|e_disk\|' "$work/err"
printf 'x,y,mu\n1,2,0\n' >"$work/badmu.csv"
check bad-mu 3 sim --catalog "$work/badmu.csv" --nx 8 --ny 8 -o "$work/x.fits"
printf 'x,y,flux_disk,hlr_disk\n1,2,-1,0.3\n' >"$work/badflux.csv"
check bad-flux 3 sim --catalog "$work/badflux.csv" --nx 8 --ny 8 -o "$work/x.fits"
printf 'x,y,g1\n1,2,nan\n' >"$work/nan.csv"
check non-finite 3 sim --catalog "$work/nan.csv" --nx 8 --ny 8 -o "$work/x.fits"
check missing-file 3 sim --catalog "$work/none.csv" --nx 8 --ny 8 -o "$work/x.fits"
[[ ! -e $work/x.fits ]] && passed=$((passed + 1)) || { failed=$((failed + 1)); echo "FAIL: output written on error"; }
check bad-psf 3 sim --catalog "$work/g9.csv" --nx 8 --ny 8 --psf-beta 1.0 -o "$work/x.fits"
check bad-method 2 sim --catalog "$work/g9.csv" --nx 8 --ny 8 --method phot -o "$work/x.fits"
check too-many-pixels 5 sim --catalog "$work/g9.csv" --nx 100000 --ny 100000 -o "$work/x.fits"

finish
