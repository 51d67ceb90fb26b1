#!/usr/bin/env bash
# The outputs a DESC user reads (issue 17 item 2): catalogues read as FITS or ECSV give the same
# shear and profile; profile tables as ECSV (astropy Quantity columns), plain CSV (astropy's
# ascii.csv), CLMM's names, radii in Mpc; an empty bin is a NaN row with n = 0 and a warning,
# and the fits leave it out; --chain-out writes the MCMC chain (walkers x steps rows) and is
# refused without the MCMC or when the fit runs on anacald; FITS catalogues carry TCOMMn and logicals.
set -u
source "$(dirname "$0")/cli_test_lib.sh"
ref=${ANACAL_REFERENCE_DIR:?}/fpfs

cp "$ref/isolated_exp/image.fits" "$work/field.fits"
psf=(--psf "$ref/isolated_exp/psf.fits" --no-renoise --local --threads 2)
check measure-fits 0 "$cli" measure "$work/field.fits" "${psf[@]}" -o "$work/cat.fits"
check measure-ecsv 0 "$cli" measure "$work/field.fits" "${psf[@]}" -o "$work/cat.ecsv"

# 1. One catalogue reader: FITS and ECSV give the same numbers, bit for bit.
check shear-fits 0 "$cli" shear "$work/cat.fits" --format json
cp "$work/out" "$work/shear_fits.json"
check shear-ecsv 0 "$cli" shear "$work/cat.ecsv" --format json
expect_ok shear-same diff "$work/shear_fits.json" "$work/out"
bins=(--center 511.5,511.5 --bins edges:10,40,70,100,130 --errors shape)
check profile-fits 0 "$cli" profile "$work/cat.fits" "${bins[@]}" -o "$work/p_fits.csv"
check profile-ecsv-cat 0 "$cli" profile "$work/cat.ecsv" "${bins[@]}" -o "$work/p_ecsv.csv"
expect_ok profile-same-bytes cmp "$work/p_fits.csv" "$work/p_ecsv.csv"
expect_ok model-same-bytes bash -c "diff <(grep -v '^# profile:' '$work/p_fits.csv.model') <(grep -v '^# profile:' '$work/p_ecsv.csv.model')"
# An ECSV written by astropy (NaN ra/dec as masked "", astropy's own meta) reads the same.
pycheck astropy-ecsv "
from astropy.table import Table
Table.read('$work/cat.fits').write('$work/astropy.ecsv')
"
check shear-astropy-ecsv 0 "$cli" shear "$work/astropy.ecsv" --format json
expect_ok shear-astropy-same diff "$work/shear_fits.json" "$work/out"
printf 'x,y\n1,2\n' >"$work/plain.txt"
check neither-format 3 "$cli" shear "$work/plain.txt"
expect_grep neither-names-both 'neither a FITS nor an ECSV catalogue' "$work/err"

# 2. Tables: plain CSV for astropy's ascii.csv, ECSV with units, CLMM names, Mpc radii.
pycheck csv-astropy "
from astropy.table import Table
t = Table.read('$work/p_fits.csv', format='ascii.csv')
assert t.colnames[:9] == ['theta_lo', 'theta_hi', 'theta_mean', 'g_t', 'g_t_err', 'g_x', 'g_x_err', 'r_t', 'n_sources'], t.colnames
assert len(t) == 4 and list(t['theta_lo']) == [10, 40, 70, 100], t
"
check profile-ecsv 0 "$cli" profile "$work/cat.fits" "${bins[@]}" -o "$work/p.ecsv"
check profile-clmm 0 "$cli" profile "$work/cat.fits" "${bins[@]}" --style clmm -o "$work/clmm.ecsv"
check profile-mpc 0 "$cli" profile "$work/cat.fits" "${bins[@]}" --style clmm --radius-unit mpc --z-lens 0.3 -o "$work/mpc.ecsv"
check profile-mpc-default 0 "$cli" profile "$work/cat.fits" "${bins[@]}" --radius-unit mpc --z-lens 0.3 -o "$work/mpc.csv" --format commented-csv
check mpc-needs-z 3 "$cli" profile "$work/cat.fits" "${bins[@]}" --radius-unit mpc -o "$work/z.ecsv"
pycheck ecsv-units "
import numpy as np, astropy.units as u
from astropy.table import Table, QTable
t = QTable.read('$work/p.ecsv')
assert t['theta_lo'].unit == u.arcsec and t['theta_mean'].unit == u.arcsec, t['theta_lo']
assert t['g_t'].unit is None or t['g_t'].unit == u.dimensionless_unscaled
assert t['n_sources'].dtype.kind == 'i'
assert 'reduced tangential shear' in Table.read('$work/p.ecsv')['g_t'].description
c = Table.read('$work/p_fits.csv', format='ascii.csv')
assert np.array_equal(np.asarray(t['g_t']), np.asarray(c['g_t'])), (t['g_t'], c['g_t'])
assert t.meta['ERROR_METHOD'] == 'shape' and t.meta['CENTER_X'] == 511.5, t.meta
k = QTable.read('$work/clmm.ecsv')
assert k.colnames[:8] == ['radius_min', 'radius', 'radius_max', 'gt', 'gt_err', 'gx', 'gx_err', 'n_src'], k.colnames
assert k.colnames[8:] == ['r_t', 'g_t_global', 'g_x_global', 'r_x', 'sum_r_t', 'sum_w'], k.colnames
assert np.array_equal(np.asarray(k['gt']), np.asarray(t['g_t'])) and np.array_equal(np.asarray(k['radius']), np.asarray(t['theta_mean']))
m = QTable.read('$work/mpc.ecsv')
assert m['radius_min'].unit == u.Mpc, m['radius_min'].unit
per = m.meta['ARCSEC_PER_MPC']
assert 200 < per < 300, per
assert np.allclose(m['radius_min'].value, k['radius_min'].value / per, rtol=1e-15, atol=0)
assert np.allclose(m['radius'].value, k['radius'].value / per, rtol=1e-15, atol=0)
"
expect_grep mpc-names '^r_lo,r_hi,r_mean,g_t,' "$work/mpc.csv"
expect_grep mpc-unit-line '^# radius_unit: Mpc$' "$work/mpc.csv"

# 3. Empty bins: a NaN row with n = 0 and a warning, not an error; the fit leaves it out.
check empty-bin 0 "$cli" profile "$work/cat.fits" --center 511.5,511.5 --bins edges:10,40,70,100,300,400 \
  -o "$work/empty.csv" --covariance-out "$work/none.csv" --errors jackknife --sectors 8
expect_grep empty-warning 'warning: bin 4 \[300, 400\) arcsec has no sources' "$work/err"
pycheck empty-row "
import numpy as np
from astropy.table import Table
t = Table.read('$work/empty.csv', format='ascii.csv')
assert t['n_sources'][4] == 0 and np.isnan(t['g_t'][4]) and np.isnan(t['g_t_err'][4]), t[4]
assert np.all(t['n_sources'][:4] > 0) and np.all(np.isfinite(t['g_t'][:4]))
c = np.genfromtxt([l for l in open('$work/none.csv') if not l.startswith('#')], delimiter=',')
assert c.shape == (4, 4), c.shape
"
expect_grep empty-cov-note '^# empty_bins: 4' "$work/none.csv"
expect_grep empty-model-note '^# empty_bins: 4' "$work/empty.csv.model"
fit=(--z-lens 0.3 --z-source 1.0 --local --walkers 8 --steps 40 --burn 20 --threads 1)
check fit-skips-empty 0 "$cli" fit profile --profile "$work/empty.csv" "${fit[@]}" --concentration fixed:4 --optimize-only --format json
expect_grep fit-empty-note 'bin\(s\) 4 have no sources' "$work/err"
expect_grep fit-empty-json '"empty_bins_left_out": "4"' "$work/out"
check fit-skips-empty-cov 0 "$cli" fit profile --profile "$work/empty.csv" --covariance "$work/none.csv" "${fit[@]}" --concentration fixed:4 --optimize-only
check fit-galaxies-empty 0 "$cli" fit profile --profile "$work/empty.csv" --model galaxies "${fit[@]}" --concentration fixed:4 --optimize-only
check fit-catalog-empty 0 "$cli" fit catalog "$work/cat.fits" --center 511.5,511.5 --bins edges:10,40,70,100,300,400 --errors shape \
  "${fit[@]}" --concentration fixed:4 --optimize-only --format json -o "$work/fc.ecsv"
expect_grep fit-catalog-empty-note 'bin 4 \[300, 400\) arcsec has no sources' "$work/err"
expect_grep fit-catalog-empty-json '"empty_bins_left_out": "4"' "$work/out"
pycheck empty-ecsv "
import numpy as np
from astropy.table import QTable
t = QTable.read('$work/fc.ecsv')
assert t['n_sources'][4] == 0 and np.isnan(t['g_t'][4]) and t.meta['EMPTY_BINS'] == '4', (t[4], t.meta.get('EMPTY_BINS'))
"
check fit-ecsv-profile 0 "$cli" fit profile --profile "$work/clmm.ecsv" "${fit[@]}" --concentration fixed:4 --optimize-only
check fit-mpc-refused 3 "$cli" fit profile --profile "$work/mpc.ecsv" "${fit[@]}" --concentration fixed:4 --optimize-only
expect_grep fit-mpc-msg 'radius-unit arcsec' "$work/err"
check profile-clmm-csv 0 "$cli" profile "$work/cat.fits" "${bins[@]}" --style clmm -o "$work/clmm.csv"
check fit-clmm-csv-refused 3 "$cli" fit profile --profile "$work/clmm.csv" "${fit[@]}" --concentration fixed:4 --optimize-only
expect_grep fit-clmm-csv-msg 'does not say its radius unit' "$work/err"

# 4. --chain-out: walkers x kept steps rows, header; refused without the MCMC or remotely.
check chain 0 "$cli" fit profile --profile "$work/p_fits.csv" "${fit[@]}" --chain-out "$work/chain.fits"
pycheck chain-table "
import numpy as np
from astropy.table import Table
t = Table.read('$work/chain.fits', hdu='CHAIN')
assert t.colnames == ['step', 'walker', 'log10_mass', 'concentration', 'log_prob'], t.colnames
assert len(t) == 8 * 20, len(t)
assert t.meta['WALKERS'] == 8 and t.meta['BURN'] == 20 and t.meta['KEPT'] == 20 and 0 <= t.meta['ACCEPT'] <= 1
assert t['step'].min() == 20 and t['step'].max() == 39 and sorted(set(t['walker'])) == list(range(8))
"
check chain-exists 2 "$cli" fit profile --profile "$work/p_fits.csv" "${fit[@]}" --chain-out "$work/chain.fits"
check chain-optimize-only 3 "$cli" fit profile --profile "$work/p_fits.csv" "${fit[@]}" --concentration fixed:4 --optimize-only --chain-out "$work/c2.fits"
check chain-remote 3 "$cli" --server 127.0.0.1:1 fit profile --profile "$work/p_fits.csv" --z-lens 0.3 --z-source 1.0 --chain-out "$work/c3.fits"
expect_grep chain-remote-msg 'needs the fit in this process' "$work/err"
check chain-no-kept-steps 3 "$cli" fit profile --profile "$work/p_fits.csv" --z-lens 0.3 --z-source 1.0 --local --walkers 8 --steps 40 --burn 40 --chain-out "$work/c4.fits"
check chain-catalog 0 "$cli" fit catalog "$work/cat.fits" "${bins[@]}" "${fit[@]}" --concentration fixed:4 --chain-out "$work/chain2.fits"
pycheck chain-catalog-rows "
from astropy.table import Table
t = Table.read('$work/chain2.fits')
assert len(t) == 8 * 20 and 'concentration' not in t.colnames, (len(t), t.colnames)
"
expect_ok no-chain-left bash -c "[[ ! -e '$work/c2.fits' && ! -e '$work/c3.fits' && ! -e '$work/c4.fits' ]]"

# 5. FITS catalogues: TCOMMn beside the TTYPE comment, units, logicals.
pycheck fits-cards "
from astropy.io import fits
from astropy.table import Table
h = fits.getheader('$work/cat.fits', 'CATALOG')
names = [h['TTYPE%d' % i] for i in range(1, h['TFIELDS'] + 1)]
i = names.index('fpfs_flux') + 1
assert 'point sources' in h['TCOMM%d' % i] and h['TUNIT%d' % i] == 'adu', repr(h)
assert h['TCOMM%d' % (names.index('x') + 1)].startswith('column of the detection pixel')
assert Table.read('$work/cat.fits')['fpfs_flux'].unit == 'adu'
"
check sim-truth 0 "$cli" simulate cluster --local --mass 5e14 --size 200 --seed 3 --threads 2 -o "$work/sim.fits" --truth-out "$work/truth.fits"
pycheck truth-logical "
from astropy.table import Table
t = Table.read('$work/truth.fits')
assert t['solved'].dtype == bool and t['drawn'].dtype == bool, (t['solved'].dtype, t['drawn'].dtype)
"
finish
