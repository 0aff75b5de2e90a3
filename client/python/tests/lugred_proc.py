"""Helpers of the Python tests: lugred as a child process, keys made by `lugre keygen`.

LUGRED and LUGRE (environment, set by CTest) are the daemon's and the CLI's paths. A daemon
started here binds port "*" on 127.0.0.1 (free ports; it prints which), writes its log to a
file, and is killed when the test process dies (PR_SET_PDEATHSIG), so a test that fails or is
killed by CTest's timeout leaves no daemon behind.
"""
from __future__ import annotations

import ctypes
import os
import select
import signal
import subprocess
import sys
import tempfile
import unittest
from pathlib import Path

LUGRED = os.environ.get("LUGRED", "")
LUGRE = os.environ.get("LUGRE", "")

_PR_SET_PDEATHSIG = 1


def _die_with_parent() -> None:  # runs in the child between fork and exec
    try:
        ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, int(signal.SIGKILL))
    except (OSError, AttributeError):
        pass


def need(path: str, what: str) -> str:
    if not path or not os.access(path, os.X_OK):
        raise unittest.SkipTest(f"{what}={path!r} is not an executable")
    return path


class Daemon:
    """lugred as a child process on free loopback ports (it binds port "*" and says which)."""

    def __init__(self, *extra: str, log_dir: str | None = None) -> None:
        need(LUGRED, "LUGRED")
        self._tmp = None if log_dir else tempfile.TemporaryDirectory(prefix="lugred-py-")
        self.log_path = Path(log_dir or self._tmp.name) / f"lugred-{os.getpid()}-{id(self)}.log"
        self._log = self.log_path.open("w+")
        self.proc = subprocess.Popen(
            [LUGRED, "--rpc", "tcp://127.0.0.1:*", "--pub", "tcp://127.0.0.1:*",
             "--log-level", "warn", *extra],
            stdout=subprocess.PIPE, stderr=self._log, text=True, preexec_fn=_die_with_parent)
        try:
            ready, _, _ = select.select([self.proc.stdout], [], [], 30)
            line = self.proc.stdout.readline() if ready else ""
            fields = dict(f.split("=", 1) for f in line.split() if "=" in f)
            if "rpc" not in fields or "pub" not in fields:
                raise RuntimeError(f"lugred did not start: stdout {line!r}, log {self.log()!r}")
        except BaseException:
            self.kill()
            raise
        self.rpc, self.pub = fields["rpc"], fields["pub"]

    def log(self) -> str:
        self._log.flush()
        return self.log_path.read_text(errors="replace")

    def kill(self) -> None:
        if self.proc.poll() is None:
            self.proc.kill()
        self.proc.wait()
        self._close()

    def _close(self) -> None:
        if self.proc.stdout:
            self.proc.stdout.close()
        if not self._log.closed:
            self._log.close()
        if self._tmp is not None:
            self._tmp.cleanup()
            self._tmp = None

    def stop(self) -> int:
        """SIGTERM, then the exit status (0: a clean stop); SIGKILL after 20 s."""
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
        try:
            self.proc.wait(timeout=20)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
        if self.proc.returncode != 0:
            sys.stderr.write(f"lugred exit status {self.proc.returncode}; its log:\n{self.log()}\n")
        rc = self.proc.returncode
        self._close()
        return rc


def keygen(path: Path) -> None:
    """`lugre keygen PATH`: PATH (public) and PATH_secret."""
    r = subprocess.run([need(LUGRE, "LUGRE"), "keygen", str(path)], capture_output=True,
                       text=True, timeout=60)
    if r.returncode != 0:
        raise RuntimeError(f"lugre keygen {path} failed ({r.returncode}): {r.stderr}")


class ModuleDaemon:
    """One lugred for a whole test module: started by the module's setUpModule, stopped by its
    tearDownModule, which fails unless lugred stops cleanly on SIGTERM. Once started it reads as
    the Daemon it holds (DAEMON.rpc, DAEMON.log(), ...)::

        DAEMON = ModuleDaemon()
        setUpModule = DAEMON.start
        tearDownModule = DAEMON.stop_cleanly
    """

    def __init__(self, *extra: str) -> None:
        self._extra = extra
        self._daemon: Daemon | None = None

    def start(self) -> None:
        self._daemon = Daemon(*self._extra)

    def stop_cleanly(self) -> None:
        if self._daemon is not None:
            daemon, self._daemon = self._daemon, None
            assert daemon.stop() == 0, "lugred did not stop cleanly on SIGTERM"

    def __getattr__(self, name: str):
        daemon = self.__dict__.get("_daemon")
        if daemon is None:
            raise AttributeError(f"the module's lugred is not running (no {name})")
        return getattr(daemon, name)
