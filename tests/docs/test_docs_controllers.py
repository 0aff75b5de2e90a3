"""docs/controllers.md, run: every code block of the guide against a real lugred.

The CTest test `docs_controllers` (tests/CMakeLists.txt). The blocks are extracted into a
temporary folder (extract_blocks.py: every fenced block must name its file) and taken in the
guide's order: `sh` blocks run with bash -eu there, `python` blocks with the venv the guide's
pip-install.sh makes, and the other blocks (the C source, the CMakeLists.txt) must be used by a
later `sh` block. Blocks run against a lugred on free loopback ports (LUGRE_SERVER); a block
marked `env=curve` against a second lugred with CURVE, made from the keys of the guide's
keys.sh.

Where the library comes from:
- LUGRE_DOCS_PREFIX set: an installed prefix (its lugred, lugre, pkg-config files and CMake
  package); the C controller is built from the guide with pkg-config and with CMake.
- else, LUGRE_DOCS_INSTALL=1 (the default preset): `cmake --install LUGRE_BUILD_DIR` into a
  temporary prefix first, then as above.
- else (the sanitize preset): the build tree only. The blocks that build against $PREFIX are
  skipped (said on stderr); the C controller is DOCS_C_BIN, which CMake built from the guide's
  block against the build tree's library.
DOCS_C_BIN is run against the daemon in every case.
"""
from __future__ import annotations

import os
import re
import shutil
import socket
import subprocess
import sys
import tempfile
import time
import unittest
from pathlib import Path

import lugred_proc
from extract_blocks import Block, parse, write
from lugred_proc import Daemon

SRC = Path(os.environ.get("LUGRE_SOURCE_DIR", Path(__file__).resolve().parents[2]))
GUIDE = SRC / "docs" / "controllers.md"
BUILD = os.environ.get("LUGRE_BUILD_DIR", "")
C_BIN = os.environ.get("DOCS_C_BIN", "")
GIVEN_PREFIX = os.environ.get("LUGRE_DOCS_PREFIX", "")
INSTALL = os.environ.get("LUGRE_DOCS_INSTALL", "0") == "1"
BLOCK_TIMEOUT = 600  # [s] generous: pip builds a wheel, cmake configures a project
FS, KP = 5.88, 200.0  # paper-fig4's stiction force [N] and the guide's kp [N/m]


class GuideTest(unittest.TestCase):
    tmp: tempfile.TemporaryDirectory
    work: Path
    prefix: Path | None
    bindir: Path

    @classmethod
    def setUpClass(cls) -> None:
        cls.tmp = tempfile.TemporaryDirectory(prefix="lugre-docs-")
        root = Path(cls.tmp.name)
        cls.work = root / "work"
        cls.prefix = None
        if GIVEN_PREFIX:
            cls.prefix = Path(GIVEN_PREFIX).resolve()
        elif INSTALL and BUILD:
            cls.prefix = root / "prefix"
            subprocess.run(["cmake", "--install", BUILD, "--prefix", str(cls.prefix)],
                           check=True, capture_output=True, timeout=BLOCK_TIMEOUT)
        if cls.prefix is not None:
            cls.bindir = cls.prefix / "bin"
        else:
            cls.bindir = Path(lugred_proc.need(lugred_proc.LUGRED, "LUGRED")).parent
        lugred_proc.LUGRED = str(cls.bindir / "lugred")  # the daemon of the same tree
        how = "given" if GIVEN_PREFIX else "installed here" if cls.prefix else "none: build tree"
        sys.stderr.write(f"--- prefix {cls.prefix or '-'} ({how}); lugred {lugred_proc.LUGRED}\n")
        cls.daemons: list[Daemon] = []

    @classmethod
    def tearDownClass(cls) -> None:
        for d in cls.daemons:
            d.kill()
        cls.tmp.cleanup()

    def env(self, daemon: Daemon) -> dict[str, str]:
        """What a reader's shell would have: PATH to the installed programs, PREFIX,
        LUGRED_SRC, LUGRE_SERVER; nothing of the test's PYTHONPATH, pip settings or keys."""
        drop = ("PYTHONPATH", "LUGRE_SERVER_KEY", "LUGRE_KEY", "PKG_CONFIG_PATH")
        env = {k: v for k, v in os.environ.items() if k not in drop and not k.startswith("PIP_")}
        env.update(PATH=f"{self.bindir}:{os.environ.get('PATH', '/usr/bin:/bin')}",
                   LUGRED_SRC=str(SRC), LUGRE_SERVER=daemon.rpc, PYTHONDONTWRITEBYTECODE="1",
                   # offline and out of the source tree; the guide's commands stay as written
                   PIP_CONFIG_FILE=os.devnull, PIP_NO_INDEX="1",
                   LUGRE_PY_BUILD_DIR=str(Path(self.tmp.name) / "pybuild"))
        if self.prefix is not None:
            env["PREFIX"] = str(self.prefix)
        return env

    def daemon(self, *extra: str) -> Daemon:
        d = Daemon(*extra, log_dir=self.tmp.name)
        self.daemons.append(d)
        return d

    def run_block(self, b: Block, daemon: Daemon) -> None:
        if b.lang == "sh":
            cmd = ["bash", "-eu", b.file]
        else:
            py = self.work / "venv" / "bin" / "python"
            self.assertTrue(py.exists(), f"{b.file}: no venv yet (the guide installs the "
                                         "client before its first Python block)")
            cmd = [str(py), b.file]
        r = subprocess.run(cmd, cwd=self.work, env=self.env(daemon), capture_output=True,
                           text=True, timeout=BLOCK_TIMEOUT)
        sys.stderr.write(f"--- {GUIDE.name}:{b.line} {b.file}: exit {r.returncode}\n"
                         f"{r.stdout}{r.stderr}")
        self.assertEqual(r.returncode, 0, f"{GUIDE.name}:{b.line}: {b.file} failed:\n"
                                          f"{r.stdout}\n{r.stderr}\nlugred log:\n{daemon.log()}")

    def test_guide(self) -> None:
        blocks = parse(GUIDE)
        write(blocks, self.work)
        names = [b.file for b in blocks]
        for want in ("controller.c", "controller.py", "run-curve.sh"):
            self.assertIn(want, names)
        if self.prefix is None:  # the controller built from the guide against the build tree
            shutil.copy(lugred_proc.need(C_BIN, "DOCS_C_BIN"), self.work / "controller")
        plain = self.daemon()
        curve: Daemon | None = None
        ran: list[str] = []
        for i, b in enumerate(blocks):
            if b.lang not in ("sh", "python"):  # a file: a later sh block must use it
                later = "".join(x.text for x in blocks[i + 1:] if x.lang == "sh")
                self.assertTrue(b.file in later or b.file == "CMakeLists.txt" and
                                "cmake -S ." in later, f"{b.file}: no later block uses it")
                continue
            if "$PREFIX" in b.text and self.prefix is None:
                sys.stderr.write(f"--- {b.file}: skipped, no installed prefix (build tree)\n")
                continue
            if b.attrs.get("env") == "curve":
                if curve is None:
                    curve = self.daemon("--secret-key", str(self.work / "server_secret"),
                                        "--keys-dir", str(self.work / "keys"))
                self.run_block(b, curve)
            else:
                self.assertNotIn("env", b.attrs, f"{b.file}: unknown env={b.attrs.get('env')}")
                self.run_block(b, plain)
            ran.append(b.file)
        self.assertIsNotNone(curve, "no block ran against the CURVE daemon")
        if self.prefix is not None:
            self.assertIn("build-pkgconfig.sh", ran)
            self.assertIn("build-cmake.sh", ran)
        for d in list(self.daemons):
            self.assertEqual(d.stop(), 0, "lugred did not stop cleanly")
            self.daemons.remove(d)

    def test_build_tree_controller(self) -> None:
        """The guide's C block, built by CMake against the build tree's library."""
        exe = lugred_proc.need(C_BIN, "DOCS_C_BIN")
        d = self.daemon()
        r = subprocess.run([exe], env=self.env(d), capture_output=True, text=True,
                           timeout=BLOCK_TIMEOUT)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        m = re.search(r"x = (-?[0-9.]+) m", r.stdout)
        self.assertIsNotNone(m, r.stdout)
        assert m is not None
        # what the guide claims: it stops within Fs / kp (5.88 N / 200 N/m), about 3 cm
        self.assertLessEqual(abs(float(m.group(1)) - 1.0), FS / KP)
        self.assertEqual(d.stop(), 0)
        self.daemons.remove(d)

    def py_env(self, daemon_rpc: str) -> dict[str, str]:
        """The build tree's lugre_client for the guide's Python programs, outside the venv."""
        env = dict(os.environ, LUGRE_SERVER=daemon_rpc, PYTHONDONTWRITEBYTECODE="1")
        env["PYTHONPATH"] = f"{SRC / 'client' / 'python'}:{Path(BUILD) / 'client/python/gen'}"
        for k in ("LUGRE_SERVER_KEY", "LUGRE_KEY"):
            env.pop(k, None)
        return env

    def test_no_daemon_fails_fast(self) -> None:
        """The guide's C and Python controllers against a port nothing listens on: a clear
        message and exit 1, no traceback (the time it takes is printed, not asserted)."""
        blocks = {b.file: b for b in parse(GUIDE)}
        work = Path(self.tmp.name) / "nodaemon"
        write(list(blocks.values()), work)
        with socket.socket() as sk:  # a loopback port that nothing listens on
            sk.bind(("127.0.0.1", 0))
            ep = f"tcp://127.0.0.1:{sk.getsockname()[1]}"
        for name, cmd in (("controller", [lugred_proc.need(C_BIN, "DOCS_C_BIN")]),
                          ("controller.py", [sys.executable, str(work / "controller.py")])):
            t0 = time.monotonic()
            r = subprocess.run(cmd, env=self.py_env(ep), capture_output=True, text=True,
                               timeout=BLOCK_TIMEOUT)
            took = time.monotonic() - t0
            self.assertEqual(r.returncode, 1, r.stdout + r.stderr)
            self.assertIn(f"no reply from {ep}", r.stderr)
            self.assertNotIn("Traceback", r.stderr)
            sys.stderr.write(f"--- {name} without a daemon: exit 1 after {took:.2f} s\n")

    def test_realtime_daemon_killed(self) -> None:
        """realtime.py with its daemon SIGKILLed once its session exists: the words, exit 1,
        no traceback."""
        blocks = {b.file: b for b in parse(GUIDE)}
        work = Path(self.tmp.name) / "killed"
        write(list(blocks.values()), work)
        d = self.daemon()
        p = subprocess.Popen([sys.executable, str(work / "realtime.py")], env=self.py_env(d.rpc),
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        sys.path[:0] = self.py_env(d.rpc)["PYTHONPATH"].split(":")  # as the program has it
        from lugre_client import Client  # pylint: disable=import-outside-toplevel
        with Client(d.rpc) as c:  # its session exists: it runs for 0.3 s of wall time at least
            end = time.monotonic() + BLOCK_TIMEOUT
            while not any(s.label == "my-realtime-controller" for s in c.list()):
                self.assertLess(time.monotonic(), end, "realtime.py made no session")
                time.sleep(0.01)
        d.kill()
        t0 = time.monotonic()
        out, err = p.communicate(timeout=BLOCK_TIMEOUT)
        took = time.monotonic() - t0
        self.daemons.remove(d)
        self.assertEqual(p.returncode, 1, out + err)
        self.assertIn(f"lugred at {d.rpc} stopped answering", err)
        self.assertNotIn("Traceback", err)
        sys.stderr.write(f"--- realtime.py: exit 1 {took:.2f} s after the kill\n")


if __name__ == "__main__":
    unittest.main()
