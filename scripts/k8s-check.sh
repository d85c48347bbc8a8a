#!/usr/bin/env bash
# The Kubernetes files of the nightly (deploy/kubernetes/, docs/nightly.md),
# checked without a cluster: parsed as YAML, checked for what the nightly needs
# (an Indexed Job whose completions, parallelism and GTBUILD_SHARDS agree, the
# recordings read-only, the dataset on the ReadWriteMany claim, the merge on the
# same volumes, the Dockerfile's image and entrypoint), then every pod of the
# Indexed Job and the merge pod are run here as Kubernetes would start them:
# the container's args with $(VAR) expanded, its env plus JOB_COMPLETION_INDEX,
# the volumes' mount paths mapped to local folders. The merged result must be
# byte-identical to one `gtbuild build` of the same data.
#
#   scripts/k8s-check.sh [--gtbuild BIN]     (default build/gtbuild)
set -euo pipefail
cd "$(dirname "$0")/.."
export LC_ALL=C
gtbuild=build/gtbuild
while [ $# -gt 0 ]; do
  case "$1" in
    --gtbuild) gtbuild=$2; shift 2 ;;
    *) echo "k8s-check.sh: unknown argument $1" >&2; exit 2 ;;
  esac
done
gtbuild=$(realpath "$gtbuild")
[ -x "$gtbuild" ] || { echo "k8s-check.sh: $gtbuild is not an executable (build first: scripts/test.sh)" >&2; exit 2; }
bash scripts/install-deps.sh --slurm-tools >/dev/null  # PyYAML

tmp=$(mktemp -d /tmp/gtbuild-k8s-check.XXXXXX)
trap 'rm -rf "$tmp"' EXIT
start=$(date +%s.%N)

"$gtbuild" -q synth --out "$tmp/recordings" --reference "$tmp/ref" --sequences 5 --objects 2-4 --width 320 --height 240
"$gtbuild" -q --threads 1 build "$tmp/recordings" --out "$tmp/one"

python3 - "$gtbuild" "$tmp" <<'EOF'
import json, math, os, re, subprocess, sys
import yaml

gtbuild, tmp = sys.argv[1], sys.argv[2]
problems = []
def check(ok, what):
    if not ok:
        problems.append(what)
    return ok

def load(path):
    with open(path) as f:
        docs = [d for d in yaml.safe_load_all(f) if d is not None]
    check(len(docs) == 1, f"{path}: expected one document, found {len(docs)}")
    return docs[0]

storage = load("deploy/kubernetes/gtbuild-storage.yaml")
shards_job = load("deploy/kubernetes/gtbuild-nightly.yaml")
merge_job = load("deploy/kubernetes/gtbuild-merge.yaml")

# The dataset claim: shared by all pods at once.
check(storage["kind"] == "PersistentVolumeClaim", "gtbuild-storage.yaml: not a PersistentVolumeClaim")
check("ReadWriteMany" in storage["spec"]["accessModes"], "gtbuild-storage.yaml: the dataset claim must be ReadWriteMany")
dataset_claim = storage["metadata"]["name"]

# The image: the Dockerfile's entrypoint is gtbuild, so args start with a subcommand.
with open("Dockerfile") as f:
    entry = [l for l in f if l.startswith("ENTRYPOINT")]
check(entry and json.loads(entry[-1].split(None, 1)[1]) == ["gtbuild"], "Dockerfile: ENTRYPOINT is not [\"gtbuild\"]")

def pod(job, name):
    check(job["kind"] == "Job" and job["apiVersion"] == "batch/v1", f"{name}: not a batch/v1 Job")
    spec = job["spec"]["template"]["spec"]
    check(spec["restartPolicy"] == "Never", f"{name}: restartPolicy must be Never")
    check(len(spec["containers"]) == 1, f"{name}: one container expected")
    c = spec["containers"][0]
    check("command" not in c, f"{name}: keep the image's entrypoint (no command:)")
    volumes = {v["name"]: v for v in spec["volumes"]}
    mounts = {}
    for m in c["volumeMounts"]:
        v = volumes[m["name"]]
        claim = v["persistentVolumeClaim"]["claimName"]
        mounts[m["mountPath"]] = (claim, m.get("readOnly", False) or v["persistentVolumeClaim"].get("readOnly", False))
    return job["spec"], c, mounts

spec, container, mounts = pod(shards_job, "gtbuild-nightly.yaml")
mspec, mcontainer, mmounts = pod(merge_job, "gtbuild-merge.yaml")
check(spec.get("completionMode") == "Indexed", "gtbuild-nightly.yaml: completionMode must be Indexed")
n = spec["completions"]
check(spec.get("parallelism") == n, "gtbuild-nightly.yaml: parallelism differs from completions")
env_list = container.get("env", [])
env_names = [e["name"] for e in env_list]
check("GTBUILD_SHARDS" in env_names, "gtbuild-nightly.yaml: GTBUILD_SHARDS is not set")
check("JOB_COMPLETION_INDEX" not in env_names, "gtbuild-nightly.yaml: JOB_COMPLETION_INDEX is Kubernetes' to set")
shards_value = next((e.get("value") for e in env_list if e["name"] == "GTBUILD_SHARDS"), None)
check(shards_value == str(n), f"gtbuild-nightly.yaml: GTBUILD_SHARDS={shards_value!r} but completions {n}")
check(container["image"] == mcontainer["image"], "the shard and merge Jobs use different images")

def resolve_env(c, extra):
    env = dict(extra)
    limits = c.get("resources", {}).get("limits", {})
    for e in c.get("env", []):
        if "value" in e:
            env[e["name"]] = e["value"]
        else:
            ref = e["valueFrom"]["resourceFieldRef"]
            check(ref["resource"] == "limits.cpu" and str(ref.get("divisor", "1")) == "1",
                  f"env {e['name']}: only limits.cpu with divisor 1 is simulated here")
            cpu = str(limits["cpu"])
            env[e["name"]] = str(math.ceil(int(cpu[:-1]) / 1000 if cpu.endswith("m") else float(cpu)))
    return env

def expand(args, env):  # Kubernetes' $(VAR) expansion in args
    return [re.sub(r"\$\(([A-Za-z_][A-Za-z0-9_]*)\)", lambda m: env.get(m.group(1), m.group(0)), a) for a in args]

# The volumes, as local folders: the claims are the same storage for every pod.
local = {"recordings": os.path.join(tmp, "recordings"), dataset_claim: os.path.join(tmp, "dataset")}
def localize(args, mounts):
    out = []
    for a in args:
        for path, (claim, _) in mounts.items():
            if a == path or a.startswith(path + "/"):
                a = local[claim] + a[len(path):]
        out.append(a)
    return out

args = container["args"]
def after(flag):
    return args[args.index(flag) + 1] if flag in args[:-1] else None
if not check("build" in args[:-1] and after("--out") and after("--shard") == "auto",
             "gtbuild-nightly.yaml: the shard pods must run build DATA --out OUT --shard auto"):
    print("k8s-check: " + problems[-1], file=sys.stderr)
    sys.exit(1)
data_path, out_path = after("build"), after("--out")
check(mounts.get(data_path, (None, False))[1], f"gtbuild-nightly.yaml: {data_path} (DATA) must be mounted read-only")
check(mounts.get(out_path, (None, True))[0] == dataset_claim and not mounts[out_path][1],
      f"gtbuild-nightly.yaml: {out_path} (OUT) must be the writable claim {dataset_claim}")
check(mcontainer["args"] == ["merge", out_path], f"gtbuild-merge.yaml: args must be [merge, {out_path}]")
check(mmounts == mounts, "gtbuild-merge.yaml: mount the same claims at the same paths as the shards")
if problems:
    print("k8s-check: deploy/kubernetes:\n  " + "\n  ".join(problems), file=sys.stderr)
    sys.exit(1)

# Run the pods: all N of the Indexed Job at once (parallelism N), then the merge.
base = {k: v for k, v in os.environ.items() if not k.startswith(("JOB_", "SLURM_", "GTBUILD_"))}
procs = []
for i in range(n):
    env = resolve_env(container, dict(base, JOB_COMPLETION_INDEX=str(i)))
    cmd = [gtbuild, "-q"] + localize(expand(args, env), mounts)
    procs.append((i, subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)))
for i, p in procs:
    out, _ = p.communicate()
    check(p.returncode == 0, f"pod {i} of gtbuild-shards: exit {p.returncode}\n{out}")
print(f"k8s-check: {n} pods of gtbuild-shards ran: {' '.join(procs[0][1].args[2:])} (index 0)")
env = resolve_env(mcontainer, dict(base))
merge = subprocess.run([gtbuild, "-q"] + localize(expand(mcontainer["args"], env), mmounts), env=env,
                       stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
check(merge.returncode == 0, f"gtbuild-merge: exit {merge.returncode}\n{merge.stdout}")
if problems:
    print("k8s-check:\n  " + "\n  ".join(problems), file=sys.stderr)
    sys.exit(1)
with open(os.path.join(tmp, "shards"), "w") as f:
    f.write(str(n))
EOF
python3 scripts/compare-outputs.py "$tmp/one" "$tmp/dataset" "$(cat "$tmp/shards")" 5
echo "k8s-check: the Indexed Job's pods and the merge give one build's output, byte for byte" \
  "($(awk -v a="$start" -v b="$(date +%s.%N)" 'BEGIN { printf "%.1f", b - a }') s)"
