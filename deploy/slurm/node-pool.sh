#!/usr/bin/env bash
# Node-pool mode: one allocation, one anacald per task on a Unix socket (the PSF set-up is paid
# once per process), and one driver that feeds the images to the daemons from a work queue.
#   sbatch deploy/slurm/node-pool.sh files.txt /pscratch/$USER/catalogues
# Needs the Python client on PYTHONPATH (the anacal_client wheel, or <build>/python).
#SBATCH --job-name=anacal-pool
#SBATCH --nodes=1
#SBATCH --constraint=cpu
#SBATCH --qos=regular
#SBATCH --ntasks-per-node=4
#SBATCH --cpus-per-task=2
#SBATCH --mem-per-cpu=4G
#SBATCH --time=04:00:00
#SBATCH --output=anacal-pool-%j.log
set -euo pipefail

list=${1:?usage: node-pool.sh FILE_LIST OUT_DIR}
outdir=${2:?usage: node-pool.sh FILE_LIST OUT_DIR}
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
anacald=${ANACALD:-anacald}
cli=${ANACAL_CLI:-anacal-cli}
ntasks=${SLURM_NTASKS:-4}
sockdir=${TMPDIR:-/tmp}/anacald.${SLURM_JOB_ID:-$$}
data_root=${ANACAL_DATA_ROOT:-$(dirname "$(realpath "$(head -n 1 "$list")")")}
mkdir -p "$sockdir" "$outdir"

# One daemon per task; each gets its own socket name from its rank.
srun --ntasks="$ntasks" --cpus-per-task="${SLURM_CPUS_PER_TASK:-2}" --kill-on-bad-exit=0 \
  bash -c 'exec "$0" --listen "unix:$1/anacald.$SLURM_PROCID.sock" --allowed-root "$2" --allowed-root "$3" \
           --threads "${SLURM_CPUS_PER_TASK:-0}" --spool-dir "$1/spool.$SLURM_PROCID" --log-format json' \
  "$anacald" "$sockdir" "$data_root" "$outdir" &
pool=$!
trap 'kill -TERM "$pool" 2>/dev/null; wait "$pool" || true; rm -rf "$sockdir"' EXIT

sockets=()
for ((r = 0; r < ntasks; r++)); do
  sock="unix:$sockdir/anacald.$r.sock"
  for _ in $(seq 300); do
    "$cli" --server "$sock" health >/dev/null 2>&1 && break
    sleep 1
  done
  "$cli" --server "$sock" health
  sockets+=("$sock")
done

/usr/bin/python3 "$here/node_pool_driver.py" --list "$list" --out "$outdir" "${sockets[@]}"
