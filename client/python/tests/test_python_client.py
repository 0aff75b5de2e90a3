"""The Python client and the example controller against a real lugred process.

Run by CTest (client/python/CMakeLists.txt) with Debian's /usr/bin/python3, with PYTHONPATH
holding the generated lugre/v1/lugre_pb2.py and lugre_client, and LUGRED the daemon's path.
By hand: LUGRED=build/default/bin/lugred \
  PYTHONPATH=build/default/client/python/gen:client/python \
  /usr/bin/python3 client/python/tests/test_python_client.py -v
"""
from __future__ import annotations

import csv
import json
import math
import os
import shutil
import subprocess
import sys
import tempfile
import threading
import time
import unittest
from pathlib import Path

import zmq

from lugre_client import Client, LugreError, LugreTimeout, Subscriber, pb, samples
from lugred_proc import Daemon, ModuleDaemon

HERE = Path(__file__).resolve().parent
CONTROLLER = HERE.parent / "examples" / "dwell_controller.py"

# What the dwell controller must achieve (paper-fig4, dt 0.01 s, its default gains).
TOL_X = 5e-3     # [m] final error and error while at rest
REST_V = 1e-3    # [m/s] |v| over the last half of each dwell


DAEMON = ModuleDaemon()
setUpModule = DAEMON.start
tearDownModule = DAEMON.stop_cleanly


def controller_env() -> dict[str, str]:
    env = dict(os.environ, PYTHONDONTWRITEBYTECODE="1")
    for name in ("LUGRE_SERVER_KEY", "LUGRE_KEY"):  # this daemon runs without CURVE
        env.pop(name, None)
    return env


class DwellControllerTest(unittest.TestCase):
    """The example controller, as its own process, closes the loop against lugred."""

    def test_reaches_and_holds_stations(self) -> None:
        assert DAEMON is not None
        stations = [(1.0, 2.0), (-0.5, 1.5)]
        with tempfile.TemporaryDirectory() as tmp:
            trace = Path(tmp) / "trace.csv"
            cmd = [sys.executable, str(CONTROLLER), "--server", DAEMON.rpc, "--json",
                   "--csv", str(trace)] + [f"--station={x}:{d}" for x, d in stations]
            run = subprocess.run(cmd, capture_output=True, text=True, timeout=120,
                                 env=controller_env())
            self.assertEqual(run.returncode, 0, f"controller failed:\n{run.stdout}\n{run.stderr}")
            summary = json.loads(run.stdout)
            with trace.open() as f:
                rows = list(csv.DictReader(f))
        self.assertTrue(summary["ok"])
        self.assertEqual(len(summary["stations"]), len(stations))
        self.assertEqual(summary["steps"], len(rows))
        for i, ((target, dwell), st) in enumerate(zip(stations, summary["stations"])):
            with self.subTest(station=i):
                self.assertTrue(st["reached"])
                self.assertLess(abs(st["error"]), TOL_X)
                self.assertLess(st["max_error_at_rest"], TOL_X)
                self.assertGreaterEqual(st["time_at_rest"], dwell - 1e-6)
                self.assertGreater(st["travel_time"], 0.0)
                # From the trace: at rest at the target over the second half of the dwell.
                held = [r for r in rows if int(r["station"]) == i and r["holding"] == "1"]
                self.assertGreaterEqual(len(held) * summary["dt"], dwell - 1e-6)
                tail = held[len(held) // 2:]
                self.assertLess(max(abs(float(r["v"])) for r in tail), REST_V)
                self.assertLess(max(abs(float(r["x"]) - target) for r in tail), TOL_X)
        # The control cycle is timed and reported.
        self.assertGreater(summary["cycle_ms_median"], 0.0)

    def test_long_dwell_counts_from_arrival(self) -> None:
        """A 30 s dwell is held: the travel allowance (--max-travel, 30 s) does not cover it.
        The trace has the C tools' columns, so `lugre plot` draws it."""
        assert DAEMON is not None
        with tempfile.TemporaryDirectory() as tmp:
            trace = Path(tmp) / "trace.csv"
            cmd = [sys.executable, str(CONTROLLER), "--json", "--csv", str(trace),
                   "--stations", "0.5:30"]
            run = subprocess.run(cmd, capture_output=True, text=True, timeout=300,
                                 env=dict(controller_env(), LUGRE_SERVER=DAEMON.rpc))
            self.assertEqual(run.returncode, 0, f"controller failed:\n{run.stdout}\n{run.stderr}")
            summary = json.loads(run.stdout)
            st = summary["stations"][0]
            self.assertTrue(summary["ok"])
            self.assertGreaterEqual(st["time_at_rest"], 30.0 - 1e-6)
            self.assertGreaterEqual(st["hold_time"], 30.0 - 1e-6)
            self.assertGreater(summary["sim_time"], 30.0 + st["travel_time"] - 1e-6)
            with trace.open() as f:
                self.assertEqual(f.readline().strip(), "t,x,v,z,l,F,vp,u,station,holding")
            lugre = os.environ.get("LUGRE", "")
            if lugre and os.access(lugre, os.X_OK) and shutil.which("gnuplot"):
                png = Path(tmp) / "trace.png"
                plot = subprocess.run([lugre, "plot", str(trace), "--out", str(png)],
                                      capture_output=True, text=True, timeout=120)
                self.assertEqual(plot.returncode, 0, plot.stderr)
                self.assertGreater(png.stat().st_size, 0)
        # the travel allowance still ends a station that cannot be reached in time
        run = subprocess.run([sys.executable, str(CONTROLLER), "--server", DAEMON.rpc, "--json",
                              "--station", "1.0:1", "--max-travel", "0.5"],
                             capture_output=True, text=True, timeout=300, env=controller_env())
        self.assertEqual(run.returncode, 1, run.stderr)
        self.assertFalse(json.loads(run.stdout)["stations"][0]["reached"])

    def test_no_server_is_a_clear_error(self) -> None:
        cmd = [sys.executable, str(CONTROLLER), "--server", "tcp://127.0.0.1:9",
               "--timeout-ms", "100"]
        run = subprocess.run(cmd, capture_output=True, text=True, timeout=60,
                             env=controller_env())
        self.assertEqual(run.returncode, 3)
        self.assertIn("no reply from tcp://127.0.0.1:9", run.stderr)

    def test_bad_arguments(self) -> None:
        run = subprocess.run([sys.executable, str(CONTROLLER), "--station", "abc"],
                             capture_output=True, text=True, timeout=60, env=controller_env())
        self.assertEqual(run.returncode, 2)
        self.assertIn("station 'abc'", run.stderr)


class ClientTest(unittest.TestCase):
    """Typed requests and the typed errors of the daemon."""

    def setUp(self) -> None:
        assert DAEMON is not None
        self.c = Client(DAEMON.rpc, timeout_ms=3000)
        self.sid = self.c.create("paper-fig4").id

    def tearDown(self) -> None:
        self.c.destroy(self.sid)
        self.c.close()

    def test_hello(self) -> None:
        h = self.c.hello()
        self.assertEqual(h.major, 1)
        self.assertTrue(h.server.startswith("lugred"))
        self.assertGreater(h.limits.max_steps_per_request, 0)

    def test_step_and_get(self) -> None:
        r = self.c.step(self.sid, 0, 50, vp=2.0)
        self.assertEqual(r.step_index, 50)
        self.assertAlmostEqual(r.t, 0.5)
        self.assertAlmostEqual(r.inputs.vp, 2.0)
        self.assertEqual(self.c.set_inputs(self.sid, 0.5), 51)  # the step (index after it)
        g = self.c.get(self.sid)
        self.assertEqual(g.info.step_index, 50)
        self.assertEqual(g.state.x, r.state.x)
        self.assertAlmostEqual(self.c.step(self.sid, 50).inputs.vp, 0.5)  # from the next step on

    def assertWireError(self, e: BaseException, code: int, field: str) -> None:
        self.assertIsInstance(e, LugreError)
        assert isinstance(e, LugreError)
        self.assertEqual(e.code, code, str(e))
        self.assertEqual(e.code_name, pb.ErrorCode.Name(code))
        self.assertEqual(e.field, field, str(e))
        self.assertTrue(e.message)

    def test_step_unknown_session(self) -> None:
        with self.assertRaises(LugreError) as ctx:
            self.c.step(987654, 0, 1)
        self.assertWireError(ctx.exception, pb.NOT_FOUND, "session_id")
        self.assertEqual(ctx.exception.request, "step")

    def test_nan_input_is_refused_and_nothing_moves(self) -> None:
        with self.assertRaises(LugreError) as ctx:
            self.c.step(self.sid, 0, 1, vp=math.nan)
        self.assertWireError(ctx.exception, pb.INVALID_ARGUMENT, "inputs.vp")
        with self.assertRaises(LugreError) as ctx:
            self.c.set_inputs(self.sid, 1.0, math.inf)
        self.assertWireError(ctx.exception, pb.INVALID_ARGUMENT, "inputs.u")
        self.assertEqual(self.c.get(self.sid).info.step_index, 0)

    def test_wrong_expected_step(self) -> None:
        self.c.step(self.sid, 0, 3)
        with self.assertRaises(LugreError) as ctx:
            self.c.step(self.sid, 1, 1)
        self.assertWireError(ctx.exception, pb.FAILED_PRECONDITION, "expected_step")
        self.assertEqual(ctx.exception.current_step, 3)

    def test_bad_create(self) -> None:
        with self.assertRaises(LugreError) as ctx:
            self.c.create("no-such-preset")
        self.assertWireError(ctx.exception, pb.NOT_FOUND, "preset")
        with self.assertRaises(LugreError) as ctx:
            self.c.create(params={"m": -1.0})
        self.assertWireError(ctx.exception, pb.INVALID_ARGUMENT, "params.m")

    def test_create_with_solver_settings(self) -> None:
        # one step of 20 s with max_step 1e-3 is at least 20000 solver steps: past a limit of
        # 5000 it fails as too much work and is undone
        s = pb.SolverSettings(dt=20.0, max_step=1e-3, max_internal_steps=5000)
        sid = self.c.create(solver=s).id
        try:
            with self.assertRaises(LugreError) as ctx:
                self.c.step(sid, 0, 1)
            self.assertIn("max_internal_steps", ctx.exception.message)
            g = self.c.get(sid)
            self.assertEqual(g.info.step_index, 0)
            self.assertEqual(g.solver.max_internal_steps, 5000)
        finally:
            self.c.destroy(sid)
        with self.assertRaises(ValueError):
            self.c.create(dt=0.1, solver=s)

    def test_timeout_without_server(self) -> None:
        c = Client("tcp://127.0.0.1:9", timeout_ms=100, retries=2)
        t0 = time.monotonic()
        with self.assertRaises(LugreTimeout):
            c.hello()
        self.assertGreaterEqual(time.monotonic() - t0, 0.29)
        self.assertEqual((c.counters.attempts, c.counters.retries), (3, 2))
        c.close()


class RetryTest(unittest.TestCase):
    """Lazy Pirate: with replies dropped, every Step and every Create still applies once."""

    def test_retried_requests_apply_once(self) -> None:
        d = Daemon("--fault-drop-replies", "0.3", "--fault-seed", "7")
        try:
            c = Client(d.rpc, timeout_ms=150, retries=8)
            sid = c.create("paper-fig4").id
            step = 0
            for _ in range(40):
                step = c.step(sid, step, 1, vp=1.0).step_index
            self.assertEqual(step, 40)
            self.assertEqual(c.get(sid).info.step_index, 40)
            self.assertGreater(c.counters.retries, 0)
            # Creates have no expected_step: only client_id keeps a retried one from making a
            # second session (the daemon answers the retry with the first attempt's reply).
            retries = c.counters.retries
            ids = [sid]
            while len(ids) < 60 and (len(ids) < 8 or c.counters.retries == retries):
                ids.append(c.create("paper-fig4", label=f"retry-{len(ids)}").id)
            self.assertGreater(c.counters.retries, retries, "no Create was retried")
            self.assertEqual(len(set(ids)), len(ids))
            self.assertEqual(sorted(s.id for s in c.list_sessions()), sorted(ids))
            c.close()
        finally:
            self.assertEqual(d.stop(), 0)


class FakeDaemon:
    """A ROUTER in place of lugred: keeps every request frame it gets, leaves the first
    ``silent`` unanswered (lost replies), answers the others with a HelloReply."""

    def __init__(self, silent: int = 1) -> None:
        self.silent = silent
        self.frames: list[bytes] = []
        self._stop = threading.Event()
        self._ready = threading.Event()
        self.endpoint = ""
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()
        if not self._ready.wait(30):
            raise RuntimeError("the fake daemon did not start")

    def _run(self) -> None:
        sock = zmq.Context.instance().socket(zmq.ROUTER)  # made and used in this thread only
        sock.setsockopt(zmq.LINGER, 0)
        sock.bind("tcp://127.0.0.1:*")
        self.endpoint = sock.getsockopt_string(zmq.LAST_ENDPOINT)
        self._ready.set()
        try:
            while not self._stop.is_set():
                if not sock.poll(50, zmq.POLLIN):
                    continue
                peer, empty, data = sock.recv_multipart()  # the REQ envelope
                self.frames.append(data)
                if len(self.frames) <= self.silent:
                    continue
                req = pb.Request.FromString(data)
                reply = pb.Reply(request_id=req.request_id,
                                 hello=pb.HelloReply(major=1, minor=1, server="fake"))
                sock.send_multipart([peer, empty, reply.SerializeToString()])
        finally:
            sock.close(linger=0)

    def close(self) -> None:
        self._stop.set()
        self._thread.join(30)


class ClientIdTest(unittest.TestCase):
    """Request.client_id: random per Client, in every request, the same bytes on a retry."""

    def test_ids_are_random_nonzero_and_stable(self) -> None:
        a = Client("tcp://127.0.0.1:9", timeout_ms=100)
        b = Client("tcp://127.0.0.1:9", timeout_ms=100)
        try:
            for c in (a, b):
                self.assertIsInstance(c.client_id, int)
                self.assertTrue(0 < c.client_id < 2**64)
                drawn = c.client_id
                c._open()  # a Lazy Pirate reconnect keeps the id: retries must carry it
                self.assertEqual(c.client_id, drawn)
            self.assertNotEqual(a.client_id, b.client_id)
        finally:
            a.close()
            b.close()

    def test_first_call_fails_fast_then_waits(self) -> None:
        # nothing listens on port 9: the first call gives up after its own caps, and the calls
        # after it keep timeout_ms and retries
        c = Client("tcp://127.0.0.1:9", timeout_ms=10000, retries=3, first_timeout_ms=300,
                   first_retries=2)
        try:
            self.assertEqual(c._limits(), (300, 2))
            with self.assertRaises(LugreTimeout) as ctx:
                c.hello()
            self.assertIn("after 3 attempts of 300 ms", str(ctx.exception))
            self.assertEqual((c.counters.attempts, c.counters.retries), (3, 2))
            self.assertEqual(c._limits(), (10000, 3))
        finally:
            c.close()
        # caps above the others are the others; 0 is "as the others"; negative is refused
        with Client("tcp://127.0.0.1:9", timeout_ms=100, retries=1, first_timeout_ms=500,
                    first_retries=5) as big, Client("tcp://127.0.0.1:9", timeout_ms=100,
                                                    retries=1) as none:
            self.assertEqual(big._limits(), (100, 1))
            self.assertEqual(none._limits(), (100, 1))
        with self.assertRaises(ValueError):
            Client("tcp://127.0.0.1:9", first_timeout_ms=-1)

    def test_id_in_the_request_bytes_and_retries_resend_them(self) -> None:
        fake = FakeDaemon(silent=1)
        a = Client(fake.endpoint, timeout_ms=2000, retries=5)
        b = Client(fake.endpoint, timeout_ms=2000, retries=5)
        try:
            self.assertEqual(a.hello().server, "fake")  # the first attempt gets no reply
            self.assertGreaterEqual(a.counters.retries, 1)
            first = list(fake.frames)
            self.assertGreaterEqual(len(first), 2)
            self.assertEqual(set(first), {first[0]}, "a retry sent other bytes")
            req = pb.Request.FromString(first[0])
            self.assertEqual(req.client_id, a.client_id)
            self.assertEqual(req.WhichOneof("body"), "hello")
            # The next request: the next request_id, the same client_id.
            a.hello()
            nxt = pb.Request.FromString(fake.frames[-1])
            self.assertEqual((nxt.client_id, nxt.request_id), (a.client_id, req.request_id + 1))
            # Another client: its own id.
            b.hello()
            other = pb.Request.FromString(fake.frames[-1])
            self.assertEqual(other.client_id, b.client_id)
            self.assertNotEqual(other.client_id, a.client_id)
        finally:
            a.close()
            b.close()
            fake.close()


class _NoPipe:
    """A REQ socket whose connection is not up (a refused CURVE handshake): it has no pipe,
    so a blocking send would wait forever, as one did in CI; a non-blocking one says Again."""

    def __init__(self, sock: zmq.Socket) -> None:
        self._sock = sock

    def send(self, data: bytes, flags: int = 0) -> None:
        if not flags & zmq.NOBLOCK:
            raise AssertionError("a blocking send on a socket that may have no pipe")
        raise zmq.Again()

    def __getattr__(self, name: str):
        return getattr(self._sock, name)


class NoPipeTest(unittest.TestCase):
    """A send that would block counts as a lost attempt: the client retries, never hangs."""

    def test_send_that_would_block_is_retried(self) -> None:
        fake = FakeDaemon(silent=0)
        c = Client(fake.endpoint, timeout_ms=300, retries=3)
        real_open = c._open
        first = [True]

        def open_without_pipe_once() -> None:
            real_open()
            if first[0]:
                first[0] = False
                c._sock = _NoPipe(c._sock)

        try:
            c._open = open_without_pipe_once  # type: ignore[method-assign]
            c._open()
            self.assertEqual(c.hello().server, "fake")
            self.assertEqual((c.counters.attempts, c.counters.retries), (2, 1))
            self.assertEqual(len(fake.frames), 1)  # the lost attempt never left
        finally:
            c.close()
            fake.close()


class SubscriberTest(unittest.TestCase):
    """The stream, joined late: the samples before the first batch are filled by ReadTrace."""

    def test_gap_free_stream_equals_steps(self) -> None:
        assert DAEMON is not None
        c = Client(DAEMON.rpc)
        info = c.create("paper-fig4", stream=True, batch_samples=8)
        seen: list[tuple[float, float, float]] = []  # (t, x, v) from the StepReplies
        step = 0
        for _ in range(30):  # before anyone subscribes: only the ring keeps these
            r = c.step(info.id, step, 1, vp=2.0)
            step = r.step_index
            seen.append((r.t, r.state.x, r.state.v))
        with Subscriber(DAEMON.pub, c) as sub:
            sub.subscribe(info.id, from_seq=0)
            got = []
            for _ in range(120):
                r = c.step(info.id, step, 1, vp=2.0)
                step = r.step_index
                seen.append((r.t, r.state.x, r.state.v))
                got += sub.poll(0)
            next_seq = c.get(info.id).counters.next_seq
            got += sub.drain(info.id, next_seq, timeout_ms=2000)
            st = sub.stats[info.id]
        c.destroy(info.id)
        c.close()
        rows = [s for b in got for s in samples(b)]
        self.assertEqual(next_seq, len(seen))
        self.assertEqual([s.seq for s in rows], list(range(len(seen))))
        self.assertEqual([(s.t, s.x, s.v) for s in rows], seen)
        self.assertGreater(st.batches, 0)
        self.assertGreaterEqual(st.gaps, 1)
        self.assertGreaterEqual(st.filled, 30)
        self.assertEqual(st.lost, 0)
        self.assertEqual(st.next_seq, len(seen))


if __name__ == "__main__":
    unittest.main()
