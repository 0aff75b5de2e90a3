# A parameter study spread over a cluster: an Indexed Job whose pod i runs
# `lugre sweep --shard i/N` (an embedded server in the CLI: no daemon needed) and writes its rows
# as CSV to a shared volume; then a gather Job joins the shards into one sweep.csv.
#
#   kubectl apply -f docker/k8s/sweep-job.yaml
#   kubectl wait --for=condition=complete --timeout=24h job/lugre-sweep job/lugre-sweep-gather
#   kubectl cp <a pod with the volume>:/results/sweep.csv sweep.csv
#
# The grid below is 1000 x 1000 = a million points (about 25 ms each at --until 20: 7 CPU-hours,
# so 100 shards finish in about 5 minutes on 100 cores). To change the study, edit SWEEP_ARGS;
# to change the spread, set SHARDS, spec.completions and spec.parallelism to the same N (the
# gather Job's SHARDS too). docker/check-k8s.sh runs these very scripts on a small case and
# checks that the shards' union equals the unsharded sweep.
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
  backoffLimit: 20
  template:
    metadata:
      labels: {app.kubernetes.io/name: lugre-sweep}
    spec:
      restartPolicy: OnFailure
      securityContext: {runAsNonRoot: true, runAsUser: 10001, runAsGroup: 10001, fsGroup: 10001}
      containers:
        - name: shard
          image: REGISTRY/lugred:TAG
          env:
            - {name: SHARDS, value: "100"}
            - {name: RESULTS_DIR, value: /results}
            - name: SWEEP_ARGS
              value: "--preset paper-fig4 --vary sigma2=0:2:1000 --vary vp=0.05:3:1000 --until 20"
          # JOB_COMPLETION_INDEX is set by the Job controller in every pod of an Indexed Job.
          # A shard is written to a temporary name and renamed, so a file that exists is whole;
          # a retried pod simply writes it again.
          command: ["/bin/sh", "-ec"]
          args:
            - |
              i=$JOB_COMPLETION_INDEX
              out="$RESULTS_DIR/shard-$i-of-$SHARDS.csv"
              lugre sweep $SWEEP_ARGS --csv --quiet --shard "$i/$SHARDS" > "$out.tmp"
              mv "$out.tmp" "$out"
              echo "shard $i/$SHARDS: $(( $(wc -l < "$out") - 1 )) rows in $out"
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
# The gather step: waits (bounded) until every shard file is there, checks that all have the
# same header, and writes sweep.csv: that header and every row, sorted by the point index (sort
# spills to the results volume: the root file system is read-only).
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
            - {name: SHARDS, value: "100"}
            - {name: RESULTS_DIR, value: /results}
            - {name: GATHER_WAIT_S, value: "86000"}
          command: ["/bin/sh", "-ec"]
          args:
            - |
              cd "$RESULTS_DIR"
              deadline=$(( $(date +%s) + GATHER_WAIT_S ))
              while :; do
                n=0; i=0
                while [ "$i" -lt "$SHARDS" ]; do
                  [ -f "shard-$i-of-$SHARDS.csv" ] && n=$((n + 1))
                  i=$((i + 1))
                done
                [ "$n" -eq "$SHARDS" ] && break
                [ "$(date +%s)" -lt "$deadline" ] || { echo "gather: only $n of $SHARDS shards"; exit 1; }
                sleep 10
              done
              head -n 1 "shard-0-of-$SHARDS.csv" > sweep.csv.tmp
              i=0
              while [ "$i" -lt "$SHARDS" ]; do
                f="shard-$i-of-$SHARDS.csv"
                [ "$(head -n 1 "$f")" = "$(head -n 1 sweep.csv.tmp)" ] || { echo "gather: $f has another header"; exit 1; }
                tail -n +2 "$f"
                i=$((i + 1))
              done | sort -t, -k1,1n -S 128M -T "$RESULTS_DIR" >> sweep.csv.tmp
              mv sweep.csv.tmp sweep.csv
              echo "gather: $(( $(wc -l < sweep.csv) - 1 )) rows from $SHARDS shards in $RESULTS_DIR/sweep.csv"
          resources:
            requests: {cpu: 100m, memory: 256Mi}
          securityContext: {allowPrivilegeEscalation: false, readOnlyRootFilesystem: true, capabilities: {drop: [ALL]}}
          volumeMounts:
            - {name: results, mountPath: /results}
      volumes:
        - name: results
          persistentVolumeClaim: {claimName: lugre-sweep-results}
