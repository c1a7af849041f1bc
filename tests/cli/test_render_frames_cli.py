"""End-to-end checks of `sortlast render --frames N --orbit DEGREES`: a frame of an orbit is the
image a single render at that azimuth makes (at P = 1 and P = 3), the numbered output names, the
per-frame statistics, the movie, and one clear error with no output file for bad values."""
import json
import os
import shlex
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from cli_support import check, run_tests  # noqa: E402

# A hollow box frame that is not square, so that a quarter turn changes the picture.
VOLUME = ["--volume", "cube:40x24x12", "--transfer", "cube"]


def render(args, ranks, extra, cwd, ffmpeg=None, volume=VOLUME):
    mpirun = shlex.split(args.mpirun)
    if ffmpeg is not None:
        mpirun += ["-x", f"SORTLAST_FFMPEG={ffmpeg}"]
    size = [] if "--size" in extra else ["--size", "40"]
    cmd = mpirun + ["-n", str(ranks), args.sortlast, "render", "--quiet"] + volume + size + extra
    return subprocess.run(cmd, capture_output=True, text=True, timeout=300, cwd=cwd)


def fresh(folder, name):
    path = os.path.join(folder, name)
    shutil.rmtree(path, ignore_errors=True)
    os.makedirs(path)
    return path


def render_stats(args, folder, name, extra):
    """`render` on 2 ranks in a fresh folder `name` with `extra`, which writes --stats s.json: the
    folder and the statistics, or None for them after a failed check of the exit code."""
    work = fresh(folder, name)
    p = render(args, 2, extra + ["--stats", "s.json"], work)
    check(p.returncode == 0, f"{name}: exit {p.returncode}: {p.stderr.strip()}")
    if p.returncode != 0:
        return work, None
    return work, json.loads(Path(work, "s.json").read_text())


def test_frame_equals_single_render(args, folder):
    for ranks, pixel, threads in ((1, "rgba32", 1), (3, "rgba32", 1), (3, "ga64", 1), (2, "rgba8", 1),
                                  (1, "rgba32", 2)):
        what = f"P={ranks} {pixel} {threads} threads"
        work = fresh(folder, f"equal{ranks}{pixel}{threads}")
        common = ["--format", pixel, "--method", "bsbrc", "--threads", str(threads)]
        p = render(args, ranks, common + ["--frames", "3", "--orbit", "90", "--out", "f_%d.png", "--npy", "f_%d.npy"],
                   work)
        check(p.returncode == 0, f"{what} orbit: exit {p.returncode}: {p.stderr.strip()}")
        q = render(args, ranks, common + ["--azimuth", "180", "--out", "single.png", "--npy", "single.npy"], work)
        check(q.returncode == 0, f"{what} single: exit {q.returncode}: {q.stderr.strip()}")
        if p.returncode != 0 or q.returncode != 0:
            continue
        frames = [np.load(os.path.join(work, f"f_{i}.npy")) for i in range(3)]
        single = np.load(os.path.join(work, "single.npy"))
        channels = 2 if pixel == "ga64" else 4
        check(frames[2].shape == (40, 40, channels), f"{what}: frame shape {frames[2].shape}")
        check(frames[2][..., -1].max() > 0.1, f"{what}: frame 2 is blank")
        check(np.array_equal(frames[2], single), f"{what}: frame 2 of --orbit 90 differs from --azimuth 180")
        check(not np.array_equal(frames[0], frames[1]), f"{what}: frames 0 and 1 are the same picture")
        png = Path(work, "f_2.png").read_bytes()
        check(png == Path(work, "single.png").read_bytes(), f"{what}: PNG of frame 2 differs from --azimuth 180")


def test_numbered_names(args, folder):
    work = fresh(folder, "names")
    p = render(args, 2, ["--frames", "3"], work)
    check(p.returncode == 0, f"default --out: exit {p.returncode}: {p.stderr.strip()}")
    check(sorted(os.listdir(work)) == ["sortlast_0000.png", "sortlast_0001.png", "sortlast_0002.png"],
          f"default --out, 3 frames: {sorted(os.listdir(work))}")
    work = fresh(folder, "one")
    p = render(args, 2, ["--frames", "1"], work)
    check(p.returncode == 0 and sorted(os.listdir(work)) == ["sortlast.png"],
          f"default --out, 1 frame: {sorted(os.listdir(work))} {p.stderr.strip()}")
    work = fresh(folder, "pattern")
    os.makedirs(os.path.join(work, "orbit"))
    p = render(args, 2, ["--frames", "2", "--out", "orbit/frame_%04d.png", "--npy", "orbit/a%%_%03d.npy"], work)
    check(p.returncode == 0, f"pattern: exit {p.returncode}: {p.stderr.strip()}")
    check(sorted(os.listdir(os.path.join(work, "orbit"))) ==
          ["a%_000.npy", "a%_001.npy", "frame_0000.png", "frame_0001.png"],
          f"pattern: {sorted(os.listdir(os.path.join(work, 'orbit')))}")


def test_statistics(args, folder):
    work, s = render_stats(args, folder, "stats", ["--frames", "4", "--azimuth", "10", "--out", ""])
    if s is None:
        return
    check([f["azimuth"] for f in s["frames"]] == [10, 100, 190, 280], f"azimuths {[f['azimuth'] for f in s['frames']]}")
    check([f["frame"] for f in s["frames"]] == [0, 1, 2, 3], "frame numbers")
    for f in s["frames"]:
        for key in ("t_render", "t_frame", "t_composite", "t_wall", "t_total", "m_max"):
            check(key in f and f[key] >= 0, f"frame {f['frame']}: {key}")
        # t_frame spans both phases on every rank, from one common start (frame 0's t_render
        # also holds the tables, built before it).
        check(f["t_frame"] >= f["t_composite"], f"frame {f['frame']}: t_frame below t_composite")
        check(f["frame"] == 0 or f["t_frame"] >= f["t_render"],
              f"frame {f['frame']}: t_frame {f['t_frame']} below t_render {f['t_render']}")
        check(f["t_wall"] >= f["t_composite"], f"frame {f['frame']}: t_wall < t_composite")
    summary = s["frame_summary"]
    check(summary["count"] == 4 and summary["orbit"] == 90, f"frame_summary {summary}")
    check(summary["frames_per_second"] > 0 and summary["median_t_render"] > 0, f"frame_summary {summary}")
    check(abs(summary["frames_per_second"] - 4 / summary["t_loop"]) < 1e-9, "frames_per_second is 4 / t_loop")
    check(len(s["runs"]) == 4 and len(s["per_rank"]) == 2, "runs: one per frame; per_rank: one per rank")
    check(sorted(os.listdir(work)) == ["s.json"], f"--out '': {sorted(os.listdir(work))}")


def test_output_times_and_png(args, folder):
    # Rank 0's output of each frame, split into its steps (docs/options.md), and the PNG written on
    # its writer thread decoding to the frame's display bytes: round(clamp(channel) * 255) over black.
    from PIL import Image
    work, s = render_stats(args, folder, "output", ["--frames", "3", "--out", "f_%d.png", "--npy", "f_%d.npy"])
    if s is None:
        return
    keys = ("t_barrier", "t_agree", "t_convert", "t_wait_writer", "t_encode", "t_write")
    for f in s["frames"]:
        for key in keys:
            check(key in f and f[key] >= 0, f"frame {f['frame']}: {key} {f.get(key)}")
        check(f["png_level"] == 1, f"frame {f['frame']}: png_level {f.get('png_level')}")
        check(f["t_wall"] >= f["t_convert"], f"frame {f['frame']}: t_convert above t_wall")
    summary = s["frame_summary"]
    for key in keys:
        values = sorted(f[key] for f in s["frames"])
        check(summary.get("median_" + key) == values[1], f"median_{key} {summary.get('median_' + key)} of {values}")
    check(summary.get("png_row_filter") == "up", f"png_row_filter {summary.get('png_row_filter')}")
    # The writer runs 10 above the ranks' nice value (which is this process's), 19 at most.
    check(summary.get("writer_niceness") == min(19, os.nice(0) + 10) - os.nice(0),
          f"writer_niceness {summary.get('writer_niceness')}")
    renders = [f["t_render"] for f in s["frames"]]
    check(abs(summary["mean_t_render"] - sum(renders) / 3) < 1e-12, f"mean_t_render {summary['mean_t_render']}")
    for i in range(3):
        frame = np.load(os.path.join(work, f"f_{i}.npy")).astype(np.float64)
        expected = (np.clip(frame[..., :3], 0, 1) * 255 + 0.5).astype(np.uint8)
        decoded = np.asarray(Image.open(os.path.join(work, f"f_{i}.png")).convert("RGB"))
        check(expected.max() > 0, f"frame {i} is blank")
        check(np.array_equal(decoded, expected), f"frame {i}: the PNG decodes to other bytes than the frame's")
    # No output: no PNG times, and the level says no PNG was made.
    p = render(args, 2, ["--frames", "2", "--out", "", "--stats", "t.json"], work)
    check(p.returncode == 0, f"no output: exit {p.returncode}: {p.stderr.strip()}")
    if p.returncode == 0:
        frames = json.loads(Path(work, "t.json").read_text())["frames"]
        check(all(f["png_level"] == -1 and f["t_encode"] == 0 and f["t_write"] == 0 for f in frames),
              f"--out '': {[(f['png_level'], f['t_encode'], f['t_write']) for f in frames]}")


def test_termination(args, folder):
    # A ray that stops at opacity `termination` leaves out at most 1 - termination of its colour
    # (premultiplied, each channel at most 1) per brick; stopping earlier takes fewer samples.
    for ranks in (1, 2):
        work = fresh(folder, f"termination{ranks}")
        images, stats = {}, {}
        for termination in ("1", "0.9", "0.5"):
            extra = ["--termination", termination, "--out", "", "--npy", f"t{termination}.npy",
                     "--stats", f"t{termination}.json"]
            p = render(args, ranks, extra, work, volume=["--volume", "sphere", "--transfer", "cube"])
            check(p.returncode == 0, f"termination {termination} P={ranks}: exit {p.returncode}: {p.stderr.strip()}")
            if p.returncode != 0:
                return
            images[termination] = np.load(os.path.join(work, f"t{termination}.npy"))
            stats[termination] = json.loads(Path(work, f"t{termination}.json").read_text())
        samples = {t: sum(s["samples"] for s in stats[t]["subimages"]) for t in stats}
        for termination in ("0.9", "0.5"):
            what = f"termination {termination} P={ranks}"
            check(stats[termination]["settings"]["termination"] == float(termination), f"{what}: statistics' settings")
            error = float(np.abs(images[termination] - images["1"]).max())
            check(0 < error <= ranks * (1 - float(termination)) + 1e-6, f"{what}: image moved by {error}")
            check(samples[termination] < samples["1"], f"{what}: {samples[termination]} samples, {samples['1']} at 1")


def test_movie(args, folder):
    if shutil.which("ffmpeg") is None:
        print("SKIP test_movie: no ffmpeg on PATH")
        return
    work = fresh(folder, "movie")
    p = render(args, 2, ["--frames", "5", "--size", "33", "--out", "", "--movie", "orbit.mp4"], work)
    check(p.returncode == 0, f"movie: exit {p.returncode}: {p.stderr.strip()}")
    check(sorted(os.listdir(work)) == ["orbit.mp4"], f"movie: {sorted(os.listdir(work))}")
    if p.returncode != 0:
        return
    check(Path(work, "orbit.mp4").read_bytes()[4:8] == b"ftyp", "movie: not an MP4 file")
    if shutil.which("ffprobe"):
        probe = subprocess.run(["ffprobe", "-v", "error", "-count_frames", "-select_streams", "v:0", "-show_entries",
                                "stream=nb_read_frames,width,height", "-of", "csv=p=0",
                                os.path.join(work, "orbit.mp4")], capture_output=True, text=True)
        check(probe.stdout.strip() == "34,34,5", f"movie: ffprobe says {probe.stdout.strip()!r}")


def test_errors(args, folder):
    cases = [
        ("frames 0", ["--frames", "0"], "--frames must be in 1..1000000, not 0"),
        ("frames negative", ["--frames=-3"], "--frames must be in 1..1000000, not -3"),
        ("orbit nan", ["--frames", "3", "--orbit", "nan"], "--orbit must be a finite number"),
        ("orbit inf", ["--frames", "3", "--orbit", "inf"], "--orbit must be a finite number"),
        ("orbit -inf", ["--frames", "3", "--orbit=-inf"], "--orbit must be a finite number"),
        ("azimuth nan", ["--azimuth", "nan"], "--azimuth must be a finite number"),
        ("pattern %s", ["--frames", "3", "--out", "f_%s.png"], "'%s' is not an integer conversion"),
        ("two conversions", ["--frames", "3", "--out", "f_%d_%d.png"], "exactly one integer conversion"),
        ("npy pattern", ["--frames", "3", "--npy", "f_%x.npy"], "--npy f_%x.npy: '%x' is not an integer"),
        ("repeat", ["--frames", "3", "--repeat", "2"], "--repeat needs --frames 1"),
        ("movie fps", ["--frames", "3", "--movie", "m.mp4", "--movie-fps", "0"], "--movie-fps must be in"),
        ("termination 0", ["--termination", "0"], "--termination must be in (0, 1]"),
        ("termination above 1", ["--termination", "1.01"], "--termination must be in (0, 1]"),
        ("termination nan", ["--termination", "nan"], "--termination takes a number, not 'nan'"),
        ("movie folder", ["--frames", "3", "--movie", "no/such/m.mp4"], "does not exist"),
    ]
    for ranks in (1, 3):
        for name, extra, text in cases:
            work = fresh(folder, "errors")
            p = render(args, ranks, extra + ["--stats", "s.json"], work)
            what = f"{name} P={ranks}"
            lines = [line for line in p.stderr.splitlines() if line.startswith("sortlast: error:")]
            check(p.returncode != 0, f"{what}: exit 0")
            check(len(lines) == 1, f"{what}: {len(lines)} error lines: {p.stderr.strip()}")
            check(any(text in line for line in lines), f"{what}: no {text!r} in {lines}")
            check(os.listdir(work) == [], f"{what}: left {os.listdir(work)}")
    # A frame that cannot be written (a folder has its name) ends the run on every rank with one
    # error naming it; the frames before it are complete and no temporary file is left.
    for ranks in (1, 3):
        work = fresh(folder, "errors")
        os.makedirs(os.path.join(work, "f_1.png"))
        p = render(args, ranks, ["--frames", "4", "--out", "f_%d.png"], work)
        lines = [line for line in p.stderr.splitlines() if line.startswith("sortlast: error:")]
        check(p.returncode != 0 and len(lines) == 1 and "f_1.png" in lines[0],
              f"unwritable frame P={ranks}: exit {p.returncode}: {p.stderr.strip()}")
        left = sorted(os.listdir(work))
        check(left[:2] == ["f_0.png", "f_1.png"] and "f_3.png" not in left and not any(n.startswith(".") for n in left),
              f"unwritable frame P={ranks}: left {left}")
    # Without ffmpeg: one not on PATH, one not executable.
    for ffmpeg, text in (("no-such-ffmpeg", "not an executable"), ("/dev/null", "not an executable")):
        work = fresh(folder, "errors")
        p = render(args, 2, ["--frames", "3", "--movie", "m.mp4"], work, ffmpeg=ffmpeg)
        lines = [line for line in p.stderr.splitlines() if line.startswith("sortlast: error:")]
        check(p.returncode != 0 and len(lines) == 1 and "--movie m.mp4: needs ffmpeg" in lines[0] and text in lines[0],
              f"ffmpeg {ffmpeg}: {p.stderr.strip()}")
        check(os.listdir(work) == [], f"ffmpeg {ffmpeg}: left {os.listdir(work)}")
    # An ffmpeg that fails: the error names the movie, and neither it nor its temporary is left.
    work = fresh(folder, "errors")
    p = render(args, 2, ["--frames", "3", "--movie", "m.mp4", "--out", ""], work, ffmpeg="/bin/false")
    lines = [line for line in p.stderr.splitlines() if line.startswith("sortlast: error:")]
    check(p.returncode != 0 and len(lines) == 1 and "m.mp4: ffmpeg" in lines[0], f"ffmpeg fails: {p.stderr.strip()}")
    check(os.listdir(work) == [], f"ffmpeg fails: left {os.listdir(work)}")


if __name__ == "__main__":
    run_tests(test_frame_equals_single_render, test_numbered_names, test_statistics, test_output_times_and_png,
              test_termination, test_movie, test_errors)
