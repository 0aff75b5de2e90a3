"""CURVE keys for the client and the subscriber: czmq certificate files and Z85 text.

``lugre keygen NAME`` (and czmq's ``zcert_save``) write a key pair as two ZPL text files (ZeroMQ
RFC 4): ``NAME`` holds the public key, ``NAME_secret`` the public and the secret key::

    #   ZeroMQ CURVE **Secret** Certificate        (comment lines start with '#')
    metadata
        name = "alice"
    curve
        public-key = "<40 characters of Z85>"
        secret-key = "<40 characters of Z85>"       (only in NAME_secret)

This reader follows the C one (``cert/cert.c``, the daemon's and the C clients'): four spaces
of indentation per level, ``name`` or ``name = value`` with the value quoted ("..." or '...',
no escapes) or bare up to the next blank, ``#`` comments on their own line or after an item; the
``curve`` section with its ``public-key`` is required, ``metadata`` is optional, anything else
is skipped. A secret certificate's public key must be the one its secret key gives. Keys are
32 bytes written as 40 characters of Z85 (ZeroMQ RFC 32).

``CurveKeys.load(server_key, key)`` resolves what the C tools take as ``--server-key FILE|Z85``
and ``--key NAME`` (``client/keys.c``); with ``environ=os.environ`` missing arguments come from
``LUGRE_SERVER_KEY`` and ``LUGRE_KEY`` as they do for every C program.

Python strings cannot be wiped: a secret key read here stays in memory until it is collected.
"""
from __future__ import annotations

import os
import stat
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Literal, Union

import zmq

Z85_ALPHABET = ("0123456789abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ"
                ".-:+=^!/*?&<>()[]{}@%$#")
Z85_KEY_LEN = 40          # characters of a 32-byte key in Z85
MAX_CERT_BYTES = 65536    # larger files are refused (as in the C reader)
MAX_NAME = 64             # longest ZPL name
MAX_VALUE = 256           # longest value
_NAME_CHARS = frozenset("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789$-_@.&+/")
_Z85_INDEX = {c: i for i, c in enumerate(Z85_ALPHABET)}

Kind = Literal["public", "secret", "any"]
PathArg = Union[str, "os.PathLike[str]"]


class CertificateError(ValueError):
    """A key or certificate that cannot be used: the message names the file (or the argument),
    the line and the rule, e.g. ``alice_secret: line 9: secret-key: not a key (39 characters;
    want 40 of Z85)``."""


def is_z85_key(text: object) -> bool:
    """True when text is exactly 40 characters of the Z85 alphabet that decode to a key
    (every group of five stays below 2**32, as zmq_z85_decode requires)."""
    if not isinstance(text, str) or len(text) != Z85_KEY_LEN:
        return False
    for g in range(0, Z85_KEY_LEN, 5):
        value = 0
        for ch in text[g:g + 5]:
            i = _Z85_INDEX.get(ch)
            if i is None:
                return False
            value = value * 85 + i
        if value > 0xFFFFFFFF:
            return False
    return True


def public_of(secret_key: str) -> str:
    """The public key (Z85) that belongs to a secret key (Z85), computed by libzmq."""
    if not is_z85_key(secret_key):
        raise CertificateError("secret key: not 40 characters of Z85")
    try:
        return zmq.curve_public(secret_key.encode("ascii")).decode("ascii")
    except zmq.ZMQError as e:  # libzmq without CURVE
        raise CertificateError(f"cannot derive a public key: {e}") from e


@dataclass(frozen=True)
class Certificate:
    """A parsed certificate: keys in Z85 (``secret_key`` "" for a public certificate), the
    metadata ``name`` ("" when there is none) and the file it came from (or None)."""

    public_key: str
    secret_key: str = field(default="", repr=False)
    name: str = ""
    path: str | None = None

    @property
    def is_secret(self) -> bool:
        return bool(self.secret_key)


def _line_item(line: str, lineno: int) -> tuple[int, str, str | None] | None:
    """One ZPL line as (depth, name, value or None); None for a blank or comment line."""
    if line.endswith("\r"):
        line = line[:-1]
    n = len(line)
    i = 0
    while i < n and line[i] == " ":
        i += 1
    if i == n or line[i] == "#":
        return None
    if line[i] == "\t":
        raise CertificateError(f"line {lineno}: tab in the indentation (ZPL indents by 4 spaces)")
    if i % 4:
        raise CertificateError(f"line {lineno}: indentation of {i} spaces is not a multiple of 4")
    depth = i // 4
    start = i
    while i < n and line[i] in _NAME_CHARS:
        i += 1
    name = line[start:i]
    if not name:
        raise CertificateError(f"line {lineno}: expected a name, found byte 0x{ord(line[i]):02x}")
    if len(name) > MAX_NAME:
        raise CertificateError(f"line {lineno}: name longer than {MAX_NAME} characters")
    while i < n and line[i] in " \t":
        i += 1
    value: str | None = None
    if i < n and line[i] == "=":
        i += 1
        while i < n and line[i] in " \t":
            i += 1
        if i < n and line[i] in "\"'":
            quote = line[i]
            end = line.find(quote, i + 1)
            if end < 0:
                raise CertificateError(f"line {lineno}: {name}: the quoted value does not end")
            value = line[i + 1:end]
            i = end + 1
        else:
            start = i
            while i < n and line[i] not in " \t":
                i += 1
            value = line[start:i]
        if len(value) > MAX_VALUE:
            raise CertificateError(f"line {lineno}: value longer than {MAX_VALUE} characters")
        while i < n and line[i] in " \t":
            i += 1
    if i < n and line[i] != "#":
        raise CertificateError(f"line {lineno}: unexpected text after {name}")
    return depth, name, value


def parse_certificate(text: str | bytes, kind: Kind = "any", *,
                      path: str | None = None) -> Certificate:
    """Parses certificate text. ``kind``: "public" (a secret-key must be absent: what an
    allowlist holds), "secret" (secret-key required), "any" (either). Raises CertificateError
    naming the line and the rule (prefixed with ``path`` when given)."""
    if kind not in ("public", "secret", "any"):
        raise ValueError(f"kind {kind!r}: want 'public', 'secret' or 'any'")
    try:
        return _parse(text, kind, path)
    except CertificateError as e:
        if path is None:
            raise
        raise CertificateError(f"{path}: {e}") from None


def _parse(text: str | bytes, kind: Kind, path: str | None) -> Certificate:
    raw = isinstance(text, bytes)
    if isinstance(text, bytes):
        if len(text) > MAX_CERT_BYTES:
            raise CertificateError(f"{len(text)} bytes: larger than a certificate can be "
                                   f"({MAX_CERT_BYTES})")
        # Byte for byte, as the C reader sees it; only metadata values are read as UTF-8.
        text = text.decode("latin-1")
    if not text:
        raise CertificateError("empty certificate")
    if len(text) > MAX_CERT_BYTES:
        raise CertificateError(f"{len(text)} characters: larger than a certificate can be "
                               f"({MAX_CERT_BYTES})")
    if "\0" in text:
        raise CertificateError("a NUL byte: not a text file")
    sections: list[str] = []  # names of the open sections by depth
    depth = -1
    have_curve = False
    public_key = secret_key = name = ""
    for lineno, line in enumerate(text.split("\n"), 1):
        item = _line_item(line, lineno)
        if item is None:
            continue
        d, key, value = item
        if d > depth + 1:
            raise CertificateError(f"line {lineno}: {key} is indented deeper than a child of "
                                   "the line above")
        depth = d
        del sections[d:]
        sections.append(key)
        if d == 0 and key == "curve":
            have_curve = True
        if d != 1:
            continue
        if sections[0] == "curve" and key in ("public-key", "secret-key"):
            if (public_key if key == "public-key" else secret_key):
                raise CertificateError(f"line {lineno}: {key} given twice")
            if value is None:
                raise CertificateError(f"line {lineno}: {key} has no value")
            if not is_z85_key(value):
                raise CertificateError(f"line {lineno}: {key}: not a key ({len(value)} "
                                       f"characters; want {Z85_KEY_LEN} of Z85)")
            if key == "public-key":
                public_key = value
            else:
                secret_key = value
        elif sections[0] == "metadata" and key == "name":
            name = value or ""
            if raw:
                name = name.encode("latin-1").decode("utf-8", "replace")
    if not have_curve:
        raise CertificateError("no curve section")
    if not public_key:
        raise CertificateError("the curve section has no public-key")
    if kind == "secret" and not secret_key:
        raise CertificateError("the curve section has no secret-key (a public certificate, "
                               "not NAME_secret)")
    if kind == "public" and secret_key:
        raise CertificateError("holds a secret-key: give the public certificate NAME, never "
                               "NAME_secret")
    if secret_key and public_of(secret_key) != public_key:
        raise CertificateError("secret-key does not belong to public-key")
    return Certificate(public_key, secret_key, name, path)


def load_certificate(path: PathArg, kind: Kind = "any") -> Certificate:
    """Reads and parses a certificate file (a regular file of at most 64 KiB). Raises
    CertificateError starting with the path: unreadable, missing, not a regular file, or a
    parse error."""
    p = os.fspath(path)
    try:
        fd = os.open(p, os.O_RDONLY | os.O_CLOEXEC | os.O_NOCTTY | os.O_NONBLOCK)
    except OSError as e:
        raise CertificateError(f"{p}: {e.strerror}") from None
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode):
            raise CertificateError(f"{p}: not a regular file")
        if st.st_size > MAX_CERT_BYTES:
            raise CertificateError(f"{p}: too large for a certificate")
        chunks: list[bytes] = []
        size = 0
        while size <= MAX_CERT_BYTES:  # the file may grow under us: read one byte too many
            b = os.read(fd, MAX_CERT_BYTES + 1 - size)
            if not b:
                break
            chunks.append(b)
            size += len(b)
    except OSError as e:
        raise CertificateError(f"{p}: {e.strerror}") from None
    finally:
        os.close(fd)
    return parse_certificate(b"".join(chunks), kind, path=p)


@dataclass(frozen=True)
class CurveKeys:
    """What a CURVE client needs: the daemon's public key and this client's key pair (Z85).
    The secret key is left out of ``repr``."""

    server_key: str
    public_key: str
    secret_key: str = field(repr=False)

    def __post_init__(self) -> None:
        for what in ("server_key", "public_key", "secret_key"):
            if not is_z85_key(getattr(self, what)):
                raise CertificateError(f"{what}: not 40 characters of Z85")
        if public_of(self.secret_key) != self.public_key:
            raise CertificateError("the secret key does not belong to the public key")

    @classmethod
    def load(cls, server_key: PathArg | Certificate | None = None,
             key: PathArg | Certificate | tuple[str, str] | None = None, *,
             environ: Mapping[str, str] | None = None) -> "CurveKeys | None":
        """The keys from what the C tools take (``client/keys.c``):

        - ``server_key``: the daemon's certificate file (public or secret: only its public key
          is taken), or its 40-character Z85 key; a path that exists is read as a file.
        - ``key``: ``NAME`` of a pair written by ``lugre keygen NAME``: reads ``NAME_secret``
          and, when the public file ``NAME`` is there, checks it holds the same public key
          (``NAME_secret`` itself is taken too); or a ``(public, secret)`` pair of Z85 keys, or
          a secret Certificate.
        - ``environ`` (e.g. ``os.environ``): what is not given (None or "") comes from
          ``LUGRE_SERVER_KEY`` and ``LUGRE_KEY``.

        None when neither is given (no CURVE); CertificateError when only one is, or a key
        or file is bad.
        """
        flags = environ is not None
        if environ is not None:
            if server_key is None or server_key == "":
                server_key = environ.get("LUGRE_SERVER_KEY") or None
            if key is None or key == "":
                key = environ.get("LUGRE_KEY") or None
        if server_key == "":
            server_key = None
        if key == "":
            key = None
        if server_key is None and key is None:
            return None
        if server_key is None or key is None:
            if flags:
                raise CertificateError(
                    "CURVE needs both the server's public key (--server-key or "
                    "LUGRE_SERVER_KEY) and a key pair of this client (--key NAME or LUGRE_KEY)")
            raise CertificateError("CURVE needs both the server's public key (server_key) and "
                                   "a key pair of this client (key)")
        skey = _server_key(server_key)
        pub, sec = _key_pair(key)
        return cls(skey, pub, sec)


def _server_key(server: PathArg | Certificate) -> str:
    if isinstance(server, Certificate):
        return server.public_key
    if not isinstance(server, str) or os.path.exists(server):
        try:
            return load_certificate(server, "any").public_key
        except CertificateError as e:
            raise CertificateError(f"server key {e}") from None
    if is_z85_key(server):
        return server
    raise CertificateError(f"server key {server[:60]!r}: neither a certificate file nor 40 "
                           "characters of Z85")


def _key_pair(key: PathArg | Certificate | tuple[str, str]) -> tuple[str, str]:
    if isinstance(key, Certificate):
        if not key.secret_key:
            raise CertificateError(f"key {key.path or key.name or key.public_key}: a public "
                                   "certificate, not NAME_secret")
        return key.public_key, key.secret_key
    if isinstance(key, tuple):
        if len(key) != 2 or not all(is_z85_key(k) for k in key):
            raise CertificateError("key: want (public, secret), two keys of 40 characters "
                                   "of Z85")
        if public_of(key[1]) != key[0]:
            raise CertificateError("key: the secret key does not belong to the public key")
        return key[0], key[1]
    name = os.fspath(key)
    secret_path, public_path = name + "_secret", name
    if not os.path.exists(secret_path) and len(name) > 7 and name.endswith("_secret"):
        secret_path, public_path = name, None  # given NAME_secret itself
    try:
        sec = load_certificate(secret_path, "secret")
    except CertificateError as e:
        hint = "" if os.path.exists(secret_path) else \
            " (--key NAME reads NAME_secret, as written by `lugre keygen NAME`)"
        raise CertificateError(f"key {e}{hint}") from None
    if public_path is not None and os.path.exists(public_path):
        try:
            pub = load_certificate(public_path, "any")
        except CertificateError as e:
            raise CertificateError(f"key {e}") from None
        if pub.public_key != sec.public_key:
            raise CertificateError(f"key {public_path}: its public key is not the one of "
                                   f"{secret_path}")
    return sec.public_key, sec.secret_key


def apply(sock: zmq.Socket, keys: CurveKeys | None) -> None:
    """Makes sock a CURVE client with keys (nothing when None). Before connect."""
    if keys is None:
        return
    sock.setsockopt(zmq.CURVE_SERVERKEY, keys.server_key.encode("ascii"))
    sock.setsockopt(zmq.CURVE_PUBLICKEY, keys.public_key.encode("ascii"))
    sock.setsockopt(zmq.CURVE_SECRETKEY, keys.secret_key.encode("ascii"))


def resolve(curve: "CurveKeys | None", server_key: PathArg | Certificate | None,
            key: PathArg | Certificate | tuple[str, str] | None) -> "CurveKeys | None":
    """The keys of a socket's constructor: ``curve`` already loaded, or ``server_key`` and
    ``key`` to load (both or neither), not both ways; None: plaintext."""
    if curve is not None and (server_key is not None or key is not None):
        raise ValueError("give either curve or server_key and key, not both")
    if curve is not None and not isinstance(curve, CurveKeys):
        raise TypeError("curve must be a CurveKeys")
    if curve is not None or server_key is not None or key is not None:
        require_curve()
    return curve if curve is not None else CurveKeys.load(server_key, key)


def require_curve() -> None:
    """Raises CertificateError when this libzmq cannot do CURVE."""
    if not zmq.has("curve"):
        raise CertificateError(f"libzmq {zmq.zmq_version()} was built without CURVE "
                               "(libsodium): it cannot connect to a CURVE daemon")


__all__ = [
    "Certificate", "CertificateError", "CurveKeys", "is_z85_key", "load_certificate",
    "parse_certificate", "public_of", "Z85_ALPHABET",
]
