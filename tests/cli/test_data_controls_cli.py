"""End-to-end checks of what decides which of a volume is shown and how it is coloured, and of time
series: --steps renders each file as a single render of it does (with the first step's range),
reads the next step while a frame runs and refuses bad series with one line; --clip-box blanks what
lies outside and leaves the rest unchanged, and equals the same half-spaces given as --clip-plane;
--gradient-opacity and --range do what they say; --legend changes only the legend's corner."""
import json
import os
import shlex
import subprocess
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from cli_support import check, run_tests  # noqa: E402

DIMS = (40, 32, 24)  # x, y, z
NORMALIZED = {"domain": "normalized", "opacity": [[0.0, 0.0], [0.3, 0.0], [0.6, 0.4], [1.0, 0.8]],
              "color": [[0.0, 0.1, 0.2, 0.9], [0.5, 0.9, 0.8, 0.2], [1.0, 0.9, 0.1, 0.1]]}


def render(args, ranks, extra, cwd, size=48):
    cmd = shlex.split(args.mpirun) + ["-n", str(ranks), args.sortlast, "render", "--quiet", "--size", str(size)] + extra
    return subprocess.run(cmd, capture_output=True, text=True, timeout=300, cwd=cwd)


def step_volume(k):
    """Step k of a series: a blob whose centre moves along x and whose values grow with k."""
    z, y, x = np.mgrid[0:DIMS[2], 0:DIMS[1], 0:DIMS[0]].astype(np.float64)
    cx = 12 + 6 * k
    r2 = (x - cx) ** 2 + (y - 16) ** 2 + (z - 12) ** 2
    return (np.clip(200 - 4 * r2, 0, None) * (1 + 0.25 * k)).astype(np.uint16)


def write_series(folder, steps):
    for k in steps:
        step_volume(k).tofile(os.path.join(folder, f"step_{k:03d}.raw"))
    Path(folder, "tf.json").write_text(json.dumps(NORMALIZED))


def raw_args(volume):
    return ["--volume", volume, "--raw-dims", "x".join(map(str, DIMS)), "--raw-type", "uint16", "--transfer", "tf.json"]


def test_steps(args, folder):
    work = os.path.join(folder, "steps")
    os.makedirs(work)
    write_series(work, range(4))
    p = render(args, 2, raw_args("step_%03d.raw") + ["--steps", "1:3", "--npy", "f_%d.npy", "--out", "f_%d.png",
                                                      "--stats", "s.json"], work)
    check(p.returncode == 0, f"--steps: exit {p.returncode}: {p.stderr.strip()}")
    if p.returncode != 0:
        return
    stats = json.loads(Path(work, "s.json").read_text())
    frames = stats["frames"]
    check([f["step"] for f in frames] == [1, 2, 3], f"--steps 1:3 rendered steps {[f['step'] for f in frames]}")
    check([f["volume"] for f in frames] == [f"step_{k:03d}.raw" for k in (1, 2, 3)], "the frames' volumes")
    check([f["read_overlapped"] for f in frames] == [False, True, True],
          f"steps 2 and 3 read while the frame before ran: {[f['read_overlapped'] for f in frames]}")
    first = step_volume(1)
    check(stats["transfer_range"] == [float(first.min()), float(first.max())] and
          stats["transfer_range_from"] == "first step", f"the series' range: {stats['transfer_range']}")
    check(frames[2]["max"] == float(step_volume(3).max()), "frame 2's own value range is its step's")
    lo, hi = first.min(), first.max()
    for i, k in enumerate((1, 2, 3)):
        q = render(args, 3, raw_args(f"step_{k:03d}.raw") + ["--range", f"{lo},{hi}", "--npy", f"single_{k}.npy"], work)
        check(q.returncode == 0, f"step {k} alone: {q.stderr.strip()}")
        if q.returncode == 0:
            a, b = np.load(os.path.join(work, f"f_{i}.npy")), np.load(os.path.join(work, f"single_{k}.npy"))
            check(np.abs(a - b).max() <= 1 / 255, f"frame {i} differs from step {k} rendered alone with its range")
            check(a[..., 3].max() > 0.1, f"frame {i} is blank")
    check(not np.array_equal(np.load(os.path.join(work, "f_0.npy")), np.load(os.path.join(work, "f_2.npy"))),
          "the series' frames are all the same picture")
    # With an orbit too: frame 1 is step 2 at azimuth 90.
    p = render(args, 2, raw_args("step_%03d.raw") + ["--steps", "1:2", "--orbit", "90", "--npy", "o_%d.npy"], work)
    q = render(args, 2, raw_args("step_002.raw") + ["--range", f"{lo},{hi}", "--azimuth", "90", "--npy", "o.npy"], work)
    check(p.returncode == 0 and q.returncode == 0, f"--steps with --orbit: {p.stderr.strip()} {q.stderr.strip()}")
    if p.returncode == 0 and q.returncode == 0:
        check(np.abs(np.load(os.path.join(work, "o_1.npy")) - np.load(os.path.join(work, "o.npy"))).max() <= 1 / 255,
              "--steps --orbit 90: frame 1 differs from step 2 at azimuth 90")


def test_bad_series(args, folder):
    work = os.path.join(folder, "bad")
    os.makedirs(work)
    write_series(work, range(2))
    np.zeros((DIMS[2], DIMS[1], DIMS[0] - 1), np.uint16).tofile(os.path.join(work, "step_002.raw"))
    cases = [
        (["--steps", "0:3"], "step_002.raw"),  # other dimensions: the raw size does not match
        (["--steps", "0:1", "--frames", "2"], "leave --frames out"),
        (["--steps", "3:1"], "0 <= A <= B"),
        (["--steps", "0:1:0"], "S >= 1"),
        (["--steps", "x"], "A:B or A:B:S"),
    ]
    for extra, expected in cases:
        p = render(args, 2, raw_args("step_%03d.raw") + extra + ["--out", "bad_%d.png"], work)
        lines = [line for line in p.stderr.strip().splitlines() if line.startswith("sortlast")]
        check(p.returncode != 0, f"{extra}: exit 0")
        check(any(expected in line for line in lines), f"{extra}: no error naming '{expected}': {p.stderr.strip()}")
    p = render(args, 2, raw_args("step_000.raw") + ["--steps", "0:1"], work)
    check(p.returncode != 0 and "pattern" in p.stderr, f"--steps without a pattern: {p.stderr.strip()}")
    p = render(args, 2, raw_args("missing_%03d.raw") + ["--steps", "0:1", "--out", "m_%d.png"], work)
    check(p.returncode != 0 and "missing_000.raw" in p.stderr, f"a missing step: {p.stderr.strip()}")
    check(not any(name.startswith("m_") for name in os.listdir(work)), "a missing first step wrote a frame")


def frame(args, work, name, extra, ranks=2, size=64):
    """The sphere through the normalized transfer function (tf.json in `work`) with `extra`."""
    Path(work, "tf.json").write_text(json.dumps(NORMALIZED))
    p = render(args, ranks, ["--volume", "sphere:40", "--transfer", "tf.json"] + extra + ["--npy", name], work, size)
    check(p.returncode == 0, f"{extra}: exit {p.returncode}: {p.stderr.strip()}")
    return np.load(os.path.join(work, name)) if p.returncode == 0 else None


def test_clip(args, folder):
    work = os.path.join(folder, "clip")
    os.makedirs(work)
    # sphere:40 lies on 0..39 on each axis (origin 0, spacing 1); keep x <= 19.5. At azimuth 0
    # the eye looks along -y, so each column of the image is one x.
    full = frame(args, work, "full.npy", [])
    box = frame(args, work, "box.npy", ["--clip-box", "0,19.5,0,39,0,39"])
    plane = frame(args, work, "plane.npy", ["--clip-plane", "1,0,0,19.5"], ranks=3)
    if full is None or box is None or plane is None:
        return
    check(np.abs(box - plane).max() <= 1 / 255, "--clip-box and the same half-space as --clip-plane differ")
    alpha_full, alpha_box = full[..., 3], box[..., 3]
    cols = np.where(alpha_full.max(axis=0) > 0)[0]
    check(len(cols) > 10, "the sphere is not in the image")
    changed = np.where(np.abs(full - box).max(axis=(0, 2)) > 1 / 255)[0]
    kept = np.where(alpha_box.max(axis=0) > 0)[0]
    check(len(changed) > 0 and len(kept) > 0, "the clip changed nothing or left nothing")
    if len(changed) and len(kept):
        # One side of the image kept as it was, the other blanked; a few columns between.
        left = kept.max() < changed.max()
        side = changed[changed > kept.max() - 3] if left else changed[changed < kept.min() + 3]
        check(len(side) >= len(cols) // 2 - 3, "the clipped half is not blanked")
        outside = [c for c in changed if (c > kept.max() if left else c < kept.min())]
        check(all(alpha_box[:, c].max() == 0 for c in outside), "a pixel outside the clip box is not blank")
        unchanged = [c for c in cols if (c < kept.max() - 2 if left else c > kept.min() + 2)]
        check(all(np.abs(full[:, c] - box[:, c]).max() <= 1 / 255 for c in unchanged),
              "a pixel whose ray stays inside the clip box changed")
    # Ranks whose bricks are clipped away entirely sit the compositing out.
    p = render(args, 4, ["--volume", "sphere:40", "--transfer", "tf.json", "--clip-box", "0,8,0,39,0,39",
                         "--stats", "s.json", "--out", ""], work)
    check(p.returncode == 0, f"a clip box that leaves bricks out: {p.stderr.strip()}")
    if p.returncode == 0:
        stats = json.loads(Path(work, "s.json").read_text())
        samples = [s["samples"] for s in stats["subimages"]]
        check(0 in samples and max(samples) > 0, f"no brick was clipped away entirely: samples {samples}")
    for bad, expected in ((["--clip-box", "1,2,3"], "six numbers"), (["--clip-box", "2,1,0,1,0,1"], "lower bound"),
                          (["--clip-plane", "0,0,0,1"], "non-zero normal"), (["--clip-plane", "1,0,0"], "per plane")):
        p = render(args, 2, ["--volume", "sphere:40"] + bad + ["--out", "x.png"], work)
        check(p.returncode != 0 and expected in p.stderr, f"{bad}: {p.stderr.strip()}")
        check(not os.path.exists(os.path.join(work, "x.png")), f"{bad} wrote an image")


def test_gradient_opacity_and_range(args, folder):
    work = os.path.join(folder, "gradient")
    os.makedirs(work)
    base = []
    full = frame(args, work, "full.npy", base)
    one = frame(args, work, "one.npy", base + ["--gradient-opacity", "0,1,1000000,1"])
    none = frame(args, work, "none.npy", base + ["--gradient-opacity", "0,0,1000000,0"])
    # The sphere is 1 inside a shell where it falls to 0 at 0.5 a voxel: its gradient is 0 inside,
    # 0.5 in the shell. Gradient opacity 0 below 0.2 hollows it out.
    some = frame(args, work, "some.npy", base + ["--gradient-opacity", "0,0,0.2,0,0.3,1"])
    if full is None or one is None or none is None or some is None:
        return
    check(np.abs(full - one).max() <= 1 / 255, "--gradient-opacity of 1 everywhere changed the image")
    check(none[..., 3].max() == 0, "--gradient-opacity of 0 everywhere left something")
    check(0 < some[..., 3].sum() < full[..., 3].sum(), "a threshold on the gradient removed nothing or everything")
    # The sphere's values span 0..1 (a float volume); the range is what a normalized function spans.
    p = render(args, 1, ["--volume", "sphere:40", "--out", "", "--stats", "s.json"], work)
    lo, hi = (json.loads(Path(work, "s.json").read_text())["volume"][k] for k in ("min", "max"))
    same = frame(args, work, "same.npy", base + ["--range", f"{lo!r},{hi!r}"])
    wide = frame(args, work, "wide.npy", base + ["--range", f"{lo!r},{hi + (hi - lo)!r}"])
    if same is not None and wide is not None:
        check(np.abs(full - same).max() <= 1 / 255, "--range of the data's range changed the image")
        check(np.abs(full - wide).max() > 0.05, "a wider --range changed nothing")
    for bad, expected in ((["--range", "2,1"], "lo < hi"), (["--gradient-opacity", "0,1,2"], "pairs"),
                          (["--gradient-opacity", "5,1,2,1"], "increasing"), (["--gradient-opacity", "0,2"], "0..1")):
        p = render(args, 2, ["--volume", "sphere:40"] + bad, work)
        check(p.returncode != 0 and expected in p.stderr, f"{bad}: {p.stderr.strip()}")


def test_legend(args, folder):
    work = os.path.join(folder, "legend")
    os.makedirs(work)
    from PIL import Image

    paths = {}
    for name, extra in (("plain", []), ("legend", ["--legend"])):
        Path(work, "tf.json").write_text(json.dumps(NORMALIZED))
        p = render(args, 2, ["--volume", "sphere:40", "--transfer", "tf.json", "--out", f"{name}.png"] + extra, work,
                   size=384)
        check(p.returncode == 0, f"{name}: {p.stderr.strip()}")
        paths[name] = os.path.join(work, f"{name}.png")
    if not all(os.path.exists(p) for p in paths.values()):
        return
    plain = np.asarray(Image.open(paths["plain"]).convert("RGB")).astype(int)
    legend = np.asarray(Image.open(paths["legend"]).convert("RGB")).astype(int)
    rows, cols = np.where(np.abs(plain - legend).max(axis=2) > 0)
    check(len(rows) > 2000, f"--legend changed only {len(rows)} pixels")
    if len(rows):
        # The bar and its numbers sit in the lower right corner; the rest is the frame as it was.
        check(rows.min() > 384 // 4 and cols.min() > 384 // 2, f"--legend drew outside its corner: from "
              f"row {rows.min()}, column {cols.min()}")
    p = subprocess.run(shlex.split(args.mpirun) + ["-x", "SORTLAST_FONT=/nonexistent.ttf", "-n", "2", args.sortlast,
                                                  "render", "--quiet", "--volume", "sphere:40", "--size", "64",
                                                  "--legend", "--out", "nofont.png"],
                       capture_output=True, text=True, timeout=300, cwd=work)
    check(p.returncode != 0 and "/nonexistent.ttf" in p.stderr, f"--legend without its font: {p.stderr.strip()}")
    check(not os.path.exists(os.path.join(work, "nofont.png")), "--legend without its font wrote an image")


if __name__ == "__main__":
    run_tests(test_steps, test_bad_series, test_clip, test_gradient_opacity_and_range, test_legend)
