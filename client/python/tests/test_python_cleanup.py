"""`with Client(...) as c:` destroys the sessions the client created when the block ends,
however it ends (normally, an exception, KeyboardInterrupt, a real SIGINT of a program), but
not those it destroyed, handed over with `keep()` or made with `create(..., keep=True)`; a
Client not used as a context manager leaves its sessions, as before. Against a real lugred;
the sessions left are read by a second client (List)."""
from __future__ import annotations

import os
import select
import signal
import subprocess
import sys
import textwrap
import time
import unittest

from lugred_proc import Daemon, ModuleDaemon

from lugre_client import Client, LugreError, pb

DEADLINE_S = 60.0  # generous: a state waited on, not a measurement
DAEMON = ModuleDaemon()
setUpModule = DAEMON.start
tearDownModule = DAEMON.stop_cleanly


def ids() -> set[int]:
    """The sessions on the daemon now, seen by a client of its own (a plain one)."""
    assert DAEMON is not None
    c = Client(DAEMON.rpc, timeout_ms=5000)
    try:
        return {s.id for s in c.list()}
    finally:
        c.close()


def destroy(sid: int) -> None:
    """Destroys a session with a client of its own (LugreError when there is none)."""
    assert DAEMON is not None
    c = Client(DAEMON.rpc, timeout_ms=5000)
    try:
        c.destroy(sid)
    finally:
        c.close()


class CleanupTest(unittest.TestCase):
    def setUp(self) -> None:
        assert DAEMON is not None
        self.rpc = DAEMON.rpc

    def test_block_end_destroys_what_it_created(self) -> None:
        with Client(self.rpc, timeout_ms=5000) as c:
            a = c.create("paper-fig4", label="owned").id
            kept = c.create("paper-fig4", label="kept", keep=True).id
            handed = c.create("paper-fig4", label="handed").id
            self.assertEqual(c.keep(handed), handed)
            fork = c.restore(c.snapshot(a), label="fork").id
            gone = c.create("paper-fig4").id
            c.destroy(gone)
            c.restore(c.snapshot(a), into=kept)  # restoring into a kept one does not own it
            self.assertEqual(c.owned, (a, fork))
            self.assertLessEqual({a, kept, handed, fork}, ids())
        left = ids()
        self.assertNotIn(a, left)
        self.assertNotIn(fork, left)
        self.assertIn(kept, left)
        self.assertIn(handed, left)
        for sid in (kept, handed):
            destroy(sid)

    def test_exception_and_keyboard_interrupt(self) -> None:
        for exc in (RuntimeError("the block's own"), KeyboardInterrupt()):
            with self.subTest(exc=type(exc).__name__):
                made = []
                with self.assertRaises(type(exc)) as cm:
                    with Client(self.rpc, timeout_ms=5000) as c:
                        made.append(c.create("paper-fig4").id)
                        made.append(c.create("paper-fig4").id)
                        raise exc
                self.assertIs(cm.exception, exc)  # not hidden by the clean-up
                self.assertFalse(set(made) & ids())

    def test_already_gone_is_not_an_error(self) -> None:
        with Client(self.rpc, timeout_ms=5000) as c:
            sid = c.create("paper-fig4").id
            destroy(sid)  # someone else destroys it first
        self.assertNotIn(sid, ids())
        with self.assertRaises(LugreError) as cm:  # and destroy() of a gone one still says so
            destroy(sid)
        self.assertEqual(cm.exception.code, pb.NOT_FOUND)

    def test_plain_client_leaves_its_sessions(self) -> None:
        c = Client(self.rpc, timeout_ms=5000)
        sid = c.create("paper-fig4").id
        c.close()
        self.assertIn(sid, ids())
        destroy(sid)

    def test_sigint_of_a_program(self) -> None:
        """Ctrl-C of a program blocked inside `with Client(...)`: its session is gone after."""
        prog = textwrap.dedent("""
            import sys, time
            from lugre_client import Client
            with Client(sys.argv[1], timeout_ms=5000) as c:
                print(c.create("paper-fig4", label="sigint").id, flush=True)
                while True:
                    time.sleep(0.05)
        """)
        p = subprocess.Popen([sys.executable, "-c", prog, self.rpc], stdout=subprocess.PIPE,
                             stderr=subprocess.PIPE, text=True, env=dict(os.environ))
        try:
            ready, _, _ = select.select([p.stdout], [], [], DEADLINE_S)
            self.assertTrue(ready, "the program made no session")
            sid = int(p.stdout.readline())
            self.assertIn(sid, ids())
            p.send_signal(signal.SIGINT)
            _, err = p.communicate(timeout=DEADLINE_S)
        finally:
            if p.poll() is None:
                p.kill()
                p.wait()
        self.assertNotEqual(p.returncode, 0)
        self.assertIn("KeyboardInterrupt", err)
        self.assertNotIn(sid, ids())

    def test_dead_daemon_does_not_hang_the_exit(self) -> None:
        d = Daemon()
        t0 = time.monotonic()
        with self.assertRaises(ValueError):
            with Client(d.rpc, timeout_ms=2000, retries=1) as c:
                c.create("paper-fig4")
                d.kill()
                raise ValueError("the block's own")
        # the clean-up asked at most once: about one attempt's patience, or the 1.5 s it
        # takes to see the daemon gone; said, not asserted (the machine may be loaded)
        sys.stderr.write(f"exit of a block whose daemon was killed: "
                         f"{time.monotonic() - t0:.2f} s\n")


if __name__ == "__main__":
    unittest.main()
