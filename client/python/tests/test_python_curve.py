"""The Python client, subscriber and example controller against lugred with CURVE.

Keys are made by `lugre keygen` as in docs/security.md and tests/test_security.c: the daemon's
pair, controllers alice and bob in DIR/controllers/*.key, a monitor mon in DIR/monitors/*.key,
and eve, whom nobody listed. lugred runs as a process on free loopback ports with
`--secret-key server_secret --keys-dir DIR`.

- alice creates and steps a session; SessionInfo.owner is her key; a Subscriber with her keys
  (from her Client) and one with the monitor's receive the stream, one without keys and one
  with eve's receive nothing; the monitor may Get but not Step (PERMISSION_DENIED);
- eve, a plaintext client and a client with the wrong server key get no reply (the handshake
  fails, as the C test expects: a time-out) and the daemon's request counter does not move;
  the daemon logs eve's refusal;
- with replies dropped, Lazy Pirate retries over CURVE (the keys set on every new socket)
  still apply every Step once;
- the example controller takes --server-key/--key and LUGRE_SERVER_KEY/LUGRE_KEY.

Run by CTest as python_curve (LUGRED, LUGRE, PYTHONPATH set). By hand:
  LUGRED=build/default/bin/lugred LUGRE=build/default/bin/lugre \
  PYTHONPATH=build/default/client/python/gen:client/python \
  /usr/bin/python3 client/python/tests/test_python_curve.py -v
"""
from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
import unittest
from pathlib import Path

from lugre_client import (Client, CurveKeys, LugreError, LugreTimeout,
                          Subscriber, load_certificate, pb, samples)
from lugred_proc import Daemon, keygen, need, LUGRE, LUGRED

HERE = Path(__file__).resolve().parent
CONTROLLER = HERE.parent / "examples" / "dwell_controller.py"

LONG_MS = 10000   # a reply from a daemon that accepts us: generous, a loaded machine is slow
SHORT_MS = 500    # a refused client: it times out whatever the wait
DEADLINE_S = 60   # waiting for the stream

TMP: tempfile.TemporaryDirectory | None = None
DIR = Path()
DAEMON: Daemon | None = None


def setUpModule() -> None:
    global TMP, DIR, DAEMON
    need(LUGRED, "LUGRED")
    need(LUGRE, "LUGRE")
    TMP = tempfile.TemporaryDirectory(prefix="lugre-py-curve-")
    try:
        DIR = Path(TMP.name)
        for role in ("controllers", "monitors"):
            (DIR / "keys" / role).mkdir(parents=True)
        for name in ("server", "alice", "bob", "mon", "eve"):
            keygen(DIR / name)
        shutil.copy(DIR / "alice", DIR / "keys" / "controllers" / "alice.key")
        shutil.copy(DIR / "bob", DIR / "keys" / "controllers" / "bob.key")
        shutil.copy(DIR / "mon", DIR / "keys" / "monitors" / "mon.key")
        DAEMON = curve_daemon()
    except BaseException:
        TMP.cleanup()
        raise


def tearDownModule() -> None:
    try:
        if DAEMON is not None:
            assert DAEMON.stop() == 0, "lugred did not stop cleanly on SIGTERM"
    finally:
        if TMP is not None:
            TMP.cleanup()


def curve_daemon(*extra: str) -> Daemon:
    return Daemon("--secret-key", str(DIR / "server_secret"), "--keys-dir", str(DIR / "keys"),
                  *extra, log_dir=str(DIR))


def k(name: str) -> str:
    return str(DIR / name)


def client(key: str | None, *, server_key: str | None = None, timeout_ms: int = LONG_MS,
           retries: int = 2, endpoint: str | None = None) -> Client:
    """A client of the CURVE daemon with key NAME (None: plaintext)."""
    assert DAEMON is not None
    if key is None:
        return Client(endpoint or DAEMON.rpc, timeout_ms=timeout_ms, retries=retries)
    return Client(endpoint or DAEMON.rpc, timeout_ms=timeout_ms, retries=retries,
                  server_key=server_key or k("server"), key=k(key))


def requests_served() -> int:
    with client("alice") as c:
        return c.stats().requests


class ControllerTest(unittest.TestCase):
    """An allowlisted controller key may do everything."""

    def test_create_step_and_own(self) -> None:
        with client("alice") as c:
            self.assertIsNotNone(c.curve)
            h = c.hello()
            self.assertTrue(h.server.startswith("lugred"))
            info = c.create("paper-fig4", label="curve")
            alice = load_certificate(k("alice")).public_key
            self.assertEqual(info.owner, alice)  # the session belongs to the creating key
            r = c.step(info.id, 0, 25, vp=2.0)
            self.assertEqual(r.step_index, 25)
            g = c.get(info.id)
            self.assertEqual(g.info.step_index, 25)
            self.assertEqual(g.info.owner, alice)
            # another controller may not drive alice's private session
            with client("bob") as b:
                with self.assertRaises(LugreError) as ctx:
                    b.step(info.id, 25, 1)
                self.assertEqual(ctx.exception.code, pb.PERMISSION_DENIED, str(ctx.exception))
            c.destroy(info.id)

    def test_keys_as_z85(self) -> None:
        assert DAEMON is not None
        server = load_certificate(k("server")).public_key
        pair = load_certificate(k("alice_secret"), "secret")
        with Client(DAEMON.rpc, timeout_ms=LONG_MS, server_key=server,
                    key=(pair.public_key, pair.secret_key)) as c:
            self.assertTrue(c.hello().server.startswith("lugred"))
        keys = CurveKeys.load(None, None, environ={"LUGRE_SERVER_KEY": server,
                                                   "LUGRE_KEY": k("alice_secret")})
        with Client(DAEMON.rpc, timeout_ms=LONG_MS, curve=keys) as c:
            self.assertTrue(c.hello().server.startswith("lugred"))

    def test_monitor_reads_only(self) -> None:
        with client("alice") as a, client("mon") as m:
            sid = a.create("paper-fig4", label="for-the-monitor").id
            a.step(sid, 0, 5)
            self.assertEqual(m.get(sid).info.step_index, 5)
            self.assertIn(sid, [s.id for s in m.list_sessions()])
            for what, call in [("step", lambda: m.step(sid, 5, 1)),
                               ("create", lambda: m.create("paper-fig4")),
                               ("destroy", lambda: m.destroy(sid))]:
                with self.subTest(what):
                    with self.assertRaises(LugreError) as ctx:
                        call()
                    self.assertEqual(ctx.exception.code, pb.PERMISSION_DENIED,
                                     str(ctx.exception))
            self.assertEqual(a.get(sid).info.step_index, 5)
            a.destroy(sid)


class StreamTest(unittest.TestCase):
    """The trace stream over CURVE: allowlisted keys receive it, others nothing."""

    def test_subscribers(self) -> None:
        assert DAEMON is not None
        c = client("alice")
        info = c.create("paper-fig4", stream=True, batch_samples=8, label="curve-stream")
        subs = {
            "alice": Subscriber(DAEMON.pub, c),  # the keys of its client
            "mon": Subscriber(DAEMON.pub, server_key=k("server"), key=k("mon")),
            "plaintext": Subscriber(DAEMON.pub),
            "eve": Subscriber(DAEMON.pub, server_key=k("server"), key=k("eve")),
        }
        try:
            self.assertEqual(subs["alice"].curve, c.curve)
            self.assertIsNone(subs["plaintext"].curve)
            subs["alice"].subscribe(info.id, from_seq=0)
            for name in ("mon", "plaintext", "eve"):
                subs[name].subscribe(info.id)
            got: dict[str, list[pb.TraceBatch]] = {n: [] for n in subs}
            step = 0
            deadline = time.monotonic() + DEADLINE_S
            # Step until both allowed subscribers have had batches from the stream itself
            # (their handshakes may take a while on a loaded machine).
            while step < 50 or not all(subs[n].stats.get(info.id, None) is not None and
                                       subs[n].stats[info.id].batches > 0
                                       for n in ("alice", "mon")):
                if time.monotonic() > deadline:
                    self.fail(f"no stream after {DEADLINE_S} s: "
                              f"{ {n: s.stats.get(info.id) for n, s in subs.items()} }")
                step = c.step(info.id, step, 1, vp=2.0).step_index
                for n, s in subs.items():
                    got[n] += s.poll(10)
            next_seq = c.get(info.id).counters.next_seq
            self.assertEqual(next_seq, step)
            got["alice"] += subs["alice"].drain(info.id, next_seq, timeout_ms=LONG_MS)
            got["mon"] += subs["mon"].drain(info.id, next_seq, timeout_ms=LONG_MS)
            for n, s in subs.items():
                got[n] += s.poll(100)
            # alice: every sample, in order (the first ones filled by ReadTrace over CURVE)
            seqs = [smp.seq for b in got["alice"] for smp in samples(b)]
            self.assertEqual(seqs, list(range(next_seq)))
            self.assertEqual(subs["alice"].stats[info.id].lost, 0)
            # the monitor: the stream from its first batch on, gap-free
            mseqs = [smp.seq for b in got["mon"] for smp in samples(b)]
            self.assertTrue(mseqs)
            self.assertEqual(mseqs, list(range(mseqs[0], mseqs[0] + len(mseqs))))
            # refused subscribers: nothing at all
            for n in ("plaintext", "eve"):
                self.assertEqual(got[n], [], n)
                self.assertEqual(subs[n].stats[info.id].batches, 0, n)
        finally:
            for s in subs.values():
                s.close()
            c.destroy(info.id)
            c.close()


class RefusedTest(unittest.TestCase):
    """Keys the daemon does not accept: no reply (time-out), nothing reaches dispatch."""

    def test_refused_clients_time_out(self) -> None:
        assert DAEMON is not None
        base0 = requests_served()
        base = requests_served() - base0  # what one requests_served() adds by itself
        before = requests_served()
        eve = load_certificate(k("eve")).public_key
        cases = {
            "unknown key": client("eve", timeout_ms=SHORT_MS, retries=1),
            "plaintext": client(None, timeout_ms=SHORT_MS, retries=1),
            "wrong server key": client("alice", server_key=k("eve"), timeout_ms=SHORT_MS,
                                       retries=1),
        }
        words = {"unknown key": "refused this client's CURVE key",
                 "plaintext": "CURVE keys",
                 "wrong server key": "lugred at"}
        try:
            for what, c in cases.items():
                with self.subTest(what):
                    with self.assertRaises(LugreTimeout) as ctx:
                        c.hello()
                    # said as a refusal (a LugreRefused) where the handshake tells, else a
                    # time-out
                    self.assertIn(words[what], str(ctx.exception))
                    # at most both attempts: a refusal the handshake tells ends the call
                    # at the attempt that hears of it
                    self.assertIn(c.counters.attempts, (1, 2))
                    self.assertEqual(c.counters.retries, c.counters.attempts - 1)
                    with self.assertRaises(LugreTimeout):
                        c.create("paper-fig4")
            self.assertEqual(requests_served() - before, base, "a refused request got through")
            # lugred logs the refused key (the client keeps trying in the background)
            deadline = time.monotonic() + DEADLINE_S
            while f"refused key {eve}" not in DAEMON.log():
                if time.monotonic() > deadline:
                    self.fail(f"no refusal of {eve} in the log:\n{DAEMON.log()}")
                time.sleep(0.1)
            self.assertIn("not in the allowlist", DAEMON.log())
        finally:
            for c in cases.values():
                c.close()


class CurveRetryTest(unittest.TestCase):
    """Lazy Pirate over CURVE: each retry opens a socket, which gets the keys again."""

    def test_retries_with_keys(self) -> None:
        d = curve_daemon("--fault-drop-replies", "0.3", "--fault-seed", "11")
        try:
            with client("alice", endpoint=d.rpc, timeout_ms=1000, retries=10) as c:
                sid = c.create("paper-fig4").id
                step = 0
                while step < 20 or (c.counters.retries == 0 and step < 100):
                    step = c.step(sid, step, 1, vp=1.0).step_index
                self.assertGreater(c.counters.retries, 0)
                self.assertEqual(c.get(sid).info.step_index, step)
                self.assertEqual([s.id for s in c.list_sessions()], [sid])
        finally:
            self.assertEqual(d.stop(), 0)


class ControllerCliTest(unittest.TestCase):
    """examples/dwell_controller.py: --server-key/--key, LUGRE_SERVER_KEY/LUGRE_KEY."""

    def run_controller(self, *args: str, env: dict[str, str] | None = None,
                       ) -> subprocess.CompletedProcess[str]:
        assert DAEMON is not None
        e = {n: v for n, v in os.environ.items() if n not in ("LUGRE_SERVER_KEY", "LUGRE_KEY")}
        e.update(env or {}, PYTHONDONTWRITEBYTECODE="1")
        return subprocess.run([sys.executable, str(CONTROLLER), "--server", DAEMON.rpc, *args],
                              capture_output=True, text=True, timeout=180, env=e)

    def test_flags(self) -> None:
        r = self.run_controller("--server-key", k("server"), "--key", k("alice"), "--json",
                                "--station=0.2:0.5", "--timeout-ms", str(LONG_MS))
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertTrue(json.loads(r.stdout)["ok"])

    def test_environment(self) -> None:
        r = self.run_controller("--json", "--station=0.2:0.5", "--timeout-ms", str(LONG_MS),
                                env={"LUGRE_SERVER_KEY": k("server"), "LUGRE_KEY": k("bob")})
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertTrue(json.loads(r.stdout)["ok"])

    def test_refused_and_bad_keys(self) -> None:
        r = self.run_controller("--server-key", k("server"), "--key", k("eve"),
                                "--timeout-ms", str(SHORT_MS))
        self.assertEqual(r.returncode, 3, r.stderr)
        self.assertIn("refused this client's CURVE key", r.stderr)
        self.assertIn("allowlist", r.stderr)
        r = self.run_controller("--server-key", k("server"), "--key", k("nobody"))
        self.assertEqual(r.returncode, 2, r.stderr)
        self.assertIn("nobody_secret: No such file", r.stderr)
        r = self.run_controller("--key", k("alice"))
        self.assertEqual(r.returncode, 2, r.stderr)
        self.assertIn("CURVE needs both", r.stderr)
        r = self.run_controller(env={"LUGRE_SERVER_KEY": k("alice_secret") + "x",
                                     "LUGRE_KEY": k("alice")})
        self.assertEqual(r.returncode, 2, r.stderr)
        self.assertIn("neither a certificate file nor 40 characters of Z85", r.stderr)


if __name__ == "__main__":
    unittest.main()
