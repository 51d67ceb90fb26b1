#!/usr/bin/env bash
# anacal-cli validate cluster on tiny fields: JSON keys, resume (nothing recomputed, same numbers),
# shards merged by copying their files, the exit code without --local, bad options, the per-galaxy
# scale cut (a cut inside a bin starts the fit there), and the estimator settings (--preset, --set:
# estimator keys only).
source "$(dirname "$0")/cli_test_lib.sh"

common=(--masses 2e15:4 --realisations 3 --size 400 --bins 8,20,29,38 --rmin-mpc 0,0.1 --cut-radii-mpc 0.1 --noise-sigma 0.1 --seed 7 --threads 2)

check "usage: no --local" 4 "$cli" --server 127.0.0.1:1 validate cluster "${common[@]}" --results-dir "$work/r"
expect_grep "usage: no --local message" "--local" "$work/err"
check "bad mass" 3 "$cli" validate cluster --local --masses 3e15 --results-dir "$work/r"
expect_grep "bad mass message" "not in the paper's Table" "$work/err"
check "bad shard" 3 "$cli" validate cluster --local "${common[@]}" --shard 2/2 --results-dir "$work/r"
check "bad lens mode" 2 "$cli" validate cluster --local --lens-mode xlens --results-dir "$work/r"
check "cut between stored edges" 3 "$cli" validate cluster --local "${common[@]}" --rmin-mpc 0.07 --results-dir "$work/r"
expect_grep "cut message" "neither a cut radius" "$work/err"
check "observation key refused" 3 "$cli" validate cluster --local "${common[@]}" --set observation.psf.fwhm=1.0 --results-dir "$work/r"
expect_grep "observation key message" "observation.psf.fwhm' does not apply" "$work/err"
check "unknown preset" 3 "$cli" validate cluster --local "${common[@]}" --preset paper --results-dir "$work/r"
expect_grep "unknown preset message" "preset .--preset paper.: must be one of anacal071, paper_table1" "$work/err"

check "full run" 0 "$cli" validate cluster --local "${common[@]}" --lens-mode both --format json --results-dir "$work/full"
cp "$work/out" "$work/full.json"
expect_grep "progress on stderr" "computed cluster_M2.000000e\+15_exact_r000000.json" "$work/err"
pycheck "json keys" "
import json
j = json.load(open('$work/full.json'))
for k in ['realisations_used', 'images_used', 'haloes', 'shear_bias', 'cost', 'run', 'fingerprint']:
    assert k in j, k
assert j['realisations_used'] == 6, j['realisations_used']
assert j['run']['computed'] == 6 and j['run']['resumed'] == 0
for k in ['simulate_seconds', 'measure_seconds', 'seconds_per_image']:
    assert j['cost'][k] > 0, k
for k in ['a', 'a_err', 'b', 'b_err', 'points', 'usable']:
    assert k in j['shear_bias'], k
modes = [h['lens_mode'] for h in j['haloes']]
assert modes == ['exact', 'no-kappa'], modes
ex, nk = j['haloes']
for h in (ex, nk):
    for k in ['mass', 'concentration', 'realisations', 'covariance', 'profile', 'shear_bias',
              'response_vs_radius', 'response_vs_kappa', 'g_x_over_g_t', 'fits']:
        assert k in h, k
    assert h['realisations'] == 3
    for b in h['profile']:
        for k in ['theta_lo', 'theta_hi', 'g_t', 'g_t_err', 'g_t_global', 'g_t_smooth', 'g_true', 'm', 'm_err', 'm_smooth', 'r_t']:
            assert k in b, k
    for k in ['bins', 'slope', 'slope_err']:
        assert k in h['response_vs_kappa'], k
assert len(nk['fits']) == 0
assert len(ex['fits']) == 12, len(ex['fits'])  # {per-bin, global, smooth} x {fixed, free} x 2 cuts
assert [f['response'] for f in ex['fits']][::4] == ['per-bin', 'global', 'smooth']
assert 'smooth_response' in ex and 'smooth_minus_per_bin' in ex
f = ex['fits'][0]
assert f['response'] == 'per-bin' and f['concentration'] == 'fixed' and f['rmin_mpc'] == 0
for k in ['log10_mass', 'mass_bias', 'usable', 'chi2', 'dof']:
    assert k in f['stack'], k
for k in ['fitted', 'mean_mass_bias', 'mean_mass_bias_err', 'mass_bias_scatter', 'mass_bias']:
    assert k in f['realisations'], k
assert f['realisations']['fitted'] == 3
# The 0.1 Mpc cut (24.7 arcsec at z = 0.25) falls inside the bin [20, 29): the fit starts there
# with the galaxies at R >= 24.7 arcsec only (a bin-edge rule would start at 29).
cut = [g for g in ex['fits'] if g['rmin_mpc'] == 0.1 and g['response'] == 'per-bin' and g['concentration'] == 'fixed'][0]
assert abs(cut['first_bin_lo_arcsec'] - 24.77) < 0.01, cut['first_bin_lo_arcsec']
assert f['first_bin_lo_arcsec'] == 8, f['first_bin_lo_arcsec']
p = ex['profile']
assert p[2]['n_sources'] < cut['sources_used'] < p[1]['n_sources'] + p[2]['n_sources'], (cut['sources_used'], p)
assert j['estimator']['preset'] == 'anacal071' and j['estimator']['snr_min'] == 12, j['estimator']
assert j['cut_radii_mpc'] == [0.1]
"
n=$(ls "$work/full" | grep -c '\.json$')
[[ $n == 6 ]] && pass || fail "6 result files expected, found $n"
expect_no_temp_files

# Resume: nothing computed, the same analysis.
check "resume" 0 "$cli" validate cluster --local "${common[@]}" --lens-mode both --format json --results-dir "$work/full"
cp "$work/out" "$work/resumed.json"
pycheck "resume: same numbers" "
import json
a = json.load(open('$work/full.json')); b = json.load(open('$work/resumed.json'))
assert b['run']['computed'] == 0 and b['run']['resumed'] == 6, b['run']
assert a['haloes'] == b['haloes']
assert a['shear_bias'] == b['shear_bias']
"

# Two shards in two directories, merged by copying.
for i in 0 1; do
  check "shard $i" 0 "$cli" -q validate cluster --local "${common[@]}" --lens-mode both --shard $i/2 --results-dir "$work/s$i"
done
mkdir -p "$work/merged" && cp "$work"/s0/*.json "$work"/s1/*.json "$work/merged/"
check "merged analysis" 0 "$cli" validate cluster "${common[@]}" --lens-mode both --analyse-only --format json --results-dir "$work/merged"
cp "$work/out" "$work/merged.json"
pycheck "shards: same numbers" "
import json
a = json.load(open('$work/full.json')); b = json.load(open('$work/merged.json'))
assert 'run' not in b
assert [h['profile'] for h in a['haloes']] == [h['profile'] for h in b['haloes']]
assert a['shear_bias'] == b['shear_bias']
"

check "text format" 0 "$cli" validate cluster "${common[@]}" --lens-mode both --analyse-only --results-dir "$work/merged"
expect_grep "text: header" "cluster validation: 6 realisations" "$work/out"
expect_grep "text: fits" "fit per-bin response, c fixed" "$work/out"

# The paper's selection: the Table-1 preset with S/N >= 5 and the size cut r2_min = 0.05.
check "paper selection" 0 "$cli" -q validate cluster --local --masses 2e15:4 --realisations 1 --size 400 --bins 8,20,29,38 \
  --rmin-mpc 0,0.1 --cut-radii-mpc 0.1 --noise-sigma 0.1 --seed 7 --threads 2 --lens-mode exact \
  --preset paper_table1 --set fpfs.snr_min=5 --set r2_min=0.05 --format json --results-dir "$work/paper"
pycheck "paper selection: settings used" "
import json
a = json.load(open('$work/full.json')); p = json.load(open('$work/out'))
assert p['estimator']['preset'] == 'paper_table1' and p['estimator']['snr_min'] == 5 and p['estimator']['r2_min'] == 0.05, p['estimator']
assert 'threshold_units: sigma' in p['estimator']['settings'], p['estimator']['settings']
assert p['fingerprint'] != a['fingerprint']
"

# The noise-cancelling design: 4 images per realisation, the paper's and the odd estimator.
check "noise-cancelling design" 0 "$cli" -q validate cluster --local --masses 2e15:4 --realisations 1 --size 400 \
  --bins 8,20,29,38 --rmin-mpc 0 --noise-sigma 0.1 --seed 7 --threads 2 --lens-mode exact --design noise-cancelling \
  --format json --results-dir "$work/nc"
pycheck "noise-cancelling: both estimators" "
import json
j = json.load(open('$work/out'))
assert j['design'] == 'noise-cancelling' and j['images_used'] == 4, (j['design'], j['images_used'])
assert [(h['estimator'], h['headline'], h['images']) for h in j['haloes']] == [('paper', False, 2), ('odd', True, 4)], j['haloes']
assert {a['estimator'] for a in j['across_masses']} == {'paper', 'odd'}
assert all('g_t_even' in b for b in j['haloes'][1]['profile'])
"
check "bad design" 2 "$cli" validate cluster --local --design brute --results-dir "$work/r"

# Another configuration on the same directory is refused (exit 3), never mixed in.
check "other configuration" 3 "$cli" validate cluster --local "${common[@]}" --density 300 --results-dir "$work/full"
expect_grep "other configuration message" "another configuration" "$work/err"
finish
