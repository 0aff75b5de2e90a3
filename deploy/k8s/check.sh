#!/usr/bin/env bash
# deploy/k8s/check.sh: checks the Kubernetes manifests (deploy/k8s/*.yaml) and the compose file
# (docker/compose.yaml) without a cluster (there is no Kubernetes server here), and checks the
# sharded sweep for real with the manifests' own scripts.
#
#   1. every YAML document parses (Debian's /usr/bin/python3 with python3-yaml), has the keys
#      its kind requires, and its references hold: Service selector -> Deployment pods, named
#      target ports, volumeMounts -> volumes, claimName -> a PVC defined here; the Indexed
#      Job's LUGRE_SHARD_COUNT == completions, parallelism <= completions, per-index retries
#      (backoffLimitPerIndex with restartPolicy Never, maxFailedIndexes <= completions), its
#      script takes the shard from the contract (no --shard) and writes with --out-dir, the
#      gather Job runs lugre sweep-gather on that folder; compose's services, volumes, networks
#      and depends_on;
#   2. the Indexed Job's own shard script (taken from the manifest, with Kubernetes' $(VAR)
#      expansion applied) runs locally as pod JOB_COMPLETION_INDEX = 0, 1, 2 with
#      LUGRE_SHARD_COUNT=3 on a small grid; index 1 runs again (a retried pod) and must write
#      the same bytes; a killed pod's temporary file is left beside them; the gather Job's own
#      script joins them, and the result must equal the unsharded `lugre sweep` byte for byte;
#      with index 1 missing the gather script must fail (after its bounded wait) naming shard 1;
#      an index beyond the count must fail the pod (exit 2).
#
# Not checked (no cluster): that the API server accepts the objects (field names, versions,
# feature gates: backoffLimitPerIndex needs Kubernetes 1.29+), that the Job controller sets
# JOB_COMPLETION_INDEX and retries per index as documented, scheduling, the image, the
# ReadWriteMany volume's semantics across nodes, and the security contexts' enforcement.
#
# Run from anywhere: bash deploy/k8s/check.sh. LUGRE_CLI: the lugre binary (default
# build/default/bin/lugre, built when missing).
set -euo pipefail
cd "$(dirname "$0")/../.."
PY=/usr/bin/python3   # Debian's: the python3 on PATH may be a pyenv one without yaml
fail() { printf 'check-k8s: FAIL: %s\n' "$*" >&2; exit 1; }
say() { printf 'check-k8s: %s\n' "$*"; }

if ! "$PY" -c 'import yaml' 2>/dev/null; then
  [ "$(id -u)" -eq 0 ] || fail "python3-yaml is missing (apt-get install python3-yaml)"
  say "installing python3-yaml"
  timeout 300 apt-get update -qq && DEBIAN_FRONTEND=noninteractive timeout 300 \
    apt-get install -y -qq --no-install-recommends python3-yaml > /dev/null || fail "apt-get install python3-yaml failed"
fi

CLI=${LUGRE_CLI:-$PWD/build/default/bin/lugre}
if [ -z "${LUGRE_CLI:-}" ]; then
  if [ ! -f build/default/build.ninja ]; then
    bash scripts/deps.sh > /dev/null && timeout 600 cmake --preset default > /dev/null || fail "cmake --preset default failed"
  fi
  timeout 900 cmake --build build/default --target lugre > /dev/null || fail "building the lugre CLI failed"
fi
[ -x "$CLI" ] || fail "no lugre CLI at $CLI"
WORK=$(mktemp -d /tmp/check-k8s.XXXXXX)
trap 'rm -rf "$WORK"' EXIT

"$PY" - "$CLI" "$WORK" deploy/k8s/*.yaml <<'EOF'
import os, re, subprocess, sys, yaml

cli, work, files = sys.argv[1], sys.argv[2], sys.argv[3:]
errors = []
def err(where, msg): errors.append("%s: %s" % (where, msg))
def need(d, path, where):
    cur = d
    for k in path.split("."):
        if not isinstance(cur, dict) or k not in cur:
            err(where, "missing " + path); return None
        cur = cur[k]
    return cur

docs = []
for f in files:
    with open(f) as fh:
        for i, d in enumerate(yaml.safe_load_all(fh)):
            if d is None: continue
            where = "%s[%d] %s/%s" % (os.path.basename(f), i, d.get("kind"), (d.get("metadata") or {}).get("name"))
            for k in ("apiVersion", "kind", "metadata.name"): need(d, k, where)
            docs.append((where, d))
by_kind = {}
for where, d in docs: by_kind.setdefault(d["kind"], []).append((where, d))
pvcs = {d["metadata"]["name"] for _, d in by_kind.get("PersistentVolumeClaim", [])}
api = {"Deployment": "apps/v1", "Job": "batch/v1", "Service": "v1", "PersistentVolumeClaim": "v1"}

def check_pod(where, tpl):
    spec = need(tpl, "spec", where) or {}
    cs = need(spec, "containers", where) or []
    if not cs: err(where, "no containers")
    vols = {v.get("name"): v for v in spec.get("volumes", [])}
    for v in vols.values():
        c = (v.get("persistentVolumeClaim") or {}).get("claimName")
        if c is not None and c not in pvcs: err(where, "claimName %s is no PVC here" % c)
    ports = set()
    for c in spec.get("initContainers", []):
        for k in ("name", "image"): need(c, k, where)
        for m in c.get("volumeMounts", []):
            if m.get("name") not in vols: err(where, "init volumeMount %s has no volume" % m.get("name"))
    for c in cs:
        for k in ("name", "image"): need(c, k, where)
        for m in c.get("volumeMounts", []):
            if m.get("name") not in vols: err(where, "volumeMount %s has no volume" % m.get("name"))
            if not str(m.get("mountPath", "")).startswith("/"): err(where, "bad mountPath")
        for p in c.get("ports", []):
            if not isinstance(p.get("containerPort"), int): err(where, "containerPort not an integer")
            ports.add(p.get("name")); ports.add(p.get("containerPort"))
    return spec, cs, ports

for where, d in docs:
    k = d["kind"]
    if k in api and d["apiVersion"] != api[k]: err(where, "apiVersion %s, expected %s" % (d["apiVersion"], api[k]))
    if k == "PersistentVolumeClaim":
        need(d, "spec.accessModes", where); need(d, "spec.resources.requests.storage", where)
    elif k == "Deployment":
        sel = need(d, "spec.selector.matchLabels", where) or {}
        labels = need(d, "spec.template.metadata.labels", where) or {}
        if any(labels.get(a) != b for a, b in sel.items()): err(where, "selector does not match the pod labels")
        check_pod(where, d["spec"]["template"])
    elif k == "Service":
        sel = need(d, "spec.selector", where) or {}
        targets = [(w, x) for w, x in by_kind.get("Deployment", [])
                   if all(x["spec"]["template"]["metadata"]["labels"].get(a) == b for a, b in sel.items())]
        if not targets: err(where, "selector matches no Deployment's pods")
        for p in need(d, "spec.ports", where) or []:
            need(p, "port", where)
            for w, x in targets:
                _, _, ports = check_pod(w, x["spec"]["template"])
                if p.get("targetPort", p.get("port")) not in ports: err(where, "targetPort %s not in %s" % (p.get("targetPort"), w))
    elif k == "Job":
        spec, cs, _ = check_pod(where, need(d, "spec.template", where) or {})
        if spec.get("restartPolicy") not in ("Never", "OnFailure"): err(where, "restartPolicy must be Never or OnFailure")
        js = d["spec"]
        script = " ".join(cs[0].get("command", []) + cs[0].get("args", [])) if cs else ""
        if js.get("completionMode") == "Indexed":
            env = {e["name"]: e.get("value") for e in cs[0].get("env", [])}
            n = js.get("completions")
            if not isinstance(n, int) or n < 1: err(where, "completions must be a positive integer")
            elif str(n) != env.get("LUGRE_SHARD_COUNT"):
                err(where, "LUGRE_SHARD_COUNT=%s but completions=%s" % (env.get("LUGRE_SHARD_COUNT"), n))
            else:
                if not isinstance(js.get("parallelism", 1), int) or js.get("parallelism", 1) > n:
                    err(where, "parallelism must be an integer <= completions")
                bl, mf = js.get("backoffLimitPerIndex"), js.get("maxFailedIndexes")
                if not isinstance(bl, int) or bl < 0: err(where, "no per-index retries (backoffLimitPerIndex)")
                if not isinstance(mf, int) or not 0 <= mf <= n: err(where, "maxFailedIndexes must be 0..completions")
                if "backoffLimit" in js: err(where, "backoffLimit and backoffLimitPerIndex together")
                if spec.get("restartPolicy") != "Never": err(where, "backoffLimitPerIndex needs restartPolicy Never")
            if "--shard" in script: err(where, "the shard script passes --shard: it must take the shard from JOB_COMPLETION_INDEX")
            if "lugre sweep" not in script or "--out-dir" not in script: err(where, "the shard script must run lugre sweep --out-dir")
        elif "sweep-gather" not in script and "--gather" not in script:
            err(where, "the gather Job must run lugre sweep-gather")
indexed = [d for _, d in by_kind.get("Job", []) if d["spec"].get("completionMode") == "Indexed"]
others = [(w, d) for w, d in by_kind.get("Job", []) if d["spec"].get("completionMode") != "Indexed"]
if len(indexed) != 1 or len(others) != 1: err("jobs", "expected one Indexed Job and one gather Job")
else:
    def envof(d): return {e["name"]: e.get("value") for e in d["spec"]["template"]["spec"]["containers"][0].get("env", [])}
    gw, gd = others[0]
    if envof(indexed[0]).get("RESULTS_DIR") != envof(gd).get("RESULTS_DIR"):
        err(gw, "RESULTS_DIR differs from the Indexed Job's")
    vi = {v["name"]: v.get("persistentVolumeClaim", {}).get("claimName") for v in indexed[0]["spec"]["template"]["spec"].get("volumes", [])}
    vg = {v["name"]: v.get("persistentVolumeClaim", {}).get("claimName") for v in gd["spec"]["template"]["spec"].get("volumes", [])}
    if set(vi.values()) != set(vg.values()): err(gw, "the gather mounts other claims than the Indexed Job")
if errors:
    print("\n".join("check-k8s: FAIL: " + e for e in errors)); sys.exit(1)
print("check-k8s: [manifests parse] %d documents in %s: %s" % (len(docs), ", ".join(files),
      ", ".join("%d %s" % (len(v), k) for k, v in sorted(by_kind.items()))))

# compose: references between services, volumes and networks.
c = yaml.safe_load(open("docker/compose.yaml"))
svcs, vols, nets = c.get("services", {}), set(c.get("volumes", {})), set(c.get("networks", {}))
for n, s in svcs.items():
    if "image" not in s and "build" not in s: err("compose " + n, "no image or build")
    for dep in (s.get("depends_on") or {}):
        if dep not in svcs: err("compose " + n, "depends_on unknown service " + dep)
    for v in s.get("volumes", []):
        src = v.split(":")[0]
        if not src.startswith((".", "/")) and src not in vols: err("compose " + n, "volume %s not declared" % src)
    for net in s.get("networks", []):
        if net not in nets: err("compose " + n, "network %s not declared" % net)
for want in ("lugred", "controller", "monitor", "keys"):
    if want not in svcs: err("compose", "no %s service" % want)
if errors:
    print("\n".join("check-k8s: FAIL: " + e for e in errors)); sys.exit(1)
print("check-k8s: [compose parses] docker/compose.yaml: services %s; volumes %s; networks %s" % (
      ", ".join(svcs), ", ".join(sorted(vols)), ", ".join(sorted(nets))))

# The sharded sweep, with the manifests' own scripts.
jobs = {d["metadata"]["name"]: d for _, d in by_kind["Job"]}
sweep = next(d for d in jobs.values() if d["spec"].get("completionMode") == "Indexed")
gather = next(d for d in jobs.values() if d is not sweep)
def container(job): return job["spec"]["template"]["spec"]["containers"][0]
def k8s_expand(s, env):   # Kubernetes' $(VAR) expansion of command/args; $$ -> $
    return re.sub(r"\$\$|\$\(([A-Za-z_][A-Za-z0-9_]*)\)",
                  lambda m: "$" if m.group(0) == "$$" else env.get(m.group(1), m.group(0)), s)
def run(job, extra, want=0):
    c = container(job)
    env = {e["name"]: e.get("value", "") for e in c.get("env", [])}
    env.update(extra)
    argv = [k8s_expand(a, env) for a in c["command"] + c.get("args", [])]
    full = dict(os.environ, **env)
    for k in ("LUGRE_SHARD", "SLURM_ARRAY_TASK_ID", "AWS_BATCH_JOB_ARRAY_INDEX"):
        full.pop(k, None)      # only what the pod would have
    full["PATH"] = os.path.dirname(os.path.abspath(cli)) + ":" + full["PATH"]
    r = subprocess.run(argv, env=full, capture_output=True, text=True, timeout=600)
    if r.returncode != want:
        print("check-k8s: FAIL: %s exited %d, expected %d: %s" % (job["metadata"]["name"], r.returncode, want, r.stderr + r.stdout)); sys.exit(1)
    return (r.stdout + r.stderr).strip()
def sha(path):
    import hashlib
    return hashlib.sha256(open(path, "rb").read()).hexdigest()

small = "--preset paper-fig4 --vary sigma2=0:1:4 --vary vp=0.1:2:5 --until 10"
n = 3
res = os.path.join(work, "results"); os.makedirs(res)
shards = os.path.join(res, "shards")
pod = lambda i: {"LUGRE_SHARD_COUNT": str(n), "RESULTS_DIR": res, "SWEEP_ARGS": small, "JOB_COMPLETION_INDEX": str(i)}
for i in range(n):
    out = run(sweep, pod(i))
    want = "shard %d/%d, from JOB_COMPLETION_INDEX=%d, LUGRE_SHARD_COUNT=%d" % (i, n, i, n)
    if want not in out:
        print("check-k8s: FAIL: pod %d did not say '%s': %s" % (i, want, out)); sys.exit(1)
    print("check-k8s:   pod JOB_COMPLETION_INDEX=%d: %s" % (i, out))
names = ["shard-%04d-of-%04d.csv" % (i, n) for i in range(n)]
found = sorted(os.path.join(d, f) for d, _, fs in os.walk(res) for f in fs if f.startswith("shard-"))
if found != [os.path.join(shards, f) for f in names]:
    print("check-k8s: FAIL: the pods wrote %s, expected %s in %s" % (found, names, shards)); sys.exit(1)
before = sha(os.path.join(shards, names[1]))
run(sweep, pod(1))                                   # the retried pod of index 1
if sha(os.path.join(shards, names[1])) != before:
    print("check-k8s: FAIL: a retried index 1 wrote other bytes"); sys.exit(1)
open(os.path.join(shards, "." + names[2] + ".k1lled"), "w").write("half a shard")   # a killed pod's leftover
print("check-k8s:   " + run(gather, {"RESULTS_DIR": res, "GATHER_WAIT_S": "5", "GATHER_POLL_S": "1"}))
whole = subprocess.run([cli, "sweep"] + small.split() + ["--csv", "--quiet"],
                       capture_output=True, text=True, timeout=600, check=True).stdout
gathered = open(os.path.join(res, "sweep.csv")).read()
wl, gl = whole.splitlines(), gathered.splitlines()
shard_rows = [len(open(os.path.join(shards, f)).read().splitlines()) - 2 for f in names]
if gathered != whole:
    print("check-k8s: FAIL: the gathered sweep.csv is not the unsharded output byte for byte (%d vs %d rows)" % (len(gl) - 1, len(wl) - 1)); sys.exit(1)
if any(r == 0 for r in shard_rows):
    print("check-k8s: FAIL: an empty shard"); sys.exit(1)
# index 1 never succeeded: the gather waits (bounded), then fails naming it
res2 = os.path.join(work, "results-missing"); os.makedirs(res2)
for i in (0, 2):
    run(sweep, dict(pod(i), RESULTS_DIR=res2))
msg = run(gather, {"RESULTS_DIR": res2, "GATHER_WAIT_S": "2", "GATHER_POLL_S": "1"}, want=1)
if "1 of 3 shards missing: 1 (shard-0001-of-0003.csv)" not in msg or os.path.exists(os.path.join(res2, "sweep.csv")):
    print("check-k8s: FAIL: the gather with index 1 missing said: " + msg); sys.exit(1)
# an index the Job could not have made (completions changed but not LUGRE_SHARD_COUNT)
bad = run(sweep, dict(pod(3), RESULTS_DIR=res2), want=2)
if "JOB_COMPLETION_INDEX=3 is out of range for LUGRE_SHARD_COUNT=3" not in bad:
    print("check-k8s: FAIL: an out-of-range index said: " + bad); sys.exit(1)
# The Deployment's init container, which lays out lugred's keys folder from the Secrets: run
# its script with the mount paths moved under a temporary folder, on keys made by lugre keygen.
dep = by_kind["Deployment"][0][1]
inits = dep["spec"]["template"]["spec"].get("initContainers", [])
has_keygen = subprocess.run([cli, "keygen", "--help"], capture_output=True).returncode == 0
keys_note = "SKIPPED (this lugre has no keygen)"
if inits and has_keygen:
    root = os.path.join(work, "pod")
    for d in ("in/server", "in/controllers", "in/monitors", "etc/lugred/keys"):
        os.makedirs(os.path.join(root, d))
    for f, d in (("server", "in/server"), ("alice", "in/controllers"), ("bob", "in/monitors")):
        subprocess.run([cli, "keygen", os.path.join(root, d, f)], check=True, capture_output=True)
    for f, d in (("alice", "in/controllers"), ("bob", "in/monitors")):
        os.rename(os.path.join(root, d, f), os.path.join(root, d, f + ".key"))
        os.remove(os.path.join(root, d, f + "_secret"))
    c = inits[0]
    argv = [a.replace("/etc/lugred/keys", root + "/etc/lugred/keys").replace("/in/", root + "/in/")
            for a in c["command"] + c.get("args", [])]
    env = dict(os.environ, PATH=os.path.dirname(os.path.abspath(cli)) + ":" + os.environ["PATH"])
    r = subprocess.run(argv, env=env, capture_output=True, text=True, timeout=60)
    k = os.path.join(root, "etc/lugred/keys")
    want = ["server", "server_secret", "health", "health_secret", "controllers/alice.key",
            "monitors/bob.key", "monitors/health.key"]
    missing = [w for w in want if not os.path.isfile(os.path.join(k, w))]
    if r.returncode != 0 or missing:
        print("check-k8s: FAIL: the keys init container: exit %d, missing %s: %s" % (r.returncode, missing, r.stdout + r.stderr)); sys.exit(1)
    keys_note = "%s -> %s" % (r.stdout.strip(), ", ".join(want))
    # ... and lugred takes that folder, and the probe (docker/lugred-health) passes with it.
    # lugred beside the lugre program, as the build tree (bin/) and an install lay them out
    lugred = os.path.join(os.path.dirname(os.path.abspath(cli)), "lugred")
    if not os.access(lugred, os.X_OK):
        print("check-k8s: FAIL: no lugred beside %s to run on the init container's keys" % cli); sys.exit(1)
    if True:
        d = subprocess.Popen([lugred, "--rpc", "tcp://127.0.0.1:*", "--pub", "tcp://127.0.0.1:*",
                              "--secret-key", k + "/server_secret", "--keys-dir", k, "--log-level", "error"],
                             stdout=subprocess.PIPE, text=True)
        try:
            line = d.stdout.readline().split()   # rpc=EP pub=EP once bound
            rpc = dict(x.split("=", 1) for x in line)["rpc"]
            h = subprocess.run(["sh", "docker/lugred-health"], env=dict(env, LUGRED_KEYS=k, LUGRED_HEALTH_SERVER=rpc),
                               capture_output=True, text=True, timeout=30)
            if h.returncode != 0:
                print("check-k8s: FAIL: lugred-health against a lugred using the init container's keys: " + h.stderr); sys.exit(1)
            keys_note += "; a lugred on them answers lugred-health (CURVE, the probe's monitor key)"
        finally:
            d.terminate(); d.wait(timeout=10)
print("check-k8s: [keys init container] " + keys_note)
skipped = 1 if keys_note.startswith("SKIPPED") else 0
print("check-k8s: [sharded sweep == unsharded] %d points (%s), pods JOB_COMPLETION_INDEX 0, 1, 2 with LUGRE_SHARD_COUNT=3 gave %s rows; the gather Job's script wrote sweep.csv == unsharded byte for byte (a killed pod's temporary file ignored)"
      % (len(wl) - 1, small, "+".join(map(str, shard_rows))))
print("check-k8s: [retried index == same bytes] index 1 run again: sha256 %s before and after" % before[:16])
print("check-k8s: [missing index named] without index 1 the gather's script failed after its wait: %s" % msg.splitlines()[-1])
print("check-k8s: [index out of range refused] JOB_COMPLETION_INDEX=3 of 3: exit 2: %s" % bad.splitlines()[-1])
print("check-k8s: %d passed, 0 failed, %d skipped" % (7 - skipped, skipped))
EOF
