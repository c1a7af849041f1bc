"""End-to-end checks of `sortlast composite --operator depth`: (H, W, 5) RGBA + depth inputs with
every kind of blank pixel, ties and +inf, against a nearest-wins NumPy reference (ties to the lower
rank) for several process counts and methods; and one clear error, a non-zero exit and no output
for every kind of bad input."""
import os
import re
import shlex
import subprocess
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from cli_support import check, run_tests  # noqa: E402


def make_depth_images(folder, ranks, shape, dtype, seed):
    """Random discs of fragments at five distinct depths (so that ranks tie), with holes of opacity
    0 (colour and depth left in), of depth +inf (colour left in) and of all zeros."""
    rng = np.random.default_rng(seed)
    h, w, _ = shape
    yy, xx = np.mgrid[:h, :w]
    paths, arrays = [], []
    for i in range(ranks):
        cx, cy, r = rng.uniform(0.3, 0.7) * w, rng.uniform(0.3, 0.7) * h, rng.uniform(0.3, 0.5) * min(w, h)
        inside = (xx - cx) ** 2 + (yy - cy) ** 2 < r * r
        alpha = rng.uniform(0.05, 1.0, (h, w))
        a = np.zeros(shape, np.float64)
        for k in range(3):
            a[..., k] = rng.uniform(0, 1, (h, w)) * alpha
        a[..., 3] = alpha
        a[..., 4] = rng.integers(-1, 4, (h, w)) * 0.5
        kind = rng.uniform(0, 1, (h, w))
        a[kind < 0.08, 3] = 0  # blank by opacity, colour and depth still set
        a[(kind >= 0.08) & (kind < 0.16), 4] = np.inf  # blank by depth, colour still set
        a[(kind >= 0.16) & (kind < 0.22)] = 0  # all zero
        a[~inside] = 0
        a[~inside, 4] = np.inf
        a = a.astype(dtype)
        path = os.path.join(folder, f"depth_{i}.npy")
        np.save(path, a)
        paths.append(path)
        arrays.append(a)
    return paths, arrays


def nearest_wins(arrays):
    """Per pixel the non-blank fragment of least depth, the lowest rank's among equal depths;
    (0, 0, 0, 0, +inf) where every rank is blank."""
    stack = np.stack(arrays)  # (P, H, W, 5)
    blank = (stack[..., 3] == 0) | (stack[..., 4] == np.inf)
    depth = np.where(blank, np.inf, stack[..., 4])
    winner = np.argmin(depth, axis=0)  # the first (lowest) rank among ties
    out = np.take_along_axis(stack, winner[None, ..., None], axis=0)[0]
    out[blank.all(axis=0)] = [0, 0, 0, 0, np.inf]
    return out


def run(args, ranks, extra):
    cmd = shlex.split(args.mpirun) + ["-n", str(ranks), args.sortlast, "composite"] + extra
    return subprocess.run(cmd, capture_output=True, text=True, timeout=120)


def test_results(args, folder):
    methods = ("serial", "bs", "bsbrc", "bslc", "bsbr", "radixk-auto", "direct-rle", "bsi-full", "radixk-brc",
               "direct-auto")
    ties_seen = 0
    for ranks in (1, 2, 3, 4, 5, 8):
        shape, dtype = ((37, 29, 5), np.float32) if ranks != 4 else ((32, 48, 5), np.float64)
        paths, arrays = make_depth_images(folder, ranks, shape, dtype, seed=ranks)
        # Compositing runs in float32 (rgbaz32), so float64 inputs are rounded to it first.
        want = nearest_wins([a.astype(np.float32) for a in arrays]).astype(dtype)
        if ranks >= 2:
            a, b = arrays[0], arrays[1]
            tie = (a[..., 3] > 0) & (b[..., 3] > 0) & (a[..., 4] == b[..., 4]) & (a[..., 4] < np.inf)
            ties_seen += int(tie.sum())
        for method in methods + (("bsbrc --remainder fold", "bsi-auto --remainder fold") if ranks in (3, 5) else ()):
            out = os.path.join(folder, "final.npy")
            if os.path.exists(out):
                os.remove(out)
            extra = ["--operator", "depth", "--method"] + method.split() + ["--out", out]
            if method == "bsbrc":
                extra += ["--png", os.path.join(folder, "final.png")]
            p = run(args, ranks, extra + paths)
            what = f"depth {method} P={ranks} {shape} {np.dtype(dtype).name}"
            check(p.returncode == 0, f"{what}: exit {p.returncode}: {p.stderr.strip()}")
            if p.returncode != 0:
                continue
            got = np.load(out)
            check(got.dtype == dtype and got.shape == shape, f"{what}: output {got.dtype} {got.shape}")
            check(np.array_equal(got, want), f"{what}: differs from NumPy at {int((got != want).any(-1).sum())} pixels")
            if method == "bsbrc":
                check(open(os.path.join(folder, "final.png"), "rb").read(8) == b"\x89PNG\r\n\x1a\n", f"{what}: PNG")
    check(ties_seen > 20, f"the inputs tie at only {ties_seen} pixels")


def test_errors(args, folder):
    paths, _ = make_depth_images(folder, 2, (16, 16, 5), np.float32, seed=11)
    rgba = os.path.join(folder, "rgba.npy")
    np.save(rgba, np.zeros((16, 16, 4), np.float32))
    bad = {}
    for name, channel, value in (("nan_depth", 4, np.nan), ("minus_inf", 4, -np.inf), ("inf_alpha", 3, np.inf),
                                 ("alpha_above_one", 3, 1.5)):
        a = np.load(paths[1])
        a[5, 7, channel] = value
        bad[name] = os.path.join(folder, name + ".npy")
        np.save(bad[name], a)
    ints = os.path.join(folder, "bytes5.npy")
    np.save(ints, np.zeros((16, 16, 5), np.uint8))
    out = os.path.join(folder, "out.npy")
    cases = [
        (2, ["--operator", "depth", paths[0], rgba], "rgba.npy: --operator depth needs \\(H, W, 5\\) images"),
        (2, ["--operator", "depth", "--format", "rgba32"] + paths, "--format rgba32 has 4 channels but the image has 5"),
        (2, paths, "RGBA \\+ depth images \\(format rgbaz32\\) are composited with --operator depth"),
        (2, ["--operator", "max"] + paths, "unknown operator 'max'"),
        (2, ["--operator", "depth", "--wire-format", "half"] + paths, "wire format 'half' would round the depth"),
        (2, ["--operator", "depth", "--method", "radixk-rle", "--wire-format", "rgba8"] + paths,
         "wire format 'rgba8' would round the depth"),
        (2, ["--operator", "depth", paths[0], bad["nan_depth"]], "nan_depth.npy: channel 4 \\(depth\\) of pixel \\(x 7, y 5\\) is NaN"),
        (2, ["--operator", "depth", paths[0], bad["minus_inf"]], "minus_inf.npy: channel 4 \\(depth\\) .* is -infinite"),
        (2, ["--operator", "depth", paths[0], bad["inf_alpha"]], "inf_alpha.npy: channel 3 \\(opacity\\) .* is infinite"),
        (2, ["--operator", "depth", paths[0], bad["alpha_above_one"]], "channel 3 \\(opacity\\) .* is 1.5, above 1"),
        (2, ["--operator", "depth", paths[0], ints], "bytes5.npy: uint8 image .*depth images are float"),
    ]
    for ranks, images, pattern in cases:
        p = run(args, ranks, ["--out", out] + images)
        lines = [l for l in p.stderr.splitlines() if l.startswith("sortlast: error:")]
        what = f"bad input {pattern!r}"
        check(p.returncode != 0, f"{what}: exit code 0")
        check(len(lines) == 1, f"{what}: {len(lines)} error lines: {p.stderr.strip()}")
        check(any(re.search(pattern, l) for l in lines), f"{what}: message was {lines}")
        check(not os.path.exists(out), f"{what}: left {out} behind")
    # --sanitize turns a NaN depth into the background and -inf into the nearest float.
    p = run(args, 2, ["--operator", "depth", "--sanitize", "--out", out, paths[0], bad["nan_depth"]])
    check(p.returncode == 0 and "clamped 1 values" in p.stderr, f"--sanitize of a NaN depth: {p.stderr.strip()}")
    if p.returncode == 0:
        fixed = np.load(bad["nan_depth"])
        fixed[5, 7, 4] = np.inf
        check(np.array_equal(np.load(out), nearest_wins([np.load(paths[0]), fixed])), "--sanitize: NaN depth as background")


if __name__ == "__main__":
    run_tests(test_results, test_errors)
