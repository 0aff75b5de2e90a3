"""The Python client when the daemon goes away or refuses: a daemon SIGKILLed under a Client
and under a Subscriber raises LugreGone ("lugred at EP stopped answering"), a LugreTimeout;
a plaintext Client of a CURVE daemon raises LugreRefused saying that it wants CURVE keys; a
Client.session() block that ends by an exception (Ctrl-C's too) destroys its session.
The time from the kill to the exception is printed as a figure, never asserted."""
from __future__ import annotations

import sys
import tempfile
import time
import unittest
from pathlib import Path

from lugred_proc import Daemon, keygen

from lugre_client import (STOPPED_ANSWERING, Client, LugreGone, LugreRefused, LugreTimeout,
                          Subscriber, pb)

DEADLINE_S = 60.0  # generous: a state waited on, not a measurement


class GoneTest(unittest.TestCase):
    def test_client_call(self) -> None:
        d = Daemon()
        with Client(d.rpc) as c:
            s = c.create("paper-fig4")
            self.assertEqual(c.down_ms(), 0)
            d.kill()
            t0 = time.monotonic()
            with self.assertRaises(LugreGone) as cm:
                c.get(s.id)
            took = time.monotonic() - t0
            self.assertIn(STOPPED_ANSWERING.format(d.rpc), str(cm.exception))
            self.assertIsInstance(cm.exception, LugreTimeout)
            self.assertGreater(c.down_ms(), 0)
        sys.stderr.write(f"detection: Client.get raised LugreGone {took:.2f} s after the kill\n")

    def test_subscriber_poll(self) -> None:
        d = Daemon()
        with Client(d.rpc) as c, Subscriber(client=c) as sub:
            s = c.create("paper-fig4", mode=pb.REALTIME, realtime_factor=10.0, stream=True)
            sub.subscribe(s.id, from_seq=0)
            c.run(s.id)
            end = time.monotonic() + DEADLINE_S
            got = 0
            while got == 0 and time.monotonic() < end:
                got = len(sub.poll(100))
            self.assertGreater(got, 0)
            d.kill()
            t0 = time.monotonic()
            with self.assertRaises(LugreGone) as cm:
                while time.monotonic() < t0 + DEADLINE_S:
                    sub.poll(100)
            took = time.monotonic() - t0
            self.assertIn(STOPPED_ANSWERING.format(d.rpc), str(cm.exception))
        sys.stderr.write(f"detection: Subscriber.poll raised LugreGone {took:.2f} s after the "
                         "kill\n")

    def test_session_context_cleans_up(self) -> None:
        """Client.session(): the session is destroyed when the block ends by an exception,
        KeyboardInterrupt included (what Ctrl-C raises)."""
        d = Daemon()
        try:
            with Client(d.rpc) as c:
                for exc in (KeyboardInterrupt, ValueError):
                    with self.assertRaises(exc):
                        with c.session("paper-fig4", label="tmp") as s:
                            c.step(s.id, expected_step=0, count=10)
                            self.assertEqual(len(c.list()), 1)
                            raise exc()
                    self.assertEqual(c.list(), [])
        finally:
            self.assertEqual(d.stop(), 0)

    def test_plaintext_client_of_curve_daemon(self) -> None:
        with tempfile.TemporaryDirectory(prefix="lugre-gone-") as tmp:
            keygen(Path(tmp) / "server")
            (Path(tmp) / "keys").mkdir()
            d = Daemon("--secret-key", str(Path(tmp) / "server_secret"), "--keys-dir",
                       str(Path(tmp) / "keys"))
            try:
                with Client(d.rpc, timeout_ms=2000, retries=1) as c:
                    with self.assertRaises(LugreRefused) as cm:
                        c.hello()
                    self.assertIn("CURVE keys", str(cm.exception))
            finally:
                self.assertEqual(d.stop(), 0)


if __name__ == "__main__":
    unittest.main()
