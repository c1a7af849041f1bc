#!/usr/bin/python3
"""Our ray caster and VTK's (bench/vtk_peer.py) side by side, in the same run.

For every case (volume and transfer preset) and image size, both render the same orbit of
--frames views (azimuth i * 360 / frames, elevation 0, orthographic, zoom 1, step 0.5 of the
smallest spacing) at each thread count; the time per frame is the median over the orbit:
- ours: `sortlast render --threads T --frames N+1 --orbit 360/N --stats` on one rank, the
  t_render of frames 1..N (frame 0, which also builds the tables and empty-space blocks made
  once per transfer function, left out as VTK's first render is; reading, compositing and
  writing not included), at our default termination (a ray stops at opacity 0.999) and again
  at VTK's (1 - 255/32767, about 0.9922: the same rays as VTK's, in a table of its own);
- VTK: vtkFixedPointVolumeRayCastMapper under `xvfb-run -a`, Render() per view, the first
  render (which also computes VTK's gradients) left out and reported apart.
Both also report CPU time (ours: of the last frame): on a shared machine the gap between wall
and CPU time is waiting.

The images at azimuth 0 are compared (PSNR over RGB in [0, 1], correlation of the luminance);
at the smallest size they are written side by side (ours | VTK | |difference|) as PNGs for
docs/rendering.md. Then P = 1 x 2 threads against P = 2 x 1 thread (mpirun) on the first case
at 768. Results: OUT/render_bench.json and OUT/render_bench.md (the tables).

    bench/render_bench.py [--cases ct-skin,ct-bone,mri] [--sizes 384,768,2048] [--threads 1,2]
                          [--frames 5] [--out bench/results/rendering]
                          [--pictures docs/images/rendering] [--data-dir DIR]
"""

import argparse
import datetime
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
CASES = {"ct-skin": ("ct-head", "ct-skin"), "ct-bone": ("ct-head", "ct-bone"), "mri": ("mri-head", "mri")}


def run(cmd, **kw):
    done = subprocess.run(cmd, capture_output=True, text=True, **kw)
    if done.returncode != 0:
        raise SystemExit(f"render_bench: {' '.join(map(str, cmd))} failed:\n{done.stderr}")
    return done


def read_png(path):
    import vtk
    from vtk.util import numpy_support

    reader = vtk.vtkPNGReader()
    reader.SetFileName(str(path))
    reader.Update()
    img = reader.GetOutput()
    w, h, _ = img.GetDimensions()
    a = numpy_support.vtk_to_numpy(img.GetPointData().GetScalars())
    a = a.reshape(h, w, -1)[::-1]  # VTK's rows run bottom up
    return a[:, :, :3].astype(np.float64) / 255.0


def write_png(path, rgb):
    import vtk
    from vtk.util import numpy_support

    h, w, _ = rgb.shape
    data = np.ascontiguousarray((np.clip(rgb, 0, 1) * 255 + 0.5).astype(np.uint8)[::-1]).reshape(-1, 3)
    img = vtk.vtkImageData()
    img.SetDimensions(w, h, 1)
    img.GetPointData().SetScalars(numpy_support.numpy_to_vtk(data, deep=True))
    writer = vtk.vtkPNGWriter()
    writer.SetFileName(str(path))
    writer.SetInputData(img)
    writer.SetCompressionLevel(9)
    writer.Write()


def compare(a, b):
    mse = float(np.mean((a - b) ** 2))
    psnr = float("inf") if mse == 0 else 10 * np.log10(1.0 / mse)
    la, lb = a @ [0.299, 0.587, 0.114], b @ [0.299, 0.587, 0.114]
    corr = float(np.corrcoef(la.ravel(), lb.ravel())[0, 1])
    return psnr, corr


# VTK's fixed-point ray caster stops a ray once its remaining opacity, in 15-bit fixed point
# (32767 is 1), is below 255 (VTKKWRCHelper_CompositeColorAndCheckEarlyTermination), so at an
# opacity of 1 - 255/32767; ours stops at --termination, 0.999 by default.
VTK_TERMINATION = 1 - 255 / 32767


def ours(sortlast, data_dir, volume, transfer, size, threads, azimuths, tmp, out_png=None, ranks=1,
         termination=None):
    # One orbit in one process, as VTK's: frame 0 at azimuths[0] is left out (it also builds the
    # tables and the empty-space blocks, made once per transfer function, and touches the image
    # memory first), as VTK's first render is; frames 1..N are the views of `azimuths` (the last
    # one a full turn on, at azimuths[0] again).
    frames = len(azimuths)
    stats = tmp / "ours.json"
    pattern = tmp / "ours_%d.png"
    cmd = [sortlast, "render", "--data-dir", data_dir, "--volume", volume, "--transfer", transfer,
           "--size", str(size), "--threads", str(threads), "--azimuth", str(azimuths[0]), "--quiet",
           "--frames", str(frames + 1), "--orbit", str(360.0 / frames), "--stats", str(stats),
           "--out", str(pattern) if out_png else ""]
    if termination is not None:
        cmd += ["--termination", repr(termination)]
    if ranks > 1:
        cmd = ["mpirun", "--oversubscribe", "--allow-run-as-root", "-n", str(ranks)] + cmd
    run(cmd)
    j = json.loads(stats.read_text())
    if out_png:  # the view at azimuths[0]
        Path(str(pattern).replace("%d", str(frames))).replace(out_png)
        for i in range(frames):
            Path(str(pattern).replace("%d", str(i))).unlink(missing_ok=True)
    walls = [f["t_render"] for f in j["frames"][1:]]
    s = j["subimages"][0]  # of the last frame
    return {"ms_per_frame": 1e3 * statistics.median(walls),
            "cpu_ms_per_frame": 1e3 * sum(x.get("t_render_cpu", 0) for x in j["subimages"]),
            "frame_ms": [1e3 * w for w in walls], "samples": s["samples"], "shaded": s.get("shaded"),
            "skipped_empty": s.get("skipped_empty"), "skipped_terminated": s.get("skipped_terminated"),
            "samples_per_second": j.get("samples_per_second"),
            "brick_bytes_per_voxel": j.get("brick_bytes_per_voxel")}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--cases", default="ct-skin,ct-bone,mri")
    ap.add_argument("--sizes", default="384,768,2048")
    ap.add_argument("--threads", default="1,2")
    ap.add_argument("--frames", type=int, default=5, help="views per orbit (2048: at most 3)")
    ap.add_argument("--out", default=str(ROOT / "bench/results/rendering"))
    ap.add_argument("--pictures", default=str(ROOT / "docs/images/rendering"))
    ap.add_argument("--data-dir", default=os.environ.get("SORTLAST_DATA", str(ROOT / "data")))
    ap.add_argument("--sortlast", default=str(ROOT / "build/bin/sortlast"))
    ap.add_argument("--no-ranks", action="store_true", help="skip P = 1 x 2 threads against P = 2 x 1")
    args = ap.parse_args()
    cases = args.cases.split(",")
    for c in cases:
        if c not in CASES:
            raise SystemExit(f"render_bench: unknown case {c} ({', '.join(CASES)})")
    sizes = [int(s) for s in args.sizes.split(",")]
    threads = [int(t) for t in args.threads.split(",")]
    out, pictures = Path(args.out), Path(args.pictures)
    out.mkdir(parents=True, exist_ok=True)
    pictures.mkdir(parents=True, exist_ok=True)
    result = {"date": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
              "machine": {"cores": os.cpu_count(), "node": platform.node(), "load_at_start": os.getloadavg()},
              "command": " ".join(sys.argv), "rows": [], "ranks_vs_threads": None}
    with tempfile.TemporaryDirectory() as t:
        tmp = Path(t)
        for case in cases:
            volume, transfer = CASES[case]
            for size in sizes:
                frames = min(args.frames, 3) if size >= 2048 else args.frames
                azimuths = [i * 360.0 / frames for i in range(frames)]
                ours_png, vtk_png, vtk_json = tmp / "ours.png", tmp / "vtk.png", tmp / "vtk.json"
                row = {"case": case, "volume": volume, "transfer": transfer, "size": size, "frames": frames,
                       "ours": {}, "ours_vtk_termination": {}, "vtk": {}, "vtk_termination": VTK_TERMINATION}
                for n in threads:
                    row["ours"][n] = ours(args.sortlast, args.data_dir, volume, transfer, size, n, azimuths, tmp,
                                          ours_png if n == threads[0] else None)
                    # The same rays as VTK's: stopped where VTK stops them.
                    row["ours_vtk_termination"][n] = ours(args.sortlast, args.data_dir, volume, transfer, size, n,
                                                          azimuths, tmp, termination=VTK_TERMINATION)
                run(["xvfb-run", "-a", str(ROOT / "bench/vtk_peer.py"), "--data-dir", args.data_dir, "--volume", volume,
                     "--transfer", transfer, "--size", str(size), "--threads", ",".join(map(str, threads)),
                     "--frames", str(frames), "--out", str(vtk_png), "--json", str(vtk_json)])
                v = json.loads(vtk_json.read_text())
                for r in v["runs"]:
                    row["vtk"][r["threads"]] = {k: r[k] for k in ("ms_per_frame", "cpu_ms_per_frame", "first_ms", "frame_ms")}
                a, b = read_png(ours_png), read_png(vtk_png)
                row["psnr"], row["correlation"] = compare(a, b)
                if size == min(sizes):
                    picture = pictures / f"{case}-{size}.png"
                    write_png(picture, np.concatenate([a, b, np.abs(a - b)], axis=1))
                    row["picture"] = str(picture.relative_to(ROOT)) if picture.is_relative_to(ROOT) else str(picture)
                result["rows"].append(row)
                line = f"{case} {size}: " + ", ".join(
                    f"{n} thr ours {row['ours'][n]['ms_per_frame']:.0f} ms vtk {row['vtk'][n]['ms_per_frame']:.0f} ms"
                    for n in threads) + f", PSNR {row['psnr']:.1f} dB, corr {row['correlation']:.3f}"
                print(line, flush=True)
                (out / "render_bench.json").write_text(json.dumps(result, indent=2) + "\n")
        if not args.no_ranks:
            volume, transfer = CASES[cases[0]]
            azimuths = [i * 360.0 / args.frames for i in range(args.frames)]
            one = ours(args.sortlast, args.data_dir, volume, transfer, 768, 2, azimuths, tmp, ranks=1)
            two = ours(args.sortlast, args.data_dir, volume, transfer, 768, 1, azimuths, tmp, ranks=2)
            result["ranks_vs_threads"] = {"case": cases[0], "size": 768, "p1_t2": one, "p2_t1": two}
            print(f"{cases[0]} 768: P=1 x 2 threads {one['ms_per_frame']:.0f} ms, "
                  f"P=2 x 1 thread {two['ms_per_frame']:.0f} ms (slowest rank's t_render)", flush=True)
    result["load_at_end"] = os.getloadavg()
    (out / "render_bench.json").write_text(json.dumps(result, indent=2) + "\n")
    (out / "render_bench.md").write_text(tables(result, threads))
    print((out / "render_bench.md").read_text())
    return 0


def tables(result, threads):
    head = "| case | size | " + " | ".join(f"ours {n}T ms (CPU) | VTK {n}T ms (CPU)" for n in threads) + \
           " | ours/VTK " + " | ours/VTK ".join(f"{n}T" for n in threads) + " | PSNR dB | corr | samples/s (1T) |\n"
    head += "|" + "---|" * (5 + 3 * len(threads)) + "\n"
    lines, same = [], []
    for r in result["rows"]:
        cells = [r["case"], f"{r['size']}²"]
        for n in threads:
            o, v = r["ours"][n], r["vtk"][n]
            cells += [f"{o['ms_per_frame']:.0f} ({o['cpu_ms_per_frame']:.0f})", f"{v['ms_per_frame']:.0f} ({v['cpu_ms_per_frame']:.0f})"]
        cells += [f"{r['ours'][n]['ms_per_frame'] / r['vtk'][n]['ms_per_frame']:.2f}" for n in threads]
        sps = r["ours"][threads[0]]["samples_per_second"]
        cells += [f"{r['psnr']:.1f}", f"{r['correlation']:.3f}", f"{sps / 1e6:.1f} M" if sps else "-"]
        lines.append("| " + " | ".join(cells) + " |")
        if r.get("ours_vtk_termination"):
            cells = [r["case"], f"{r['size']}²"]
            for n in threads:
                o = r["ours_vtk_termination"][n]
                cells += [f"{o['ms_per_frame']:.0f} ({o['cpu_ms_per_frame']:.0f})",
                          f"{o['ms_per_frame'] / r['vtk'][n]['ms_per_frame']:.2f}"]
            cells += [f"{r['ours_vtk_termination'][threads[0]]['samples']}", f"{r['ours'][threads[0]]['samples']}"]
            same.append("| " + " | ".join(cells) + " |")
    text = head + "\n".join(lines) + "\n"
    if same:
        text += (f"\nOurs with VTK's termination (--termination {result['rows'][0]['vtk_termination']:.7f}, the same "
                 "rays as VTK's), against the same VTK runs:\n\n| case | size | " +
                 " | ".join(f"ours {n}T ms (CPU) | ours/VTK {n}T" for n in threads) +
                 " | samples (last view) | samples at 0.999 |\n|" + "---|" * (4 + 2 * len(threads)) + "\n" +
                 "\n".join(same) + "\n")
    rv = result.get("ranks_vs_threads")
    if rv:
        text += (f"\n{rv['case']} at {rv['size']}²: P = 1 x 2 threads {rv['p1_t2']['ms_per_frame']:.0f} ms, "
                 f"P = 2 x 1 thread {rv['p2_t1']['ms_per_frame']:.0f} ms (t_render of the slowest rank, median).\n")
    return text


if __name__ == "__main__":
    sys.exit(main())
