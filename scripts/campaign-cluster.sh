#!/usr/bin/env bash
# The headline cluster validation campaign (issue 13): the noise-cancelling design (4 images per
# realisation), the paper's selection (Table-1 preset, S/N >= 5, size cut r2_min = 0.05), the 9
# masses of the paper's Table, exact lensing, 5000 x 5000 fields; the no-kappa control for 1e15.
# Resumable: every realisation is one file in $DIR; rerun to continue, raise STEPS to add more.
# The analysis (docs/validation/cluster-summary.json) reads every valid file:
#   scripts/campaign-cluster.sh analyse
# Runs for hours: start it in the background (nohup), never in CI.
#   DIR=/work/campaign/headline CLI=build/client/cli/anacal-cli STEPS="8 16 32" scripts/campaign-cluster.sh
set -euo pipefail
cd "$(dirname "$0")/.."
cli=${CLI:-build/client/cli/anacal-cli}
dir=${DIR:-campaign/headline}
threads=${THREADS:-0}
common=(--design noise-cancelling --preset paper_table1 --set fpfs.snr_min=5 --set fpfs.r2_min=0.05
        --results-dir "$dir" --threads "$threads")
if [[ ${1:-run} == analyse ]]; then
  n=${REALISATIONS:-32}  # the largest count run (absent files are skipped)
  exec "$cli" -q validate cluster --analyse-only --lens-mode both --realisations "$n" "${common[@]}" \
    --mcmc-steps "${MCMC_STEPS:-0}" --format "${FORMAT:-json}"
fi
for n in ${STEPS:-8 16 32}; do
  "$cli" validate cluster --local --lens-mode exact --realisations "$n" "${common[@]}" --format json >/dev/null
  "$cli" validate cluster --local --lens-mode no-kappa --masses 1e15 --realisations "$n" "${common[@]}" --format json >/dev/null
done
