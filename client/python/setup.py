"""Builds lugre_client with the generated lugre.v1 messages inside the wheel.

The build step runs protoc (Debian's protobuf-compiler) on the schema of the source tree,
../../proto/lugre/v1/lugre.proto, and writes lugre/v1/lugre_pb2.py into the build directory
beside lugre_client: every wheel carries the module of the .proto it was built from, and
nothing generated is ever written into the source tree. The version is the project's
(project(lugred VERSION ...) in ../../CMakeLists.txt). In the environment, PROTOC picks another
protoc and LUGRE_PY_BUILD_DIR moves setuptools' build/ and egg-info out of this folder (the
tests use it). Everything else is in pyproject.toml.
"""
from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

from setuptools import setup
from setuptools.command.build_py import build_py

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent.parent
PROTO_DIR = ROOT / "proto"
PROTO = Path("lugre") / "v1" / "lugre.proto"
PB2 = Path("lugre") / "v1" / "lugre_pb2.py"


def fail(msg: str) -> None:
    sys.stderr.write(f"lugre_client setup.py: {msg}\n")
    raise SystemExit(1)


def project_version() -> str:
    cmake = ROOT / "CMakeLists.txt"
    try:
        m = re.search(r"project\(\s*lugred\s+VERSION\s+([0-9.]+)", cmake.read_text())
    except OSError:
        m = None
    if not m:
        fail(f"cannot read the version from {cmake}: build from the lugred source tree")
    return m.group(1)


def protoc_into(out_dir: Path) -> Path:
    """Runs protoc on proto/lugre/v1/lugre.proto; returns the generated lugre_pb2.py."""
    if not (PROTO_DIR / PROTO).is_file():
        fail(f"{PROTO_DIR / PROTO} not found: lugre_client is built from the lugred source "
             "tree (pip install ./client/python from its top folder)")
    protoc = os.environ.get("PROTOC") or shutil.which("protoc")
    if protoc and not os.access(protoc, os.X_OK):
        fail(f"PROTOC={protoc} is not an executable")
    if not protoc:
        fail("protoc not found: install Debian's protobuf-compiler (apt-get install "
             "protobuf-compiler, or scripts/deps.sh), or set PROTOC to its path")
    cmd = [protoc, f"--proto_path={PROTO_DIR}", f"--python_out={out_dir}", str(PROTO_DIR / PROTO)]
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        fail(f"{' '.join(cmd)} failed ({r.returncode}): {r.stderr.strip()}")
    return out_dir / PB2


class BuildPyWithProto(build_py):
    """build_py, then protoc: lugre/v1/lugre_pb2.py beside lugre_client in build_lib."""

    def run(self) -> None:
        super().run()
        with tempfile.TemporaryDirectory() as tmp:
            generated = protoc_into(Path(tmp))
            dest = Path(self.build_lib) / PB2
            dest.parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(generated, dest)
        self.announce(f"protoc {PROTO} -> {dest}", level=2)

    def get_outputs(self, include_bytecode: bool = True) -> list[str]:
        return super().get_outputs(include_bytecode) + [str(Path(self.build_lib) / PB2)]


def options() -> dict[str, dict[str, str]]:
    where = os.environ.get("LUGRE_PY_BUILD_DIR")
    if not where:
        return {}
    return {"build": {"build_base": os.path.join(where, "build")},
            "egg_info": {"egg_base": where}}


setup(version=project_version(), cmdclass={"build_py": BuildPyWithProto}, options=options())
