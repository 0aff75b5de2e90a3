# lugred beside a controller and a monitor, on a private network.
#
#   docker compose -f docker/compose.yaml up --build -d      (from the repository root)
#   docker compose -f docker/compose.yaml logs -f controller
#   lugre --server tcp://127.0.0.1:5555 --server-key keys/server --key keys/controller list
#     (from the host, ports on loopback, after copying the client keys out of their volume:
#      mkdir keys && docker run --rm -v lugred_client-keys:/k:ro --entrypoint tar \
#        localhost/lugred -C /k -cf - . | tar -C keys -xf -)
#   docker compose -f docker/compose.yaml down               (add -v to drop the volumes)
#
# Without a registry, build the base first and pass it: BASE=$(bash docker/base-image.sh).
# See docker/README.md for what runs here, the keys, and the volumes.
name: lugred

x-image: &image
  image: localhost/lugred:latest

networks:
  lugre:
    # A user-defined bridge: only these services reach each other by name. lugred's ports are
    # also published on the host's loopback (below), never on other interfaces, and CURVE
    # admits only the keys in lugred's allowlist.
    driver: bridge

volumes:
  state:        # lugred's state folder, /var/lib/lugred (its sessions, with --state-dir)
  keys:         # the daemon's CURVE keys and allowlist, /etc/lugred/keys
  client-keys:  # the clients' key pairs and the daemon's public key, /etc/lugre/keys
  records:      # the monitor's recordings, /var/lib/lugre-monitor

services:
  # CURVE keys at first start: the daemon's key pair, the health check's, and one per client
  # (controller, monitor), with the clients' public keys in the daemon's allowlist. Keeps the
  # keys that exist, so it runs at every `up`. (With a lugre that has no keygen it makes none
  # and says so.) See docker/lugred-keys-init.
  keys:
    <<: *image
    build:
      context: ..
      dockerfile: docker/Dockerfile
      args:
        BASE: ${BASE:-debian:bookworm-slim}
    entrypoint: ["lugred-keys-init"]
    healthcheck: {disable: true}   # the image's check asks a daemon; this one is not one
    volumes:
      - keys:/etc/lugred/keys
      - client-keys:/etc/lugre/keys
    network_mode: none
    restart: "no"

  lugred:
    <<: *image
    depends_on:
      keys:
        condition: service_completed_successfully
    # Bound on 0.0.0.0 inside (the image's LUGRED_RPC / LUGRED_PUB), with CURVE on: the entry
    # point finds the keys volume's server_secret and allowlist. State in the state volume.
    command: ["--log-level", "info"]
    volumes:
      - state:/var/lib/lugred
      - keys:/etc/lugred/keys:ro
    networks: [lugre]
    ports:
      - "127.0.0.1:5555:5555"
      - "127.0.0.1:5556:5556"
    # The image's HEALTHCHECK (lugre stats against the daemon itself) gates the others.
    stop_grace_period: 15s
    restart: unless-stopped

  # A controller as a separate process: lugre-dwell (client/controllers/) creates a real-time
  # session, moves the capsule from station to station by the pulling velocity alone and holds
  # it at rest at each for its dwell time, following the session's stream and setting its
  # inputs every step; it prints a JSON summary and exits, leaving the session (--keep) for the
  # monitor and for `lugre get`. Run it again: docker compose -f docker/compose.yaml run controller
  controller:
    <<: *image
    depends_on:
      lugred:
        condition: service_healthy
    healthcheck: {disable: true}
    entrypoint: ["lugre-dwell"]
    environment:
      LUGRE_SERVER_KEY: /etc/lugre/keys/server
      LUGRE_KEY: /etc/lugre/keys/controller
    volumes:
      - client-keys:/etc/lugre/keys:ro
    command: ["--server", "tcp://lugred:5555", "--stream", "tcp://lugred:5556",
              "--mode", "realtime", "--stations", "1:2,2.5:2,0.5:1,2:3",
              "--label", "compose-controller", "--keep", "--json"]
    networks: [lugre]
    restart: "no"

  # A monitor recording every session to the records volume as CSV: `lugre monitor --no-tty
  # --record` (one file per monitor start, a status line every 10 s, a JSON summary at the end).
  # With a lugre that has no `monitor` command yet it falls back to `lugre watch` of the
  # controller's session, one file per session, resuming after the last recorded sample.
  monitor:
    <<: *image
    depends_on:
      lugred:
        condition: service_healthy
    healthcheck: {disable: true}
    entrypoint: ["/bin/sh", "-ec"]
    command:
      - |
        L="lugre --server tcp://lugred:5555 --stream tcp://lugred:5556"
        cd /var/lib/lugre-monitor
        if $$L monitor --help > /dev/null 2>&1; then
          f=record-$$(date -u +%Y%m%dT%H%M%SZ).csv
          echo "monitor: lugre monitor --record /var/lib/lugre-monitor/$$f"
          exec $$L monitor --no-tty --status-every 10 --record "$$f" --summary "$${f%.csv}.json"
        fi
        trap 'trap - TERM INT; kill 0; exit 0' TERM INT   # sh as PID 1: stop watch too
        while :; do
          id=$$($$L list | awk '$$2 == "compose-controller" { id = $$1 } END { print id }')
          if [ -n "$$id" ]; then
            f=session-$$id.csv
            if [ -s "$$f" ]; then
              # Resume after the last recorded sample (read back from the ring), no header.
              last=$$(tail -n 1 "$$f" | cut -d, -f1)
              echo "monitor: resuming $$f after seq $$last"
              $$L watch --seq --from $$((last + 1)) --idle 30000 $$id | tail -n +2 >> "$$f" &
            else
              echo "monitor: recording session $$id to $$f"
              $$L watch --seq --from 0 --idle 30000 $$id > "$$f" &
            fi
            wait $$! || true
          fi
          sleep 2 & wait $$!
        done
    environment:   # a monitor key: it may only read
      LUGRE_SERVER_KEY: /etc/lugre/keys/server
      LUGRE_KEY: /etc/lugre/keys/monitor
    volumes:
      - records:/var/lib/lugre-monitor
      - client-keys:/etc/lugre/keys:ro
    networks: [lugre]
    restart: unless-stopped
