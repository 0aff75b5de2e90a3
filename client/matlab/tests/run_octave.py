#!/usr/bin/env python3
"""Runs one Octave test script of the Octave/MATLAB client against lugred on loopback.

    run_octave.py TEST.m [--curve] [--install]

The daemon (LUGRED) is started on free loopback ports (client/python/tests/lugred_proc.py)
and named to the script by LUGRE_SERVER (requests) and LUGRE_PUB (stream). With --curve a
second daemon runs with CURVE: keys made by `lugre keygen` (LUGRE) in a temporary folder, the
client's public key in its allowlist; the script gets LUGRE_CURVE_SERVER, LUGRE_TEST_SERVER_CERT
(the daemon's public certificate), LUGRE_TEST_KEY (the client's NAME) and LUGRE_TEST_OTHER_KEY
(a pair the daemon does not know): docs/security.md's layout. With --install the build tree is installed with
`cmake --install` into a temporary prefix (LUGRE_BUILD_DIR) and the script runs on the
installed folder PREFIX/share/lugre/matlab instead of the build tree's (LUGRE_MATLAB_DIR).

octave-cli runs with --no-gui --no-history (without --no-history Octave 7 prints a spurious
"ignoring const execution_exception" at exit). The script fails the test by raising an error;
the daemons must still be alive afterwards and stop cleanly. Without octave-cli the test is
skipped (exit 77) unless LUGRE_TESTS_NO_SKIP=1. In the sanitize preset LUGRE_OCTAVE_PRELOAD
names the sanitizer runtimes octave-cli preloads (the MEX there is built with ASan and UBSan).
"""
from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import lugred_proc
from lugred_proc import Daemon, keygen

HERE = Path(__file__).resolve().parent
SKIP = 77
TIMEOUT_S = 900  # generous: a loaded machine


def octave() -> str:
    exe = os.environ.get("OCTAVE_CLI") or shutil.which("octave-cli") or ""
    if exe and os.access(exe, os.X_OK):
        return exe
    why = "octave-cli not found (Debian: octave; scripts/deps.sh installs it)"
    if os.environ.get("LUGRE_TESTS_NO_SKIP") == "1":
        print(f"FAILED (LUGRE_TESTS_NO_SKIP is set, so no skip): {why}", file=sys.stderr)
        sys.exit(1)
    print(f"SKIPPED: {why}", file=sys.stderr)
    sys.exit(SKIP)


def octave_str(s: str) -> str:
    return "'" + s.replace("'", "''") + "'"


def main(argv: list[str]) -> int:
    args = [a for a in argv if not a.startswith("--")]
    flags = {a for a in argv if a.startswith("--")}
    if len(args) != 1 or flags - {"--curve", "--install"}:
        print(__doc__, file=sys.stderr)
        return 2
    script = (HERE / args[0]).resolve()
    exe = octave()
    tmp = tempfile.TemporaryDirectory(prefix="lugre-octave-")
    root = Path(tmp.name)
    mdir = os.environ.get("LUGRE_MATLAB_DIR", "")
    env = {k: v for k, v in os.environ.items()
           if k not in ("LUGRE_SERVER_KEY", "LUGRE_KEY", "LUGRE_SERVER")}
    if "--install" in flags:
        prefix = root / "prefix"
        subprocess.run(["cmake", "--install", os.environ["LUGRE_BUILD_DIR"], "--prefix",
                        str(prefix)], check=True, capture_output=True, timeout=600)
        mdir = str(prefix / "share" / "lugre" / "matlab")
        env["LUGRE_TEST_PREFIX"] = str(prefix)
    daemons = []
    try:
        d = Daemon(log_dir=str(root))
        daemons.append(d)
        env.update(LUGRE_SERVER=d.rpc, LUGRE_PUB=d.pub, LUGRE_TEST_TMP=str(root))
        if "--curve" in flags:
            keys = root / "keys"
            (keys / "controllers").mkdir(parents=True)
            for name in ("server", "alice", "mallory"):
                keygen(root / name)
            shutil.copy(root / "alice", keys / "controllers" / "alice.key")
            cd = Daemon("--secret-key", str(root / "server_secret"), "--keys-dir", str(keys),
                        log_dir=str(root))
            daemons.append(cd)
            env.update(LUGRE_CURVE_SERVER=cd.rpc, LUGRE_TEST_SERVER_CERT=str(root / "server"),
                       LUGRE_TEST_KEY=str(root / "alice"),
                       LUGRE_TEST_OTHER_KEY=str(root / "mallory"))
        preload = os.environ.get("LUGRE_OCTAVE_PRELOAD", "")
        if preload:
            # the sanitize preset: octave is not built with the sanitizers, so their runtimes
            # must come first in its process for the MEX and liblugre-client; leaks are not
            # checked there (octave's own allocations at exit are not this project's)
            env["LD_PRELOAD"] = preload
            env["ASAN_OPTIONS"] = ":".join(
                x for x in (env.get("ASAN_OPTIONS", ""), "detect_leaks=0") if x)
        paths = [mdir, str(HERE), str(HERE.parent / "examples")]
        code = ("".join(f"addpath({octave_str(p)}); " for p in paths) +
                f"try, run({octave_str(str(script))}); "
                "catch e, fprintf(2, 'FAILED: %s: %s\\n', e.identifier, e.message); "
                "for i = 1:numel(e.stack), fprintf(2, '  at %s line %d\\n', e.stack(i).name, "
                "e.stack(i).line); end; exit(1); end; exit(0);")
        r = subprocess.run([exe, "--no-gui", "--no-history", "--no-window-system", "--quiet",
                            "--eval", code], cwd=root, env=env, timeout=TIMEOUT_S)
        for dm in daemons:
            if dm.proc.poll() is not None:
                print(f"lugred died during the test; its log:\n{dm.log()}", file=sys.stderr)
                return 1
        if r.returncode != 0:
            for dm in daemons:
                print(f"--- lugred log ({dm.rpc}):\n{dm.log()}", file=sys.stderr)
            return 1
        for dm in list(daemons):
            daemons.remove(dm)
            if dm.stop() != 0:
                return 1
        return 0
    finally:
        for dm in daemons:
            dm.kill()
        tmp.cleanup()


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
