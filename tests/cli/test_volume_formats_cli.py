"""The same voxels written by VTK's own writers (vtkXMLImageDataWriter in every data mode,
encoding, compressor and header type, vtkMetaImageWriter as .mhd + .raw and .mha, compressed or
not) and as headerless raw: `sortlast render` at 2 and 3 ranks must make the same picture from
each, within 1/255 of the raw file's. Python's VTK (Debian's python3-paraview) is required: without
it this test fails."""
import os
import shlex
import subprocess
import sys
from pathlib import Path

import numpy as np
from PIL import Image
from vtkmodules.util.numpy_support import numpy_to_vtk
from vtkmodules.vtkCommonDataModel import vtkImageData
from vtkmodules.vtkIOImage import vtkMetaImageWriter
from vtkmodules.vtkIOXML import vtkXMLImageDataWriter

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from cli_support import check, run_tests  # noqa: E402

DIMS = (26, 21, 17)  # x, y, z
# Float32 values: vtkMetaImageWriter writes the spacing in single precision.
SPACING = (1.0, 1.25, 0.75)


def voxels():
    """A smooth blob with a shell, int16, indexed [z, y, x] (x fastest in memory)."""
    z, y, x = np.meshgrid(*(np.linspace(-1, 1, n) for n in DIMS[::-1]), indexing="ij")
    r = np.sqrt(x * x + 1.3 * y * y + 0.8 * z * z)
    v = 1200 * np.exp(-4 * r * r) + 900 * np.exp(-60 * (r - 0.75) ** 2) - 150 * x
    return np.round(v).astype(np.int16)


def image_data(values):
    image = vtkImageData()
    image.SetDimensions(*DIMS)
    image.SetSpacing(*SPACING)
    image.SetOrigin(3.0, -2.0, 1.5)
    array = numpy_to_vtk(values.ravel(), deep=True)
    array.SetName("density")
    image.GetPointData().SetScalars(array)
    # A second array, first in the file's order, that the active scalars must win over.
    other = numpy_to_vtk((values.ravel() // 3).astype(np.float32), deep=True)
    other.SetName("other")
    image.GetPointData().AddArray(other)
    return image


def write_vti_variants(folder, image):
    """Every vtkXMLImageDataWriter mode and option, with small blocks so arrays span several."""
    paths = []
    for mode in ("ascii", "binary", "appended-raw", "appended-base64"):
        for compressor in ("none", "zlib", "lz4"):
            for header in ("UInt32", "UInt64"):
                if mode == "ascii" and (compressor != "none" or header != "UInt32"):
                    continue
                w = vtkXMLImageDataWriter()
                w.SetInputData(image)
                if mode == "ascii":
                    w.SetDataModeToAscii()
                elif mode == "binary":
                    w.SetDataModeToBinary()
                else:
                    w.SetDataModeToAppended()
                    w.SetEncodeAppendedData(1 if mode == "appended-base64" else 0)
                {"none": w.SetCompressorTypeToNone, "zlib": w.SetCompressorTypeToZLib,
                 "lz4": w.SetCompressorTypeToLZ4}[compressor]()
                (w.SetHeaderTypeToUInt64 if header == "UInt64" else w.SetHeaderTypeToUInt32)()
                w.SetBlockSize(4096)
                if compressor == "zlib" and header == "UInt64":
                    w.SetByteOrderToBigEndian()
                path = os.path.join(folder, f"v-{mode}-{compressor}-{header}.vti")
                w.SetFileName(path)
                check(w.Write() == 1, f"vtkXMLImageDataWriter could not write {path}")
                paths.append(path)
    return paths


def write_metaimage_variants(folder, image):
    paths = []
    for name, raw_name, compressed in (("m.mhd", "m.raw", False), ("mz.mhd", "mz.zraw", True),
                                       ("m.mha", None, False), ("mz.mha", None, True)):
        w = vtkMetaImageWriter()
        w.SetInputData(image)
        w.SetFileName(os.path.join(folder, name))
        if raw_name:
            w.SetRAWFileName(os.path.join(folder, raw_name))
        w.SetCompression(compressed)
        w.Write()
        paths.append(os.path.join(folder, name))
    return paths


def render(args, ranks, volume, png, extra=()):
    cmd = shlex.split(args.mpirun) + ["-n", str(ranks), args.sortlast, "render", "--quiet", "--volume", volume,
                                      "--size", "64", "--azimuth", "30", "--elevation", "20", "--out", png, *extra]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=300)


def read_png(path):
    return np.asarray(Image.open(path).convert("RGBA"), dtype=np.float64) / 255.0


def test_every_writer_renders_as_raw(args, folder):
    values = voxels()
    image = image_data(values)
    raw = os.path.join(folder, "v.raw")
    values.astype("<i2").tofile(raw)
    raw_flags = ["--raw-dims", "x".join(map(str, DIMS)), "--raw-type", "int16",
                 "--raw-spacing", *map(str, SPACING)]
    files = write_vti_variants(folder, image) + write_metaimage_variants(folder, image)
    check(any("LOCAL" in Path(p).read_text(errors="replace")[:2000] for p in files if p.endswith(".mha")),
          "vtkMetaImageWriter wrote no .mha with its data in the file (ElementDataFile = LOCAL)")
    for ranks in (2, 3):
        reference_png = os.path.join(folder, f"raw-{ranks}.png")
        p = render(args, ranks, raw, reference_png, raw_flags)
        check(p.returncode == 0, f"raw at P={ranks}: exit {p.returncode}: {p.stderr.strip()}")
        if p.returncode != 0:
            continue
        reference = read_png(reference_png)
        check(reference[..., :3].max() > 0.2, f"raw at P={ranks}: the picture is blank")
        for path in files:
            what = f"{os.path.basename(path)} at P={ranks}"
            png = os.path.join(folder, f"{os.path.basename(path)}-{ranks}.png")
            p = render(args, ranks, path, png)
            check(p.returncode == 0, f"{what}: exit {p.returncode}: {p.stderr.strip()}")
            if p.returncode != 0:
                continue
            difference = np.abs(read_png(png) - reference).max()
            check(difference <= 1 / 255 + 1e-9, f"{what}: differs from the raw file's picture by {difference * 255:.1f}/255")


def test_array_choice_and_errors(args, folder):
    values = voxels()
    image = image_data(values)
    w = vtkXMLImageDataWriter()
    w.SetInputData(image)
    path = os.path.join(folder, "arrays.vti")
    w.SetFileName(path)
    w.Write()
    # --array other picks the float array: a third of the values, so a different picture.
    p = render(args, 2, path, os.path.join(folder, "density.png"))
    q = render(args, 2, path, os.path.join(folder, "other.png"), ["--array", "other"])
    check(p.returncode == 0 and q.returncode == 0, f"--array: exits {p.returncode}, {q.returncode}: {q.stderr.strip()}")
    if p.returncode == 0 and q.returncode == 0:
        check(np.abs(read_png(os.path.join(folder, "density.png")) - read_png(os.path.join(folder, "other.png"))).max() > 0.05,
              "--array other renders the same picture as the active scalars")
    # An unknown array, and a truncated file: one line naming the file and the problem, no output.
    for extra, mangle, expect in ((["--array", "pressure"], None, "no point data array \"pressure\""),
                                  ([], "cut", "truncated")):
        target = path
        if mangle == "cut":
            # Cut inside the first array's compressed blocks, 200 bytes past the appended data's '_'.
            target = os.path.join(folder, "cut.vti")
            data = Path(path).read_bytes()
            Path(target).write_bytes(data[: data.index(b"<AppendedData") + 200])
        out = os.path.join(folder, f"bad-{mangle}.png")
        p = render(args, 3, target, out, extra)
        lines = [line for line in p.stderr.splitlines() if expect in line]
        check(p.returncode != 0, f"{expect}: exit 0")
        check(len(lines) >= 1 and os.path.basename(target) in lines[0], f"{expect}: stderr {p.stderr.strip()!r}")
        check(not os.path.exists(out), f"{expect}: an output file was written")


if __name__ == "__main__":
    run_tests(test_every_writer_renders_as_raw, test_array_choice_and_errors)
