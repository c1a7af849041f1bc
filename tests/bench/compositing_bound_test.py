#!/usr/bin/python3
"""The compositing lower bound (bench/compositing_bound.py) on hand-made cases: the bytes and
seconds its formula gives, the counts it takes from subimages, and its errors. No times measured."""

import sys
import tempfile
import unittest
from pathlib import Path

import numpy as np

sys.dont_write_bytecode = True
sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "bench"))
import compositing_bound as cb  # noqa: E402


def mask(shape, pixels):
    m = np.zeros(shape, dtype=bool)
    for y, x in pixels:
        m[y, x] = True
    return m


class LowerBound(unittest.TestCase):
    def test_two_ranks_memory_bound(self):
        # 4 x 3 image of 16-byte pixels; rank 1 has 3 non-blank pixels: 48 bytes must reach rank 0,
        # and each rank reads its 12 pixels (192 bytes) on its own core.
        b = cb.lower_bound(2, 4, 3, 16, [2, 3], 3, mpi_bandwidth=48.0, read_bandwidth=96.0, cores=2)
        self.assertEqual(b["wire_bytes"], 48)
        self.assertEqual(b["memory_bytes"], 192)
        self.assertAlmostEqual(b["t_wire"], 1.0)
        self.assertAlmostEqual(b["t_memory"], 2.0)
        self.assertAlmostEqual(b["t_bound"], 2.0)
        self.assertEqual(b["bound_by"], "memory")

    def test_wire_bound_when_the_network_is_slow(self):
        b = cb.lower_bound(2, 4, 3, 16, [2, 3], 3, mpi_bandwidth=12.0, read_bandwidth=96.0, cores=2)
        self.assertAlmostEqual(b["t_wire"], 4.0)
        self.assertAlmostEqual(b["t_bound"], 4.0)
        self.assertEqual(b["bound_by"], "wire")

    def test_more_ranks_than_cores_share_the_cores(self):
        # P = 8 on 2 cores: each core reads four subimages of 10 x 10 pixels of 4 bytes.
        b = cb.lower_bound(8, 10, 10, 4, [0] * 8, 0, mpi_bandwidth=1.0, read_bandwidth=1.0, cores=2)
        self.assertEqual(b["memory_bytes"], 4 * 100 * 4)
        self.assertEqual(b["wire_bytes"], 0)
        self.assertAlmostEqual(b["t_bound"], 1600.0)

    def test_counts_alone_take_the_busiest_other_rank(self):
        b = cb.lower_bound(3, 10, 10, 16, [100, 30, 70], mpi_bandwidth=1.0, read_bandwidth=1e9, cores=4)
        self.assertEqual(b["wire_bytes"], 16 * 70)

    def test_one_rank_sends_nothing(self):
        b = cb.lower_bound(1, 5, 5, 8, [25], mpi_bandwidth=1.0, read_bandwidth=10.0, cores=2)
        self.assertEqual(b["wire_bytes"], 0)
        self.assertAlmostEqual(b["t_bound"], 20.0)

    def test_impossible_inputs_are_refused(self):
        with self.assertRaisesRegex(ValueError, "2 non-blank counts for 3 ranks"):
            cb.lower_bound(3, 4, 4, 16, [1, 2], mpi_bandwidth=1, read_bandwidth=1, cores=1)
        with self.assertRaisesRegex(ValueError, "outside 0..16"):
            cb.lower_bound(2, 4, 4, 16, [1, 17], mpi_bandwidth=1, read_bandwidth=1, cores=1)
        # The union of the others cannot be smaller than the largest of them nor larger than their sum.
        with self.assertRaisesRegex(ValueError, "union of the other ranks' non-blank pixels 2 is impossible"):
            cb.lower_bound(3, 4, 4, 16, [0, 3, 1], 2, mpi_bandwidth=1, read_bandwidth=1, cores=1)
        with self.assertRaisesRegex(ValueError, "pixels 5 is impossible"):
            cb.lower_bound(3, 4, 4, 16, [0, 3, 1], 5, mpi_bandwidth=1, read_bandwidth=1, cores=1)


class FromSubimages(unittest.TestCase):
    def test_counts_and_union_of_the_other_ranks(self):
        shape = (3, 4)
        masks = [mask(shape, [(0, 0), (1, 1)]), mask(shape, [(1, 1), (2, 3)]), mask(shape, [(2, 3), (0, 2)])]
        nonblank, union_others = cb.counts_from_masks(masks)
        self.assertEqual(nonblank, [2, 2, 2])
        self.assertEqual(union_others, 3)  # (1, 1), (2, 3), (0, 2); rank 0's own (0, 0) need not travel

    def test_shapes_must_agree(self):
        with self.assertRaisesRegex(ValueError, r"subimage 1: shape \(2, 2\) differs from rank 0's \(3, 4\)"):
            cb.counts_from_masks([np.zeros((3, 4), bool), np.zeros((2, 2), bool)])

    def test_case_bound_from_npy_files(self):
        with tempfile.TemporaryDirectory() as folder:
            a = np.zeros((3, 4, 4), dtype=np.float32)
            b = np.zeros((3, 4, 4), dtype=np.float32)
            a[0, 0] = [0.5, 0.5, 0.5, 0.5]
            a[0, 1, 2] = -0.0  # negative zero is blank
            b[0, 0, 3] = 0.25  # one channel is enough to be non-blank
            b[2, 3] = [0.1, 0, 0, 0.1]
            b[1, 2, 1] = -0.0
            paths = [Path(folder) / "sub_000.npy", Path(folder) / "sub_001.npy"]
            np.save(paths[0], a)
            np.save(paths[1], b)
            limits = {"read": {"best_gbps": 1e-9 * 192 / 2.0},
                      "mpi_one_way": {"best_gbps": 1e-9 * 16},
                      "mpi_exchange": {"best_gbps": 1e-9 * 32}}
            bound = cb.case_bound(paths, 16, limits, cores=2)
        self.assertEqual(bound["nonblank"], [1, 2])
        self.assertEqual(bound["union_others"], 2)
        self.assertEqual(bound["wire_bytes"], 32)
        self.assertAlmostEqual(bound["t_wire"], 1.0)  # the faster MPI figure: 32 B/s
        self.assertAlmostEqual(bound["t_memory"], 2.0)
        self.assertAlmostEqual(bound["t_bound"], 2.0)
        self.assertAlmostEqual(cb.ratio(5.0, bound), 2.5)
        self.assertIsNone(cb.ratio(None, bound))

    def test_a_flat_array_is_refused_with_its_name(self):
        with tempfile.TemporaryDirectory() as folder:
            path = Path(folder) / "flat.npy"
            np.save(path, np.zeros(12, dtype=np.float32))
            with self.assertRaisesRegex(ValueError, r"flat\.npy: expected an \(H, W, C\) array"):
                cb.nonblank_mask(path)

    def test_limits_without_mpi_are_refused(self):
        with self.assertRaisesRegex(ValueError, "no MPI or memory read figures"):
            cb.bandwidths_from_limits({"read": {"best_gbps": 10.0}})


if __name__ == "__main__":
    unittest.main()
