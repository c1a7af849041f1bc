#!/usr/bin/python3
"""The Renderer API against the command line, for the same orbit: does the API cost anything?

For every process count P and image size, both render the same orbit of --frames views
(azimuth i * 360 / frames, elevation --elevation, orthographic, zoom 1) of one volume with one
transfer function, method and thread count, under `mpirun -n P`:
- the command: `sortlast render --frames N --stats` (no image written), whose per-frame t_frame
  (render and composite from a common start, slowest rank) and t_wall come from its JSON;
- the API: sortlast.Renderer (the Python package, a shell over sortlast::api::Renderer) over
  the same volume name, one render() per view; t_frame is Renderer.stats["t_frame"], measured
  inside the library the same way, and t_wall rank 0's time around render(), which includes
  the copy of the frame into a NumPy array.
The first frame (which also builds the transfer tables and the empty-space blocks) is left out
of both medians and reported apart. The command and the API take turns, --rounds times per
case, because this machine's speed drifts; the medians are over every round's frames. Then the same with every second view at half size
(set_size per frame, as `sortlast view` does for previews), whose full-size frames are held
against the plain orbit's. Nothing is timed here unless this script is run; it asserts nothing.

Results: OUT/renderer_api_bench.json and OUT/renderer_api_bench.md.

    bench/renderer_api_bench.py [--volume ct-head] [--transfer ct-skin] [--method bsbrc]
                                [--ranks 1,2] [--sizes 512,1024] [--threads 1] [--frames 12]
                                [--elevation 20] [--build build] [--python PYTHON]
                                [--mpirun "mpirun --oversubscribe"] [--data-dir DIR]
                                [--out bench/results/renderer_api]

PYTHON must import sortlast (the pip-installed package, such as the venv that the tests make in
BUILD/tests/api/python/venv) and mpi4py.
"""

import argparse
import datetime
import json
import os
import platform
import shlex
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

# The API side, run by PYTHON under mpirun: prints one JSON object on rank 0.
API_PROGRAM = r"""
import json, sys, time
from mpi4py import MPI
import sortlast

cfg = json.loads(sys.argv[1])
comm = MPI.COMM_WORLD
full = (cfg["size"], cfg["size"])
half = (cfg["size"] // 2, cfg["size"] // 2)
r = sortlast.Renderer(cfg["volume"], comm=comm, size=full, transfer=cfg["transfer"], method=cfg["method"],
                      threads=cfg["threads"], data_dir=cfg["data_dir"] or None)
result = {}
for mode in ("orbit", "preview"):
    frames = []
    for i in range(cfg["frames"]):
        size = half if mode == "preview" and i % 2 == 1 else full
        comm.Barrier()
        start = time.perf_counter()
        r.render(azimuth=i * 360.0 / cfg["frames"], elevation=cfg["elevation"], size=size)
        wall = time.perf_counter() - start
        frames.append({"frame": i, "size": size[0], "t_frame": r.stats["t_frame"], "t_wall": wall})
    result[mode] = frames
if comm.Get_rank() == 0:
    print(json.dumps(result))
"""


def run(cmd, **kw):
    done = subprocess.run(cmd, capture_output=True, text=True, **kw)
    if done.returncode != 0:
        raise SystemExit(f"renderer_api_bench: {' '.join(map(str, cmd))} failed:\n{done.stderr}")
    return done


def median_after_first(rounds, key, size=None):
    """The median of `key` over every round's frames but its first."""
    values = [f[key] for frames in rounds for f in frames[1:] if size is None or f.get("size", size) == size]
    return statistics.median(values) if values else float("nan")


def first_frames(rounds, key):
    return statistics.median(frames[0][key] for frames in rounds)


def cli_case(args, mpirun, ranks, size):
    with tempfile.TemporaryDirectory() as tmp:
        stats = Path(tmp) / "stats.json"
        cmd = [*mpirun, "-n", str(ranks), str(args.build / "bin" / "sortlast"), "render", "--volume", args.volume,
               "--transfer", args.transfer, "--method", args.method, "--size", str(size), "--threads",
               str(args.threads), "--frames", str(args.frames), "--elevation", str(args.elevation), "--out", "",
               "--stats", str(stats), "--quiet"]
        if args.data_dir:
            cmd += ["--data-dir", args.data_dir]
        run(cmd)
        return json.loads(stats.read_text())["frames"]


def cli_summary(rounds):
    return {"first_t_frame": first_frames(rounds, "t_frame"), "median_t_frame": median_after_first(rounds, "t_frame"),
            "median_t_wall": median_after_first(rounds, "t_wall"), "rounds": rounds}


def api_case(args, mpirun, ranks, size):
    cfg = {"volume": args.volume, "transfer": args.transfer, "method": args.method, "threads": args.threads,
           "frames": args.frames, "elevation": args.elevation, "size": size, "data_dir": args.data_dir}
    done = run([*mpirun, "-n", str(ranks), args.python, "-c", API_PROGRAM, json.dumps(cfg)])
    return json.loads(done.stdout.strip().splitlines()[-1])


def api_summary(results, size):
    orbit = [r["orbit"] for r in results]
    preview = [r["preview"] for r in results]
    return {"first_t_frame": first_frames(orbit, "t_frame"), "median_t_frame": median_after_first(orbit, "t_frame"),
            "median_t_wall": median_after_first(orbit, "t_wall"),
            "preview_median_t_frame_full": median_after_first(preview, "t_frame", size),
            "preview_median_t_frame_half": median_after_first(preview, "t_frame", size // 2),
            "orbit": orbit, "preview": preview}


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--volume", default="ct-head")
    p.add_argument("--transfer", default="ct-skin")
    p.add_argument("--method", default="bsbrc")
    p.add_argument("--ranks", default="1,2")
    p.add_argument("--sizes", default="512,1024")
    p.add_argument("--threads", type=int, default=1)
    p.add_argument("--frames", type=int, default=12)
    p.add_argument("--rounds", type=int, default=3)
    p.add_argument("--elevation", type=float, default=20)
    p.add_argument("--build", type=Path, default=ROOT / "build")
    p.add_argument("--python", default=str(ROOT / "build" / "tests" / "api" / "python" / "venv" / "bin" / "python"))
    p.add_argument("--mpirun", default="mpirun --oversubscribe")
    p.add_argument("--data-dir", default=os.environ.get("SORTLAST_DATA", ""))
    p.add_argument("--out", type=Path, default=ROOT / "bench" / "results" / "renderer_api")
    args = p.parse_args()
    if args.frames < 3:
        raise SystemExit("renderer_api_bench: --frames must be 3 or more (the first is left out of the medians)")
    mpirun = shlex.split(args.mpirun)
    cases = []
    for ranks in (int(v) for v in args.ranks.split(",")):
        for size in (int(v) for v in args.sizes.split(",")):
            cli_rounds, api_rounds = [], []
            for _ in range(args.rounds):
                cli_rounds.append(cli_case(args, mpirun, ranks, size))
                api_rounds.append(api_case(args, mpirun, ranks, size))
            cli, api = cli_summary(cli_rounds), api_summary(api_rounds, size)
            cases.append({"ranks": ranks, "size": size, "cli": cli, "api": api})
            print(f"P={ranks} {size}x{size}: t_frame cli {cli['median_t_frame']:.4f} s, api "
                  f"{api['median_t_frame']:.4f} s (medians of frames 1..{args.frames - 1})", file=sys.stderr)
    args.out.mkdir(parents=True, exist_ok=True)
    meta = {"date": datetime.datetime.now().isoformat(timespec="seconds"), "host": platform.node(),
            "load": os.getloadavg(), "volume": args.volume, "transfer": args.transfer, "method": args.method,
            "threads": args.threads, "frames": args.frames, "rounds": args.rounds, "elevation": args.elevation}
    (args.out / "renderer_api_bench.json").write_text(json.dumps({"meta": meta, "cases": cases}, indent=1))
    lines = [f"# Renderer API against `sortlast render` ({meta['date']}, load {meta['load'][0]:.2f})", "",
             f"{args.volume}, {args.transfer}, {args.method}, {args.threads} thread(s) a rank, {args.frames} frames, "
             f"{args.rounds} rounds taking turns (medians leave out each round's first frame; the first-frame "
             f"columns are its median over rounds)", "",
             "| P | size | cli t_frame | api t_frame | api / cli | cli t_wall | api t_wall | first cli | first api | "
             "preview full | preview half |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for c in cases:
        cli, api = c["cli"], c["api"]
        ratio = api["median_t_frame"] / cli["median_t_frame"] if cli["median_t_frame"] > 0 else float("nan")
        lines.append(f"| {c['ranks']} | {c['size']} | {cli['median_t_frame']:.4f} | {api['median_t_frame']:.4f} | "
                     f"{ratio:.2f} | {cli['median_t_wall']:.4f} | {api['median_t_wall']:.4f} | "
                     f"{cli['first_t_frame']:.3f} | {api['first_t_frame']:.3f} | "
                     f"{api['preview_median_t_frame_full']:.4f} | {api['preview_median_t_frame_half']:.4f} |")
    (args.out / "renderer_api_bench.md").write_text("\n".join(lines) + "\n")
    print(f"wrote {args.out / 'renderer_api_bench.md'}", file=sys.stderr)


if __name__ == "__main__":
    main()
