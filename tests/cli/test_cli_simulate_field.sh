#!/usr/bin/env bash
# anacal-cli simulate cluster / constant-shear: outputs, headers, seeds, twins, errors; and a
# simulate -> measure -> shear round trip.
set -u
source "$(dirname "$0")/cli_test_lib.sh"

check cluster 0 "$cli" simulate cluster --local --mass 5e14 --size 600 --seed 4 --threads 2 -o "$work/c0.fits" \
  --truth-out "$work/t0.fits" --noise-image-out "$work/n0.fits" --psf-out "$work/psf.fits"
check twin 0 "$cli" simulate cluster --local --mass 5e14 --size 600 --seed 4 --rotation 1 -o "$work/c1.fits" --truth-out "$work/t1.fits"
check same-seed 0 "$cli" simulate cluster --local --mass 5e14 --size 600 --seed 4 --threads 1 -o "$work/c0b.fits"
pycheck cluster-files "
from astropy.io import fits
from astropy.table import Table
import numpy as np
w='$work'
a=fits.getdata(w+'/c0.fits'); b=fits.getdata(w+'/c0b.fits'); h=fits.getheader(w+'/c0.fits')
assert a.shape==(600,600) and a.dtype.kind=='f' and a.dtype.itemsize==4, a.dtype
assert np.array_equal(a,b), 'same seed, other thread count: different image'
assert h['M200C']==5e14 and abs(h['C200C']-3.88)<1e-12 and h['SEED']==4 and h['ROTATION']==0
assert h['XAXIS']=='column' and 'SHEARCON' in h and abs(h['NOISEVAR']-0.59574**2)<1e-9
t0=Table.read(w+'/t0.fits'); t1=Table.read(w+'/t1.fits')
assert len(t0)==len(t1)>500
assert np.allclose(t1['beta_x'],-t0['beta_y']) and np.allclose(t1['beta_y'],t0['beta_x'])
assert np.allclose(t1['e1_disk'],-t0['e1_disk']) and np.allclose(t1['e2_disk'],-t0['e2_disk'])
n=fits.getdata(w+'/n0.fits'); c1=fits.getdata(w+'/c1.fits')
assert abs(n.std()-0.59574)<0.01 and abs(np.corrcoef(n.ravel(),a.ravel())[0,1])<0.02
assert abs(np.corrcoef((a-np.median(a)).ravel(),(c1-np.median(c1)).ravel())[0,1])<0.5
p=fits.getdata(w+'/psf.fits'); assert p.shape==(64,64) and abs(p.sum()-1)<1e-12 and p.argmax()==32*64+32
"
check shear-field 0 "$cli" simulate constant-shear --local --g 0.05 --component 2 --sign - --kappa 0.05 --size 400 --no-noise \
  --layout grid --spacing 6 --population fixed --dtype float64 -o "$work/s.fits" --truth-out "$work/st.fits"
pycheck shear-truth "
from astropy.table import Table
import numpy as np
t=Table.read('$work/st.fits'); d=t[t['drawn']]
assert len(d)>50
assert np.allclose(d['g2'],-0.05/0.95) and np.allclose(d['g1'],0) and np.allclose(d['mu'],1/(0.95**2-0.05**2))
"
check exists 2 "$cli" simulate cluster --local --mass 5e14 --size 600 -o "$work/c0.fits"
# A negative mass is a bad value (exit 3, as measure --pixel-scale -1), not a usage error.
check bad-mass 3 "$cli" simulate cluster --local --mass -1 --size 600 -o "$work/x.fits"
expect_grep bad-mass-msg "--mass: must be > 0, got -1" "$work/err"
check no-table-c 3 "$cli" simulate cluster --local --mass 3e14 --size 600 -o "$work/x.fits"
check bad-zs 3 "$cli" simulate cluster --local --mass 1e15 --z-source 0.2 --size 600 -o "$work/x.fits"
# Round trip: the simulated field measures with its own PSF and noise image.
check measure 0 "$cli" measure "$work/c0.fits" --local --psf "$work/psf.fits" --noise-image "$work/n0.fits" -o "$work/cat.fits"
pycheck measure-cat "
from astropy.table import Table
t=Table.read('$work/cat.fits'); assert len(t)>100 and t.meta['PIXSRC']=='WCS Jacobian at the image centre' and abs(t.meta['PIXSCALE']-0.2)<1e-9 and t.meta['NOISESRC']=='header NOISEVAR'
"
expect_no_temp_files
finish
