"""The bridge's --zmq-view read as PlotJuggler's ZMQ subscriber reads it: a SUB socket that
connects, subscribes to every topic, and takes multipart messages of two frames, the topic and
a serialized lugre.v1.Sample (decoded here with the generated lugre_pb2; PlotJuggler's
protobuf parser does the same from lugre.proto), whose `timestamp` is the time. The samples
equal ReadTrace's (`lugre trace --seq`). Also: the security rule refuses a non-loopback
--listen or --zmq-view without TLS or --insecure.
"""
from __future__ import annotations

import csv
import io
import os
import subprocess
import sys
import time
import unittest

import zmq

from lugre.v1 import lugre_pb2 as pb
from lugred_proc import Daemon

LUGRE = os.environ.get("LUGRE", "")
STEPS = 400


class ZmqView(unittest.TestCase):
    def setUp(self) -> None:
        self.daemon = Daemon()
        self.addCleanup(self.daemon.stop)

    def lugre(self, *args: str) -> str:
        return subprocess.run([LUGRE, "--server", self.daemon.rpc, *args], check=True,
                              capture_output=True, text=True, timeout=60).stdout

    def test_plotjuggler_reads_the_view(self) -> None:
        # port *: the bridge binds a free one and prints it (no port picked here and raced for)
        bridge = subprocess.Popen([LUGRE, "--server", self.daemon.rpc, "bridge", "--listen",
                                   "127.0.0.1:0", "--zmq-view", "tcp://127.0.0.1:*",
                                   "--list-every", "0.1"],
                                  stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        self.addCleanup(bridge.kill)
        line = bridge.stdout.readline()
        self.assertIn("PlotJuggler ZMQ view at tcp://127.0.0.1:", line)
        view = line.split("PlotJuggler ZMQ view at ")[1].split()[0]
        self.assertNotIn("*", view)
        ctx = zmq.Context.instance()
        sub = ctx.socket(zmq.SUB)
        self.addCleanup(sub.close, 0)
        sub.connect(view)
        sub.setsockopt(zmq.SUBSCRIBE, b"")
        sid = int(self.lugre("create", "--stream", "--ring", "10000").strip())
        got = []

        def receive(timeout_ms: int) -> None:
            while sub.poll(timeout_ms):
                frames = sub.recv_multipart()
                self.assertEqual(len(frames), 2, "topic and payload, no timestamp frame")
                self.assertEqual(frames[0].decode(), f"/lugre/session/{sid}")
                s = pb.Sample()
                s.ParseFromString(frames[1])
                got.append(s)
                timeout_ms = 0

        # one step at a time until the bridge follows the session and the SUB is connected
        steps = 0
        while not got:
            self.assertLess(steps, 300, "nothing on the view")
            self.lugre("step", str(sid))
            steps += 1
            receive(200)
        self.lugre("step", str(sid), "--count", str(STEPS))
        steps += STEPS
        deadline = time.monotonic() + 120
        while got[-1].seq < steps - 1 and time.monotonic() < deadline:
            receive(500)
        rows = list(csv.DictReader(io.StringIO(self.lugre("trace", str(sid), "--seq"))))
        self.assertEqual(len(rows), steps)
        rows = [r for r in rows if int(r["seq"]) >= got[0].seq]
        self.assertEqual(len(got), len(rows))
        self.assertGreaterEqual(len(got), STEPS)
        for s, r in zip(got, rows):
            self.assertEqual(s.seq, int(r["seq"]))
            self.assertEqual(s.session_id, sid)
            for col, field in (("t", "timestamp"), ("x", "x"), ("v", "v"), ("z", "z"),
                               ("l", "l"), ("F", "friction"), ("vp", "vp"), ("u", "u")):
                self.assertEqual(getattr(s, field), float(r[col]), f"seq {s.seq} {field}")
            self.assertIn(s.phase, (pb.PHASE_STICK, pb.PHASE_SLIP))
        bridge.terminate()
        self.assertEqual(bridge.wait(30), 0)

    def test_non_loopback_refused(self) -> None:
        for extra in (["--listen", "0.0.0.0:0"],
                      ["--listen", "127.0.0.1:0", "--zmq-view", "tcp://0.0.0.0:1"],
                      ["--listen", "127.0.0.1:0", "--zmq-view", "tcp://*:1"],
                      ["--listen", "127.0.0.1:0", "--zmq-view", "tcp://0.0.0.0:*"]):
            p = subprocess.run([LUGRE, "--server", self.daemon.rpc, "bridge", *extra],
                               capture_output=True, text=True, timeout=60)
            self.assertEqual(p.returncode, 2, p.stderr)
            self.assertIn("--insecure", p.stderr)


if __name__ == "__main__":
    unittest.main()
