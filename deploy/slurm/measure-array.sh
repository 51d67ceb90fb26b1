#!/usr/bin/env bash
# Array mode (no daemon): every task measures its shard of a file list in-process.
#   sbatch -A <project> --array=0-99%20 deploy/slurm/measure-array.sh files.txt $SCRATCH/catalogues
# The file list: one image per line, optionally followed by its PSF image and its renoising noise
# image (whitespace-separated; "-" for none), e.g.
#   /pscratch/sd/u/user/visit1.fits  /pscratch/sd/u/user/visit1_psf.fits  /pscratch/sd/u/user/visit1_noise.fits
#   /pscratch/sd/u/user/visit2.fits  -  /pscratch/sd/u/user/visit2_noise.fits
# Blank lines and # comments are skipped. Task k of N takes lines k, k+N, k+2N, ..., so the
# shards are disjoint and cover the list for any N. Catalogues that exist are skipped (anacal-cli
# writes them atomically: an existing file is complete), so a requeued or resubmitted array only
# redoes what is missing. Extra arguments go to every `anacal-cli measure` (e.g. --set
# fpfs.snr_min=10); --psf-fwhm/--psf-beta among them apply to the lines without a PSF file. Exit status: 0 if every image of the
# shard has a catalogue, 1 otherwise (the failing images are listed).
#
# NERSC Perlmutter: CPU nodes (-C cpu) in the shared QOS (a task of a few CPUs shares a node),
# charged to your project (-A, on the sbatch line: it differs per user). With the container
# (--image below, pulled once with `shifterimg pull anacal/anacal:0.1`) the tasks run
# `shifter anacal-cli`; without it, the anacal-cli on PATH (or $ANACAL_CLI).
#SBATCH --job-name=anacal-measure
#SBATCH --constraint=cpu
#SBATCH --qos=shared
#SBATCH --cpus-per-task=2
#SBATCH --mem-per-cpu=4G
#SBATCH --time=02:00:00
#SBATCH --image=docker:anacal/anacal:0.1
#SBATCH --output=anacal-measure-%A_%a.log
set -euo pipefail

usage="usage: measure-array.sh FILE_LIST OUT_DIR [anacal-cli measure options...]"
list=${1:?$usage}
outdir=${2:?$usage}
shift 2
task=${SLURM_ARRAY_TASK_ID:?not a Slurm array task (set SLURM_ARRAY_TASK_ID and SLURM_ARRAY_TASK_COUNT)}
count=${SLURM_ARRAY_TASK_COUNT:?SLURM_ARRAY_TASK_COUNT is not set}
shard=$((task - ${SLURM_ARRAY_TASK_MIN:-0}))  # arrays may start at an index other than 0
# Shifter when the job asked for an image and shifter exists; else the anacal-cli on PATH.
if [[ -n ${SHIFTER_IMAGEREQUEST:-} ]] && command -v shifter >/dev/null 2>&1 && [[ -z ${ANACAL_CLI:-} ]]; then
  cli=(shifter anacal-cli)
else
  cli=("${ANACAL_CLI:-anacal-cli}")
fi
# One process per task, threads = the CPUs Slurm gave it (never oversubscribe a node).
threads=${SLURM_CPUS_PER_TASK:-0}

if ((count < 1 || shard < 0 || shard >= count)); then
  echo "measure-array: task $task is outside an array of $count tasks" >&2
  exit 2
fi
mkdir -p "$outdir"
mapfile -t lines < <(grep -v -E '^[[:space:]]*(#|$)' "$list")

failed=()
done_count=0
for ((i = shard; i < ${#lines[@]}; i += count)); do
  read -r image psf noise extra <<< "${lines[i]}"
  if [[ -n ${extra:-} ]]; then
    failed+=("line $((i + 1)): more than IMAGE [PSF [NOISE]]")
    continue
  fi
  per_image=()
  options=("$@")
  if [[ -n ${psf:-} && $psf != - ]]; then
    per_image+=(--psf "$psf")
    options=()  # the line's PSF file replaces a Moffat given for the others
    for ((k = 1; k <= $#; k++)); do
      case ${!k} in
        --psf-fwhm | --psf-beta) k=$((k + 1)) ;;
        --psf-fwhm=* | --psf-beta=*) ;;
        *) options+=("${!k}") ;;
      esac
    done
  fi
  [[ -n ${noise:-} && $noise != - ]] && per_image+=(--noise-image "$noise")
  out="$outdir/$(basename "${image%.fits}")_anacal.fits"
  if [[ -s $out ]]; then
    echo "skip $image ($out exists)"
    continue
  fi
  echo "measure $image ${per_image[*]} -> $out"
  if "${cli[@]}" -q measure --local "$image" "${per_image[@]}" -o "$out" --threads "$threads" "${options[@]}"; then
    done_count=$((done_count + 1))
  else
    failed+=("$image (exit $?)")
  fi
done

echo "measure-array: task $task/$count measured $done_count, failed ${#failed[@]}"
if ((${#failed[@]})); then
  printf 'failed: %s\n' "${failed[@]}" >&2
  exit 1
fi
