#!/usr/bin/env bash
# Drives `anacal-cli fit catalog` end to end: `simulate cluster` (a 600x600 90° pair of a 1e15 Msun
# halo) -> `measure` -> `fit catalog` with the profile's own jackknife covariance; the result
# equals `profile` + `fit profile` bit for bit; the richness-bin covariance and the single-unit
# (sigma per bin) paths; bad inputs.
set -u
source "$(dirname "$0")/cli_test_lib.sh"

halo=(--mass 1e15 --concentration 4 --z-lens 0.25 --z-source 1.0)
for rot in 0 1; do
  check "simulate-$rot" 0 "$cli" simulate cluster "${halo[@]}" --size 600 --seed 5 --rotation $rot --noise-sigma 0.05 \
    --psf-out "$work/psf.fits" -o "$work/img$rot.fits" --overwrite --threads 2 --local
  check "measure-$rot" 0 "$cli" measure "$work/img$rot.fits" --psf "$work/psf.fits" --no-renoise --local --threads 2 \
    -o "$work/cat$rot.fits"
done
cats=("$work/cat0.fits" "$work/cat1.fits")
# The halo sits on the patch centre, pixel (600 − 1)/2; 3 bins inside the 60" half-width, 8 jackknife
# units (each galaxy with its 90° scene twin: --twins scene); c fixed to the truth (the field is too
# small to constrain it).
prof=(--center 299.5,299.5 --bins linear:25:60:3 --twins scene --sectors 8)
quick=(--walkers 16 --steps 1500 --burn 500 --seed 3 --threads 2 --concentration fixed:4)
base=(--z-lens 0.25 --z-source 1.0)

check catalog-json 0 "$cli" fit catalog --local "${cats[@]}" "${prof[@]}" "${base[@]}" "${quick[@]}" --format json -o "$work/p.csv" \
  --profile-format commented-csv
cp "$work/out" "$work/catalog.json"
expect_grep catalog-note 'covariance: the profile.s own jackknife covariance \(8 units, divided by the Hartlap factor 0.42857' "$work/err"
# The jackknife covariance of 3 bins over 8 units is divided by the Hartlap factor (8 - 3 - 2)/(8 - 1).
pycheck catalog-values "
import json; j = json.load(open('$work/catalog.json'))
print(j['log10_mass'], j['concentration'], j['chi2'])
assert j['model'] == 'galaxies' and j['profile_errors'] == 'jackknife', j
assert 'jackknife covariance (8 units' in j['covariance_source'], j['covariance_source']
assert abs(float(j['hartlap_factor']) - 3 / 7) < 1e-15, j['hartlap_factor']
assert abs(j['log10_mass']['median'] - 15.0) < 0.3, j['log10_mass']
assert j['log10_mass']['p16'] < j['log10_mass']['median'] < j['log10_mass']['p84']
assert j['dof'] == 2 and j['samples'] == 16 * 1000 and j['concentration_model'] == 'fixed:4'"
expect_ok profile-written test -s "$work/p.csv" -a -s "$work/p.csv.model"
expect_grep profile-twins '^# twins: scene' "$work/p.csv"
expect_grep profile-twins-group '^# group_size: 2$' "$work/p.csv"

# The same three steps by hand (the covariance's 8 units given): the numbers are identical.
check profile 0 "$cli" profile "${cats[@]}" "${prof[@]}" --z-lens 0.25 --covariance-out "$work/cov.csv" -o "$work/p2.csv"
check fit-profile 0 "$cli" fit profile --local --profile "$work/p2.csv" --covariance "$work/cov.csv" --covariance-units 8 \
  --model galaxies "${base[@]}" "${quick[@]}" --format json
pycheck three-steps-identical "
import json; a = json.load(open('$work/catalog.json')); b = json.load(open('$work/out'))
for k in ('log10_mass', 'concentration', 'best_fit', 'chi2', 'acceptance', 'autocorr_time', 'bins_used'):
    assert a[k] == b[k], (k, a[k], b[k])
assert a['hartlap_factor'] == b['hartlap_factor'] or float(a['hartlap_factor']) == float(b['hartlap_factor'])"
# Without the units the covariance is taken as exact: a smaller mass error than with the correction.
check fit-profile-raw 0 "$cli" fit profile --local --profile "$work/p2.csv" --covariance "$work/cov.csv" \
  --model galaxies "${base[@]}" "${quick[@]}" --format json
pycheck hartlap-widens "
import json; a = json.load(open('$work/catalog.json')); b = json.load(open('$work/out'))
w = lambda j: j['log10_mass']['p84'] - j['log10_mass']['p16']
assert 'hartlap_factor' not in b and w(a) > 1.2 * w(b), (w(a), w(b))"
check units-need-cov 2 "$cli" fit profile --local --profile "$work/p2.csv" --covariance-units 8 "${base[@]}" --optimize-only
check units-too-few 3 "$cli" fit profile --local --profile "$work/p2.csv" --covariance "$work/cov.csv" --covariance-units 5 \
  "${base[@]}" --optimize-only --concentration fixed:4
expect_grep units-too-few-msg 'cov.csv over 5 units cannot be inverted for the 3 bins fitted' "$work/err"
pycheck same-profile-file "
strip = lambda f: [l for l in open(f) if not l.startswith('#')]
assert strip('$work/p.csv') == strip('$work/p2.csv')"

# Gaussian covariance of a richness bin on the profile's bins; text output says which covariance.
check richness 0 "$cli" fit catalog --local "${cats[@]}" "${prof[@]}" "${base[@]}" --richness-bin 120,200 --optimize-only \
  --concentration fixed:4 --threads 2
expect_grep richness-source 'covariance_source: Gaussian covariance of richness bin \[120, 200\)' "$work/out"
expect_grep richness-fixed 'concentration: best 4 \(fixed\)' "$work/out"
# One catalogue, no sectors: one resampling unit, so sigma per bin (and said so).
check single 0 "$cli" fit catalog --local "$work/cat0.fits" --center 299.5,299.5 --bins linear:30:60:3 "${base[@]}" --optimize-only \
  --model area-average --format json
pycheck single-source "
import json; j = json.load(open('$work/out'))
assert j['covariance'] is None and j['covariance_source'].startswith('none: the profile') and j['model'] == 'area-average', j"

# Bad inputs.
check exists 2 "$cli" fit catalog --local "${cats[@]}" "${prof[@]}" "${base[@]}" --optimize-only -o "$work/p.csv"
expect_grep exists-msg 'p.csv exists' "$work/err"
check no-center 2 "$cli" fit catalog --local "${cats[@]}" "${base[@]}" --optimize-only
check bad-center 3 "$cli" fit catalog --local "${cats[@]}" --center 1,x "${base[@]}" --optimize-only
expect_grep bad-center-msg "--center '1,x'" "$work/err"
check bad-z 3 "$cli" fit catalog --local "${cats[@]}" "${prof[@]}" --z-lens 0.25 --z-source 0.2 --optimize-only
expect_grep bad-z-msg '--z-source must be' "$work/err"
check both-covariances 2 "$cli" fit catalog --local "${cats[@]}" "${prof[@]}" "${base[@]}" --covariance "$work/cov.csv" \
  --richness-bin 120,200
check richness-one 3 "$cli" fit catalog --local "${cats[@]}" "${prof[@]}" "${base[@]}" --richness-bin 120 --optimize-only
expect_grep richness-one-msg 'richness-bin needs two' "$work/err"
check twins-bad 2 "$cli" fit catalog --local "${cats[@]}" "${prof[@]}" "${base[@]}" --twins rotated --optimize-only
check twins-odd 3 "$cli" fit catalog --local "$work/cat0.fits" --center 299.5,299.5 --twins scene "${base[@]}" --optimize-only
expect_grep twins-odd-msg 'twins scene takes the catalogues in pairs .*got 1 catalogues' "$work/err"
check cov-size 3 "$cli" fit catalog --local "${cats[@]}" --center 299.5,299.5 --bins linear:25:60:2 --group-size 2 --sectors 8 \
  "${base[@]}" --covariance "$work/cov.csv" --optimize-only
expect_grep cov-size-msg 'cov.csv: the covariance has 3 rows, the profile has 2 bins' "$work/err"
# 2 jackknife units for 3 bins: a rank-1 covariance, refused with a hint.
check jackknife-rank 3 "$cli" fit catalog --local "${cats[@]}" --center 299.5,299.5 --bins linear:30:60:3 "${base[@]}" --optimize-only
expect_grep jackknife-rank-msg 'jackknife covariance over 2 units cannot be inverted for the 3 bins fitted .*--sectors' "$work/err"
expect_no_temp_files
finish
