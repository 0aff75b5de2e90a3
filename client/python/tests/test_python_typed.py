"""Every typed method of lugre_client.Client against a real lugred, and LUGRE_SERVER.

Run by CTest as `python_typed` (client/python/CMakeLists.txt), like test_python_client.py:
/usr/bin/python3 with PYTHONPATH = the generated module and client/python, LUGRED the daemon.
"""
from __future__ import annotations

import math
import os
import unittest
from unittest import mock

from lugre_client import (DEFAULT_ENDPOINT, Client, Linearization, LugreError, LugreTimeout,
                          Subscriber, default_endpoint, pb, samples)
from lugre_client.client import connectable
from lugred_proc import ModuleDaemon

DAEMON = ModuleDaemon()
setUpModule = DAEMON.start
tearDownModule = DAEMON.stop_cleanly


class TypedTest(unittest.TestCase):
    """One test per request: what the typed call sends and what it gives back."""

    def setUp(self) -> None:
        assert DAEMON is not None
        self.c = Client(DAEMON.rpc, timeout_ms=5000)
        self.made: list[int] = []

    def tearDown(self) -> None:
        for sid in self.made:
            try:
                self.c.destroy(sid)
            except LugreError:
                pass  # the test destroyed it
        self.c.close()

    def new(self, **kw: object) -> pb.SessionInfo:
        info = self.c.create(**kw)  # type: ignore[arg-type]
        self.made.append(info.id)
        return info

    def assertCode(self, ctx: unittest.case._AssertRaisesContext, code: int,
                   field: str | None = None) -> None:
        e = ctx.exception
        self.assertIsInstance(e, LugreError)
        self.assertEqual(e.code, code, str(e))
        if field is not None:
            self.assertEqual(e.field, field, str(e))

    def test_create(self) -> None:
        info = self.new(preset="paper-fig4", params={"sigma2": 0.5, "law": "lugre"}, dt=0.02,
                        label="typed-create", idle_timeout_s=600)
        self.assertIsInstance(info, pb.SessionInfo)
        self.assertGreater(info.id, 0)
        self.assertEqual((info.label, info.preset, info.dt, info.step_index),
                         ("typed-create", "paper-fig4", 0.02, 0))
        self.assertEqual(info.idle_timeout_s, 600)
        p = {q.name: q for q in self.c.get(info.id).params}
        self.assertEqual(p["sigma2"].value, 0.5)
        self.assertEqual(p["law"].text, "lugre")
        with self.assertRaises(LugreError) as ctx:
            self.c.create(params={"sigm2": 0.5})
        self.assertCode(ctx, pb.NOT_FOUND)

    def test_destroy(self) -> None:
        sid = self.c.create(label="typed-destroy").id
        info = self.c.destroy(sid)
        self.assertEqual((info.id, info.label), (sid, "typed-destroy"))
        with self.assertRaises(LugreError) as ctx:
            self.c.destroy(sid)
        self.assertCode(ctx, pb.NOT_FOUND, "session_id")

    def test_list(self) -> None:
        a, b = self.new(label="typed-list-a").id, self.new(label="typed-list-b").id
        got = self.c.list()
        self.assertTrue(all(isinstance(s, pb.SessionInfo) for s in got))
        self.assertLessEqual({a, b}, {s.id for s in got})
        self.assertEqual([s.id for s in got], [s.id for s in self.c.list_sessions()])

    def test_get(self) -> None:
        sid = self.new().id
        self.c.step(sid, 0, 10, vp=1.5)
        g = self.c.get(sid)
        self.assertIsInstance(g, pb.GetReply)
        self.assertEqual(g.info.step_index, 10)
        self.assertAlmostEqual(g.info.t, 0.1)
        self.assertEqual(g.inputs.vp, 1.5)
        self.assertEqual(g.counters.steps, 10)
        self.assertIn("sigma0", {p.name for p in g.params})
        with self.assertRaises(LugreError) as ctx:
            self.c.get(987654)
        self.assertCode(ctx, pb.NOT_FOUND, "session_id")

    def test_configure(self) -> None:
        sid = self.new().id
        v0 = self.c.get(sid).info.config_version
        r = self.c.configure(sid, {"Fc": 3.0}, sigma2=0.7)
        self.assertIsInstance(r, pb.ConfigureReply)
        self.assertEqual(r.config_version, v0 + 1)
        self.assertEqual(r.effective_step, 1)  # at the next step boundary
        self.c.step(sid, 0)
        p = {q.name: q.value for q in self.c.get(sid).params}
        self.assertEqual((p["Fc"], p["sigma2"]), (3.0, 0.7))
        with self.assertRaises(LugreError) as ctx:  # all or nothing
            self.c.configure(sid, sigma2=0.1, m=-1.0)
        self.assertCode(ctx, pb.INVALID_ARGUMENT, "params.m")
        self.assertEqual({q.name: q.value for q in self.c.get(sid).params}["sigma2"], 0.7)
        with self.assertRaises(ValueError):
            self.c.configure(sid)

    def test_set_inputs(self) -> None:
        sid = self.new().id
        self.c.step(sid, 0, 4)
        self.assertEqual(self.c.set_inputs(sid, vp=0.25, u=0.5), 5)
        r = self.c.step(sid, 4)
        self.assertEqual((r.inputs.vp, r.inputs.u), (0.25, 0.5))
        with self.assertRaises(LugreError) as ctx:
            self.c.set_inputs(sid, vp=math.nan)
        self.assertCode(ctx, pb.INVALID_ARGUMENT, "vp")
        # one input alone keeps the other, also over a change still waiting for its step
        self.c.set_inputs(sid, vp=0.75)
        self.c.set_inputs(sid, u=-0.5)
        r = self.c.step(sid, 5)
        self.assertEqual((r.inputs.vp, r.inputs.u), (0.75, -0.5))
        with self.assertRaises(ValueError):
            self.c.set_inputs(sid)

    def test_step(self) -> None:
        sid = self.new().id
        r = self.c.step(sid, expected_step=0, count=20, vp=2.0, u=0.1)
        self.assertIsInstance(r, pb.StepReply)
        self.assertEqual(r.step_index, 20)
        self.assertEqual((r.inputs.vp, r.inputs.u), (2.0, 0.1))
        self.assertGreater(r.state.l, 0.0)
        with self.assertRaises(LugreError) as ctx:  # a stale index: not applied
            self.c.step(sid, expected_step=0)
        self.assertCode(ctx, pb.FAILED_PRECONDITION, "expected_step")
        self.assertEqual(ctx.exception.current_step, 20)
        with self.assertRaises(ValueError):
            self.c.step(sid, 20, u=1.0)  # u without vp
        self.assertEqual(self.c.get(sid).info.step_index, 20)

    def test_run(self) -> None:
        sid = self.new(stream=True).id
        r = self.c.run(sid, until=0.5)
        self.assertIsInstance(r, pb.RunReply)
        self.assertEqual(r.target_step, 50)
        self.assertAlmostEqual(r.target_t, 0.5)
        g = self.c.wait_idle(sid, timeout_s=120)
        self.assertEqual(g.info.step_index, 50)
        self.assertFalse(g.info.running)
        with self.assertRaises(LugreError) as ctx:  # behind the session's t
            self.c.run(sid, until=0.2)
        self.assertCode(ctx, pb.FAILED_PRECONDITION, "until")
        # real time: runs on the daemon's clock until stopped
        rt = self.new(mode=pb.REALTIME, realtime_factor=50.0).id
        self.c.run(rt, until=0.0)
        self.assertTrue(self.c.get(rt).info.running)
        self.c.run(rt, stop=True)
        self.assertFalse(self.c.get(rt).info.running)

    def test_reset(self) -> None:
        sid = self.new().id
        self.c.configure(sid, sigma2=0.9)
        self.c.step(sid, 0, 30, vp=0.3)
        info = self.c.reset(sid)
        self.assertIsInstance(info, pb.SessionInfo)
        self.assertEqual((info.step_index, info.t), (0, 0.0))
        g = self.c.get(sid)
        self.assertEqual(g.state.x, 0.0)
        self.assertEqual(g.inputs.vp, 2.0)  # the preset's (paper-fig4 pulls at 2 m/s)
        self.assertEqual({q.name: q.value for q in g.params}["sigma2"], 0.9)  # kept

    def test_snapshot_and_restore(self) -> None:
        sid = self.new().id
        self.c.step(sid, 0, 40, vp=2.0)
        snap = self.c.snapshot(sid)
        self.assertIsInstance(snap, pb.SnapshotReply)
        self.assertEqual(snap.step_index, 40)
        self.assertGreater(len(snap.snapshot), 0)
        ahead = self.c.step(sid, 40, 25)
        # a fork (into a new session) continues exactly as the original did
        fork = self.c.restore(snap, label="typed-fork")
        self.made.append(fork.id)
        self.assertNotEqual(fork.id, sid)
        self.assertEqual((fork.label, fork.step_index), ("typed-fork", 40))
        again = self.c.step(fork.id, 40, 25)
        self.assertEqual(again.state, ahead.state)  # bit for bit: a fork changes nothing
        # into an existing session, from the bytes
        back = self.c.restore(snap.snapshot, into=sid)
        self.assertEqual((back.id, back.step_index), (sid, 40))
        with self.assertRaises(LugreError) as ctx:
            self.c.restore(b"not a snapshot")
        self.assertCode(ctx, pb.INVALID_ARGUMENT)

    def test_read_trace(self) -> None:
        sid = self.new(stream=True).id
        steps = [self.c.step(sid, i, 1, vp=1.0) for i in range(12)]
        tr = self.c.read_trace(sid, from_seq=2, max_samples=5)
        self.assertIsInstance(tr, pb.ReadTraceReply)
        got = list(samples(tr.batch))
        self.assertEqual([s.seq for s in got], [2, 3, 4, 5, 6])
        self.assertEqual(tr.next_seq, 12)
        # sample k is the state after step k
        self.assertEqual([s.x for s in got], [r.state.x for r in steps[2:7]])
        self.assertEqual([s.F for s in got], list(tr.batch.friction))  # the wire's name

    def test_linearize(self) -> None:
        lin = self.c.linearize(preset="paper-fig4")
        self.assertIsInstance(lin, Linearization)
        self.assertEqual(len(lin.jacobian), 4)
        self.assertTrue(all(len(row) == 4 for row in lin.jacobian))
        self.assertEqual(len(lin.eigenvalues), 4)
        self.assertTrue(all(isinstance(e, complex) for e in lin.eigenvalues))
        self.assertEqual(len(lin.characteristic_polynomial), 4)  # cubic of (l, v, z)
        self.assertAlmostEqual(lin.critical_damping, 2 * math.sqrt(2.0 * 1.0))  # k 2, m 1
        # J[x][v] = 1 (x' = v), J[l][v] = -1 (l' = vp - v): rows and columns in (x, l, v, z)
        self.assertEqual((lin.jacobian[0][2], lin.jacobian[1][2]), (1.0, -1.0))
        sid = self.new().id
        at = self.c.linearize(sid, state={"x": 0.0, "l": 0.1, "v": 0.2, "z": 0.0})
        self.assertEqual((at.state.l, at.state.v), (0.1, 0.2))
        self.assertNotEqual(at.eigenvalues, lin.eigenvalues)  # away from the origin
        with self.assertRaises(LugreError) as ctx:
            self.c.linearize(preset="no-such-preset")
        self.assertCode(ctx, pb.NOT_FOUND)

    def test_stats(self) -> None:
        before = self.c.stats()
        self.assertIsInstance(before, pb.StatsReply)
        sid = self.new().id
        self.c.step(sid, 0, 7)
        after = self.c.stats()
        self.assertGreaterEqual(after.steps, before.steps + 7)
        self.assertGreater(after.requests, before.requests)
        self.assertGreaterEqual(after.sessions_created, before.sessions_created + 1)


class ServerEnvTest(unittest.TestCase):
    """LUGRE_SERVER: the endpoint when none is given, for the Client and the Subscriber."""

    def test_default_endpoint(self) -> None:
        self.assertEqual(default_endpoint({}), DEFAULT_ENDPOINT)
        self.assertEqual(default_endpoint({"LUGRE_SERVER": ""}), DEFAULT_ENDPOINT)
        self.assertEqual(default_endpoint({"LUGRE_SERVER": "tcp://h:1"}), "tcp://h:1")

    def test_client_and_subscriber_from_the_environment(self) -> None:
        assert DAEMON is not None
        with mock.patch.dict(os.environ, {"LUGRE_SERVER": DAEMON.rpc}):
            with Client(timeout_ms=5000) as c:
                self.assertEqual(c.endpoint, DAEMON.rpc)
                self.assertTrue(c.hello().server.startswith("lugred"))
                explicit = Client("tcp://127.0.0.1:9", timeout_ms=100, retries=0)
                self.assertEqual(explicit.endpoint, "tcp://127.0.0.1:9")  # an argument wins
                with self.assertRaises(LugreTimeout):
                    explicit.hello()
                explicit.close()
                with Subscriber() as sub:  # asks $LUGRE_SERVER where the stream is
                    self.assertEqual(sub.endpoint, DAEMON.pub)
                with Subscriber(client=c) as sub:
                    self.assertEqual(sub.endpoint, DAEMON.pub)
        with mock.patch.dict(os.environ, {"LUGRE_SERVER": ""}):
            with Client(timeout_ms=100, retries=0) as c:
                self.assertEqual(c.endpoint, DEFAULT_ENDPOINT)

    def test_connectable(self) -> None:
        self.assertEqual(connectable("tcp://*:5556", "tcp://host:5555"), "tcp://host:5556")
        self.assertEqual(connectable("tcp://0.0.0.0:7", "tcp://10.0.0.2:5"), "tcp://10.0.0.2:7")
        self.assertEqual(connectable("tcp://127.0.0.1:6", "tcp://h:5"), "tcp://127.0.0.1:6")
        self.assertEqual(connectable("ipc:///tmp/x", "tcp://h:5"), "ipc:///tmp/x")


if __name__ == "__main__":
    unittest.main()
