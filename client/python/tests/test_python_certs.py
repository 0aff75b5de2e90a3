"""lugre_client.curve: the certificate reader on files made by `lugre keygen`, and bad ones.

Run by CTest as python_certs with LUGRE = the lugre CLI (for keygen, and to check that the C
reader, cert/cert.c through `lugre --server-key`, accepts and refuses the same files). No daemon.
By hand: LUGRE=build/default/bin/lugre \
  PYTHONPATH=build/default/client/python/gen:client/python \
  /usr/bin/python3 client/python/tests/test_python_certs.py -v
"""
from __future__ import annotations

import os
import re
import subprocess
import tempfile
import unittest
from pathlib import Path

import zmq
import zmq.utils.z85

from lugre_client import (Certificate, CertificateError, Client, CurveKeys, Subscriber,
                          is_z85_key, load_certificate, parse_certificate)
from lugre_client.curve import public_of
from lugred_proc import LUGRE, keygen, need


def cert_text(public: str, secret: str | None = None, name: str = "x") -> str:
    text = f'metadata\n    name = "{name}"\ncurve\n    public-key = "{public}"\n'
    if secret is not None:
        text += f'    secret-key = "{secret}"\n'
    return text


class KeygenFilesTest(unittest.TestCase):
    """What `lugre keygen NAME` writes reads back, with the right kinds."""

    @classmethod
    def setUpClass(cls) -> None:
        need(LUGRE, "LUGRE")
        cls.tmp = tempfile.TemporaryDirectory(prefix="lugre-py-certs-")
        cls.dir = Path(cls.tmp.name)
        for n in ("alice", "bob", "server"):
            keygen(cls.dir / n)

    @classmethod
    def tearDownClass(cls) -> None:
        cls.tmp.cleanup()

    def p(self, name: str) -> str:
        return str(self.dir / name)

    def test_public_and_secret_files(self) -> None:
        pub = load_certificate(self.p("alice"))
        sec = load_certificate(self.p("alice_secret"), "secret")
        self.assertEqual(pub.name, "alice")
        self.assertEqual(sec.name, "alice")
        self.assertTrue(is_z85_key(pub.public_key))
        self.assertFalse(pub.is_secret)
        self.assertEqual(pub.secret_key, "")
        self.assertTrue(sec.is_secret)
        self.assertEqual(sec.public_key, pub.public_key)
        self.assertEqual(public_of(sec.secret_key), pub.public_key)
        self.assertEqual(pub.path, self.p("alice"))
        self.assertNotIn(sec.secret_key, repr(sec))  # never printed by accident
        # The keys are what libzmq uses.
        self.assertEqual(zmq.curve_public(sec.secret_key.encode()).decode(), pub.public_key)
        # What keygen printed is in the file (it says "public key <Z85>" on stdout).
        self.assertEqual(load_certificate(self.p("alice"), "public").public_key, pub.public_key)

    def test_kinds(self) -> None:
        with self.assertRaisesRegex(CertificateError, r"alice: .*no secret-key.*NAME_secret"):
            load_certificate(self.p("alice"), "secret")
        with self.assertRaisesRegex(CertificateError, r"alice_secret: holds a secret-key"):
            load_certificate(self.p("alice_secret"), "public")
        self.assertTrue(load_certificate(self.p("alice_secret"), "any").is_secret)
        with self.assertRaises(ValueError):
            load_certificate(self.p("alice"), "private")  # type: ignore[arg-type]

    def test_keys_like_the_c_tools(self) -> None:
        alice = load_certificate(self.p("alice_secret"))
        server = load_certificate(self.p("server"))
        for skey in (self.p("server"), self.p("server_secret"), server.public_key, server):
            for key in (self.p("alice"), self.p("alice_secret"),
                        (alice.public_key, alice.secret_key), alice):
                k = CurveKeys.load(skey, key)
                assert k is not None
                self.assertEqual((k.server_key, k.public_key, k.secret_key),
                                 (server.public_key, alice.public_key, alice.secret_key))
                self.assertNotIn(alice.secret_key, repr(k))
        self.assertIsNone(CurveKeys.load(None, None))
        self.assertIsNone(CurveKeys.load("", "", environ={}))
        env = {"LUGRE_SERVER_KEY": self.p("server"), "LUGRE_KEY": self.p("alice")}
        k = CurveKeys.load(None, None, environ=env)
        assert k is not None
        self.assertEqual(k.public_key, alice.public_key)
        # flags before the environment
        k = CurveKeys.load(None, self.p("bob"), environ=env)
        assert k is not None
        self.assertEqual(k.public_key, load_certificate(self.p("bob")).public_key)

    def test_key_errors(self) -> None:
        server = self.p("server")
        with self.assertRaisesRegex(CertificateError, "CURVE needs both.*--server-key"):
            CurveKeys.load(server, None, environ={})
        with self.assertRaisesRegex(CertificateError, "CURVE needs both"):
            CurveKeys.load(None, self.p("alice"))
        with self.assertRaisesRegex(CertificateError,
                                    r"key .*nobody_secret: No such file.*lugre keygen NAME"):
            CurveKeys.load(server, self.p("nobody"))
        with self.assertRaisesRegex(CertificateError,
                                    r"server key 'nosuch': neither a certificate file nor 40"):
            CurveKeys.load("nosuch", self.p("alice"))
        with self.assertRaisesRegex(CertificateError, r"server key .*: not a regular file"):
            CurveKeys.load(str(self.dir), self.p("alice"))
        with self.assertRaisesRegex(CertificateError, r"key .*/broken: no curve section"):
            CurveKeys.load(server, self._pair_with_public("broken", "garbage\n"))
        with self.assertRaisesRegex(CertificateError,
                                    r"its public key is not the one of .*mixed_secret"):
            CurveKeys.load(server, self._pair_with_public(
                "mixed", (self.dir / "bob").read_text()))
        (self.dir / "pubonly_secret").write_text((self.dir / "alice").read_text())
        with self.assertRaisesRegex(CertificateError, r"key .*/pubonly_secret: .*no secret-key"):
            CurveKeys.load(server, self.p("pubonly"))  # NAME_secret holds no secret
        alice = load_certificate(self.p("alice_secret"))
        bob = load_certificate(self.p("bob_secret"))
        with self.assertRaisesRegex(CertificateError, "does not belong"):
            CurveKeys.load(server, (alice.public_key, bob.secret_key))
        with self.assertRaisesRegex(CertificateError, "want \\(public, secret\\)"):
            CurveKeys.load(server, (alice.public_key, "short"))
        with self.assertRaisesRegex(CertificateError, "a public certificate"):
            CurveKeys.load(server, load_certificate(self.p("alice")))
        # The client and the subscriber refuse before anything is sent.
        with self.assertRaisesRegex(CertificateError, "nobody_secret"):
            Client("tcp://127.0.0.1:9", server_key=server, key=self.p("nobody"))
        with self.assertRaisesRegex(CertificateError, "CURVE needs both"):
            Subscriber("tcp://127.0.0.1:9", server_key=server)
        keys = CurveKeys.load(server, self.p("alice"))
        for make in (Client, Subscriber):  # the same rules for both (curve.resolve)
            with self.assertRaisesRegex(ValueError, "not both"):
                make("tcp://127.0.0.1:9", server_key=server, key=self.p("alice"), curve=keys)
            with self.assertRaisesRegex(TypeError, "must be a CurveKeys"):
                make("tcp://127.0.0.1:9", curve=(keys.public_key, keys.secret_key))

    def _pair_with_public(self, name: str, public_text: str) -> str:
        """NAME_secret = alice's secret file, NAME = public_text."""
        (self.dir / f"{name}_secret").write_text((self.dir / "alice_secret").read_text())
        (self.dir / name).write_text(public_text)
        return self.p(name)

    def test_c_client_accepts_what_python_reads(self) -> None:
        """The same keygen files through the C reader (lugre --server-key/--key)."""
        ok, msg = c_reads(self.p("server"), self.p("alice"))
        self.assertTrue(ok, msg)


def c_reads(server_key: str, key: str) -> tuple[bool, str]:
    """Whether the C CLI takes these keys (it then tries a daemon that is not there and times
    out: "no reply"); the message it gave."""
    r = subprocess.run([LUGRE, "--server", "tcp://127.0.0.1:9", "--timeout", "100",
                        "--retries", "0", "--server-key", server_key, "--key", key, "stats"],
                       capture_output=True, text=True, timeout=60,
                       env={k: v for k, v in os.environ.items()
                            if k not in ("LUGRE_SERVER_KEY", "LUGRE_KEY")})
    if "no reply" in r.stderr:
        return True, r.stderr.strip()
    if "key " in r.stderr:
        return False, r.stderr.strip()
    raise AssertionError(f"lugre stats: unexpected outcome {r.returncode}: {r.stderr}")


class ParserTest(unittest.TestCase):
    """ZPL details (quotes, comments, sections) and malformed certificates."""

    @classmethod
    def setUpClass(cls) -> None:
        need(LUGRE, "LUGRE")
        cls.tmp = tempfile.TemporaryDirectory(prefix="lugre-py-zpl-")
        cls.dir = Path(cls.tmp.name)
        keygen(cls.dir / "a")
        keygen(cls.dir / "b")
        cls.a = load_certificate(cls.dir / "a_secret")
        cls.b = load_certificate(cls.dir / "b_secret")
        cls.n = 0

    @classmethod
    def tearDownClass(cls) -> None:
        cls.tmp.cleanup()

    def write(self, data: str | bytes) -> str:
        type(self).n += 1
        path = self.dir / f"case{self.n}"
        if isinstance(data, str):
            data = data.encode("utf-8")
        path.write_bytes(data)
        return str(path)

    def agree_with_c(self, path: str, accepted: bool) -> None:
        """The C reader takes the file as a server key (kind "any") exactly when we do, and
        names the same line when both refuse it."""
        ok, msg = c_reads(path, str(self.dir / "a"))
        self.assertEqual(ok, accepted, f"C reader: {msg}")
        if not accepted:
            try:
                load_certificate(path)
            except CertificateError as e:
                ours = re.search(r"line \d+", str(e))
                theirs = re.search(r"line \d+", msg)
                self.assertEqual(ours and ours.group(), theirs and theirs.group(),
                                 f"python: {e}; C: {msg}")

    def test_valid_variants(self) -> None:
        a, b = self.a, self.b
        cases = {
            "czmq style": (f'#   ZeroMQ CURVE **Secret** Certificate\n#   DO NOT PROVIDE\n\n'
                           f'metadata\n    name = "a"\n    email = "a@example.org"\n'
                           f'    created-by = "CZMQ zcert"\n'
                           f'curve\n    public-key = "{a.public_key}"\n'
                           f'    secret-key = "{a.secret_key}"\n'),
            "single quotes": f"curve\n    public-key = '{a.public_key}'\n",
            "bare value": f"curve\n    public-key = {a.public_key}\n",
            "no spaces around =": f'curve\n    public-key="{a.public_key}"\n',
            "trailing comment": f'curve   # keys\n    public-key = "{a.public_key}"   # mine\n',
            "CRLF": f'metadata\r\n    name = "a"\r\ncurve\r\n    public-key = "{a.public_key}"\r\n',
            "no final newline": f'curve\n    public-key = "{a.public_key}"',
            "curve first, metadata after": (f'curve\n    public-key = "{a.public_key}"\n'
                                            'metadata\n    name = "late"\n'),
            "other sections and children": (f'other\n    public-key = "nonsense"\n'
                                            f'curve\n    extra = 1\n        deeper = "x"\n'
                                            f'    public-key = "{a.public_key}"\n'),
            "comment lines anywhere": (f'# a\ncurve\n# b\n        # indented comment\n'
                                       f'    public-key = "{a.public_key}"\n#\n'),
            "blank lines with spaces": f'\n   \ncurve\n\n    public-key = "{a.public_key}"\n  \n',
        }
        # '#' is a Z85 character: inside a quoted or a bare value it is the key, not a comment.
        z = "0000#" + a.public_key[5:]
        hashed = {"a '#' in a quoted key": f'curve\n    public-key = "{z}"\n',
                  "a '#' in a bare key": f'curve\n    public-key = {z}  # comment\n'}
        for what, text in [*cases.items(), *hashed.items()]:
            with self.subTest(what):
                c = parse_certificate(text)
                self.assertEqual(c.public_key, z if what in hashed else a.public_key)
                self.agree_with_c(self.write(text), True)
        self.assertEqual(parse_certificate(cases["czmq style"], "secret").secret_key, a.secret_key)
        self.assertEqual(parse_certificate(cases["czmq style"]).name, "a")
        self.assertEqual(parse_certificate(cases["curve first, metadata after"]).name, "late")
        self.assertEqual(parse_certificate(cases["single quotes"]).name, "")
        utf8 = cert_text(a.public_key, name="Zoë").encode("utf-8")
        self.assertEqual(parse_certificate(utf8).name, "Zoë")
        self.assertEqual(load_certificate(self.write(utf8)).name, "Zoë")

    def test_malformed(self) -> None:
        a, b = self.a, self.b
        k = a.public_key
        overflow = "#" * 40  # every group is 85**5 - 1 > 2**32 - 1
        cases: dict[str, tuple[str | bytes, str]] = {
            "empty": ("", "empty certificate"),
            "only comments": ("# nothing\n\n", "no curve section"),
            "no curve section": ('metadata\n    name = "x"\n', "no curve section"),
            "no public-key": ('curve\n    secret-key = "x"\n', "line 2: secret-key: not a key"),
            "curve without keys": ("curve\n", "the curve section has no public-key"),
            "public-key at the top": (f'public-key = "{k}"\ncurve\n',
                                      "the curve section has no public-key"),
            "public-key too deep": (f'curve\n    x\n        public-key = "{k}"\n',
                                    "the curve section has no public-key"),
            "short key": (f'curve\n    public-key = "{k[:39]}"\n',
                          "line 2: public-key: not a key (39 characters; want 40 of Z85)"),
            "long key": (f'curve\n    public-key = "{k}A"\n', "line 2: public-key: not a key"),
            "not Z85": (f'curve\n    public-key = "{k[:39]},"\n', "not a key"),
            "Z85 overflow": (f'curve\n    public-key = "{overflow}"\n', "not a key"),
            "no value": ("curve\n    public-key\n", "line 2: public-key has no value"),
            "given twice": (f'curve\n    public-key = "{k}"\n    public-key = "{k}"\n',
                            "line 3: public-key given twice"),
            "tab indentation": (f'curve\n\tpublic-key = "{k}"\n', "line 2: tab in the indentation"),
            "two spaces": (f'curve\n  public-key = "{k}"\n', "line 2: indentation of 2 spaces"),
            "indented too deep": (f'curve\n        public-key = "{k}"\n',
                                  "line 2: public-key is indented deeper"),
            "first line indented": ('    curve\n', "line 1: curve is indented deeper"),
            "unterminated quote": (f'curve\n    public-key = "{k}\n',
                                   "line 2: public-key: the quoted value does not end"),
            "text after the value": (f'curve\n    public-key = "{k}" extra\n',
                                     "line 2: unexpected text after public-key"),
            "two bare words": (f"curve\n    public-key = {k} more\n",
                               "line 2: unexpected text after public-key"),
            "not a name": (f'curve\n    = "{k}"\n', "line 2: expected a name, found byte 0x3d"),
            "name too long": ("n" * 65 + "\n", "line 1: name longer than 64"),
            "value too long": ('metadata\n    name = "' + "v" * 257 + '"\n',
                               "line 2: value longer than 256"),
            "NUL byte": (b"curve\n    public-key = \"" + k.encode() + b"\"\n\0", "NUL byte"),
            "secret does not match": (cert_text(a.public_key, b.secret_key),
                                      "secret-key does not belong to public-key"),
            "binary junk": (bytes(range(1, 256)), "line 1: expected a name"),
            "too large": ("#" * 65537, "larger than a certificate"),
        }
        for what, (text, why) in cases.items():
            with self.subTest(what):
                with self.assertRaises(CertificateError) as ctx:
                    parse_certificate(text)
                self.assertIn(why, str(ctx.exception))
                path = self.write(text)
                with self.assertRaises(CertificateError) as ctx:
                    load_certificate(path)
                msg = str(ctx.exception)
                self.assertTrue(msg.startswith(f"{path}: "), msg)
                if what != "too large":  # the file is refused before it is parsed
                    self.assertIn(why, msg)
                self.agree_with_c(path, False)

    def test_files_that_cannot_be_read(self) -> None:
        with self.assertRaisesRegex(CertificateError, r"nosuch: No such file or directory"):
            load_certificate(self.dir / "nosuch")
        with self.assertRaisesRegex(CertificateError, r": not a regular file"):
            load_certificate(self.dir)
        fifo = self.dir / "fifo"
        os.mkfifo(fifo)
        with self.assertRaisesRegex(CertificateError, r"fifo: not a regular file"):
            load_certificate(fifo)  # refused, not waited on
        if os.geteuid() != 0:  # root reads anything
            locked = Path(self.write(cert_text(self.a.public_key)))
            locked.chmod(0)
            with self.assertRaisesRegex(CertificateError, "Permission denied"):
                load_certificate(locked)

    def test_z85(self) -> None:
        self.assertTrue(is_z85_key(self.a.public_key))
        self.assertFalse(is_z85_key(self.a.public_key[:39]))
        self.assertFalse(is_z85_key("#" * 40))
        self.assertFalse(is_z85_key(None))
        self.assertFalse(is_z85_key(b"0" * 40))
        self.assertTrue(is_z85_key("0" * 40))
        self.assertEqual(zmq.utils.z85.encode(b"\xff" * 4), b"%nSc0")  # the largest group
        self.assertTrue(is_z85_key("%nSc0" * 8))
        self.assertFalse(is_z85_key("%nSc1" * 8))
        self.assertIsInstance(parse_certificate(cert_text(self.a.public_key)), Certificate)


if __name__ == "__main__":
    unittest.main()
