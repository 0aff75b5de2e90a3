"""docs/matlab.md, run: every code block of the guide with Debian's octave-cli against lugred.

The CTest test `docs_matlab` (client/matlab/tests/CMakeLists.txt). The build tree is installed
with `cmake --install LUGRE_BUILD_DIR` into a temporary prefix ($PREFIX of the guide), the
blocks are extracted into a temporary folder (extract_blocks.py: every fenced block must name
its file) and taken in the guide's order: `sh` blocks run there with bash -eu, the `octave`
blocks are files a later `sh` block must run. Blocks run against a lugred on free loopback
ports (LUGRE_SERVER); a block marked `env=curve` against a second lugred with CURVE, made from
the keys of the guide's keys.sh. Without octave-cli the test is skipped (exit 77) unless
LUGRE_TESTS_NO_SKIP=1.
"""
from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tempfile
import unittest
from pathlib import Path

from extract_blocks import parse, write
from lugred_proc import Daemon

SRC = Path(os.environ.get("LUGRE_SOURCE_DIR", Path(__file__).resolve().parents[2]))
GUIDE = SRC / "docs" / "matlab.md"
BUILD = os.environ.get("LUGRE_BUILD_DIR", "")
BLOCK_TIMEOUT = 600  # [s] generous: a loaded machine


class GuideTest(unittest.TestCase):
    def test_guide(self) -> None:
        with tempfile.TemporaryDirectory(prefix="lugre-docs-matlab-") as tmp:
            root = Path(tmp)
            prefix = root / "prefix"
            subprocess.run(["cmake", "--install", BUILD, "--prefix", str(prefix)], check=True,
                           capture_output=True, timeout=BLOCK_TIMEOUT)
            work = root / "work"
            blocks = parse(GUIDE)
            write(blocks, work)
            names = [b.file for b in blocks]
            for want in ("first_steps.m", "errors.m", "position.m", "live.m", "curve.m",
                         "run-curve.sh"):
                self.assertIn(want, names)
            daemons: list[Daemon] = []
            try:
                plain = Daemon(log_dir=tmp)
                daemons.append(plain)
                curve: Daemon | None = None
                for i, b in enumerate(blocks):
                    if b.lang != "sh":  # a file: a later sh block must run it
                        later = "".join(x.text for x in blocks[i + 1:] if x.lang == "sh")
                        self.assertIn(b.file, later, f"{b.file}: no later block runs it")
                        continue
                    d = plain
                    if b.attrs.get("env") == "curve":
                        if curve is None:
                            curve = Daemon("--secret-key", str(work / "server_secret"),
                                           "--keys-dir", str(work / "keys"), log_dir=tmp)
                            daemons.append(curve)
                        d = curve
                    else:
                        self.assertNotIn("env", b.attrs, f"{b.file}: unknown env")
                    self.run_block(b, work, prefix, d)
                self.assertIsNotNone(curve, "no block ran against the CURVE daemon")
                for d in list(daemons):
                    daemons.remove(d)
                    self.assertEqual(d.stop(), 0, "lugred did not stop cleanly")
            finally:
                for d in daemons:
                    d.kill()

    def run_block(self, b, work: Path, prefix: Path, daemon: Daemon) -> None:
        # what a reader's shell would have: PATH to the installed programs, PREFIX and
        # LUGRE_SERVER; none of the test's keys
        drop = ("LUGRE_SERVER_KEY", "LUGRE_KEY", "PYTHONPATH")
        env = {k: v for k, v in os.environ.items() if k not in drop}
        env.update(PATH=f"{prefix / 'bin'}:{os.environ.get('PATH', '/usr/bin:/bin')}",
                   PREFIX=str(prefix), LUGRE_SERVER=daemon.rpc)
        r = subprocess.run(["bash", "-eu", b.file], cwd=work, env=env, capture_output=True,
                           text=True, timeout=BLOCK_TIMEOUT)
        sys.stderr.write(f"--- {GUIDE.name}:{b.line} {b.file}: exit {r.returncode}\n"
                         f"{r.stdout[-4000:]}{r.stderr[-4000:]}")
        self.assertEqual(r.returncode, 0, f"{GUIDE.name}:{b.line}: {b.file} failed:\n"
                         f"{r.stdout}\n{r.stderr}\nlugred log:\n{daemon.log()}")


if __name__ == "__main__":
    exe = shutil.which("octave-cli")
    if not exe:
        why = "octave-cli not found (Debian: octave; scripts/deps.sh installs it)"
        if os.environ.get("LUGRE_TESTS_NO_SKIP") == "1":
            print(f"FAILED (LUGRE_TESTS_NO_SKIP is set, so no skip): {why}", file=sys.stderr)
            sys.exit(1)
        print(f"SKIPPED: {why}", file=sys.stderr)
        sys.exit(77)
    unittest.main()
