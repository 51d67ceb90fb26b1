#!/usr/bin/env bash
# The headline cluster validation campaign (issue 13): the noise-cancelling design (4 images per
# realisation), the paper's selection (Table-1 preset, S/N >= 5, size cut r2_min = 0.05), the 9
# masses of the paper's Table, exact lensing, 5000 x 5000 fields; the no-kappa control for 1e15.
# Resumable: every realisation is one file in $DIR; rerun to continue, raise STEPS to add more.
# The analysis (docs/validation/cluster-summary.json) reads every valid file:
#   scripts/campaign-cluster.sh analyse
# SELECTION=anacal071 runs the same with AnaCal 0.7.1's defaults (S/N >= 12): the comparison column.
# Runs for hours: start it in the background (nohup) from a copy of this script (bash reads a
# script while it runs), never in CI.
#   DIR=/work/campaign/headline CLI=build/client/cli/anacal-cli STEPS="8 16 32" scripts/campaign-cluster.sh
set -euo pipefail
cd "$(dirname "$0")/.."
cli=${CLI:-build/client/cli/anacal-cli}
dir=${DIR:-campaign/headline}
threads=${THREADS:-0}
case ${SELECTION:-paper} in
  paper) selection=(--preset paper_table1 --set fpfs.snr_min=5 --set fpfs.r2_min=0.05) ;;
  anacal071) selection=(--preset anacal071) ;;
  *) echo "SELECTION must be paper or anacal071" >&2; exit 2 ;;
esac
common=(--design noise-cancelling "${selection[@]}" --results-dir "$dir" --threads "$threads")
if [[ ${1:-run} == analyse ]]; then
  n=${REALISATIONS:-32}  # the largest count run (absent files are skipped)
  exec "$cli" -q validate cluster --analyse-only --lens-mode both --realisations "$n" "${common[@]}" \
    --mcmc-steps "${MCMC_STEPS:-0}" --format "${FORMAT:-json}"
fi
for n in ${STEPS:-8 16 32}; do
  "$cli" validate cluster --local --lens-mode exact --realisations "$n" "${common[@]}" --format json >/dev/null
  "$cli" validate cluster --local --lens-mode no-kappa --masses 1e15 --realisations "$n" "${common[@]}" --format json >/dev/null
done
