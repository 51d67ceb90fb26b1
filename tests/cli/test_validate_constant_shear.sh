#!/usr/bin/env bash
# Drives `anacal-cli validate constant-shear` on a tiny run: JSON keys, text output, the results
# directory and resume, and bad options (usage 2, bad input 3, no --local 4).
set -u
source "$(dirname "$0")/cli_test_lib.sh"

tiny=(validate constant-shear --local --population isolated --isolated-cells 4 --isolated-mag-max 24 --groups 3 --threads 2)

check "json run" 0 "$cli" -q "${tiny[@]}" --g 0.02,0.08 --kappa 0 --format json --results-dir "$work/res"
cp "$work/out" "$work/first.json"
pycheck "json keys" "
import json
j = json.load(open('$work/first.json'))
for k in ['m', 'm_err', 'c', 'c_err', 'm_detect', 'm_detect_err', 'a', 'a_err', 'b', 'b_err', 'entries', 'fits', 'galaxies']:
    assert k in j, k
assert len(j['entries']) == 2 and j['groups'] == 3 and j['groups_computed'] == 3
assert all(e['galaxies'] == 48 for e in j['entries'])
assert abs(j['m']) < 0.2 and j['m_err'] > 0
"
expect_ok "one file per group" test -f "$work/res/group-000002.txt"
check "resume" 0 "$cli" -q "${tiny[@]}" --g 0.02,0.08 --kappa 0 --format json --results-dir "$work/res"
pycheck "resumed numbers identical" "
import json
a, b = json.load(open('$work/first.json')), json.load(open('$work/out'))
assert b['groups_resumed'] == 3 and b['groups_computed'] == 0
for k in ['m', 'm_err', 'c', 'c_err', 'm_detect', 'm_detect_err', 'a', 'b']:
    assert a[k] == b[k], k
"
check "text" 0 "$cli" -q "${tiny[@]}" --g 0.02 --noise-sigma 0
expect_grep "text table" "isolated +0.0200 +0.0000" "$work/out"
expect_grep "text has forced and detect" "detect" "$work/out"
# Position-fixed blended pairs and the ablations reach the run (JSON config, fingerprint) and are
# refused when malformed; the same run with the default positions has another fingerprint.
blend=(validate constant-shear --local --population blended --blended-size 160 --groups 2 --threads 2 --g 0.02 --kappa 0 --noise-sigma 0 --format json)
check "blended sheared" 0 "$cli" -q "${blend[@]}"
cp "$work/out" "$work/sheared.json"
check "blended fixed" 0 "$cli" -q "${blend[@]}" --blended-positions fixed --unit-weight --threshold-noise-sigma 0.5
pycheck "fixed positions and ablations in the summary" "
import json
a, b = json.load(open('$work/sheared.json')), json.load(open('$work/out'))
assert a['config']['blended_positions'] == 'sheared' and not a['config']['unit_weight'], a['config']
assert b['config']['blended_positions'] == 'fixed' and b['config']['unit_weight'] is True, b['config']
assert b['config']['threshold_noise_sigma'] == 0.5
assert a['fingerprint'] != b['fingerprint'] and a['galaxies'] == b['galaxies']
e = b['entries'][0]['forced']
assert e['w_positive_plus'] == e['rows_plus'], e  # w = 1 on every forced row
"
check "bad blended positions" 2 "$cli" "${blend[@]}" --blended-positions moved
check "negative threshold sigma" 3 "$cli" "${blend[@]}" --threshold-noise-sigma -1
check "another seed into the same directory" 3 "$cli" -q "${tiny[@]}" --seed 5 --results-dir "$work/res"
expect_grep "names the file" "group-000000.txt" "$work/err"
check "no server" 4 "$cli" --server 127.0.0.1:1 validate constant-shear --quick --results-dir "$work/remote"
expect_grep "says to use --local" "--local" "$work/err"
check "bad population" 2 "$cli" "${tiny[@]}" --population crowded
# Below the two groups a jackknife needs is a bad value (the number rule, exit 3), not a usage error.
check "one group" 3 "$cli" "${tiny[@]}" --groups 1
check "odd cells" 3 "$cli" validate constant-shear --local --isolated-cells 5 --groups 2
check "gamma out of range" 3 "$cli" "${tiny[@]}" --g 0.7
check "bad format" 2 "$cli" "${tiny[@]}" --format yaml
expect_no_temp_files
finish
