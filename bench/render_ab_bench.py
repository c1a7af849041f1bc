#!/usr/bin/env python3
"""Two builds of `sortlast render`, and VTK, casting the same rays, in one run.

For each case (volume, transfer function, size) each binary renders --frames views of an orbit
(azimuth i * 360 / frames, elevation 0, orthographic, zoom 1, step 0.5, 1 thread, one rank; the
first frame, which also builds the tables, is dropped) --repeats times, the binaries alternating,
and VTK's CPU ray caster (bench/vtk_peer.py, the same views, sample distance and parallel scale)
once per repeat between them. Prints and writes (--out) the median ms per frame of each, and each
binary's over VTK's; the machine's load average before and after.

    bench/render_ab_bench.py --old /path/to/old/sortlast --new build/bin/sortlast \\
        --data-dir data --out bench/results/rendering-ab/run.json
"""
import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
CASES = [("ct-head", "ct-skin", 768), ("ct-head", "ct-bone", 768), ("mri-head", "mri", 768)]


def ours(binary, volume, transfer, size, frames, data_dir, folder):
    stats = Path(folder) / "stats.json"
    cmd = [binary, "render", "--volume", volume, "--transfer", transfer, "--size", str(size), "--threads", "1",
           "--frames", str(frames + 1), "--orbit", str(360.0 / frames), "--out", "", "--stats", str(stats), "--quiet",
           "--data-dir", data_dir]
    subprocess.run(cmd, check=True, timeout=900)
    j = json.loads(stats.read_text())
    return 1e3 * statistics.median(f["t_render"] for f in j["frames"][1:])


def vtk(volume, transfer, size, frames, data_dir, folder):
    out = Path(folder) / "vtk.json"
    cmd = ["xvfb-run", "-a", "/usr/bin/python3", str(HERE / "vtk_peer.py"), "--volume", volume, "--transfer", transfer,
           "--size", str(size), "--frames", str(frames), "--data-dir", data_dir, "--out", str(Path(folder) / "vtk.png"),
           "--json", str(out)]
    subprocess.run(cmd, check=True, timeout=1800, stdout=subprocess.DEVNULL)
    j = json.loads(out.read_text())
    return j["runs"][0]["ms_per_frame"]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--old", required=True)
    ap.add_argument("--new", required=True)
    ap.add_argument("--data-dir", default=str(HERE.parent / "data"))
    ap.add_argument("--frames", type=int, default=5)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--no-vtk", action="store_true")
    ap.add_argument("--out")
    args = ap.parse_args()
    load_before = os.getloadavg()
    rows = []
    with tempfile.TemporaryDirectory() as folder:
        for volume, transfer, size in CASES:
            times = {"old": [], "new": [], "vtk": []}
            for _ in range(args.repeats):
                for name in ("old", "new"):
                    times[name].append(ours(getattr(args, name), volume, transfer, size, args.frames, args.data_dir,
                                            folder))
                if not args.no_vtk:
                    times["vtk"].append(vtk(volume, transfer, size, args.frames, args.data_dir, folder))
            row = {"volume": volume, "transfer": transfer, "size": size, "frames": args.frames, "runs": times}
            for name, values in times.items():
                if values:
                    row[f"{name}_ms"] = statistics.median(values)
            row["new_over_old"] = row["new_ms"] / row["old_ms"]
            if times["vtk"]:
                row["old_over_vtk"] = row["old_ms"] / row["vtk_ms"]
                row["new_over_vtk"] = row["new_ms"] / row["vtk_ms"]
            rows.append(row)
            print(json.dumps({k: v for k, v in row.items() if k != "runs"}), flush=True)
    result = {"load_before": load_before, "load_after": os.getloadavg(), "old": args.old, "new": args.new,
              "threads": 1, "ranks": 1, "cases": rows}
    print(f"load average before {load_before[0]:.2f}, after {result['load_after'][0]:.2f}")
    if args.out:
        Path(args.out).parent.mkdir(parents=True, exist_ok=True)
        Path(args.out).write_text(json.dumps(result, indent=2) + "\n")


if __name__ == "__main__":
    sys.exit(main())
