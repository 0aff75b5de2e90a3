# lugred on Kubernetes: its state folder on a PersistentVolumeClaim, one Deployment (one
# replica: sessions live in that one process) and a ClusterIP Service in front of it.
#
#   kubectl apply -f deploy/k8s/lugred.yaml
#   kubectl run -it --rm cli --image=REGISTRY/lugred:TAG --restart=Never --command -- \
#     lugre --server tcp://lugred:5555 stats
#
# The image is docker/Dockerfile pushed to a registry your cluster pulls from: replace
# REGISTRY/lugred:TAG below. See docker/README.md for how clients pick a daemon and what a pod's
# death costs.
#
# CURVE keys come from three Secrets (made once with `lugre keygen`, see docker/README.md):
#   lugred-server       server, server_secret          (the daemon's key pair)
#   lugred-controllers  <name>.key ...                 (public keys that may do everything)
#   lugred-monitors     <name>.key ...                 (public keys that may only read)
# The init container lays them out as lugred's keys folder and adds a fresh key pair for the
# probes. Without lugred-server the pod runs no CURVE and lugred refuses to bind 0.0.0.0
# (a pod's address is reachable from the whole cluster) unless LUGRED_INSECURE is "1".
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: lugred-state
  labels: {app.kubernetes.io/name: lugred}
spec:
  accessModes: [ReadWriteOnce]
  resources:
    requests:
      storage: 1Gi
---
apiVersion: apps/v1
kind: Deployment
metadata:
  name: lugred
  labels: {app.kubernetes.io/name: lugred}
spec:
  replicas: 1
  # Recreate: the ReadWriteOnce state volume can be mounted by one pod at a time.
  strategy:
    type: Recreate
  selector:
    matchLabels: {app.kubernetes.io/name: lugred}
  template:
    metadata:
      labels: {app.kubernetes.io/name: lugred}
    spec:
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        fsGroup: 10001
      terminationGracePeriodSeconds: 15
      initContainers:
        - name: keys
          image: REGISTRY/lugred:TAG
          command: ["/bin/sh", "-ec"]
          args:
            - |
              K=/etc/lugred/keys
              if [ ! -f /in/server/server_secret ]; then
                echo "keys: no Secret lugred-server: lugred runs without CURVE"; exit 0
              fi
              umask 077
              mkdir -p $K/controllers $K/monitors
              cp -L /in/server/server /in/server/server_secret $K/
              for f in /in/controllers/*.key; do [ -f "$f" ] && cp -L "$f" $K/controllers/; done
              for f in /in/monitors/*.key; do [ -f "$f" ] && cp -L "$f" $K/monitors/; done
              lugre keygen --name health $K/health > /dev/null
              cp $K/health $K/monitors/health.key
              echo "keys: $(ls $K/controllers | wc -l) controller and $(ls $K/monitors | wc -l) monitor keys allowed"
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            capabilities: {drop: [ALL]}
          volumeMounts:
            - {name: keys, mountPath: /etc/lugred/keys}
            - {name: server-key, mountPath: /in/server, readOnly: true}
            - {name: controller-keys, mountPath: /in/controllers, readOnly: true}
            - {name: monitor-keys, mountPath: /in/monitors, readOnly: true}
      containers:
        - name: lugred
          image: REGISTRY/lugred:TAG
          args: ["--log-level", "info"]
          env:
            # Bound on all of the pod's interfaces; the Service is the way in.
            - {name: LUGRED_RPC, value: "tcp://0.0.0.0:5555"}
            - {name: LUGRED_PUB, value: "tcp://0.0.0.0:5556"}
          ports:
            - {name: rpc, containerPort: 5555, protocol: TCP}
            - {name: stream, containerPort: 5556, protocol: TCP}
          # The image's HEALTHCHECK: lugre stats against the daemon itself (with the probe's own
          # monitor key when CURVE is on).
          readinessProbe:
            exec:
              command: ["lugred-health"]
            initialDelaySeconds: 1
            periodSeconds: 10
            timeoutSeconds: 5
          livenessProbe:
            exec:
              command: ["lugred-health"]
            initialDelaySeconds: 5
            periodSeconds: 30
            timeoutSeconds: 5
            failureThreshold: 3
          resources:
            requests: {cpu: "1", memory: 256Mi}
            limits: {memory: 2Gi}
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            capabilities: {drop: [ALL]}
          volumeMounts:
            - {name: state, mountPath: /var/lib/lugred}
            - {name: keys, mountPath: /etc/lugred/keys, readOnly: true}
      volumes:
        - name: state
          persistentVolumeClaim: {claimName: lugred-state}
        # lugred's keys folder, filled by the init container (memory only, gone with the pod).
        - name: keys
          emptyDir: {medium: Memory, sizeLimit: 1Mi}
        - name: server-key
          secret: {secretName: lugred-server, optional: true, defaultMode: 0440}   # group: fsGroup
        - name: controller-keys
          secret: {secretName: lugred-controllers, optional: true, defaultMode: 0444}
        - name: monitor-keys
          secret: {secretName: lugred-monitors, optional: true, defaultMode: 0444}
---
apiVersion: v1
kind: Service
metadata:
  name: lugred
  labels: {app.kubernetes.io/name: lugred}
spec:
  type: ClusterIP
  selector: {app.kubernetes.io/name: lugred}
  ports:
    - {name: rpc, port: 5555, targetPort: rpc, protocol: TCP}
    - {name: stream, port: 5556, targetPort: stream, protocol: TCP}
