#!/usr/bin/env bash
# docker/check-k8s.sh: checks the Kubernetes manifests (docker/k8s/*.yaml) and the compose file
# without a cluster (kubectl is not available here), and checks the sharded sweep for real.
#
#   1. every YAML document parses (Debian's /usr/bin/python3 with python3-yaml), has the keys
#      its kind requires, and its references hold: Service selector -> Deployment pods, named
#      target ports, volumeMounts -> volumes, claimName -> a PVC defined here, the Indexed
#      Job's SHARDS == completions == the gather Job's SHARDS; compose's services, volumes,
#      networks and depends_on;
#   2. the Indexed Job's own shard script (taken from the manifest, with Kubernetes' $(VAR)
#      expansion applied) runs locally for JOB_COMPLETION_INDEX = 0, 1, 2 of 3 on a small grid,
#      the gather Job's own script joins them, and the result must equal the unsharded
#      `lugre sweep` row for row (and as sorted row sets).
#
# Run from anywhere: bash docker/check-k8s.sh. LUGRE_CLI: the lugre binary (default
# build/default/bin/lugre, built when missing).
set -euo pipefail
cd "$(dirname "$0")/.."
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

"$PY" - "$CLI" "$WORK" docker/k8s/*.yaml <<'EOF'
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
        if d["spec"].get("completionMode") == "Indexed":
            env = {e["name"]: e.get("value") for e in cs[0].get("env", [])}
            if str(d["spec"].get("completions")) != env.get("SHARDS"):
                err(where, "SHARDS=%s but completions=%s" % (env.get("SHARDS"), d["spec"].get("completions")))
indexed = [d for _, d in by_kind.get("Job", []) if d["spec"].get("completionMode") == "Indexed"]
others = [(w, d) for w, d in by_kind.get("Job", []) if d["spec"].get("completionMode") != "Indexed"]
if len(indexed) != 1 or len(others) != 1: err("jobs", "expected one Indexed Job and one gather Job")
else:
    sh = {e["name"]: e.get("value") for e in indexed[0]["spec"]["template"]["spec"]["containers"][0].get("env", [])}.get("SHARDS")
    gw, gd = others[0]
    gh = {e["name"]: e.get("value") for e in gd["spec"]["template"]["spec"]["containers"][0].get("env", [])}.get("SHARDS")
    if sh != gh: err(gw, "SHARDS=%s but the Indexed Job has SHARDS=%s" % (gh, sh))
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
def run(job, extra):
    c = container(job)
    env = {e["name"]: e.get("value", "") for e in c.get("env", [])}
    env.update(extra)
    argv = [k8s_expand(a, env) for a in c["command"] + c.get("args", [])]
    full = dict(os.environ, **env)
    full["PATH"] = os.path.dirname(os.path.abspath(cli)) + ":" + full["PATH"]
    r = subprocess.run(argv, env=full, capture_output=True, text=True, timeout=600)
    if r.returncode != 0:
        print("check-k8s: FAIL: %s exited %d: %s" % (job["metadata"]["name"], r.returncode, r.stderr + r.stdout)); sys.exit(1)
    return r.stdout.strip()

small = "--preset paper-fig4 --vary sigma2=0:1:4 --vary vp=0.1:2:5 --until 10"
n = 3
res = os.path.join(work, "results"); os.makedirs(res)
for i in range(n):
    print("check-k8s:   " + run(sweep, {"SHARDS": str(n), "RESULTS_DIR": res, "SWEEP_ARGS": small, "JOB_COMPLETION_INDEX": str(i)}))
print("check-k8s:   " + run(gather, {"SHARDS": str(n), "RESULTS_DIR": res, "GATHER_WAIT_S": "5"}))
whole = subprocess.run([cli, "sweep"] + small.split() + ["--csv", "--quiet"],
                       capture_output=True, text=True, timeout=600, check=True).stdout
gathered = open(os.path.join(res, "sweep.csv")).read()
wl, gl = whole.splitlines(), gathered.splitlines()
shard_rows = [len(open(os.path.join(res, "shard-%d-of-%d.csv" % (i, n))).read().splitlines()) - 1 for i in range(n)]
if sorted(wl[1:]) != sorted(gl[1:]):
    print("check-k8s: FAIL: the shards' union differs from the unsharded sweep (%d vs %d rows)" % (len(gl) - 1, len(wl) - 1)); sys.exit(1)
if gl != wl:
    print("check-k8s: FAIL: the gathered sweep.csv is not the unsharded output line for line"); sys.exit(1)
if any(r == 0 for r in shard_rows):
    print("check-k8s: FAIL: an empty shard"); sys.exit(1)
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
    lugred = os.path.join(os.path.dirname(os.path.abspath(cli)), "..", "server", "lugred")
    if os.access(lugred, os.X_OK):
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
print("check-k8s: [sharded sweep == unsharded] %d points (%s), shards 0/3, 1/3, 2/3 gave %s rows; sorted union == unsharded, gathered sweep.csv == unsharded line for line"
      % (len(wl) - 1, small, "+".join(map(str, shard_rows))))
print("check-k8s: %d passed, 0 failed, %d skipped" % (4 - skipped, skipped))
EOF
