#!/usr/bin/env bash
# The Slurm path of the nightly for real (issue 11, docs/nightly.md): start a
# single-node Slurm on localhost (Debian's slurm-wlm 22.05 with munge), run
# deploy/slurm/submit.sh (an array job of N shards, then the merge job), and
# check that the merged dataset is byte-identical to one `gtbuild build` of the
# same data; then a second night with one recording broken: its task fails
# (exit 1), the merge still runs and lists it (exit 1), the other sequences are
# skipped, and the result equals the single build's second run. Stops every
# daemon it started, also on failure or Ctrl-C.
#
#   scripts/slurm-check.sh [--gtbuild BIN] [--shards N] [--keep]
#
#   --gtbuild BIN  the program to test (default build/gtbuild, as scripts/test.sh builds it)
#   --shards N     array tasks (default 3)
#   --keep         keep the temporary folder (configuration, daemon logs, data)
#
# Idempotent: everything lives in a fresh temporary folder, the daemons use
# their own munge socket and free TCP ports, so a Slurm or munge already
# installed or running on the machine is neither used nor disturbed.
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)
export LC_ALL=C

gtbuild=build/gtbuild shards=3 keep=0
while [ $# -gt 0 ]; do
  case "$1" in
    --gtbuild) gtbuild=$2; shift 2 ;;
    --shards) shards=$2; shift 2 ;;
    --keep) keep=1; shift ;;
    *) echo "slurm-check.sh: unknown argument $1" >&2; exit 2 ;;
  esac
done
gtbuild=$(realpath "$gtbuild")
[ -x "$gtbuild" ] || { echo "slurm-check.sh: $gtbuild is not an executable (build first: scripts/test.sh)" >&2; exit 2; }

t_start=$(date +%s.%N)
elapsed() { awk -v a="$t_start" -v b="$(date +%s.%N)" 'BEGIN { printf "%.1f", b - a }'; }
say() { echo "slurm-check: [$(elapsed) s] $*"; }

bash scripts/install-deps.sh --slurm-tools
for tool in munged slurmctld slurmd sbatch scontrol squeue scancel sinfo python3; do
  command -v "$tool" >/dev/null || { echo "slurm-check.sh: $tool not found after install-deps.sh --slurm-tools" >&2; exit 2; }
done
say "$(slurmctld -V), $(munged --version 2>&1 | head -n 1)"

tmp=$(mktemp -d /tmp/gtbuild-slurm-check.XXXXXX)
chmod 755 "$tmp"  # munged wants its socket's directories searchable by all
# Every process this check starts (daemons, their job steps, the jobs) carries
# this variable, so that the cleanup finds exactly those and nothing else.
marker="GTBUILD_SLURM_CHECK=$tmp"
pids=()
ok=0

marked_pids() {
  grep -lzxF "$marker" /proc/[0-9]*/environ 2>/dev/null | sed -n 's|^/proc/\([0-9]*\)/environ$|\1|p' | grep -vx "$$" || true
}

cleanup() {
  local status=$?
  set +e
  trap - EXIT INT TERM
  if [ -n "${SLURM_CONF:-}" ] && [ -f "$SLURM_CONF" ]; then
    local jobs
    jobs=$(squeue -h -o %A 2>/dev/null)
    [ -n "$jobs" ] && scancel $jobs 2>/dev/null
  fi
  # Daemons in reverse order of their start: slurmd, slurmctld, munged.
  local i p
  for ((i = ${#pids[@]} - 1; i >= 0; i--)); do
    p=${pids[i]}
    kill -TERM "$p" 2>/dev/null || continue
    for _ in $(seq 50); do kill -0 "$p" 2>/dev/null || break; sleep 0.2; done
    kill -KILL "$p" 2>/dev/null
    wait "$p" 2>/dev/null
  done
  # Job steps and jobs left behind (slurmstepd detaches from slurmd).
  local left
  left=$(marked_pids)
  if [ -n "$left" ]; then
    kill -KILL $left 2>/dev/null
    sleep 0.5
  fi
  left=$(marked_pids)
  if [ -n "$left" ]; then
    echo "slurm-check: processes still running after cleanup: $left" >&2
    status=3
  fi
  if [ "$ok" != 1 ]; then
    for f in "$tmp"/log/*.log "$tmp"/out/sharded/logs/slurm-*.out; do
      [ -f "$f" ] || continue
      echo "----- $f (last 30 lines)" >&2
      tail -n 30 "$f" >&2
    done
  fi
  if [ "$keep" = 1 ]; then echo "slurm-check: kept $tmp"; else rm -rf "$tmp"; fi
  say "daemons stopped, no process left; exit $status"
  exit "$status"
}
trap cleanup EXIT
trap 'exit 130' INT
trap 'exit 143' TERM

free_port() {
  python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])'
}
wait_for() {  # wait_for SECONDS WHAT COMMAND...
  local limit=$1 what=$2
  shift 2
  for _ in $(seq $((limit * 5))); do
    "$@" >/dev/null 2>&1 && return 0
    sleep 0.2
  done
  echo "slurm-check: $what not ready after $limit s" >&2
  return 1
}

# --- munge, with a key of its own
mkdir -p "$tmp"/munge "$tmp"/munge-run "$tmp"/state "$tmp"/spool "$tmp"/log "$tmp"/run "$tmp"/out
chmod 700 "$tmp"/munge
dd if=/dev/urandom of="$tmp/munge/munge.key" bs=1024 count=1 status=none
chmod 400 "$tmp/munge/munge.key"
socket=$tmp/munge-run/munge.socket
env "$marker" munged --foreground --key-file="$tmp/munge/munge.key" --socket="$socket" \
  --pid-file="$tmp/run/munged.pid" --log-file="$tmp/log/munged.log" --seed-file="$tmp/munge/munge.seed" \
  >"$tmp/log/munged.stderr.log" 2>&1 &
pids+=($!)
wait_for 10 "munged" sh -c "munge --socket='$socket' -n | unmunge --socket='$socket'"
say "munged running (pid ${pids[0]})"

# --- slurm.conf: one node with this machine's CPUs and memory
cpus=$(nproc)
mem_mb=$(awk '/^MemTotal:/ { printf "%d", $2 / 1024 * 0.9 }' /proc/meminfo)
ctld_port=$(free_port)
slurmd_port=$(free_port)
while [ "$slurmd_port" = "$ctld_port" ]; do slurmd_port=$(free_port); done
export SLURM_CONF=$tmp/slurm.conf
cat >"$SLURM_CONF" <<EOF
# Single-node Slurm of scripts/slurm-check.sh (slurm-wlm 22.05).
ClusterName=gtbuildcheck
SlurmctldHost=localhost
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$socket
StateSaveLocation=$tmp/state
SlurmdSpoolDir=$tmp/spool
SlurmctldPidFile=$tmp/run/slurmctld.pid
SlurmdPidFile=$tmp/run/slurmd.pid
SlurmctldLogFile=$tmp/log/slurmctld.log
SlurmdLogFile=$tmp/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
MpiDefault=none
SwitchType=switch/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SlurmdParameters=config_overrides
ReturnToService=2
MinJobAge=600
NodeName=gtbuild-check NodeHostname=localhost NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=$mem_mb State=UNKNOWN
PartitionName=check Nodes=gtbuild-check Default=YES MaxTime=INFINITE State=UP
EOF

# --- slurmctld, slurmd
env "$marker" slurmctld -D -i -f "$SLURM_CONF" >"$tmp/log/slurmctld.stderr.log" 2>&1 &
pids+=($!)
wait_for 30 "slurmctld" scontrol ping
env "$marker" slurmd -D -N gtbuild-check -f "$SLURM_CONF" >"$tmp/log/slurmd.stderr.log" 2>&1 &
pids+=($!)
node_idle() { sinfo -h -n gtbuild-check -o %T | grep -qx idle; }
wait_for 60 "node gtbuild-check (idle)" node_idle
say "slurmctld (port $ctld_port) and slurmd (port $slurmd_port) running: node gtbuild-check, $cpus CPUs, $mem_mb MB"

# --- a small dataset, and the reference: one build of it
"$gtbuild" -q synth --out "$tmp/data" --reference "$tmp/ref" --sequences 5 --objects 2-4 --width 320 --height 240
"$gtbuild" -q --threads 1 build "$tmp/data" --out "$tmp/out/one"
say "dataset of 5 sequences built once (reference)"

# --- the nightly on Slurm: array of shards, then the merge
t_submit=$(date +%s.%N)
# In the background, so that a signal to this script is handled at once (the cleanup cancels the jobs).
env "$marker" GTBUILD="$gtbuild" timeout 900 bash deploy/slurm/submit.sh --shards "$shards" --cpus 1 --mem 1G --wait \
  "$tmp/data" "$tmp/out/sharded" >"$tmp/submit.log" 2>&1 &
merge_status=0
wait $! || merge_status=$?
cat "$tmp/submit.log"
t_slurm=$(awk -v a="$t_submit" -v b="$(date +%s.%N)" 'BEGIN { printf "%.1f", b - a }')
[ "$merge_status" = 0 ] || { echo "slurm-check: the merge job ended with status $merge_status" >&2; exit 1; }
array_id=$(sed -n 's/^gtbuild shards: job \([0-9]*\) .*/\1/p' "$tmp/submit.log")
[ -n "$array_id" ] || { echo "slurm-check: no array job id in submit.sh's output" >&2; exit 1; }
say "array job $array_id and merge done in $t_slurm s (submission to merged)"

# Every array task ran as its own shard and succeeded.
tasks=$(scontrol -o show job "$array_id" | grep -c 'JobState=COMPLETED .*ExitCode=0:0' || true)
[ "$tasks" = "$shards" ] || {
  scontrol -o show job "$array_id" >&2
  echo "slurm-check: $tasks of $shards array tasks completed with exit code 0" >&2
  exit 1
}
for ((i = 0; i < shards; i++)); do
  grep -q "^gtbuild-array: job $array_id task $i = shard $i of $shards " "$tmp/out/sharded/logs/slurm-${array_id}_$i.out" ||
    { echo "slurm-check: task $i's log does not say it ran as shard $i of $shards" >&2; exit 1; }
done

# --- merged shards == one build, byte for byte
python3 scripts/compare-outputs.py "$tmp/out/one" "$tmp/out/sharded" "$shards" 5
say "merged output of $shards Slurm array tasks is byte-identical to one build"

# --- the next night: one recording broken, the rest unchanged. Its task exits 1,
# the merge still runs (afterany), lists the failure and exits 1; the other
# sequences are skipped, and the result equals the single build's next run.
broken=$(cd "$tmp/data" && find . -name 0002.png -path '*/rgb/*' | sort | head -n 1)
broken=${broken#./}
broken=${broken%/rgb/0002.png}
find "$tmp/data/$broken" -name 0002.png -exec sh -c 'printf broken >"$1"' sh {} \;
status=0
"$gtbuild" -q --threads 1 build "$tmp/data" --out "$tmp/out/one" 2>/dev/null || status=$?
[ "$status" = 1 ] || { echo "slurm-check: the single build with $broken broken ended with $status, not 1" >&2; exit 1; }
env "$marker" GTBUILD="$gtbuild" timeout 900 bash deploy/slurm/submit.sh --shards "$shards" --cpus 1 --mem 1G --wait \
  "$tmp/data" "$tmp/out/sharded" >"$tmp/submit.log" 2>&1 &
merge_status=0
wait $! || merge_status=$?
cat "$tmp/submit.log"
[ "$merge_status" = 1 ] || { echo "slurm-check: with $broken broken the merge ended with $merge_status, not 1" >&2; exit 1; }
array_id=$(sed -n 's/^gtbuild shards: job \([0-9]*\) .*/\1/p' "$tmp/submit.log")
failed_tasks=$(scontrol -o show job "$array_id" | grep -c 'JobState=FAILED .*ExitCode=1:0' || true)
[ "$failed_tasks" = 1 ] || { echo "slurm-check: $failed_tasks array tasks failed with exit 1, expected 1" >&2; exit 1; }
grep -q "gtbuild: error: $broken: " "$tmp"/out/sharded/logs/slurm-*-merge.out ||
  { echo "slurm-check: the merge's log does not name $broken" >&2; exit 1; }
python3 scripts/compare-outputs.py "$tmp/out/one" "$tmp/out/sharded" "$shards" 5 1
python3 -c '
import json, sys
run = json.load(open(sys.argv[1]))["run"]["sequences"]
built, skipped = run["built"], run["skipped"]
if (built, skipped) != (0, 4):
    sys.exit(f"slurm-check: the second night built {built} and skipped {skipped}, expected 0 and 4")
' "$tmp/out/sharded/dataset_stats.json"
ok=1
say "next night with $broken broken: its task failed, the merge listed it (exit 1), 4 sequences skipped, same bytes as one build"
