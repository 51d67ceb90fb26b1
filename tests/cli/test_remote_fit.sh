#!/usr/bin/env bash
# `fit profile`, `fit bias` and `covariance` without --local run on a real anacald
# (127.0.0.1:<kernel port>) and print/write exactly what --local gives (the fit text apart from
# its timing line); no server -> exit 4.
set -u
source "$(dirname "$0")/cli_test_lib.sh"
anacald=${ANACALD:-$(dirname "$cli")/../../server/anacald}
if [[ ! -x $anacald ]]; then echo "SKIP: no anacald at $anacald"; exit 0; fi

"$anacald" --listen 127.0.0.1:0 --port-file "$work/port" --threads 2 --spool-dir "$work/spool" \
  --results-dir "$work/results" --log-level warn 2>"$work/daemon.log" &
daemon=$!
trap 'kill $daemon 2>/dev/null; wait $daemon 2>/dev/null; rm -rf "$work"' EXIT
for _ in $(seq 100); do [[ -s $work/port ]] && break; sleep 0.1; done
server=127.0.0.1:$(cat "$work/port")

centres=$(seq -s, 31 32 479)
"$cli" model nfw --mass 1e15 --concentration 3.95 --z-lens 0.25 --z-source 1.0 --theta "$centres" >"$work/nfw.csv"
"$py" - "$work" <<'PY'
import csv, sys
work = sys.argv[1]
with open(f"{work}/profile.csv", "w") as f:
    f.write("theta_lo,theta_hi,g_t,g_t_err\n")
    for r in csv.DictReader(open(f"{work}/nfw.csv")):
        t, gt = float(r["theta"]), float(r["g_t"])
        f.write(f"{t - 16},{t + 16},{gt!r},{0.003 + 0.05 * gt!r}\n")
with open(f"{work}/bias.csv", "w") as b:
    b.write("g_true,m,sigma_m\n")
    for g in (0.0, 0.02, 0.05, 0.1, 0.2):
        b.write(f"{g},{-0.001 + 0.845 * g * g!r},0.001\n")
PY
fitargs=(--profile "$work/profile.csv" --z-lens 0.25 --z-source 1.0 --walkers 16 --steps 1000 --burn 200 --seed 3 --threads 2)

check fit-remote 0 "$cli" --server "$server" fit profile "${fitargs[@]}" --format json
cp "$work/out" "$work/fit_remote.json"
check fit-local 0 "$cli" fit profile --local "${fitargs[@]}" --format json
pycheck fit-equal "
import json
a = json.load(open('$work/fit_remote.json')); b = json.load(open('$work/out'))
for d in (a, b):
    for k in [k for k in d if 'second' in k or k.endswith('_s')]: d.pop(k)
assert a == b, [k for k in a if a.get(k) != b.get(k)]
"
check bias-remote 0 "$cli" --server "$server" fit bias --table "$work/bias.csv" --format json
cp "$work/out" "$work/bias_remote.json"
check bias-local 0 "$cli" fit bias --local --table "$work/bias.csv" --format json
cp "$work/out" "$work/bias_local.json"
check bias-equal 0 cmp "$work/bias_remote.json" "$work/bias_local.json"

cov=(--richness-bin 120,200 --bins linear:15:495:6 --threads 2)
check cov-remote 0 "$cli" --server "$server" covariance "${cov[@]}" -o "$work/cov_remote.csv"
check cov-local 0 "$cli" covariance --local "${cov[@]}" -o "$work/cov_local.csv"
check cov-equal 0 cmp "$work/cov_remote.csv" "$work/cov_local.csv"
check cov-exists 2 "$cli" --server "$server" covariance "${cov[@]}" -o "$work/cov_remote.csv"

check no-server 4 "$cli" --server 127.0.0.1:1 fit bias --table "$work/bias.csv"
expect_grep no-server-msg "127.0.0.1:1" "$work/err"
finish
