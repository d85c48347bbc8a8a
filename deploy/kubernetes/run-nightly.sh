#!/bin/bash
# gtbuild nightly on Kubernetes: run the shards (gtbuild-nightly.yaml), wait until
# the Indexed Job has ended, then run the merge (gtbuild-merge.yaml) and exit with
# its status: 0 all built, 1 some sequences failed (listed in its log), 2 a shard
# missing or unfinished. From cron or any scheduler with kubectl access:
#
#   deploy/kubernetes/run-nightly.sh [-n NAMESPACE] [--timeout SECONDS]
#
# The Jobs of the previous night are deleted first (the dataset volume is not
# touched; gtbuild-storage.yaml is applied once by hand).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
ns=() timeout=86400
while [ $# -gt 0 ]; do
  case "$1" in
    -n|--namespace) ns=(-n "$2"); shift 2 ;;
    --timeout) timeout=$2; shift 2 ;;
    *) echo "run-nightly.sh: unknown argument $1" >&2; exit 2 ;;
  esac
done
k() { kubectl "${ns[@]}" "$@"; }

# Wait until job $1 has the condition Complete or Failed; print which.
wait_ended() {
  local end=$(($(date +%s) + timeout)) state
  while [ "$(date +%s)" -lt "$end" ]; do
    state=$(k get job "$1" -o jsonpath='{range .status.conditions[?(@.status=="True")]}{.type}{" "}{end}')
    case " $state " in
      *" Complete "*) echo Complete; return 0 ;;
      *" Failed "*) echo Failed; return 0 ;;
    esac
    sleep 20
  done
  echo "run-nightly.sh: job $1 has not ended after $timeout s" >&2
  return 1
}

k delete job gtbuild-shards gtbuild-merge --ignore-not-found --wait=true
k apply -f "$here/gtbuild-nightly.yaml"
shards=$(wait_ended gtbuild-shards)
echo "gtbuild-shards: $shards ($(k get job gtbuild-shards -o jsonpath='{.status.succeeded}') succeeded," \
  "failed indexes: $(k get job gtbuild-shards -o jsonpath='{.status.failedIndexes}'))"
# Merge also after a failed shard Job: the merge names what is missing or failed.
k apply -f "$here/gtbuild-merge.yaml"
wait_ended gtbuild-merge >/dev/null
k logs job/gtbuild-merge
code=$(k get pods -l job-name=gtbuild-merge -o jsonpath='{.items[0].status.containerStatuses[0].state.terminated.exitCode}')
echo "gtbuild-merge: exit status ${code:-unknown}"
exit "${code:-3}"
