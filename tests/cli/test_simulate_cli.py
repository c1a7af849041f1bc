"""The simulator against the MPI run on the real renderer's subimages: for P = 4, 8 and 12 and
several methods, `sortlast simulate` must give exactly the final image and the Mmax of
`mpirun -n P sortlast render` with the same volume, view and method."""
import argparse
import json
import os
import shlex
import subprocess
import sys
import tempfile

import numpy as np

VIEW = ["--volume", "cube:48", "--transfer", "cube", "--size", "80", "--azimuth", "30", "--elevation", "20"]
CASES = [(4, "bsbrc"), (8, "bslc"), (12, "bsbrc"), (12, "radixk-auto"), (8, "direct-rle"), (12, "bsi-br")]


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--sortlast", required=True)
    parser.add_argument("--mpirun", required=True)
    args = parser.parse_args()
    failures = 0
    with tempfile.TemporaryDirectory() as folder:
        for ranks, method in CASES:
            r_npy, r_json = os.path.join(folder, "r.npy"), os.path.join(folder, "r.json")
            s_npy, s_json = os.path.join(folder, "s.npy"), os.path.join(folder, "s.json")
            render = shlex.split(args.mpirun) + ["-n", str(ranks), args.sortlast, "render", "--quiet", "--out", "",
                                                 "--method", method, "--skip-empty-ranks=false", "--npy", r_npy,
                                                 "--stats", r_json] + VIEW
            simulate = [args.sortlast, "simulate", "--quiet", "--ranks", str(ranks), "--methods", method,
                        "--npy", s_npy, "--stats", s_json] + VIEW
            for cmd in (render, simulate):
                p = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
                if p.returncode != 0:
                    print(f"FAIL: {' '.join(cmd)}: exit {p.returncode}: {p.stderr.strip()}")
                    failures += 1
            if failures:
                continue
            mpi_image, sim_image = np.load(r_npy), np.load(s_npy)
            mpi_mmax = json.load(open(r_json))["m_max"]
            sim_mmax = json.load(open(s_json))["runs"][0]["cases"][0]["m_max"]
            same = mpi_image.shape == sim_image.shape and np.array_equal(mpi_image, sim_image)
            print(f"P={ranks} {method}: images equal {same}, m_max mpi {mpi_mmax} simulated {sim_mmax}")
            if not same or mpi_mmax != sim_mmax or np.count_nonzero(mpi_image[..., 3]) == 0:
                print("FAIL")
                failures += 1
    print(f"{failures} failures")
    sys.exit(1 if failures else 0)


if __name__ == "__main__":
    main()
