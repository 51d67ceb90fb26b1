#!/usr/bin/env bash
# The CLI helps a person who mistypes: "did you mean" for subcommands and long options (with the
# command they were given to), option values are not taken for commands, a per-command --local
# may come before the command, and --help shows the defaults (but not the sentinels meaning
# "unset", such as a 0 where the option must be > 0).
set -u
source "$(dirname "$0")/cli_test_lib.sh"

check typo-command 2 "$cli" mesure image.fits
expect_grep typo-command-hint "unknown command 'mesure' for 'anacal-cli'; did you mean 'measure'\?" "$work/err"
check typo-subcommand 2 "$cli" simulate clustr --size 64
expect_grep typo-subcommand-hint "unknown command 'clustr' for 'anacal-cli simulate'; did you mean 'cluster'\?" "$work/err"
check typo-option 2 "$cli" measure image.fits --psf-fwhm 0.8 --psf-fhwm 0.8
expect_grep typo-option-hint "unknown option '--psf-fhwm' for 'anacal-cli measure'; did you mean '--psf-fwhm'\?" "$work/err"
check typo-option-equals 2 "$cli" validate cluster --realisatons=3
expect_grep typo-option-equals-hint "did you mean '--realisations'\?" "$work/err"
# A global option's value is not a command; the typo after it is still found.
check typo-after-global 2 "$cli" --server 127.0.0.1:1 mesure
expect_grep typo-after-global-hint "unknown command 'mesure' for 'anacal-cli'; did you mean 'measure'" "$work/err"
# Nothing close: the commands are listed instead of a guess.
check unknown-command 2 "$cli" zzqqxx
expect_grep unknown-command-list "unknown command 'zzqqxx' for 'anacal-cli' \(commands: .*measure.*\)" "$work/err"
if grep -q "did you mean" "$work/err"; then fail "a far-off word got a guess"; else pass; fi

# --local before the command reaches the command: the same output as after it.
check local-after 0 "$cli" info --local
cp "$work/out" "$work/info-after"
check local-before 0 "$cli" --local info
if grep -v '^uptime\|seconds' "$work/out" | cmp -s - <(grep -v '^uptime\|seconds' "$work/info-after"); then pass; else
  fail "--local info and info --local differ"; diff "$work/out" "$work/info-after" | head; fi

# The light commands run here unless a server is named: no daemon needed by default, and a named
# one is used (an address without a daemon is exit 4, not a silent local run).
check light-local-default 0 env -u ANACAL_SERVER "$cli" covariance --richness-bin 120,200 --bins linear:15:495:3 \
  -o "$work/cov.csv"
[[ -s $work/cov.csv ]] && pass || fail "covariance without a server wrote nothing"
check light-named-server 4 env -u ANACAL_SERVER "$cli" --server 127.0.0.1:1 covariance --richness-bin 120,200 \
  --bins linear:15:495:3 -o "$work/cov2.csv"
check light-env-server 4 env ANACAL_SERVER=127.0.0.1:1 "$cli" covariance --richness-bin 120,200 \
  --bins linear:15:495:3 -o "$work/cov3.csv"
check light-local-wins 0 env ANACAL_SERVER=127.0.0.1:1 "$cli" covariance --local --richness-bin 120,200 \
  --bins linear:15:495:3 -o "$work/cov4.csv"

# One --bins grammar: validate cluster takes profile's specs; a bare list (as before) is edges:, so
# both name the same configuration (the results of one are found by the other's fingerprint).
tiny=(--local --masses 2e15:4 --realisations 1 --size 400 --noise-sigma 0.1 --rmin-mpc 0 --cut-radii-mpc 0.05
      --lens-mode exact --threads 1 --results-dir "$work/vbins" --format json)
check bins-bare 0 "$cli" validate cluster "${tiny[@]}" --bins 8 20 38
check bins-spec 0 "$cli" validate cluster "${tiny[@]}" --analyse-only --bins edges:8,20,38
check bins-other 3 "$cli" validate cluster "${tiny[@]}" --analyse-only --bins linear:8:38:2
expect_grep bins-other-msg "no results of this configuration" "$work/err"
check bins-bad 3 "$cli" validate cluster "${tiny[@]}" --bins linear:38:8:2
expect_grep bins-bad-msg "bins 'linear:38:8:2': needs 0 <= LO < HI" "$work/err"

# Defaults in every help; sentinels hidden.
check help-simulate 0 "$cli" simulate cluster --help
expect_grep help-simulate-size '--size INT:in \[64, 20000\]=5000' "$work/out"
expect_grep help-simulate-fwhm '--psf-fwhm FLOAT:> 0=0.8' "$work/out"
check help-fit 0 "$cli" fit profile --help
expect_grep help-fit-walkers '--walkers INT=32' "$work/out"
if grep -qE -- '--z-lens FLOAT:> 0=0' "$work/out"; then fail "a required option shows a sentinel default"; else pass; fi
check help-measure 0 "$cli" measure --help
if grep -qE -- '--pixel-scale FLOAT:> 0=0|--psf-fwhm FLOAT:> 0=0' "$work/out"; then
  fail "measure --help shows the 0 sentinels"; grep -E -- '--pixel-scale|--psf-fwhm' "$work/out"; else pass; fi
# anacald's help names each value's kind and default (not TEXT for all).
anacald=${ANACALD:-$(dirname "$cli")/../../server/anacald}
if [[ -x $anacald ]]; then
  check anacald-help 0 "$anacald" --help
  expect_grep anacald-help-threads '--threads INT=0' "$work/out"
  expect_grep anacald-help-bytes '--max-upload-bytes BYTES=[0-9]+' "$work/out"
  expect_grep anacald-help-seconds '--exit-timeout SECONDS=60' "$work/out"
  expect_grep anacald-help-listen '--listen ADDR=127.0.0.1:50051' "$work/out"
fi
finish
