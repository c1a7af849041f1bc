#!/usr/bin/python3
"""Reading an HDF5 volume collectively through MPI-IO against each rank reading its hyperslab
alone. Not a test; asserts nothing.

Writes an N^3 float32 dataset with h5py (contiguous, or chunked and gzip-compressed with
--chunked), then runs `sortlast render` on --ranks ranks --rounds times each way, alternating:
"collective" (the default) and "independent" (SORTLAST_HDF5_INDEPENDENT=1). Prints one JSON line
per run with t_read from the --stats JSON (the slowest rank's brick read, seconds), each rank's
t_read and what the statistics say the read was; then the median t_read of each way. The page
cache makes every read after the first a read from memory: drop it between runs (as root,
`sync; echo 3 > /proc/sys/vm/drop_caches`) to measure the disk.

    bench/hdf5_read_bench.py --sortlast build/bin/sortlast [--n 256] [--ranks 2] [--rounds 3]
                             [--chunked] [--folder DIR]
"""

import argparse
import json
import os
import shlex
import statistics
import subprocess
import tempfile

import h5py
import numpy as np


def write_volume(path, n, chunked):
    z, y, x = np.meshgrid(*(np.linspace(-1, 1, n, dtype=np.float32),) * 3, indexing="ij")
    field = np.clip(1.0 - np.sqrt(x * x + y * y + z * z), 0, 1).astype(np.float32)
    with h5py.File(path, "w") as f:
        options = {"chunks": (32, 32, 32), "compression": "gzip"} if chunked else {}
        f.create_dataset("/volume/density", data=field, **options)


def mpirun():
    cmd = ["mpirun", "--oversubscribe"]
    if os.geteuid() == 0:
        cmd.append("--allow-run-as-root")
    return cmd


def run_once(a, spec, folder, independent):
    stats = os.path.join(folder, "stats.json")
    env = ["-x", "SORTLAST_HDF5_INDEPENDENT=1"] if independent else []
    cmd = mpirun() + env + ["-n", str(a.ranks), a.sortlast, "render", "--quiet", "--volume", spec,
                            "--size", "64", "--out", "", "--stats", stats]
    subprocess.run(cmd, check=True, timeout=600)
    with open(stats) as f:
        s = json.load(f)
    return {"way": "independent" if independent else "collective", "t_read": s["t_read"],
            "t_read_per_rank": [r["t_read"] for r in s["subimages"]], "read": s["volume"]["read"]}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--sortlast", required=True)
    ap.add_argument("--n", type=int, default=256)
    ap.add_argument("--ranks", type=int, default=2)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--chunked", action="store_true")
    ap.add_argument("--folder", help="where the dataset is written (default: a temporary folder)")
    a = ap.parse_args()
    with tempfile.TemporaryDirectory(dir=a.folder) as folder:
        path = os.path.join(folder, "volume.h5")
        write_volume(path, a.n, a.chunked)
        spec = path + ":/volume/density"
        print(json.dumps({"dataset": spec, "n": a.n, "chunked": a.chunked, "ranks": a.ranks,
                          "command": " ".join(map(shlex.quote, mpirun() + ["-n", str(a.ranks), a.sortlast]))}))
        seen = {"collective": [], "independent": []}
        for _ in range(a.rounds):
            for independent in (False, True):
                row = run_once(a, spec, folder, independent)
                seen[row["way"]].append(row["t_read"])
                print(json.dumps(row))
        print(json.dumps({way: {"median_t_read": statistics.median(t)} for way, t in seen.items()}))


if __name__ == "__main__":
    main()
