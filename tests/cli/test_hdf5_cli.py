"""End-to-end checks of `sortlast render --volume file.h5:/group/dataset`: the same voxels written
by h5py (chunked, gzip-compressed, with a spacing attribute) and as a raw file render to the same
PNG within 1/255 at 2 ranks, collectively through MPI-IO and independently
(SORTLAST_HDF5_INDEPENDENT=1), as the statistics report; and a missing dataset is one error line
and a non-zero exit, with no output."""
import json
import os
import shlex
import subprocess
import sys
from pathlib import Path

import h5py
import numpy as np
from PIL import Image

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from cli_support import check, run_tests  # noqa: E402

DIMS = (40, 32, 24)  # x, y, z
SPACING = (1.0, 1.25, 1.5)


def voxels():
    """A float32 blob that is not symmetric (so that a swapped axis would show), shape (z, y, x)."""
    nx, ny, nz = DIMS
    z, y, x = np.mgrid[:nz, :ny, :nx].astype(np.float64)
    r = np.sqrt(((x - 0.45 * nx) / nx) ** 2 + ((y - 0.55 * ny) / ny) ** 2 + ((z - 0.4 * nz) / nz) ** 2)
    return (np.clip(1.0 - 2.2 * r, 0, 1) * 200.0 + 0.3 * x).astype(np.float32)


def render(args, spec, extra, folder, env=None):
    mpirun = shlex.split(args.mpirun)
    for name, value in (env or {}).items():
        mpirun += ["-x", f"{name}={value}"]
    cmd = mpirun + ["-n", "2", args.sortlast, "render", "--quiet", "--volume", spec, "--size", "64",
                    "--azimuth", "30", "--elevation", "20"] + extra
    return subprocess.run(cmd, capture_output=True, text=True, timeout=300, cwd=folder)


def pixels(path):
    return np.asarray(Image.open(path).convert("RGBA"), dtype=np.int16)


def test_hdf5_renders_as_raw(args, folder):
    data = voxels()
    raw = os.path.join(folder, "v.raw")
    data.tofile(raw)
    h5 = os.path.join(folder, "v.h5")
    with h5py.File(h5, "w") as f:
        d = f.create_dataset("fields/density", data=data, chunks=(8, 16, 16), compression="gzip")
        d.attrs["spacing"] = np.array(SPACING)
    raw_args = ["--raw-dims", "x".join(map(str, DIMS)), "--raw-type", "float32",
                "--raw-spacing"] + [str(s) for s in SPACING]
    p = render(args, raw, raw_args + ["--out", "raw.png"], folder)
    check(p.returncode == 0, f"raw render: exit {p.returncode}: {p.stderr.strip()}")
    if p.returncode != 0:
        return
    want = pixels(os.path.join(folder, "raw.png"))
    check((want[..., 3] > 0).mean() > 0.1, "the raw render is almost blank, so the comparison would prove nothing")
    for mode, env in (("collective", {}), ("independent", {"SORTLAST_HDF5_INDEPENDENT": "1"})):
        png, stats = f"h5_{mode}.png", f"h5_{mode}.json"
        p = render(args, h5 + ":/fields/density", ["--out", png, "--stats", stats], folder, env)
        check(p.returncode == 0, f"{mode} HDF5 render: exit {p.returncode}: {p.stderr.strip()}")
        if p.returncode != 0:
            continue
        got = pixels(os.path.join(folder, png))
        check(got.shape == want.shape, f"{mode}: image shape {got.shape}, raw's {want.shape}")
        if got.shape == want.shape:
            diff = int(np.abs(got - want).max())
            check(diff <= 1, f"{mode}: HDF5 and raw renders differ by up to {diff}/255")
        volume = json.loads(Path(folder, stats).read_text())["volume"]
        check(volume["dims"] == list(DIMS), f"{mode}: dims {volume['dims']}")
        check(volume["spacing"] == list(SPACING), f"{mode}: spacing {volume['spacing']} (from the attribute)")
        check(volume["source"] == h5 + ":/fields/density", f"{mode}: source {volume['source']}")
        said = volume["read"]
        check(("MPI-IO" in said) if mode == "collective" else said == "independent HDF5 hyperslabs",
              f"{mode}: the statistics say the volume was read as '{said}'")


def test_missing_dataset(args, folder):
    h5 = os.path.join(folder, "one.h5")
    with h5py.File(h5, "w") as f:
        f.create_dataset("v", data=voxels())
    p = render(args, h5 + ":/nope", ["--out", "nope.png"], folder)
    lines = [line for line in p.stderr.splitlines() if line.startswith("sortlast: error:")]
    check(p.returncode != 0, "a missing dataset exits 0")
    check(len(lines) == 1 and "one.h5:/nope" in lines[0] and "no such dataset" in lines[0],
          f"a missing dataset: stderr {p.stderr!r}")
    check("HDF5-DIAG" not in p.stderr, f"HDF5 printed its error stack: {p.stderr!r}")
    check(not os.path.exists(os.path.join(folder, "nope.png")), "a missing dataset left an image")


if __name__ == "__main__":
    run_tests(test_hdf5_renders_as_raw, test_missing_dataset)
