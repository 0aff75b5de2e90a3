"""Client.batch_step against a real lugred: many sessions in one round trip, each item's
result or error in order, the whole batch refused with a typed error when malformed.

Run by CTest (client/python/CMakeLists.txt) like test_python_client.py.
"""
from __future__ import annotations

import unittest

from lugre_client import Client, LugreError, pb
from lugred_proc import Daemon


class BatchStepTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls) -> None:
        cls.daemon = Daemon()
        cls.client = Client(cls.daemon.rpc, timeout_ms=5000)

    @classmethod
    def tearDownClass(cls) -> None:
        cls.client.close()
        assert cls.daemon.stop() == 0

    def test_items_and_item_errors(self) -> None:
        a = self.client.create().id
        b = self.client.create().id
        out = self.client.batch_step([(a, 0, 3),
                                      {"session_id": b, "expected_step": 0, "vp": 0.25},
                                      (b + 1000, 0), (b + 2000, 0, 1)])
        self.assertEqual(len(out), 4)
        self.assertIsInstance(out[0], pb.StepReply)
        self.assertEqual(out[0].step_index, 3)
        self.assertEqual(out[1].step_index, 1)
        self.assertEqual(out[1].inputs.vp, 0.25)
        for e in out[2:]:
            self.assertIsInstance(e, LugreError)
            self.assertEqual(e.code, pb.NOT_FOUND)
            self.assertEqual(e.field, "session_id")
        # a wrong expected step is that item's FAILED_PRECONDITION, with the session's step
        out = self.client.batch_step([(a, 0), (b, 1)])
        self.assertEqual(out[0].code, pb.FAILED_PRECONDITION)
        self.assertEqual(out[0].current_step, 3)
        self.assertEqual(out[1].step_index, 2)
        self.assertEqual(self.client.get(a).info.step_index, 3)

    def test_malformed_batch(self) -> None:
        a = self.client.create().id
        for items, code in (([], pb.INVALID_ARGUMENT), ([(a, 0), (a, 1)], pb.INVALID_ARGUMENT)):
            with self.assertRaises(LugreError) as cm:
                self.client.batch_step(items)
            self.assertEqual(cm.exception.code, code)
            self.assertEqual(cm.exception.field, "steps")
        with self.assertRaises(ValueError):
            self.client.batch_step([(a,)])
        self.assertEqual(self.client.get(a).info.step_index, 0)


if __name__ == "__main__":
    unittest.main()
