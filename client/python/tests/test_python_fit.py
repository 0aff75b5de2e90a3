"""Client.fit and the fit-job calls against a real lugred (docs/fit.md, "In the daemon").

Run by CTest as `python_fit` (client/python/CMakeLists.txt): /usr/bin/python3 with
PYTHONPATH = the generated module and client/python, LUGRED the daemon, LUGRE the CLI (it
simulates the trace and gives the in-process answer to compare with).
"""
from __future__ import annotations

import csv
import json
import os
import subprocess
import tempfile
import time
import unittest

from lugre_client import Client, LugreError, pb
from lugred_proc import Daemon, need

DAEMON: Daemon | None = None
TRACE: dict[str, list[float]] = {}
TMP = tempfile.TemporaryDirectory()
START = {"sigma1": 140.0}  # the truth of paper-sigma2-0.2 is 107


def setUpModule() -> None:
    global DAEMON
    lugre = need(os.environ.get("LUGRE", ""), "LUGRE (the lugre CLI)")
    path = os.path.join(TMP.name, "sim.csv")
    subprocess.run([lugre, "simulate", "--preset", "paper-sigma2-0.2", "--until", "4",
                    "--rtol", "1e-10", "--atol", "1e-12", "--quiet", "--csv", path],
                   check=True, stdout=subprocess.DEVNULL)
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    for col in ("t", "x", "v", "l"):
        TRACE[col] = [float(r[col]) for r in rows]
    with open(os.path.join(TMP.name, "xvl.csv"), "w") as f:
        f.write("t,x,v,l\n")
        for i in range(len(rows)):
            f.write(",".join(rows[i][c] for c in ("t", "x", "v", "l")) + "\n")
    DAEMON = Daemon()


def tearDownModule() -> None:
    if DAEMON is not None:
        assert DAEMON.stop() == 0, "lugred did not stop cleanly on SIGTERM"
    TMP.cleanup()


class FitTest(unittest.TestCase):
    def setUp(self) -> None:
        assert DAEMON is not None
        self.c = Client(DAEMON.rpc, timeout_ms=5000)

    def tearDown(self) -> None:
        self.c.close()

    def test_fit_equals_cli(self) -> None:
        seen: list[pb.FitStatusReply] = []
        got = self.c.fit(TRACE, "sigma1,Fc", preset="paper-sigma2-0.2", params=START, starts=2,
                         progress=seen.append, poll_s=0.05)
        self.assertTrue(got["converged"], got)
        self.assertAlmostEqual(got["parameters"]["sigma1"]["value"] / 107, 1, delta=1e-3)
        self.assertTrue(seen and seen[-1].state == pb.FIT_DONE)
        # the CLI on the embedded server: the same object but for the seconds
        out = subprocess.run([os.environ["LUGRE"], "fit", os.path.join(TMP.name, "xvl.csv"),
                              "--preset", "paper-sigma2-0.2", "--set", "sigma1=140",
                              "--free", "sigma1,Fc", "--starts", "2", "--json", "--quiet"],
                             check=True, capture_output=True, text=True).stdout
        want = json.loads(out)
        for d in (got, want):
            d.pop("seconds")
        self.assertEqual(got, want)

    def test_cancel_and_owner(self) -> None:
        job = self.c.fit_start(TRACE, ["sigma0", "sigma1", "Fc", "Fs", "vs", "m"],
                               preset="paper-sigma2-0.2", params=START, starts=64, stages=1,
                               max_iterations=100000)
        deadline = time.monotonic() + 120
        while self.c.fit_status(job).iterations < 1:
            self.assertLess(time.monotonic(), deadline, "the job made no iteration")
            time.sleep(0.02)
        # another client neither sees nor cancels it
        with Client(DAEMON.rpc) as other:  # type: ignore[union-attr]
            with self.assertRaises(LugreError) as ctx:
                other.fit_cancel(job)
            self.assertEqual(ctx.exception.code, pb.NOT_FOUND)
            self.assertEqual(ctx.exception.field, "job_id")
        self.assertFalse(self.c.fit_status(job).cancel_requested)
        self.assertTrue(self.c.fit_cancel(job).cancel_requested)
        while (st := self.c.fit_status(job)).state == pb.FIT_RUNNING:
            self.assertLess(time.monotonic(), deadline, "the job did not stop")
            time.sleep(0.02)
        self.assertEqual(st.state, pb.FIT_CANCELLED)
        self.assertEqual(st.result.reason, "cancelled")
        self.assertEqual(len(st.result.parameters), 6)

    def test_bad_input(self) -> None:
        cases = [
            ({k: v for k, v in TRACE.items() if k != "t"}, "sigma1", "columns"),
            (dict(TRACE, x=[float("nan")] * len(TRACE["t"])), "sigma1", "columns.x"),
            (dict(TRACE, t=list(reversed(TRACE["t"]))), "sigma1", "columns.t"),
            (TRACE, "sigmaX", "free"),
        ]
        for cols, free, field in cases:
            with self.subTest(field=field), self.assertRaises(LugreError) as ctx:
                self.c.fit(cols, free, preset="paper-sigma2-0.2", params=START)
            self.assertEqual(ctx.exception.code, pb.INVALID_ARGUMENT, str(ctx.exception))
            self.assertEqual(ctx.exception.field, field, str(ctx.exception))
        with self.assertRaises(LugreError) as ctx:
            self.c.fit(TRACE, "sigma1", preset="paper-sigma2-0.2", params=START,
                       bounds={"sigma1": (3000, 4000)})
        self.assertEqual((ctx.exception.code, ctx.exception.field),
                         (pb.INVALID_ARGUMENT, "bounds"))


if __name__ == "__main__":
    unittest.main()
