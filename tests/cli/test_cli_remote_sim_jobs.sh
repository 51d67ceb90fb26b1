#!/usr/bin/env bash
# anacal-cli simulate (without --local) and jobs against a real anacald on 127.0.0.1:<kernel port>:
# the remote files equal --local's apart from DATE/CHECKSUM/DATASUM; a measure job runs to
# SUCCEEDED with its catalogue on the server; cancel, unknown ids and exit codes.
set -u
source "$(dirname "$0")/cli_test_lib.sh"
anacald=${ANACALD:-$(dirname "$cli")/../../server/anacald}
if [[ ! -x $anacald ]]; then echo "SKIP: no anacald at $anacald"; exit 0; fi

mkdir -p "$work/root"
"$anacald" --listen 127.0.0.1:0 --port-file "$work/port" --allowed-root "$work/root" --threads 2 \
  --spool-dir "$work/spool" --results-dir "$work/results" --log-level warn 2>"$work/daemon.log" &
daemon=$!
trap 'kill $daemon 2>/dev/null; wait $daemon 2>/dev/null; rm -rf "$work"' EXIT
for _ in $(seq 100); do [[ -s $work/port ]] && break; sleep 0.1; done
server=127.0.0.1:$(cat "$work/port")
run() { "$cli" --server "$server" --progress log "$@"; }

sim=(--mass 5e14 --size 200 --seed 7 --threads 1 --noise-sigma 0.05)
check remote-sim 0 run simulate cluster "${sim[@]}" -o "$work/root/r.fits" --truth-out "$work/root/r_truth.fits" \
  --psf-out "$work/root/r_psf.fits" --noise-image-out "$work/root/r_noise.fits"
expect_grep remote-summary 'r.fits: 200x200, [0-9]+ sources' "$work/err"
check local-sim 0 "$cli" simulate cluster --local "${sim[@]}" -o "$work/l.fits" --truth-out "$work/l_truth.fits" \
  --psf-out "$work/l_psf.fits" --noise-image-out "$work/l_noise.fits"
pycheck remote-equals-local "
import sys
def cards(p):
    b=open(p,'rb').read()
    return b''.join(b' '*80 if b[i:i+8].rstrip().startswith((b'DATE',b'CHECKSUM',b'DATASUM')) else b[i:i+80] for i in range(0,len(b),80))
for s in ['', '_truth', '_psf', '_noise']:
    a=cards('$work/root/r'+s+'.fits'); b=cards('$work/l'+s+'.fits')
    assert len(a)==len(b) and a==b, s
    assert open('$work/root/r'+s+'.fits','rb').read()!=b'', s
"
# --center-radec reaches the server (FieldSpec.center); RA 0 is a position, not "unset".
check remote-center 0 run simulate cluster "${sim[@]}" --center-radec 0,-30 -o "$work/root/c.fits"
pycheck remote-center-wcs "
from astropy.io import fits
h = fits.getheader('$work/root/c.fits')
assert (h['CRVAL1'], h['CRVAL2'], h['CTYPE1']) == (0.0, -30.0, 'RA---TAN'), (h['CRVAL1'], h['CRVAL2'])
assert h['CD1_1'] < 0 and h['CD2_2'] > 0"
check remote-exists 2 run simulate cluster "${sim[@]}" -o "$work/root/r.fits"
check remote-bad-c 3 run simulate cluster --mass 3e14 --size 200 -o "$work/x.fits"
check remote-too-big 5 "$cli" --server "$server" simulate constant-shear --size 20000 -o "$work/x.fits"
check no-server 4 "$cli" --server 127.0.0.1:1 simulate constant-shear --size 100 -o "$work/y.fits"
[[ ! -e $work/x.fits && ! -e $work/y.fits ]] && pass || fail "a failed simulation left a file"

# Jobs: a measurement of the remote field on the server.
check submit 0 run jobs submit-measure "$work/root/r.fits" --psf "$work/root/r_psf.fits" \
  --noise-image "$work/root/r_noise.fits" --request-id m1
job=$(cat "$work/out")
check watch 0 run jobs watch "$job"
expect_grep watch-succeeded "SUCCEEDED" "$work/out"
expect_grep watch-result "results/$job/r_anacal.fits" "$work/out"
[[ -f $work/results/$job/r_anacal.fits ]] && pass || fail "no catalogue at results/$job"
check resubmit 0 run jobs submit-measure "$work/root/r.fits" --psf "$work/root/r_psf.fits" \
  --noise-image "$work/root/r_noise.fits" --request-id m1
[[ $(cat "$work/out") == "$job" ]] && pass || fail "same request id, other job: $(cat "$work/out")"
check conflict 2 run jobs submit-measure "$work/root/r.fits" --no-renoise --request-id m1
check get 0 run jobs get "$job" --format json
expect_grep get-json '"state": "JOB_STATE_SUCCEEDED"' "$work/out"
check list 0 run jobs list
expect_grep list-has "$job  SUCCEEDED  measure" "$work/out"
check unknown 3 run jobs get job-nope
check unknown-cancel 3 run jobs cancel job-nope
# jobs fetch: the job's catalogue, byte for byte, into a new directory; not over an existing
# file without --overwrite; nothing for unknown or failed jobs.
check fetch 0 run jobs fetch "$job" -o "$work/fetched/sub"
expect_grep fetch-lists "fetched/sub/r_anacal.fits" "$work/out"
cmp -s "$work/fetched/sub/r_anacal.fits" "$work/results/$job/r_anacal.fits" && pass || fail "fetched catalogue differs"
check fetch-exists 2 run jobs fetch "$job" -o "$work/fetched/sub"
expect_grep fetch-exists-msg "r_anacal.fits: exists \(give --overwrite" "$work/err"
check fetch-overwrite 0 run jobs fetch "$job" -o "$work/fetched/sub" --overwrite
cmp -s "$work/fetched/sub/r_anacal.fits" "$work/results/$job/r_anacal.fits" && pass || fail "overwritten catalogue differs"
check fetch-unknown 3 run jobs fetch job-nope -o "$work/fetched/none"
check outside 0 run jobs submit-measure /etc/hostname
failed_job=$(cat "$work/out")
check outside-watch 3 run jobs watch "$failed_job"
expect_grep outside-denied "FAILED" "$work/out"
check fetch-failed 3 run jobs fetch "$failed_job" -o "$work/fetched/failed"
expect_grep fetch-failed-msg "is FAILED: only a succeeded job has results" "$work/err"
[[ -z $(ls -A "$work/fetched/failed" 2>/dev/null) ]] && pass || fail "a failed fetch left files"
expect_no_temp_files
finish
