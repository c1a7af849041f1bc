"""End-to-end checks of `sortlast composite`: results against NumPy, statistics keys and values,
and one clear error with a non-zero exit and no output for every kind of bad input."""
import json
import os
import re
import shlex
import subprocess
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from cli_support import check, run_tests  # noqa: E402


def make_images(folder, ranks, shape, dtype, seed):
    rng = np.random.default_rng(seed)
    h, w, c = shape
    yy, xx = np.mgrid[:h, :w]
    paths, arrays = [], []
    for i in range(ranks):
        cx, cy, r = rng.uniform(0.3, 0.7) * w, rng.uniform(0.3, 0.7) * h, rng.uniform(0.25, 0.45) * min(w, h)
        inside = (xx - cx) ** 2 + (yy - cy) ** 2 < r * r
        alpha = rng.uniform(0.05, 0.95, (h, w))
        a = np.zeros(shape, np.float64)
        a[..., c - 1] = np.where(inside, alpha, 0)
        for k in range(c - 1):
            a[..., k] = np.where(inside, rng.uniform(0, 1, (h, w)) * alpha, 0)
        a = a.astype(dtype)
        path = os.path.join(folder, f"sub_{i}.npy")
        np.save(path, a)
        paths.append(path)
        arrays.append(a.astype(np.float64))
    return paths, arrays


def over_front_to_back(arrays):
    acc = np.zeros_like(arrays[0])
    for a in arrays:
        acc = acc + (1 - acc[..., -1:]) * a
    return acc


def run(args, ranks, extra):
    cmd = shlex.split(args.mpirun) + ["-n", str(ranks), args.sortlast, "composite"] + extra
    return subprocess.run(cmd, capture_output=True, text=True, timeout=120)


def test_results(args, folder):
    cases = [((48, 64, 2), np.float64, 1e-12), ((37, 29, 4), np.float32, 1e-5), ((40, 40, 2), np.float32, 1e-5)]
    methods = ("serial", "bs", "bsbr", "bslc", "bsbrc", "radixk-auto", "direct-brc", "bsi-auto", "radixk-auto:fixed")
    for ranks in (1, 2, 3, 4, 6):
        for shape, dtype, tol in cases:
            paths, arrays = make_images(folder, ranks, shape, dtype, seed=ranks)
            want = over_front_to_back(arrays)
            for method in methods:
                out = os.path.join(folder, "final.npy")
                stats = os.path.join(folder, "stats.json")
                png = os.path.join(folder, "final.png")
                name, _, parts = method.partition(":")
                p = run(args, ranks, ["--method", name, "--parts", parts or "auto", "--out", out, "--png", png,
                                      "--stats", stats] + paths)
                what = f"{method} P={ranks} {shape} {np.dtype(dtype).name}"
                check(p.returncode == 0, f"{what}: exit {p.returncode}: {p.stderr.strip()}")
                if p.returncode != 0:
                    continue
                got = np.load(out)
                check(got.dtype == dtype and got.shape == shape, f"{what}: output {got.dtype} {got.shape}")
                check(np.abs(got.astype(np.float64) - want).max() <= tol, f"{what}: differs from NumPy")
                check(open(png, "rb").read(8) == b"\x89PNG\r\n\x1a\n", f"{what}: PNG signature")
                s = json.load(open(stats))
                for key in ("method", "ranks", "width", "height", "pixel_bytes", "t_comp", "t_comm", "t_total",
                            "t_gather", "t_frame", "m_max", "per_rank"):
                    check(key in s, f"{what}: stats lack {key}")
                check(s["method"] == name and s["ranks"] == ranks, f"{what}: stats method/ranks")
                by_content = name in ("radixk-auto", "direct-brc") and not parts
                check(s["parts"] == ("content" if by_content else "fixed"), f"{what}: stats parts {s['parts']}")
                check(s["width"] == shape[1] and s["height"] == shape[0], f"{what}: stats size")
                check(len(s["per_rank"]) == ranks, f"{what}: per_rank length")
                check(s["m_max"] == max(r["bytes_received"] for r in s["per_rank"]), f"{what}: m_max")
                check(s["t_total"] >= max(r["t_comp"] for r in s["per_rank"]), f"{what}: t_total")
                check(s["t_frame"] == max(r["t_frame"] for r in s["per_rank"]), f"{what}: t_frame")
                check(s["t_frame"] >= s["t_gather"], f"{what}: t_frame below t_gather")
                if method == "bs" and ranks in (1, 2, 4) and shape[0] % 4 == 0 and shape[1] % 4 == 0:
                    expected = s["pixel_bytes"] * shape[0] * shape[1] * (1 - 1 / ranks)
                    check(s["m_max"] == expected, f"{what}: m_max {s['m_max']} != {expected}")


def test_keep_distributed(args, folder):
    """The pieces written with --keep-distributed, added at their rectangles, give the image of
    --out; --repeat medians include t_frame."""
    pieces = os.path.join(folder, "pieces")
    os.makedirs(pieces, exist_ok=True)
    for ranks in (1, 3, 4):
        paths, arrays = make_images(folder, ranks, (37, 29, 4), np.float32, seed=20 + ranks)
        want = over_front_to_back(arrays)
        for method in ("bsbrc", "bslc", "radixk-auto", "direct-rle", "bs"):
            for name in os.listdir(pieces):
                os.remove(os.path.join(pieces, name))
            what = f"--keep-distributed {method} P={ranks}"
            stats = os.path.join(folder, "stats.json")
            p = run(args, ranks, ["--method", method, "--keep-distributed", pieces, "--repeat", "3", "--stats", stats]
                    + paths)
            check(p.returncode == 0, f"{what}: exit {p.returncode}: {p.stderr.strip()}")
            if p.returncode != 0:
                continue
            total = np.zeros((37, 29, 4), np.float64)
            for r in range(ranks):
                region = json.load(open(os.path.join(pieces, f"piece_{r:03d}.json")))
                piece = np.load(os.path.join(pieces, f"piece_{r:03d}.npy")).astype(np.float64)
                check(region["rank"] == r and region["width"] == 29 and region["height"] == 37, f"{what}: region {r}")
                check(piece.shape == (region["y1"] - region["y0"], region["x1"] - region["x0"], 4), f"{what}: shape")
                total[region["y0"]:region["y1"], region["x0"]:region["x1"]] += piece
            check(np.abs(total - want).max() <= 1e-5, f"{what}: reassembled pieces differ from NumPy")
            s = json.load(open(stats))
            check(s["repeat"] == 3 and len(s["runs"]) == 3 and "t_frame" in s["runs"][0], f"{what}: runs")
    paths, _ = make_images(folder, 2, (16, 16, 4), np.float32, seed=9)
    p = run(args, 2, paths)
    check(p.returncode != 0 and "exactly one of --out" in p.stderr, "neither --out nor --keep-distributed refused")
    p = run(args, 2, ["--keep-distributed", os.path.join(folder, "nowhere")] + paths)
    check(p.returncode != 0 and "not a folder" in p.stderr, "missing --keep-distributed folder refused")


def test_errors(args, folder):
    paths, _ = make_images(folder, 4, (16, 16, 4), np.float32, seed=9)
    small = os.path.join(folder, "small.npy")
    np.save(small, np.zeros((8, 8, 4), np.float32))
    ints = os.path.join(folder, "ints.npy")
    np.save(ints, np.zeros((16, 16, 4), np.int32))
    three = os.path.join(folder, "three.npy")
    np.save(three, np.zeros((16, 16, 3), np.float32))
    truncated = os.path.join(folder, "truncated.npy")
    with open(paths[0], "rb") as f:
        data = f.read()
    with open(truncated, "wb") as f:
        f.write(data[: len(data) // 2])
    out = os.path.join(folder, "out.npy")
    cases = [
        (4, paths[:3], "composite got 3 images for 4 ranks"),
        (3, ["--method", "radixk", "--radix", "2,2"] + paths[:3], "radix 2,2 multiplies to 4, not to the 3 ranks"),
        (2, ["--wire-format", "zip"] + paths[:2], "--wire must be native, half or rgba8, not 'zip'"),
        (2, ["--remainder", "squash"] + paths[:2], "--remainder must be telescope or fold, not 'squash'"),
        (2, ["--parts", "nearest"] + paths[:2], "--parts must be auto, fixed or content, not 'nearest'"),
        (2, ["--method", "bsbrc", "--parts", "content"] + paths[:2],
         "parts by content need the radixk or direct schedule, not method 'bsbrc'"),
        (4, [paths[0], paths[1], small, paths[3]], "small.npy has shape \\(8, 8, 4\\) float32 but"),
        (2, [paths[0], ints], "ints.npy: .*dtype"),
        (2, [paths[0], three], "three.npy"),
        (2, [paths[0], os.path.join(folder, "missing.npy")], "missing.npy: cannot open"),
        (2, [paths[0], truncated], "truncated.npy"),
    ]
    for ranks, images, pattern in cases:
        if os.path.exists(out):
            os.remove(out)
        p = run(args, ranks, ["--out", out] + images)
        lines = [l for l in p.stderr.splitlines() if l.startswith("sortlast: error:")]
        what = f"bad input {pattern!r}"
        check(p.returncode != 0, f"{what}: exit code 0")
        check(len(lines) == 1, f"{what}: {len(lines)} error lines: {p.stderr.strip()}")
        check(any(re.search(pattern, l) for l in lines), f"{what}: message was {lines}")
        check(not os.path.exists(out), f"{what}: left {out} behind")
        check(not [n for n in os.listdir(folder) if n.startswith(".out.npy")], f"{what}: left a temporary file")
    fold = os.path.join(folder, "fold.npy")
    p = run(args, 3, ["--method", "bsbrc", "--remainder", "fold", "--out", fold] + paths[:3])
    check(p.returncode == 0 and os.path.exists(fold), f"--remainder fold on 3 ranks: {p.stderr.strip()}")
    p = run(args, 4, ["--method", "radixk", "--radix", "2,2", "--wire-format", "half", "--out", fold] + paths)
    check(p.returncode == 0, f"--radix 2,2 --wire-format half on 4 ranks: {p.stderr.strip()}")
    p = run(args, 2, ["--method", "nonsense", "--out", out] + paths[:2])
    check(p.returncode != 0 and "unknown method 'nonsense'" in p.stderr, "unknown method refused")
    p = run(args, 2, ["--out", os.path.join(folder, "no", "such", "dir.npy")] + paths[:2])
    check(p.returncode != 0 and "does not exist" in p.stderr, "missing output folder refused")


if __name__ == "__main__":
    run_tests(test_results, test_keep_distributed, test_errors)
