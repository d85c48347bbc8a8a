#!/bin/bash
# Submit gtbuild's nightly to Slurm: N shard tasks (gtbuild-array.sbatch), then
# `gtbuild merge OUT` as a job that starts when every task has ended (docs/nightly.md).
#
#   deploy/slurm/submit.sh [--shards N] [--cpus C] [--mem SIZE] [--wait] [--log-dir DIR]
#                          DATA OUT [gtbuild build options...]
#
#   --shards N     array tasks (default: GTBUILD_SHARDS or 4)
#   --cpus C       CPUs of each task, its worker threads (default: the script's 4)
#   --mem SIZE     memory of each task (default: the script's 8G)
#   --wait         wait for the merge and exit with its status (0 all built,
#                  1 some sequences failed, 2 a shard missing or unfinished, ...)
#   --log-dir DIR  where Slurm writes each job's output (default OUT/logs, beside
#                  gtbuild's own run logs)
# Other sbatch settings come from the environment sbatch reads itself, e.g.
# SBATCH_PARTITION, SBATCH_ACCOUNT, SBATCH_TIMELIMIT; GTBUILD names the program
# on the nodes (default: gtbuild on PATH). Prints the two job ids.
#
# The merge depends on the array with afterany, not afterok: a shard in which
# some sequences failed exits 1, and the merge must still run to list them in
# dataset_stats.json. The merge itself refuses a shard that has not finished
# (killed, timed out, never ran): it exits 2 and names the shard.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)

shards=${GTBUILD_SHARDS:-4} wait_merge=0 log_dir="" task_opts=()
while [ $# -gt 0 ]; do
  case "$1" in
    --shards) shards=$2; shift 2 ;;
    --cpus) task_opts+=(--cpus-per-task="$2"); shift 2 ;;
    --mem) task_opts+=(--mem="$2"); shift 2 ;;
    --wait) wait_merge=1; shift ;;
    --log-dir) log_dir=$2; shift 2 ;;
    -h|--help) sed -n '2,22p' "$0"; exit 0 ;;
    --) shift; break ;;
    -*) echo "submit.sh: unknown option $1" >&2; exit 2 ;;
    *) break ;;
  esac
done
if [ $# -lt 2 ]; then
  echo "usage: $0 [--shards N] [--cpus C] [--mem SIZE] [--wait] [--log-dir DIR] DATA OUT [build options...]" >&2
  exit 2
fi
case "$shards" in ''|*[!0-9]*|0) echo "submit.sh: --shards $shards: need a positive number" >&2; exit 2 ;; esac
data=$(realpath -m "$1") out=$(realpath -m "$2")
shift 2
log_dir=${log_dir:-$out/logs}
mkdir -p "$log_dir"   # Slurm opens the output files before gtbuild creates OUT

array_id=$(sbatch --parsable --array="0-$((shards - 1))" "${task_opts[@]}" \
  --output="$log_dir/slurm-%A_%a.out" \
  "$here/gtbuild-array.sbatch" "$data" "$out" "$@")
array_id=${array_id%%;*}   # "id;cluster" on multi-cluster setups

merge_cmd="exec $(printf '%q' "${GTBUILD:-gtbuild}") merge $(printf '%q' "$out")"
merge_args=(--parsable --job-name=gtbuild-merge --ntasks=1 --cpus-per-task=1
  --dependency="afterany:$array_id" --kill-on-invalid-dep=yes
  --output="$log_dir/slurm-%j-merge.out" --wrap="$merge_cmd")
if [ "$wait_merge" = 1 ]; then
  echo "gtbuild shards: job $array_id (${shards} tasks); merge queued after it, waiting for it"
  set +e
  sbatch --wait "${merge_args[@]:1}"   # without --parsable: "Submitted batch job ID"
  status=$?
  set -e
  echo "gtbuild merge: exit status $status (log in $log_dir)"
  exit "$status"
fi
merge_id=$(sbatch "${merge_args[@]}")
echo "gtbuild shards: job $array_id (${shards} tasks); merge: job ${merge_id%%;*} (after all tasks); logs in $log_dir"
