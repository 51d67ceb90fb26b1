#!/usr/bin/env bash
# Drives `anacal-cli fit profile|bias`: a mock profile from `model nfw` fitted in every
# concentration mode, JSON keys, covariance input, scale cuts, and bad inputs (exit 3, file named).
set -u
source "$(dirname "$0")/cli_test_lib.sh"

# Mock: g_t of 1e15 Msun, c = 3.95 at the centres of the paper's bins (15-495", 32" wide).
centres=$(seq -s, 31 32 479)
"$cli" model nfw --mass 1e15 --concentration 3.95 --z-lens 0.25 --z-source 1.0 --theta "$centres" >"$work/nfw.csv"
"$py" - "$work" <<'PY'
import csv, sys
work = sys.argv[1]
rows = list(csv.DictReader(open(f"{work}/nfw.csv")))
with open(f"{work}/profile.csv", "w") as f, open(f"{work}/nosigma.csv", "w") as g, open(f"{work}/cov.csv", "w") as c:
    f.write("# mock\ntheta_lo,theta_hi,g_t,g_t_err\n")
    g.write("theta_lo,theta_hi,g_t\n")
    sig = []
    for r in rows:
        t, gt = float(r["theta"]), float(r["g_t"])
        s = 0.003 + 0.05 * gt
        sig.append(s)
        f.write(f"{t - 16},{t + 16},{gt!r},{s!r}\n")
        g.write(f"{t - 16},{t + 16},{gt!r}\n")
    n = len(sig)
    for i in range(n):
        c.write(",".join(repr(sig[i] ** 2 if i == j else 0.2 * sig[i] * sig[j] if abs(i - j) == 1 else 0.0) for j in range(n)) + "\n")
    with open(f"{work}/cov_small.csv", "w") as c2:
        c2.write("1,0\n0,1\n")
    with open(f"{work}/cov_notpd.csv", "w") as c3:
        for i in range(n):
            c3.write(",".join(("-1" if i == 3 else "1") if i == j else "0" for j in range(n)) + "\n")
with open(f"{work}/bias.csv", "w") as b:
    b.write("g_true,m,sigma_m\n")
    for gg in (0.0, 0.02, 0.05, 0.1, 0.2):
        b.write(f"{gg},{-0.001 + 0.845 * gg * gg!r},0.001\n")
PY

quick=(--walkers 16 --steps 2000 --burn 500 --seed 3)
base=(--z-lens 0.25 --z-source 1.0)
check free-json 0 "$cli" fit profile --local --profile "$work/profile.csv" "${base[@]}" "${quick[@]}" --threads 2 --format json
for key in log10_mass concentration best_fit chi2 acceptance autocorr_time converged usable median p16 p84; do
  expect_grep "json-$key" "\"$key\": " "$work/out"
done
pycheck free-values "
import json; j = json.load(open('$work/out'))
assert abs(j['log10_mass']['median'] - 15.0) < 0.02, j['log10_mass']
assert abs(j['concentration']['median'] - 3.95) < 0.3, j['concentration']
assert j['log10_mass']['p16'] < j['log10_mass']['median'] < j['log10_mass']['p84']
assert 0.3 < j['acceptance'] < 0.9 and len(j['autocorr_time']) == 2 and j['dof'] == 13
assert j['concentration_model'] == 'free' and j['constants'] == 'lenstronomy'"
check same-seed 0 "$cli" fit profile --local --profile "$work/profile.csv" "${base[@]}" "${quick[@]}" --threads 1 --format json
cp "$work/out" "$work/one.json"
check same-seed-2 0 "$cli" fit profile --local --profile "$work/profile.csv" "${base[@]}" "${quick[@]}" --threads 2 --format json
pycheck identical-for-threads "
import json; a = json.load(open('$work/one.json')); b = json.load(open('$work/out'))
assert a['log10_mass'] == b['log10_mass'] and a['acceptance'] == b['acceptance']"

check fixed-text 0 "$cli" fit profile --local --profile "$work/profile.csv" "${base[@]}" "${quick[@]}" --concentration fixed:3.95
expect_grep fixed-report 'concentration: best 3.95 \(fixed\)' "$work/out"
expect_grep fixed-usable 'usable' "$work/out"
check relation 0 "$cli" fit profile --local --profile "$work/profile.csv" "${base[@]}" "${quick[@]}" --concentration relation --format json
expect_grep relation-name '"concentration_model": "table"' "$work/out"
check cov 0 "$cli" fit profile --local --profile "$work/nosigma.csv" --covariance "$work/cov.csv" "${base[@]}" "${quick[@]}" --format json
expect_grep cov-recorded '"covariance": ".*cov.csv"' "$work/out"
check cut-mpc 0 "$cli" fit profile --local --profile "$work/profile.csv" "${base[@]}" --optimize-only --rmin-mpc 0.2 --format json
pycheck cut-bins "
import json; j = json.load(open('$work/out')); assert j['bins_used'][0] == 2 and len(j['bins_used']) == 13, j['bins_used']"

# Bad inputs.
check no-sigma 3 "$cli" fit profile --local --profile "$work/nosigma.csv" "${base[@]}" --optimize-only
expect_grep no-sigma-msg 'nosigma.csv: no g_t_err' "$work/err"
check cov-size 3 "$cli" fit profile --local --profile "$work/profile.csv" --covariance "$work/cov_small.csv" "${base[@]}" --optimize-only
expect_grep cov-size-msg 'cov_small.csv: the covariance has 2 rows, the profile has 15 bins' "$work/err"
check cov-notpd 3 "$cli" fit profile --local --profile "$work/profile.csv" --covariance "$work/cov_notpd.csv" "${base[@]}" --optimize-only
expect_grep cov-notpd-msg 'cov_notpd.csv: the covariance is not positive-definite' "$work/err"
check bad-conc 3 "$cli" fit profile --local --profile "$work/profile.csv" "${base[@]}" --concentration fixed:-2
expect_grep bad-conc-msg '--concentration' "$work/err"
check bad-walkers 3 "$cli" fit profile --local --profile "$work/profile.csv" "${base[@]}" --walkers 3
expect_grep bad-walkers-msg 'walkers' "$work/err"
check bad-z 3 "$cli" fit profile --local --profile "$work/profile.csv" --z-lens 0.25 --z-source 0.1
check relation-z 3 "$cli" fit profile --local --profile "$work/profile.csv" --z-lens 0.3 --z-source 1 --concentration relation
expect_grep relation-z-msg 'z = 0.25' "$work/err"
check both-cuts 2 "$cli" fit profile --local --profile "$work/profile.csv" "${base[@]}" --rmin-mpc 0.2 --rmin-arcsec 40
check missing-profile 2 "$cli" fit profile --local --profile "$work/absent.csv" "${base[@]}"

check bias-json 0 "$cli" fit bias --local --table "$work/bias.csv" --format json
pycheck bias-values "
import json; j = json.load(open('$work/out'))
assert abs(j['a'] + 0.001) < 1e-12 and abs(j['b'] - 0.845) < 1e-9, j
assert len(j['covariance']) == 2 and j['absolute_sigma'] is True and j['sigma_b'] > 0"
check bias-text 0 "$cli" fit bias --local --table "$work/bias.csv"
expect_grep bias-text-b '^b 0\.84' "$work/out"
echo "g_true,m" >"$work/badbias.csv"; echo "0.1,0.2" >>"$work/badbias.csv"
check bias-bad 3 "$cli" fit bias --local --table "$work/badbias.csv"
expect_grep bias-bad-msg "badbias.csv: missing column 'sigma_m'" "$work/err"
finish
