"""Robustness of `sortlast composite` end to end (docs/robustness.md):

- a rank that exits or throws in the middle of compositing (SORTLAST_FAULT) ends the whole job
  within 30 seconds, non-zero, with a message naming the rank and the stage, and no output or
  temporary file is left;
- NaN, infinite, negative and opacity > 1 pixels are refused naming the file, pixel and value,
  or clamped with --sanitize;
- images whose shapes or dtypes differ across ranks are refused naming both files;
- an 8192 x 8192 image (2^26 pixels, 256 MiB per rank in rgba8) composites correctly.

The 30-second bound is the harness's timeout; nothing here asserts how fast anything ran."""
import os
import re
import shlex
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from cli_support import check, run_tests  # noqa: E402

JOB_TIMEOUT = 30  # seconds: a job still running then counts as hung


def run(args, ranks, extra, env_extra=None, timeout=JOB_TIMEOUT):
    """Runs mpirun in its own process group; on timeout kills the whole group and returns None."""
    cmd = shlex.split(args.mpirun) + ["-n", str(ranks), args.sortlast, "composite"] + extra
    env = dict(os.environ)
    env.pop("SORTLAST_FAULT", None)
    env.update(env_extra or {})
    p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env,
                         start_new_session=True)
    try:
        out, err = p.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        os.killpg(p.pid, signal.SIGKILL)
        p.communicate()
        return None
    return subprocess.CompletedProcess(cmd, p.returncode, out, err)


def error_lines(p):
    return [l for l in p.stderr.splitlines() if l.startswith("sortlast: error:")]


def leftovers(folder, names):
    """Outputs or their temporaries (".<name>.tmp.*", see atomic_file.hpp) present in `folder`."""
    found = []
    for n in os.listdir(folder):
        if n in names or any(n.startswith("." + name + ".tmp") for name in names):
            found.append(n)
    return found


def images(folder, ranks, shape, dtype, seed, prefix="sub"):
    rng = np.random.default_rng(seed)
    paths, arrays = [], []
    for i in range(ranks):
        alpha = rng.uniform(0.1, 0.9, shape[:2])
        a = np.zeros(shape, np.float64)
        a[..., -1] = alpha
        for k in range(shape[2] - 1):
            a[..., k] = rng.uniform(0, 1, shape[:2]) * alpha
        a = a.astype(dtype)
        path = os.path.join(folder, f"{prefix}_{i}.npy")
        np.save(path, a)
        paths.append(path)
        arrays.append(a)
    return paths, arrays


def over_all(arrays):
    acc = np.zeros_like(arrays[0], dtype=np.float64)
    for a in arrays:
        acc = acc + (1 - acc[..., -1:]) * a.astype(np.float64)
    return acc


def test_failing_ranks(args, folder):
    paths, _ = images(folder, 4, (24, 32, 4), np.float32, seed=1)
    outputs = ["out.npy", "out.png", "stats.json"]
    out_args = ["--out", os.path.join(folder, "out.npy"), "--png", os.path.join(folder, "out.png"),
                "--stats", os.path.join(folder, "stats.json")]
    faults = [(0, 1, "exit"), (1, 1, "throw"), (3, 1, "exit"), (2, 2, "throw"), (0, 2, "throw"), (3, 2, "exit"),
              (1, 2, "exit"), (0, 1, "throw")]
    # Each method has two stages at P = 4 (radix-k with k = 2, 2).
    for method in (["bsbrc"], ["bsi-full"], ["radixk-rle", "--radix", "2,2"]):
        for rank, stage, mode in faults:
            what = f"{' '.join(method)} SORTLAST_FAULT={rank}:{stage}:{mode}"
            p = run(args, 4, ["--method"] + method + out_args + paths, {"SORTLAST_FAULT": f"{rank}:{stage}:{mode}"})
            check(p is not None, f"{what}: job still running after {JOB_TIMEOUT} s")
            if p is None:
                continue
            check(p.returncode != 0, f"{what}: exit code 0")
            named = [l for l in error_lines(p) if f"rank {rank} at stage {stage}" in l]
            check(len(named) >= 1, f"{what}: no error line names rank {rank} and stage {stage}: {p.stderr.strip()}")
            left = leftovers(folder, outputs)
            check(not left, f"{what}: left {left}")
            for n in left:
                os.remove(os.path.join(folder, n))
    # A malformed switch is refused, not ignored; a stage that never comes changes nothing.
    p = run(args, 2, out_args + paths[:2], {"SORTLAST_FAULT": "1:two"})
    check(p is not None and p.returncode != 0 and "SORTLAST_FAULT='1:two'" in p.stderr,
          f"malformed SORTLAST_FAULT refused: {p and p.stderr.strip()}")
    check(not leftovers(folder, outputs), "malformed SORTLAST_FAULT left outputs")
    p = run(args, 2, out_args + paths[:2], {"SORTLAST_FAULT": "1:9:throw"})
    check(p is not None and p.returncode == 0, f"a fault at a stage never reached: {p and p.stderr.strip()}")
    for n in leftovers(folder, outputs):
        os.remove(os.path.join(folder, n))


def test_bad_pixels(args, folder):
    out = os.path.join(folder, "out.npy")
    cases = [(np.nan, 0, r"is NaN"), (np.inf, 1, r"is infinite"), (-np.inf, 3, r"is -infinite"),
             (-0.25, 2, r"is -0\.25, negative"), (1.5, 3, r"is 1\.5, above 1"), (1.0000001, 3, r"is 1\.000000\d*, above 1")]
    for dtype in (np.float32, np.float64):
        for value, channel, words in cases:
            paths, arrays = images(folder, 2, (8, 12, 4), dtype, seed=3, prefix="bad")
            arrays[1][3, 5, channel] = value
            np.save(paths[1], arrays[1])
            what = f"{np.dtype(dtype).name} value {value} in channel {channel}"
            p = run(args, 2, ["--out", out] + paths)
            check(p is not None and p.returncode != 0, f"{what}: not refused")
            if p is None:
                continue
            lines = error_lines(p)
            want = re.escape(f"{paths[1]}: channel {channel}") + r"( \(opacity\))? of pixel \(x 5, y 3\) " + words
            check(len(lines) == 1 and re.search(want, lines[0]), f"{what}: message {lines}")
            check(not os.path.exists(out), f"{what}: left {out}")
            p = run(args, 2, ["--sanitize", "--out", out] + paths)
            check(p is not None and p.returncode == 0, f"{what} --sanitize: {p and p.stderr.strip()}")
            if p is None or p.returncode != 0:
                continue
            check("clamped 1 values" in p.stderr, f"{what} --sanitize: no warning: {p.stderr.strip()}")
            fixed = [a.astype(np.float64) for a in arrays]
            fixed[1][3, 5, channel] = 0.0 if (np.isnan(value) or value < 0) else 1.0
            got = np.load(out).astype(np.float64)
            tol = 1e-5  # RGBA images composite as rgba32 (float32) whatever their dtype
            check(np.abs(got - over_all(fixed)).max() <= tol, f"{what} --sanitize: result differs from NumPy")
            os.remove(out)


def test_sizes_differ(args, folder):
    out = os.path.join(folder, "out.npy")
    paths, _ = images(folder, 4, (16, 16, 4), np.float32, seed=4, prefix="same")
    wide = os.path.join(folder, "wide.npy")
    np.save(wide, np.zeros((16, 20, 4), np.float32))
    doubles = os.path.join(folder, "doubles.npy")
    np.save(doubles, np.zeros((16, 16, 4), np.float64))
    for odd, words in ((wide, r"wide\.npy has shape \(16, 20, 4\) float32 but .*same_0\.npy has \(16, 16, 4\) float32"),
                       (doubles, r"doubles\.npy has shape \(16, 16, 4\) float64 but .*same_0\.npy has \(16, 16, 4\) float32")):
        p = run(args, 4, ["--out", out, paths[0], paths[1], odd, paths[3]])
        check(p is not None and p.returncode != 0, f"{words}: not refused")
        if p is None:
            continue
        lines = error_lines(p)
        check(len(lines) == 1 and re.search(words, lines[0]), f"sizes differ: message {lines}")
        check(not os.path.exists(out), "sizes differ: output left")


def test_large_image(args, folder):
    """8192 x 8192 rgba8 at P = 2: blocks that overlap in one corner, so the result is known."""
    n = 8192
    out = os.path.join(folder, "large_out.npy")
    front = np.zeros((n, n, 4), np.uint8)
    back = np.zeros((n, n, 4), np.uint8)
    front[100:4100, 200:6200] = (100, 50, 0, 128)
    back[3000:8000, 5000:8100] = (0, 60, 200, 255)
    paths = [os.path.join(folder, "large_0.npy"), os.path.join(folder, "large_1.npy")]
    np.save(paths[0], front)
    np.save(paths[1], back)
    p = run(args, 2, ["--method", "bsbrc", "--out", out] + paths, timeout=600)
    check(p is not None and p.returncode == 0, f"8192^2 rgba8: {p and p.stderr.strip()}")
    if p is None or p.returncode != 0:
        return
    got = np.load(out)
    want = front.copy()
    only_back = (front[..., 3] == 0)
    want[only_back] = back[only_back]
    both = (front[..., 3] != 0) & (back[..., 3] != 0)
    # The 8-bit over of pixel.hpp: front + round((255 - front.alpha) * back / 255), exactly.
    scaled = (255 - 128) * back[both].astype(np.int32) + 128
    want[both] = np.minimum(front[both].astype(np.int32) + ((scaled + (scaled >> 8)) >> 8), 255).astype(np.uint8)
    diff = np.abs(got.astype(np.int32) - want.astype(np.int32)).max()
    check(got.shape == (n, n, 4) and diff == 0, f"8192^2 rgba8: result differs by {diff}")
    for f in paths + [out]:
        os.remove(f)


def test_large_image_unless_skipped(args, folder):
    if os.environ.get("SORTLAST_SKIP_LARGE_TESTS") != "1":
        test_large_image(args, folder)


if __name__ == "__main__":
    run_tests(test_failing_ranks, test_bad_pixels, test_sizes_differ, test_large_image_unless_skipped)
