#!/bin/bash
# gtbuild nightly on Slurm: one array task per shard (docs/nightly.md).
#
#   sbatch --array=0-(N-1) deploy/slurm/gtbuild-array.sbatch DATA OUT [build options...]
#
# Usually submitted by deploy/slurm/submit.sh, which also queues the merge.
# Task I builds shard I of N: `gtbuild build DATA --out OUT --shard auto` reads
# I = SLURM_ARRAY_TASK_ID - SLURM_ARRAY_TASK_MIN and N = SLURM_ARRAY_TASK_COUNT,
# so the array must be one contiguous range without a step (0-3, not 0-6:2).
# DATA and OUT are paths on a file system that every node mounts (OUT shared
# and writable; DATA read-only is enough). The defaults below are overridden by
# sbatch options on the command line (--array, --cpus-per-task, --output, ...).
#
#SBATCH --job-name=gtbuild-shard
#SBATCH --array=0-3
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=4
#SBATCH --mem=8G
#SBATCH --output=gtbuild-shard-%A_%a.out
#
# Environment: GTBUILD = the program (default: gtbuild on PATH, e.g. the
# installed /opt/gtbuild/bin/gtbuild).
set -euo pipefail

if [ $# -lt 2 ]; then
  echo "usage: sbatch --array=0-(N-1) $0 DATA OUT [gtbuild build options...]" >&2
  exit 2
fi
data=$1 out=$2
shift 2
if [ -z "${SLURM_ARRAY_TASK_ID:-}" ]; then
  echo "gtbuild-array.sbatch: not a Slurm array task (SLURM_ARRAY_TASK_ID is unset): submit with sbatch --array" >&2
  exit 2
fi
if [ -n "${SLURM_ARRAY_TASK_STEP:-}" ] && [ "${SLURM_ARRAY_TASK_STEP}" != 1 ]; then
  echo "gtbuild-array.sbatch: --array with step ${SLURM_ARRAY_TASK_STEP}: use a contiguous range 0-(N-1)" >&2
  exit 2
fi

# One worker thread per CPU Slurm gave this task (all of the node's otherwise).
threads=${SLURM_CPUS_PER_TASK:-0}
echo "gtbuild-array: job ${SLURM_ARRAY_JOB_ID:-?} task ${SLURM_ARRAY_TASK_ID} = shard" \
  "$((SLURM_ARRAY_TASK_ID - ${SLURM_ARRAY_TASK_MIN:-0})) of ${SLURM_ARRAY_TASK_COUNT:-?} on $(hostname), ${threads} threads"
# Exit status as gtbuild's: 0 all built, 1 some sequences failed (listed), 2 bad
# command line or configuration, 3 internal error, 4 OUT's shard locked by another run.
exec "${GTBUILD:-gtbuild}" --threads "$threads" build "$data" --out "$out" --shard auto "$@"
