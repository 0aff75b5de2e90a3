"""`pip install ./client/python` offline into a fresh venv, and the installed client at work.

Run by CTest as `python_package`. A venv made by Debian's /usr/bin/python3 with
--system-site-packages (python3-zmq, python3-protobuf, python3-setuptools, python3-wheel), and
`pip install --no-index ./client/python`, with pip's build isolation (the plain command) and with
--no-build-isolation: nothing is downloaded (--no-index: a missing build requirement or
dependency fails at once instead of reaching for the network). Then, with no PYTHONPATH: the wheel's lugre/v1/lugre_pb2.py
is byte for byte the one protoc makes in the build tree from the same .proto (LUGRE_PY_PB2),
a small controller made of typed calls runs against lugred, and so does the example. Without
protoc the build fails with a message that names it.
"""
from __future__ import annotations

import json
import os
import subprocess
import tempfile
import textwrap
import unittest
from pathlib import Path

from lugred_proc import Daemon

HERE = Path(__file__).resolve().parent
PKG = HERE.parent
BUILD_PB2 = os.environ.get("LUGRE_PY_PB2", "")
SYSTEM_PYTHON = os.environ.get("LUGRE_PYTHON3", "/usr/bin/python3")

CONTROLLER = textwrap.dedent("""
    import json, sys
    import lugre_client
    from lugre_client import Client
    with Client(sys.argv[1], timeout_ms=5000) as c:
        s = c.create("paper-fig4", {"sigma2": 0.5}, label="pip", stream=True)
        step, x, xs = s.step_index, 0.0, []
        for _ in range(100):                       # lockstep: vp from a P law on x
            r = c.step(s.id, expected_step=step, count=1, vp=2.0 * (0.2 - x))
            step, x = r.step_index, r.state.x
            xs.append(x)
        c.configure(s.id, Fc=3.0)
        snap = c.snapshot(s.id)
        fork = c.restore(snap, label="pip-fork")
        lin = c.linearize(s.id)
        c.run(fork.id, until=2.0)
        g = c.wait_idle(fork.id, timeout_s=120)
        c.reset(s.id)
        tr = c.read_trace(s.id, from_seq=0, max_samples=5)
        out = dict(module=lugre_client.__file__, steps=step, x=xs[-1],
                   sessions=sorted(i.id for i in c.list()), fork=fork.id,
                   fork_t=g.info.t, eig=len(lin.eigenvalues), stats=c.stats().steps)
        c.destroy(fork.id)
        c.destroy(s.id)
    print(json.dumps(out))
""")


def clean_env(**extra: str) -> dict[str, str]:
    """The environment without PYTHONPATH and pip's settings (no index, no config)."""
    env = {k: v for k, v in os.environ.items()
           if k != "PYTHONPATH" and not k.startswith("PIP_")}
    env.update(PIP_CONFIG_FILE=os.devnull, PYTHONDONTWRITEBYTECODE="1", **extra)
    return env


class PackageTest(unittest.TestCase):
    tmp: tempfile.TemporaryDirectory
    venv: Path
    py: Path

    @classmethod
    def setUpClass(cls) -> None:
        cls.tmp = tempfile.TemporaryDirectory(prefix="lugre-pip-")
        cls.venv = Path(cls.tmp.name) / "venv"
        subprocess.run([SYSTEM_PYTHON, "-m", "venv", "--system-site-packages", str(cls.venv)],
                       check=True, timeout=300, env=clean_env())
        cls.py = cls.venv / "bin" / "python"

    @classmethod
    def tearDownClass(cls) -> None:
        cls.tmp.cleanup()

    def pip_install(self, *flags: str, **env: str) -> subprocess.CompletedProcess[str]:
        build_dir = tempfile.mkdtemp(dir=self.tmp.name, prefix="build-")
        cmd = [str(self.py), "-m", "pip", "install", *flags, "--no-index", "--no-cache-dir",
               str(PKG)]
        return subprocess.run(cmd, capture_output=True, text=True, timeout=600,
                              env=clean_env(LUGRE_PY_BUILD_DIR=build_dir, **env))

    def test_1_install_and_use(self) -> None:
        r = self.pip_install()  # isolated: the backend takes Debian's setuptools, asks for none
        self.assertEqual(r.returncode, 0, f"pip install failed:\n{r.stdout}\n{r.stderr}")
        r = self.pip_install("--no-build-isolation", "--force-reinstall", "--no-deps")
        self.assertEqual(r.returncode, 0, f"pip install --no-build-isolation failed:\n"
                                          f"{r.stdout}\n{r.stderr}")
        # dependencies are Debian's, seen through --system-site-packages: pip check has
        # nothing to say about this package (other system packages are not ours to judge)
        chk = subprocess.run([str(self.py), "-m", "pip", "check"], capture_output=True,
                             text=True, timeout=120, env=clean_env())
        self.assertNotIn("lugre-client", chk.stdout + chk.stderr)
        where = subprocess.run(
            [str(self.py), "-c", "import lugre.v1.lugre_pb2 as m, lugre_client as c; "
             "print(m.__file__); print(c.__file__)"],
            capture_output=True, text=True, timeout=60, cwd=self.tmp.name, env=clean_env())
        self.assertEqual(where.returncode, 0, where.stderr)
        pb2, init = where.stdout.split()
        site = str(self.venv)
        self.assertTrue(pb2.startswith(site) and init.startswith(site), where.stdout)
        if BUILD_PB2:  # in step with the .proto: the same bytes as protoc's in the build tree
            self.assertEqual(Path(pb2).read_bytes(), Path(BUILD_PB2).read_bytes())

        d = Daemon()
        try:
            run = subprocess.run([str(self.py), "-c", CONTROLLER, d.rpc], capture_output=True,
                                 text=True, timeout=300, cwd=self.tmp.name, env=clean_env())
            self.assertEqual(run.returncode, 0, run.stderr)
            out = json.loads(run.stdout)
            self.assertTrue(out["module"].startswith(site))
            self.assertEqual(out["steps"], 100)
            self.assertEqual(out["eig"], 4)
            self.assertAlmostEqual(out["fork_t"], 2.0)
            self.assertEqual(len(out["sessions"]), 2)
            self.assertGreaterEqual(out["stats"], 100)
            ex = subprocess.run(
                [str(self.py), str(PKG / "examples" / "dwell_controller.py"), "--json",
                 "--station", "0.5:1"],
                capture_output=True, text=True, timeout=300, cwd=self.tmp.name,
                env=clean_env(LUGRE_SERVER=d.rpc))
            self.assertEqual(ex.returncode, 0, ex.stdout + ex.stderr)
            self.assertTrue(json.loads(ex.stdout)["ok"])
        finally:
            self.assertEqual(d.stop(), 0)

    def test_2_no_protoc_is_a_clear_error(self) -> None:
        empty = tempfile.mkdtemp(dir=self.tmp.name, prefix="nopath-")
        r = self.pip_install("--force-reinstall", "--no-deps", PATH=empty)
        self.assertNotEqual(r.returncode, 0)
        self.assertIn("protoc not found", r.stdout + r.stderr)
        self.assertIn("protobuf-compiler", r.stdout + r.stderr)
        r = self.pip_install("--no-build-isolation", "--force-reinstall", "--no-deps",
                             PROTOC="/nonexistent/protoc")
        self.assertNotEqual(r.returncode, 0)
        self.assertIn("PROTOC=/nonexistent/protoc is not an executable", r.stdout + r.stderr)


if __name__ == "__main__":
    unittest.main()
