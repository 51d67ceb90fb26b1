#!/usr/bin/env bash
# Array mode (no daemon): every task measures its shard of a file list in-process.
#   sbatch --array=0-99%20 deploy/slurm/measure-array.sh files.txt /pscratch/$USER/catalogues
# Task k of N takes lines k, k+N, k+2N, ... of the list (blank lines and # comments skipped), so
# the shards are disjoint and cover the list for any N. Catalogues that exist are skipped
# (anacal-cli writes them atomically: an existing file is complete), so a requeued or resubmitted
# array only redoes what is missing. Exit status: 0 if every image of the shard has a
# catalogue, 1 otherwise (the failing images are listed).
#SBATCH --job-name=anacal-measure
#SBATCH --cpus-per-task=2
#SBATCH --mem-per-cpu=4G
#SBATCH --time=02:00:00
#SBATCH --output=anacal-measure-%A_%a.log
set -euo pipefail

list=${1:?usage: measure-array.sh FILE_LIST OUT_DIR [anacal-cli measure options...]}
outdir=${2:?usage: measure-array.sh FILE_LIST OUT_DIR [anacal-cli measure options...]}
shift 2
task=${SLURM_ARRAY_TASK_ID:?not a Slurm array task (set SLURM_ARRAY_TASK_ID and SLURM_ARRAY_TASK_COUNT)}
count=${SLURM_ARRAY_TASK_COUNT:?SLURM_ARRAY_TASK_COUNT is not set}
shard=$((task - ${SLURM_ARRAY_TASK_MIN:-0}))  # arrays may start at an index other than 0
cli=${ANACAL_CLI:-anacal-cli}
# One process per task, threads = the CPUs Slurm gave it (never oversubscribe a node).
threads=${SLURM_CPUS_PER_TASK:-0}

if ((count < 1 || shard < 0 || shard >= count)); then
  echo "measure-array: task $task is outside an array of $count tasks" >&2
  exit 2
fi
mkdir -p "$outdir"
mapfile -t files < <(grep -v -E '^[[:space:]]*(#|$)' "$list")

failed=()
done_count=0
for ((i = shard; i < ${#files[@]}; i += count)); do
  image=${files[i]}
  out="$outdir/$(basename "${image%.fits}")_anacal.fits"
  if [[ -s $out ]]; then
    echo "skip $image ($out exists)"
    continue
  fi
  echo "measure $image -> $out"
  if "$cli" -q measure --local "$image" -o "$out" --threads "$threads" "$@"; then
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
