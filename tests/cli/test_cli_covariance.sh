#!/usr/bin/env bash
# anacal-cli covariance: the reference case end to end, the CSV the fit reads, JSON, options, errors.
source "$(dirname "$0")/cli_test_lib.sh"
ref=${ANACAL_REFERENCE_DIR:?}/lensing

check "covariance [120,200]" 0 "$cli" covariance --local --richness-bin 120,200 -o "$work/cov.csv"
expect_grep "header richness" '^# richness_bin: 120,200$' "$work/cov.csv"
expect_grep "header counts" '^# counts_source: core/halo' "$work/cov.csv"
expect_grep "header variant" '^# variant: paper$' "$work/cov.csv"
expect_grep "note" 'N_cl 360\.4' "$work/err"
pycheck "diagonal within 1% of the reference, sigma within 1e-3" "
import numpy as np, json
c = np.loadtxt('$work/cov.csv', delimiter=',', comments='#')
r = np.loadtxt('$ref/cov_gT_independent_lam120_200_paperformula.csv', delimiter=',')
j = json.load(open('$ref/cov_gT_independent_lam120_200.json'))
assert c.shape == (15, 15), c.shape
assert np.allclose(c, c.T, rtol=0, atol=0)
assert np.all(np.abs(np.diag(c) / np.diag(r) - 1) < 1e-2)
s = np.sqrt(np.diag(c)); assert np.all(np.abs(s / j['sigma_total_paper_formula'] - 1) < 1e-3), s
np.linalg.cholesky(c)
"
check "no overwrite" 2 "$cli" covariance --local --richness-bin 120,200 -o "$work/cov.csv"
check "given counts, codelike, json" 0 "$cli" covariance --local --richness-bin 120,200 --n-clusters 360.4270691782218 \
  --mean-bias 9.24943905469184 --variant codelike --format json -o "$work/cov.json"
pycheck "json" "
import json, numpy as np
j = json.load(open('$work/cov.json')); r = json.load(open('$ref/cov_gT_independent_lam120_200.json'))
assert j['inputs']['variant'] == 'codelike' and j['inputs']['counts_source'] == 'given'
assert np.all(np.abs(np.array(j['sigma']) / r['sigma_total_codelike'] - 1) < 1e-3)
assert max(j['sigma_diag']['Chk_sq']) == 0
assert len(j['covariance']) == 15
"
check "log bins" 0 "$cli" covariance --local --richness-bin 200,300 --bins log:15:493.6:15 --z-lens-range 0.2,0.4 -o "$work/log.csv"
expect_grep "log edges" '^# theta_edges_arcsec: 15,' "$work/log.csv"
check "bad richness bin" 3 "$cli" covariance --local --richness-bin 200,120 -o "$work/x.csv"
expect_grep "bad richness message" 'richness bin upper edge' "$work/err"
check "one richness value" 3 "$cli" covariance --local --richness-bin 120 -o "$work/x.csv"
check "bad bins" 3 "$cli" covariance --local --richness-bin 120,200 --bins linear:495:15:15 -o "$work/x.csv"
check "counts half given" 3 "$cli" covariance --local --richness-bin 120,200 --n-clusters 100 -o "$work/x.csv"
check "slab beyond sources" 3 "$cli" covariance --local --richness-bin 120,200 --z-lens-range 0.2,1.2 -o "$work/x.csv"
check "bad variant" 2 "$cli" covariance --local --richness-bin 120,200 --variant clens -o "$work/x.csv"
[[ -e "$work/x.csv" ]] && fail "an output was written on error" || pass
expect_no_temp_files
finish
