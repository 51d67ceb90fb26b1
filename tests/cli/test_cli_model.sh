#!/usr/bin/env bash
# Drives `anacal-cli model nfw|distances`: output columns and keys, spot values, exit codes.
set -u
source "$(dirname "$0")/cli_test_lib.sh"

halo=(--mass 1e15 --concentration 3.95 --z-lens 0.25 --z-source 1.0)
check nfw-csv 0 "$cli" model nfw "${halo[@]}" --theta 5,15,120 --constants lenstronomy --format csv
expect_grep nfw-header '^theta,kappa,gamma_t,g_t,mu,alpha$' "$work/out"
expect_lines nfw-rows 4 "$work/out"
# docs/design/lensing.md §2.4 spot values (1e15 / 3.95 at 120″: κ 0.097101, γ_t 0.081104, g_t 0.089826, μ 1.23663).
expect_grep nfw-120 '^120,0\.0971013[0-9]*,0\.0811035[0-9]*,0\.0898257[0-9]*,1\.236631[0-9]*,21\.38458[0-9]*$' "$work/out"
check nfw-default-constants 0 "$cli" model nfw "${halo[@]}" --theta 120
expect_grep nfw-default-is-lenstronomy '^120,0\.0971013' "$work/out"
check nfw-codata 0 "$cli" model nfw "${halo[@]}" --theta 5 --constants codata
expect_grep nfw-codata-differs '^5,0\.830489' "$work/out"
check nfw-json 0 "$cli" model nfw "${halo[@]}" --theta 30 --phi 30 --format json
expect_grep nfw-json-profile '"g_t": 0\.19775' "$work/out"
expect_grep nfw-json-constants '"constants": "lenstronomy"' "$work/out"
expect_grep nfw-json-theta-s '"theta_s_arcsec": 121\.3485970' "$work/out"
check nfw-phi-invariant 0 "$cli" model nfw "${halo[@]}" --theta 120 --phi 77
expect_grep nfw-phi-same '^120,0\.0971013[0-9]*,0\.0811035' "$work/out"

check distances-json 0 "$cli" model distances --z-lens 0.25 --z-source 1.0 --format json
for key in d_l_mpc d_s_mpc d_ls_mpc sigma_crit_msun_mpc2; do expect_grep "distances-$key" "\"$key\": " "$work/out"; done
expect_grep distances-dl '"d_l_mpc": 832\.70183' "$work/out"
expect_grep distances-sigma-astropy '"sigma_crit_msun_mpc2": 2\.879756' "$work/out"
check distances-text 0 "$cli" model distances --z-lens 0.25 --z-source 1.0 --constants lenstronomy
expect_grep distances-sigma-lenstronomy '^sigma_crit_msun_mpc2 +287895' "$work/out"

# Bad values: exit 3 with the option named; malformed usage: exit 2.
check bad-mass 3 "$cli" model nfw --mass -1 --concentration 3.95 --z-lens 0.25 --z-source 1 --theta 5
expect_grep bad-mass-msg '--mass' "$work/err"
check bad-conc 3 "$cli" model nfw --mass 1e15 --concentration 0 --z-lens 0.25 --z-source 1 --theta 5
expect_grep bad-conc-msg '--concentration' "$work/err"
check bad-zs 3 "$cli" model nfw "${halo[@]:0:6}" --z-source 0.2 --theta 5
expect_grep bad-zs-msg '--z-source' "$work/err"
check bad-theta 3 "$cli" model nfw "${halo[@]}" --theta 5,-1
expect_grep bad-theta-msg '--theta' "$work/err"
check nan-theta 3 "$cli" model nfw "${halo[@]}" --theta nan
check bad-zl 3 "$cli" model distances --z-lens 0 --z-source 1
expect_grep bad-zl-msg '--z-lens' "$work/err"
check bad-constants 2 "$cli" model nfw "${halo[@]}" --theta 5 --constants iau
check missing-theta 2 "$cli" model nfw "${halo[@]}"
check no-subcommand 2 "$cli" model

finish
