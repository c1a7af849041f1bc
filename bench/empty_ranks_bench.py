#!/usr/bin/python3
"""Empty ranks sit compositing out: t_frame with half the ranks' bricks showing nothing, against
every brick showing something, in the same run. Not a test; asserts nothing.

Under `mpirun -n P` (P even), every rank owns one z slab of an N^3 float volume through
sortlast.Renderer (the caller's-brick path). "full": a ball of radius 0.45 N at the centre, which
every slab cuts; "half": a ball of radius 0.22 N in the lowest quarter of z, so that only the
lower slabs hold any voxel of non-zero opacity. The two alternate, --frames views each
(azimuth i * 360 / frames, the first frame of each left out), --rounds times. Rank 0 prints one
JSON line per case with the medians of t_frame, t_render and t_composite (the largest over ranks)
and ranks_compositing.

    mpirun -n 4 PYTHON bench/empty_ranks_bench.py [--n 128] [--size 768] [--frames 9] [--rounds 3]
"""

import argparse
import json
import statistics

import numpy as np
from mpi4py import MPI

import sortlast


def slab(n, rank, size, radius, centre_z):
    z0, z1 = n * rank // size, n * (rank + 1) // size
    z, y, x = np.meshgrid(np.arange(z0, z1), np.arange(n), np.arange(n), indexing="ij")
    c = (n - 1) / 2
    r = np.sqrt((x - c) ** 2 + (y - c) ** 2 + (z - centre_z) ** 2)
    field = np.clip(1.0 - r / radius, 0.0, 1.0).astype(np.float32)
    return np.ascontiguousarray(field), ((0, 0, z0), (n, n, z1))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=128)
    ap.add_argument("--size", type=int, default=768)
    ap.add_argument("--frames", type=int, default=9)
    ap.add_argument("--rounds", type=int, default=3)
    a = ap.parse_args()
    comm = MPI.COMM_WORLD
    rank, size = comm.Get_rank(), comm.Get_size()
    # Opacity only above 0.05, so that the half case's upper slabs (all 0) show nothing.
    points = [(0.0, 1, 1, 1, 0.0), (0.05, 1, 0.8, 0.6, 0.0), (0.5, 1, 0.6, 0.3, 0.05), (1.0, 1, 1, 1, 0.2)]
    cases = {"full": (0.45 * a.n, (a.n - 1) / 2), "half": (0.22 * a.n, 0.25 * a.n)}
    renderers = {}
    for name, (radius, cz) in cases.items():
        block, box = slab(a.n, rank, size, radius, cz)
        renderers[name] = (sortlast.Renderer(block, box=box, global_shape=(a.n, a.n, a.n), size=(a.size, a.size),
                                             transfer=points, threads=1), block)
    seen = {name: [] for name in cases}
    for _ in range(a.rounds):
        for name, (r, _) in renderers.items():
            for i in range(a.frames):
                r.render(azimuth=i * 360.0 / a.frames, elevation=20)
                if i > 0:
                    seen[name].append(dict(r.stats))
    if rank == 0:
        for name, stats in seen.items():
            med = {k: statistics.median(s[k] for s in stats) for k in ("t_frame", "t_render", "t_composite")}
            med["ranks_compositing"] = sorted({s["ranks_compositing"] for s in stats})
            print(json.dumps({"case": name, "ranks": size, "size": a.size, "frames": len(stats), **med}))


if __name__ == "__main__":
    main()
