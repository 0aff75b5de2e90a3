"""lugre_client.Sample: the names of a trace sample are the trace CSV's (C, MATLAB) and F is
the friction force; ``friction``, its old name, still reads it with a DeprecationWarning.

Run by CTest as python_sample with LUGRE = the lugre CLI (its trace CSV's header is the
reference). No daemon. By hand: LUGRE=build/default/bin/lugre \
  PYTHONPATH=build/default/client/python/gen:client/python \
  /usr/bin/python3 client/python/tests/test_python_sample.py -v
"""
from __future__ import annotations

import dataclasses
import subprocess
import tempfile
import unittest
import warnings
from pathlib import Path

from lugre_client import Sample, pb, samples
from lugred_proc import LUGRE, need


def batch() -> pb.TraceBatch:
    """Two samples on the wire, each column distinct so that a swap shows."""
    b = pb.TraceBatch(session_id=3, first_seq=7)
    for i in range(2):
        b.t.append(0.01 * (i + 1))
        b.x.append(1.0 + i)
        b.v.append(2.0 + i)
        b.z.append(3.0 + i)
        b.l.append(4.0 + i)
        b.friction.append(5.0 + i)
        b.vp.append(6.0 + i)
        b.u.append(7.0 + i)
    return b


class SampleTest(unittest.TestCase):
    def test_fields_are_the_csv_columns(self) -> None:
        with tempfile.TemporaryDirectory() as d:
            csv = Path(d) / "trace.csv"
            subprocess.run([need(LUGRE, "LUGRE"), "simulate", "--preset", "paper-fig4",
                            "--until", "0.01", "--csv", str(csv)],
                           check=True, capture_output=True, timeout=120)
            header = csv.read_text(encoding="ascii").splitlines()[0].split(",")
        self.assertEqual(header, ["t", "x", "v", "z", "l", "F", "vp", "u"])
        names = [f.name for f in dataclasses.fields(Sample)]
        self.assertEqual(names, ["seq", *header])

    def test_F_is_the_wire_friction(self) -> None:
        got = list(samples(batch()))
        self.assertEqual([s.seq for s in got], [7, 8])
        self.assertEqual([s.F for s in got], [5.0, 6.0])
        self.assertEqual([(s.l, s.vp) for s in got], [(4.0, 6.0), (5.0, 7.0)])
        self.assertEqual(dataclasses.asdict(got[0])["F"], 5.0)
        self.assertNotIn("friction", dataclasses.asdict(got[0]))
        # built by name, as a user's own code or test would
        s = Sample(seq=0, t=0.0, x=0.0, v=0.0, z=0.0, l=0.0, F=1.5, vp=0.0, u=0.0)
        self.assertEqual(s.F, 1.5)

    def test_friction_still_reads_with_a_warning(self) -> None:
        s = next(samples(batch()))
        with warnings.catch_warnings(record=True) as w:
            warnings.simplefilter("always")
            self.assertEqual(s.friction, s.F)
        self.assertEqual(len(w), 1)
        self.assertIs(w[0].category, DeprecationWarning)
        self.assertIn("Sample.F", str(w[0].message))
        self.assertEqual(w[0].filename, __file__)  # the warning points at the caller's line
        with self.assertRaises(dataclasses.FrozenInstanceError):
            s.F = 0.0  # type: ignore[misc]


if __name__ == "__main__":
    unittest.main()
