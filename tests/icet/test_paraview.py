"""ParaView composites through sortlast, unchanged: each scene of tests/icet/pv_scene.py (opaque
geometry with z-buffer compositing, a volume with ordered blending, both together) rendered by
pvbatch at P ranks once on Debian's IceT and once under sortlast-icet-run. The screenshots must be
equal to the bit; every rank of the second run must have sortlast's libraries loaded and stock
IceT's Core and MPI libraries not (read from /proc/self/maps), and ParaView's own log must report
ICET_COMPOSITE_TIME from them. pvbatch renders through X: one Xvfb, started here with -noreset
(without it, Xvfb resets whenever its last client leaves and refuses the connections that arrive
meanwhile, which makes pvbatch abort at random)."""
import argparse
import json
import os
import re
import shlex
import subprocess
import sys
import tempfile

import numpy as np
from PIL import Image

SCENES = ["geometry", "volume", "both"]


def start_xvfb(xvfb):
    read, write = os.pipe()
    server = subprocess.Popen([xvfb, "-displayfd", str(write), "-screen", "0", "1280x1024x24", "-nolisten", "tcp",
                               "-noreset"], pass_fds=[write], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    os.close(write)
    with os.fdopen(read) as f:
        number = f.readline().strip()
    if not number:
        server.kill()
        raise RuntimeError("Xvfb did not start")
    return server, ":" + number


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--pvbatch", required=True)
    parser.add_argument("--xvfb", required=True)
    parser.add_argument("--run", required=True, help="sortlast-icet-run")
    parser.add_argument("--mpirun", required=True)
    parser.add_argument("--ranks", default="2,3,4")
    parser.add_argument("--icet-dir", required=True, help="where sortlast's IceT libraries are (build/icet)")
    args = parser.parse_args()
    scene_script = os.path.join(os.path.dirname(os.path.abspath(__file__)), "pv_scene.py")
    icet_dir = os.path.realpath(args.icet_dir)
    server, display = start_xvfb(args.xvfb)
    env = dict(os.environ, DISPLAY=display, PARAVIEW_LOG_RENDERING_VERBOSITY="INFO")
    failures = []
    try:
        with tempfile.TemporaryDirectory() as work:
            for ranks in [int(p) for p in args.ranks.split(",")]:
                mpirun = shlex.split(args.mpirun) + ["-n", str(ranks), "-x", "DISPLAY", "-x",
                                                     "PARAVIEW_LOG_RENDERING_VERBOSITY"]
                for scene in SCENES:
                    shots = {}
                    for name in ["icet", "sortlast"]:
                        png = os.path.join(work, f"{scene}_{ranks}_{name}.png")
                        maps = os.path.join(work, f"{scene}_{ranks}_{name}.maps")
                        cmd = mpirun + ([args.run] if name == "sortlast" else []) + [args.pvbatch, scene_script, scene,
                                                                                   png, maps]
                        p = subprocess.run(cmd, capture_output=True, text=True, timeout=300, env=env)
                        if p.returncode != 0 or not os.path.exists(png):
                            failures.append(f"{scene} at P = {ranks} on {name}: pvbatch failed ({p.returncode})\n"
                                            + p.stdout[-2000:] + p.stderr[-2000:])
                            continue
                        shots[name] = np.asarray(Image.open(png)).astype(int)
                        for r in range(ranks):
                            with open(f"{maps}.{r}") as f:
                                loaded = [os.path.realpath(lib) for lib in json.load(f)]
                            ours = [lib for lib in loaded if os.path.dirname(lib) == icet_dir]
                            want = {"libvtkIceTCore-pv5.11.so.5.11", "libvtkIceTMPI-pv5.11.so.5.11"}
                            got = {os.path.basename(lib) for lib in ours}
                            if name == "sortlast" and got != want:
                                failures.append(f"{scene} at P = {ranks}: rank {r} loaded {loaded}, not sortlast's {want}")
                            if name == "sortlast" and any("Core" in lib or "MPI" in lib for lib in loaded if lib not in ours):
                                failures.append(f"{scene} at P = {ranks}: rank {r} also loaded stock IceT: {loaded}")
                            if name == "icet" and ours:
                                failures.append(f"{scene} at P = {ranks}: the stock run loaded sortlast's {ours}")
                        if name == "sortlast":
                            times = [float(t) for t in re.findall(r"\[pvbatch\.0\s*\].*ICET_COMPOSITE_TIME: ([0-9.]+)",
                                                                 p.stdout + p.stderr)]
                            if not times or max(times) <= 0:
                                failures.append(f"{scene} at P = {ranks}: ParaView's log has no ICET_COMPOSITE_TIME "
                                                f"from sortlast on rank 0 ({times})")
                    if len(shots) == 2:
                        a, b = shots["icet"], shots["sortlast"]
                        if a.shape != b.shape:
                            failures.append(f"{scene} at P = {ranks}: screenshots of {a.shape} and {b.shape}")
                            continue
                        d = np.abs(a - b).max(axis=-1)
                        changed = int((d > 0).sum())
                        print(f"{scene:9s} P = {ranks}: {changed} of {d.size} pixels differ (largest {int(d.max())})"
                              f"; {int((a.sum(axis=-1) != a[0, 0].sum()).sum())} pixels not background")
                        if changed:
                            failures.append(f"{scene} at P = {ranks}: {changed} pixels differ, by up to {int(d.max())}")
    finally:
        server.kill()
        server.wait()
    for f in failures:
        print("FAIL:", f)
    print(f"{len(failures)} failures")
    sys.exit(1 if failures else 0)


if __name__ == "__main__":
    main()
