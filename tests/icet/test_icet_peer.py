"""bench/icet_peer.cpp built against Debian's IceT (icet_peer) and against sortlast's IceT libraries
(icet_peer_sortlast), and the first run under sortlast-icet-run, on the same subimages (rendered by
`sortlast render --save-subimages`) at P = 2, 3 and 4: the same image for every strategy, with
IceT's interlacing on and off, to the bit."""
import argparse
import os
import shlex
import subprocess
import sys
import tempfile

import numpy as np

STRATEGIES = ["bswap", "radixkr", "radixk", "tree"]


def run(cmd):
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=240)
    if p.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed ({p.returncode}):\n{p.stdout}{p.stderr}")


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--stock", required=True)
    parser.add_argument("--sortlast", required=True)
    parser.add_argument("--run", required=True)
    parser.add_argument("--render", required=True)
    parser.add_argument("--mpirun", required=True)
    args = parser.parse_args()
    mpirun = shlex.split(args.mpirun)
    failures, compared = [], 0
    with tempfile.TemporaryDirectory() as work:
        for ranks in [2, 3, 4]:
            subs = os.path.join(work, f"subs{ranks}")
            os.makedirs(subs)
            run(mpirun + ["-n", str(ranks), args.render, "render", "--volume", "cube:48", "--size", "72",
                          "--azimuth", "30", "--save-subimages", subs, "--out", "", "--quiet"])
            images = [os.path.join(subs, f"sub_{i:03d}.npy") for i in range(ranks)]
            for strategy in STRATEGIES:
                for interlace in [[], ["--no-interlace"]]:
                    outs = {}
                    for name, prefix in [("icet", [args.stock]), ("sortlast", [args.sortlast]),
                                         ("icet_peer under sortlast-icet-run", [args.run, args.stock])]:
                        out = os.path.join(work, f"{name.split()[0]}_{len(outs)}_{ranks}_{strategy}.npy")
                        try:
                            run(mpirun + ["-n", str(ranks)] + prefix + ["--strategy", strategy, "--out", out] + interlace +
                                images)
                            outs[name] = np.load(out)
                        except RuntimeError as e:
                            failures.append(str(e))
                    if len(outs) != 3:
                        continue
                    compared += 1
                    ref = outs["icet"]
                    if not np.any(ref):
                        failures.append(f"P = {ranks}, {strategy}: IceT's image is blank")
                    for name, got in outs.items():
                        if got.shape != ref.shape or not np.array_equal(got, ref):
                            diff = np.abs(got.astype(np.float64) - ref).max() if got.shape == ref.shape else "shape"
                            failures.append(f"P = {ranks}, {strategy} {interlace}: {name} differs from IceT by {diff}")
    for f in failures:
        print("FAIL:", f)
    print(f"{compared} cases compared, {len(failures)} failures")
    sys.exit(1 if failures or compared == 0 else 0)


if __name__ == "__main__":
    main()
