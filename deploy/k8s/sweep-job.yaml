# A parameter study spread over a cluster: an Indexed Job whose pod i runs `lugre sweep` with
# an embedded server (no daemon needed). The shard comes from the shard contract
# (docs/scale.md): the Job controller sets JOB_COMPLETION_INDEX in every pod, and
# LUGRE_SHARD_COUNT below says how many there are. Each pod writes its shard atomically to
# /results/shards/shard-IIII-of-NNNN.csv on a shared volume, so a retried pod rewrites its own
# file with the same bytes; then a gather Job joins the shards, in grid order, into
# /results/sweep.csv.
#
#   kubectl apply -f deploy/k8s/sweep-job.yaml
#   kubectl wait --for=condition=complete --timeout=24h job/lugre-sweep job/lugre-sweep-gather
#   kubectl cp <a pod with the volume>:/results/sweep.csv sweep.csv
#
# The grid below is 1000 x 1000 = a million points (about 25 ms each at --until 20: 7 CPU-hours,
# so 100 shards finish in about 5 minutes on 100 cores). To change the study, edit SWEEP_ARGS;
# to change the spread, set LUGRE_SHARD_COUNT and spec.completions to the same N (and
# parallelism to at most N). Retries are per index (backoffLimitPerIndex, Kubernetes 1.29+;
# beta and on by default from 1.29, GA in 1.33): a failing shard is retried on its own, and the
# Job gives up once more than maxFailedIndexes shards have used up their retries.
# deploy/k8s/check.sh runs these very scripts locally, index by index, on a small case.
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: lugre-sweep-results
  labels: {app.kubernetes.io/name: lugre-sweep}
spec:
  # Shards run on many nodes at once, so the volume must be ReadWriteMany (NFS, CephFS, ...).
  accessModes: [ReadWriteMany]
  resources:
    requests:
      storage: 2Gi
---
apiVersion: batch/v1
kind: Job
metadata:
  name: lugre-sweep
  labels: {app.kubernetes.io/name: lugre-sweep}
spec:
  completionMode: Indexed
  completions: 100
  parallelism: 100
  # Per index: shard i may fail 3 times (a fresh pod each time); after 10 indexes have failed
  # for good the whole Job is marked failed instead of retrying the rest.
  backoffLimitPerIndex: 3
  maxFailedIndexes: 10
  template:
    metadata:
      labels: {app.kubernetes.io/name: lugre-sweep}
    spec:
      # backoffLimitPerIndex needs Never: each retry is a new pod with the same index.
      restartPolicy: Never
      securityContext: {runAsNonRoot: true, runAsUser: 10001, runAsGroup: 10001, fsGroup: 10001}
      containers:
        - name: shard
          image: REGISTRY/lugred:TAG
          env:
            - {name: LUGRE_SHARD_COUNT, value: "100"}
            - {name: RESULTS_DIR, value: /results}
            - name: SWEEP_ARGS
              value: "--preset paper-fig4 --vary sigma2=0:2:1000 --vary vp=0.05:3:1000 --until 20"
          # lugre reads JOB_COMPLETION_INDEX and LUGRE_SHARD_COUNT itself and says on stderr
          # which shard it runs; --out-dir writes the file atomically (temporary file in the
          # folder, fsync, rename, fsync of the folder).
          command: ["/bin/sh", "-ec"]
          args:
            - |
              exec lugre sweep $SWEEP_ARGS --quiet --out-dir "$RESULTS_DIR/shards"
          resources:
            requests: {cpu: "1", memory: 128Mi}
            limits: {memory: 512Mi}
          securityContext: {allowPrivilegeEscalation: false, readOnlyRootFilesystem: true, capabilities: {drop: [ALL]}}
          volumeMounts:
            - {name: results, mountPath: /results}
      volumes:
        - name: results
          persistentVolumeClaim: {claimName: lugre-sweep-results}
---
# The gather step: Kubernetes has no dependency between Jobs, so it waits (bounded) until
# lugre sweep-gather stops naming missing shards; any other refusal (a shard of another grid,
# of another shard count) fails it at once. It writes /results/sweep.csv atomically: the
# header and every row in index order, exactly what the unsharded `lugre sweep` prints.
apiVersion: batch/v1
kind: Job
metadata:
  name: lugre-sweep-gather
  labels: {app.kubernetes.io/name: lugre-sweep}
spec:
  completions: 1
  backoffLimit: 3
  activeDeadlineSeconds: 86400
  template:
    metadata:
      labels: {app.kubernetes.io/name: lugre-sweep}
    spec:
      restartPolicy: OnFailure
      securityContext: {runAsNonRoot: true, runAsUser: 10001, runAsGroup: 10001, fsGroup: 10001}
      containers:
        - name: gather
          image: REGISTRY/lugred:TAG
          env:
            - {name: RESULTS_DIR, value: /results}
            - {name: GATHER_WAIT_S, value: "86000"}
            - {name: GATHER_POLL_S, value: "10"}
          command: ["/bin/sh", "-ec"]
          args:
            - |
              deadline=$(( $(date +%s) + GATHER_WAIT_S ))
              while :; do
                if msg=$(lugre sweep-gather "$RESULTS_DIR/shards" --out "$RESULTS_DIR/sweep.csv" 2>&1); then
                  echo "$msg"; exit 0
                fi
                case $msg in
                  *"shards missing"*|*"no shard files"*|*"No such file"*) ;;
                  *) echo "$msg"; exit 1 ;;
                esac
                [ "$(date +%s)" -lt "$deadline" ] || { echo "$msg"; exit 1; }
                sleep "$GATHER_POLL_S"
              done
          resources:
            requests: {cpu: 100m, memory: 256Mi}
          securityContext: {allowPrivilegeEscalation: false, readOnlyRootFilesystem: true, capabilities: {drop: [ALL]}}
          volumeMounts:
            - {name: results, mountPath: /results}
      volumes:
        - name: results
          persistentVolumeClaim: {claimName: lugre-sweep-results}
