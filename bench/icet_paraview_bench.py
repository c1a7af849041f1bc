"""ParaView on stock IceT against ParaView on sortlast's IceT libraries (sortlast-icet-run), in the
same run, taking turns: pvbatch renders tests/icet/pv_scene.py's volume (ordered blending of 8-bit
pixels) at SIZE² for FRAMES frames after two warm-up renders, at each P. Per run: the median over
the frames of pvbatch's whole Render() on rank 0 (what the user waits for) and of the
ICET_COMPOSITE_TIME ParaView logs on each rank (rank 0's, and the largest over ranks). Writes
OUT.json and prints a table with the load average before each run.

    /usr/bin/python3 bench/icet_paraview_bench.py --run build/bin/sortlast-icet-run [--ranks 2,4]
        [--size 1024] [--frames 20] [--rounds 3] [--out bench/results/icet-paraview/volume-1024]

Needs pvbatch and Xvfb (scripts/test installs both). Time it on a quiet machine only."""
import argparse
import json
import os
import re
import shlex
import statistics
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "tests", "icet"))
from test_paraview import start_xvfb  # noqa: E402

SCENE = os.path.join(HERE, "..", "tests", "icet", "pv_scene.py")
LOG = re.compile(r"\[pvbatch\.(\d+)\s*\].*ICET_COMPOSITE_TIME: ([0-9.]+)")


def load():
    with open("/proc/loadavg") as f:
        return float(f.read().split()[0])


def one_run(mpirun, prefix, args, env, work):
    times = os.path.join(work, "times.json")
    cmd = mpirun + prefix + ["pvbatch", SCENE, "volume", os.path.join(work, "shot.png"), os.path.join(work, "maps"),
                             "--size", f"{args.size}x{args.size}", "--frames", str(args.frames), "--times", times]
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=1800, env=env)
    if p.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed:\n{p.stdout[-3000:]}{p.stderr[-3000:]}")
    with open(times) as f:
        render = json.load(f)["render_seconds"]
    per_rank = {}
    for rank, seconds in LOG.findall(p.stdout + p.stderr):
        per_rank.setdefault(int(rank), []).append(float(seconds))
    # The last FRAMES composites of each rank are the timed frames (the first ones are the warm-up).
    largest = [max(per_rank[r][-args.frames + i] for r in per_rank) for i in range(args.frames)]
    least = [min(per_rank[r][-args.frames + i] for r in per_rank) for i in range(args.frames)]
    return {"render_median": statistics.median(render),
            "composite_rank0_median": statistics.median(per_rank[0][-args.frames:]),
            "composite_max_rank_median": statistics.median(largest),
            "composite_min_rank_median": statistics.median(least),
            "render_seconds": render, "composite_seconds": {str(r): v[-args.frames:] for r, v in per_rank.items()}}


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--run", required=True, help="sortlast-icet-run")
    parser.add_argument("--ranks", default="2,4")
    parser.add_argument("--size", type=int, default=1024)
    parser.add_argument("--frames", type=int, default=20)
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--method", default="", help="SORTLAST_ICET_METHOD for the sortlast runs")
    parser.add_argument("--mpirun", default="mpirun --oversubscribe" + (" --allow-run-as-root" if os.getuid() == 0 else ""))
    parser.add_argument("--out", default="")
    args = parser.parse_args()
    server, display = start_xvfb("Xvfb")
    env = dict(os.environ, DISPLAY=display, PARAVIEW_LOG_RENDERING_VERBOSITY="INFO")
    if args.method:
        env["SORTLAST_ICET_METHOD"] = args.method
    results = []
    try:
        with tempfile.TemporaryDirectory() as work:
            for ranks in [int(p) for p in args.ranks.split(",")]:
                mpirun = shlex.split(args.mpirun) + ["-n", str(ranks), "-x", "DISPLAY", "-x",
                                                     "PARAVIEW_LOG_RENDERING_VERBOSITY"]
                if args.method:
                    mpirun += ["-x", "SORTLAST_ICET_METHOD"]
                for rnd in range(args.rounds):
                    for name, prefix in [("icet", []), ("sortlast", [args.run])]:
                        before = load()
                        r = one_run(mpirun, prefix, args, env, work)
                        r.update({"ranks": ranks, "round": rnd, "library": name, "load_before": before})
                        results.append(r)
                        print(f"P = {ranks} round {rnd} {name:8s} load {before:4.2f}: Render() {1e3 * r['render_median']:7.1f} ms, "
                              f"ICET_COMPOSITE_TIME rank 0 {1e3 * r['composite_rank0_median']:6.2f} ms, "
                              f"largest rank {1e3 * r['composite_max_rank_median']:6.2f} ms, "
                              f"least {1e3 * r['composite_min_rank_median']:6.2f} ms", flush=True)
    finally:
        server.kill()
        server.wait()
    print("\nmedians over the rounds, sortlast / IceT:")
    for ranks in sorted({r["ranks"] for r in results}):
        row = {}
        for name in ["icet", "sortlast"]:
            runs = [r for r in results if r["ranks"] == ranks and r["library"] == name]
            row[name] = {k: statistics.median(r[k] for r in runs)
                         for k in ["render_median", "composite_rank0_median", "composite_max_rank_median",
                                   "composite_min_rank_median"]}
        ratio = {k: row["sortlast"][k] / row["icet"][k] for k in row["icet"]}
        print(f"P = {ranks}: Render() {1e3 * row['icet']['render_median']:.1f} -> {1e3 * row['sortlast']['render_median']:.1f} ms "
              f"({ratio['render_median']:.2f} x); ICET_COMPOSITE_TIME rank 0 {1e3 * row['icet']['composite_rank0_median']:.2f} -> "
              f"{1e3 * row['sortlast']['composite_rank0_median']:.2f} ms ({ratio['composite_rank0_median']:.2f} x), largest rank "
              f"{1e3 * row['icet']['composite_max_rank_median']:.2f} -> {1e3 * row['sortlast']['composite_max_rank_median']:.2f} ms "
              f"({ratio['composite_max_rank_median']:.2f} x), least rank "
              f"{1e3 * row['icet']['composite_min_rank_median']:.2f} -> {1e3 * row['sortlast']['composite_min_rank_median']:.2f} ms "
              f"({ratio['composite_min_rank_median']:.2f} x)")
    if args.out:
        os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
        with open(args.out + ".json", "w") as f:
            json.dump({"size": args.size, "frames": args.frames, "method": args.method or "default", "runs": results}, f,
                      indent=1)


if __name__ == "__main__":
    main()
