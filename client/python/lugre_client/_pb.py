"""The generated lugre.v1 messages (lugre/v1/lugre_pb2.py, made by protoc at build time)."""
from __future__ import annotations

try:
    from lugre.v1 import lugre_pb2 as pb
except ImportError as e:  # pragma: no cover - a setup error, reported plainly
    raise ImportError(
        "lugre_client needs the generated module lugre/v1/lugre_pb2.py: pip install "
        "--no-build-isolation ./client/python builds it in; or, on PYTHONPATH, build the "
        "project (cmake --build build/default makes build/default/client/python/gen) or run "
        "protoc --proto_path=proto --python_out=DIR proto/lugre/v1/lugre.proto and put DIR on "
        f"PYTHONPATH ({e})"
    ) from e

__all__ = ["pb"]
