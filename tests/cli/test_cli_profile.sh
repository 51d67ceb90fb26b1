#!/usr/bin/env bash
# Drives `anacal-cli profile` on synthetic FPFS catalogues (written with Debian's numpy/astropy):
# a noiseless tangential field recovers g_t exactly with g_x = 0, halves stack to the whole,
# the model and covariance files, Mpc bins, overwrite rules and bad input with exit codes.
set -u
source "$(dirname "$0")/cli_test_lib.sh"

# 30000 sources on a 5000^2 px, 0.2"/px field with e = R g_pattern (g_T = 0.03, no noise),
# de/dg = R varying across the field, w = 1: g_t = 0.03 and g_x = 0 in every bin.
"$py" - "$work" <<'PY'
import sys, numpy as np
from astropy.table import Table
d = sys.argv[1]
rng = np.random.default_rng(4)
n = 30000
x = rng.uniform(0, 5000, n); y = rng.uniform(0, 5000, n)
phi = np.arctan2(y - 2500.0, x - 2500.0)
r = 0.4 + 0.2 * rng.uniform(size=n)
g = 0.03
def table(sel):
    t = Table()
    t['y'] = y[sel]; t['x'] = x[sel]
    t['fpfs_e1'] = -g * np.cos(2 * phi[sel]) * r[sel]; t['fpfs_de1_dg1'] = r[sel]
    t['fpfs_e2'] = -g * np.sin(2 * phi[sel]) * r[sel]; t['fpfs_de2_dg2'] = r[sel]
    t['fpfs_w'] = np.ones(sel.sum()); t['fpfs_dw_dg1'] = np.zeros(sel.sum()); t['fpfs_dw_dg2'] = np.zeros(sel.sum())
    t.meta['PIXSCALE'] = 0.2; t.meta['IMAGENX'] = 5000; t.meta['IMAGENY'] = 5000
    return t
allr = np.ones(n, bool)
table(allr).write(f'{d}/whole.fits', format='fits')
half = rng.uniform(size=n) < 0.5
table(half).write(f'{d}/half1.fits', format='fits')
table(~half).write(f'{d}/half2.fits', format='fits')
t = table(allr); del t['fpfs_dw_dg2']; t.write(f'{d}/missing.fits', format='fits')
t = table(allr); del t.meta['PIXSCALE']; t.write(f'{d}/noscale.fits', format='fits')
PY

check whole 0 "$cli" profile "$work/whole.fits" --center 2500,2500 -o "$work/whole.csv" --errors none --format commented-csv
expect_grep header '^theta_lo,theta_hi,theta_mean,g_t,g_t_err,g_x,g_x_err,r_t,n_sources' "$work/whole.csv"
expect_grep meta-center '^# center_x: 2500$' "$work/whole.csv"
expect_grep meta-edges '^# edges_arcsec: 15,47,79,' "$work/whole.csv"
expect_grep meta-scale '^# pixel_scale: 0.2$' "$work/whole.csv"
expect_ok g_t-exact "$py" -c "
import numpy as np
a = np.genfromtxt([l for l in open('$work/whole.csv') if not l.startswith('#')], delimiter=',', names=True)
assert len(a) == 15, len(a)
assert np.allclose(a['g_t'], 0.03, rtol=1e-12, atol=0), a['g_t']
assert np.all(np.abs(a['g_x']) < 1e-15), a['g_x']
assert np.all(a['n_sources'] > 100)
assert np.all((a['theta_mean'] > a['theta_lo']) & (a['theta_mean'] < a['theta_hi']))
"
expect_ok model-file "$py" -c "
import numpy as np
m = np.genfromtxt([l for l in open('$work/whole.csv.model') if not l.startswith('#')], delimiter=',', names=True)
for b in range(15):
    w = m['weight'][m['bin'] == b]
    assert abs(w.sum() - 1) < 1e-12, (b, w.sum())
"
check halves 0 "$cli" profile "$work/half1.fits" "$work/half2.fits" --center 2500,2500 -o "$work/halves.csv" --errors none
expect_ok halves-equal-whole bash -c "diff <(grep -v '^#' '$work/whole.csv') <(grep -v '^#' '$work/halves.csv') && diff <(grep -v '^#' '$work/whole.csv.model') <(grep -v '^#' '$work/halves.csv.model')"

check jackknife-cov 0 "$cli" profile "$work/half1.fits" "$work/half2.fits" --center 2500,2500 -o "$work/jk.csv" --covariance-out "$work/cov.csv" --format commented-csv
expect_grep jk-method '^# error_method: jackknife$' "$work/jk.csv"
expect_ok cov-shape bash -c "[[ \$(grep -vc '^#' '$work/cov.csv') == 15 ]] && [[ \$(grep -v '^#' '$work/cov.csv' | head -1 | tr ',' '\n' | wc -l) == 15 ]]"
check grouped 0 "$cli" profile "$work/half1.fits" "$work/half2.fits" --center 2500,2500 -o "$work/grouped.csv" --group-size 2 --format commented-csv
expect_grep grouped-units '^# resampling_units: 1$' "$work/grouped.csv"
expect_grep grouped-shape '^# error_method: shape$' "$work/grouped.csv"
check group-not-divisor 3 "$cli" profile "$work/half1.fits" "$work/half2.fits" "$work/whole.fits" --center 2500,2500 -o "$work/g3.csv" --group-size 2
expect_grep group-msg 'group-size' "$work/err"
check sectors 0 "$cli" profile "$work/whole.fits" --center 2500,2500 -o "$work/sectors.csv" --sectors 8 --errors jackknife --covariance-out "$work/sectors_cov.csv" --format commented-csv
expect_grep sectors-units '^# resampling_units: 8$' "$work/sectors.csv"
expect_ok sectors-zero-error "$py" -c "
import numpy as np
a = np.genfromtxt([l for l in open('$work/sectors.csv') if not l.startswith('#')], delimiter=',', names=True)
assert np.all(a['g_t_err'] < 1e-12), a['g_t_err']  # noiseless: every sector gives 0.03
"
# Sums files: two runs stacked later equal one run over both catalogues, bit for bit.
check sums-1 0 "$cli" profile "$work/half1.fits" --center 2500,2500 -o "$work/s1.csv" --sums-out "$work/s1.sums" --no-model
check sums-2 0 "$cli" profile "$work/half2.fits" --center 2500,2500 -o "$work/s2.csv" --sums-out "$work/s2.sums" --no-model
check sums-merge 0 "$cli" profile --sums "$work/s1.sums" --sums "$work/s2.sums" -o "$work/merged.csv" --errors none
expect_ok sums-equal-halves bash -c "diff <(grep -v '^#' '$work/halves.csv') <(grep -v '^#' '$work/merged.csv') && diff <(grep -v '^#' '$work/halves.csv.model') <(grep -v '^#' '$work/merged.csv.model')"
check sums-plus-cat 0 "$cli" profile "$work/half2.fits" --sums "$work/s1.sums" --center 2500,2500 -o "$work/mixed.csv" --errors none --no-model
expect_ok sums-mixed-equal bash -c "diff <(grep -v '^#' '$work/halves.csv') <(grep -v '^#' '$work/mixed.csv')"
check sums-other-bins 3 "$cli" profile "$work/half2.fits" --sums "$work/s1.sums" --center 2500,2500 --bins linear:15:495:5 -o "$work/z.csv"
expect_grep sums-other-bins-msg 's1.sums' "$work/err"
check nothing 3 "$cli" profile -o "$work/z.csv"
check no-center 3 "$cli" profile "$work/half2.fits" -o "$work/z.csv"
check bootstrap 0 "$cli" profile "$work/half1.fits" "$work/half2.fits" --center 2500,2500 -o "$work/bs.csv" --errors bootstrap:20 --seed 7 --no-model --format commented-csv
expect_grep bs-seed '^# bootstrap_seed: 7$' "$work/bs.csv"
expect_ok no-model bash -c "[[ ! -e '$work/bs.csv.model' ]]"

check mpc 0 "$cli" profile "$work/whole.fits" --center 2500,2500 --bins edges:0.2,0.5,1.0 --bins-unit mpc --z-lens 0.25 -o "$work/mpc.csv" --format commented-csv
expect_grep mpc-edges '^# edges_arcsec: 49\.5' "$work/mpc.csv"
check log 0 "$cli" profile "$work/whole.fits" --center 2500,2500 --bins log:20:400:6 -o "$work/log.csv" --pixel-scale 0.2
expect_grep log-rows '^400,|,400,' "$work/log.csv"

# Overwrite rules: exit 2 without --overwrite, nothing half-written.
check exists 2 "$cli" profile "$work/whole.fits" --center 2500,2500 -o "$work/whole.csv"
expect_grep exists-msg 'exists' "$work/err"
check overwrite 0 "$cli" profile "$work/whole.fits" --center 2500,2500 -o "$work/whole.csv" --overwrite
expect_ok no-temp bash -c "! ls '$work' | grep -v -E '\.(fits|csv|model|sums)$|^(out|err|check)$'"

# Bad input: exit 3 naming the problem.
check missing-col 3 "$cli" profile "$work/missing.fits" --center 2500,2500 -o "$work/x.csv"
expect_grep missing-col-msg "fpfs_dw_dg2" "$work/err"
check no-scale 3 "$cli" profile "$work/noscale.fits" --center 2500,2500 -o "$work/x.csv"
expect_grep no-scale-msg "PIXSCALE" "$work/err"
check bad-bins 3 "$cli" profile "$work/whole.fits" --center 2500,2500 --bins linear:15:495 -o "$work/x.csv"
expect_grep bad-bins-msg "linear:15:495" "$work/err"
check bad-center 3 "$cli" profile "$work/whole.fits" --center 2500 -o "$work/x.csv"
expect_grep bad-center-msg "--center" "$work/err"
check outside 3 "$cli" profile "$work/whole.fits" --center 6000,2500 -o "$work/x.csv"
expect_grep outside-msg "outside" "$work/err"
check outside-allowed 0 "$cli" profile "$work/whole.fits" --center 5100,2500 --allow-outside-center --bins linear:200:400:4 -o "$work/x.csv"
check mpc-no-z 3 "$cli" profile "$work/whole.fits" --center 2500,2500 --bins-unit mpc --bins edges:0.2,1 -o "$work/y.csv"
expect_grep mpc-no-z-msg "z-lens" "$work/err"
check jk-one 3 "$cli" profile "$work/whole.fits" --center 2500,2500 --errors jackknife -o "$work/y.csv"
# An empty bin is a row with n = 0 and NaN values plus a warning naming it, not an error.
check empty-bin 0 "$cli" profile "$work/whole.fits" --center 2500,2500 --bins edges:15,100,800,900 -o "$work/e.csv"
expect_grep empty-bin-msg "warning: bin 2 \[800, 900\) arcsec has no sources" "$work/err"
expect_grep empty-bin-row '^800,900,nan,nan,nan,nan,nan,nan,0,' "$work/e.csv"
check cov-shape-errors 3 "$cli" profile "$work/whole.fits" --center 2500,2500 --covariance-out "$work/c.csv" -o "$work/y.csv"
check bad-errors 3 "$cli" profile "$work/whole.fits" --center 2500,2500 --errors bootstrap:x -o "$work/y.csv"
check no-file 2 "$cli" profile "$work/none.fits" --center 1,1 -o "$work/y.csv"
expect_ok nothing-written bash -c "[[ ! -e '$work/y.csv' && ! -e '$work/y.csv.model' ]]"

finish
