#!/usr/bin/python3
"""VTK's CPU ray caster on the same volume, transfer function, view and sample distance as
`sortlast render`, for the side-by-side comparison in bench/render_bench.py and docs/rendering.md.

It uses Debian's python3-vtk9 (installed by scripts/get-peers) with
vtkFixedPointVolumeRayCastMapper, the ray caster ParaView and VisIt users get without a GPU,
rendering offscreen; run it under `xvfb-run -a`, since Debian's VTK is built for X:

    xvfb-run -a bench/vtk_peer.py --volume ct-head --transfer ct-skin --size 768 \
        --threads 1,2 --frames 10 --out vtk.png --json vtk.json

What is matched, and how:
- the volume: the same file our readers load (the CT head's int16 raw slab behind its NRRD
  header, the MRI head's NIfTI-1), handed to VTK through numpy with x varying fastest and no
  flip, placed like our world frame (origin at the centre of the domain, one unit a millimetre);
- the transfer function: the preset's control points, read from render/transfer_function.cpp
  (a "normalized" preset is scaled to the volume's value range), opacities per the smallest
  voxel spacing (ScalarOpacityUnitDistance, the same correction 1 - (1 - a)^(dt / unit) as ours),
  the preset's ambient, diffuse, specular and shininess;
- the view: render/camera.cpp's orbit (azimuth 0 puts the eye on +y looking along -y, +z up,
  elevation raises the eye), orthographic, zoom 1 fitting the projected corners of the domain
  with a 2% margin;
- the sample distance: --step times the smallest spacing, with VTK's automatic adjustment off
  and one ray per pixel (image sample distance 1).

Time per frame (wall, and CPU time of the process, which on a shared machine shows how much of the
wall time was spent waiting) is the median over an orbit of --frames views (azimuth + i * 360 / frames), the
first render (which also computes VTK's gradients and min-max structure) reported apart. The
image written is the view at --azimuth, rendered after the orbit.
"""

import argparse
import gzip
import json
import math
import re
import statistics
import struct
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent


def load_volume(name, data_dir):
    """The voxels as a (z, y, x) numpy array, the spacing (x, y, z) and a description."""
    data_dir = Path(data_dir)
    if name == "ct-head":
        header = (data_dir / "ct-head" / "ct-head.nhdr").read_text()
        fields = dict(line.split(":", 1) for line in header.splitlines()[1:] if ":" in line and not line.startswith("#"))
        fields = {k.strip(): v.strip() for k, v in fields.items()}
        if fields.get("type") != "int16" or fields.get("encoding") != "raw" or fields.get("endian") != "little":
            raise SystemExit(f"vtk_peer: {name}: expected a raw little-endian int16 NRRD")
        dims = [int(v) for v in fields["sizes"].split()]
        spacing = [float(v) for v in fields["spacings"].split()]
        raw = np.fromfile(data_dir / "ct-head" / fields["data file"], dtype="<i2")
        return raw.reshape(dims[2], dims[1], dims[0]), spacing, "ct-head"
    if name == "mri-head":
        data = gzip.decompress((data_dir / "mri-head" / "ch2.nii.gz").read_bytes())
        if struct.unpack_from("<i", data, 0)[0] != 348:
            raise SystemExit(f"vtk_peer: {name}: not a little-endian NIfTI-1 file")
        dim = struct.unpack_from("<8h", data, 40)
        datatype = struct.unpack_from("<h", data, 70)[0]
        pixdim = struct.unpack_from("<8f", data, 76)
        vox_offset = int(struct.unpack_from("<f", data, 108)[0])
        slope, inter = struct.unpack_from("<2f", data, 112)
        types = {2: "u1", 4: "<i2", 8: "<i4", 16: "<f4", 64: "<f8", 256: "i1", 512: "<u2", 768: "<u4"}
        nx, ny, nz = dim[1], dim[2], dim[3]
        v = np.frombuffer(data, dtype=types[datatype], count=nx * ny * nz, offset=vox_offset)
        v = v.reshape(nz, ny, nx)
        if math.isfinite(slope) and slope != 0 and (slope != 1 or inter != 0):
            v = v.astype(np.float32) * slope + inter
        return v, [abs(pixdim[1]), abs(pixdim[2]), abs(pixdim[3])], "mri-head"
    raise SystemExit(f"vtk_peer: unknown volume {name} (ct-head or mri-head)")


def preset(name):
    """The preset's JSON, read from our transfer_function.cpp so there is one copy of it."""
    text = (ROOT / "src/sortlast/render/transfer_function.cpp").read_text()
    m = re.search(r'\{"' + re.escape(name) + r'", R"\((.*?)\)"\}', text, re.S)
    if not m:
        raise SystemExit(f"vtk_peer: no preset {name} in transfer_function.cpp")
    return json.loads(m.group(1))


def orbit_position(azimuth, elevation, distance):
    az, el = math.radians(azimuth), math.radians(elevation)
    return (distance * math.sin(az) * math.cos(el), distance * math.cos(az) * math.cos(el), distance * math.sin(el))


def fit_half_width(half_extent, azimuth, elevation, zoom):
    """camera.cpp's fit: the largest |projected corner| on the image axes, 2% margin, / zoom."""
    toward = np.array(orbit_position(azimuth, elevation, 1.0))
    forward = -toward
    up = np.array([0.0, 0.0, 1.0])
    if abs(np.dot(up, forward)) > 0.999:
        up = np.array([0.0, 1.0, 0.0]) if abs(forward[1]) < 0.9 else np.array([1.0, 0.0, 0.0])
    right = np.cross(forward, up)
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    need = 1e-9
    for corner in range(8):
        p = np.array([half_extent[a] if corner >> a & 1 else -half_extent[a] for a in range(3)])
        need = max(need, abs(np.dot(p, right)), abs(np.dot(p, up)))
    return 1.02 * need / zoom


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--data-dir", default=str(ROOT / "data"))
    ap.add_argument("--volume", default="ct-head", help="ct-head or mri-head")
    ap.add_argument("--transfer", default="ct-skin", help="a preset of render/transfer_function.cpp")
    ap.add_argument("--size", type=int, default=768)
    ap.add_argument("--step", type=float, default=0.5, help="sample distance / smallest spacing")
    ap.add_argument("--azimuth", type=float, default=0.0)
    ap.add_argument("--elevation", type=float, default=0.0)
    ap.add_argument("--zoom", type=float, default=1.0)
    ap.add_argument("--threads", default="1", help="comma-separated thread counts to time")
    ap.add_argument("--frames", type=int, default=10, help="views of the orbit timed per thread count")
    ap.add_argument("--out", help="PNG of the view at --azimuth (with the last thread count)")
    ap.add_argument("--json", help="write the times as JSON here")
    args = ap.parse_args()
    if args.size < 1 or args.size > 16384:
        raise SystemExit("vtk_peer: --size must be in 1..16384")
    if args.frames < 1:
        raise SystemExit("vtk_peer: --frames must be at least 1")
    try:
        threads = [int(t) for t in args.threads.split(",")]
    except ValueError:
        raise SystemExit(f"vtk_peer: --threads {args.threads}: not a list of integers")
    if any(t < 1 or t > 256 for t in threads):
        raise SystemExit("vtk_peer: --threads must be in 1..256")

    import vtk
    from vtk.util import numpy_support

    voxels, spacing, source = load_volume(args.volume, args.data_dir)
    nz, ny, nx = voxels.shape
    vmin, vmax = float(voxels.min()), float(voxels.max())
    image = vtk.vtkImageData()
    image.SetDimensions(nx, ny, nz)
    image.SetSpacing(*spacing)
    image.SetOrigin(*[-0.5 * (n - 1) * s for n, s in zip((nx, ny, nz), spacing)])
    flat = np.ascontiguousarray(voxels).ravel()
    array = numpy_support.numpy_to_vtk(flat, deep=True)
    image.GetPointData().SetScalars(array)

    tf = preset(args.transfer)
    scale = (lambda v: vmin + v * (vmax - vmin)) if tf.get("domain") == "normalized" else (lambda v: v)
    opacity = vtk.vtkPiecewiseFunction()
    for v, a in tf["opacity"]:
        opacity.AddPoint(scale(v), a)
    color = vtk.vtkColorTransferFunction()
    for v, r, g, b in tf.get("color", [[0, 1, 1, 1]]):
        color.AddRGBPoint(scale(v), r, g, b)
    min_spacing = min(spacing)
    prop = vtk.vtkVolumeProperty()
    prop.SetScalarOpacity(opacity)
    prop.SetColor(color)
    prop.SetInterpolationTypeToLinear()
    prop.SetScalarOpacityUnitDistance(tf.get("opacity_unit", min_spacing))
    shading = tf.get("shading", False)
    if shading:
        s = {"ambient": 0.3, "diffuse": 0.7, "specular": 0.2, "shininess": 24}
        if isinstance(shading, dict):
            s.update(shading)
        prop.ShadeOn()
        prop.SetAmbient(s["ambient"])
        prop.SetDiffuse(s["diffuse"])
        prop.SetSpecular(s["specular"])
        prop.SetSpecularPower(s["shininess"])

    mapper = vtk.vtkFixedPointVolumeRayCastMapper()
    mapper.SetInputData(image)
    mapper.SetAutoAdjustSampleDistances(0)
    mapper.SetSampleDistance(args.step * min_spacing)
    mapper.SetImageSampleDistance(1.0)
    volume = vtk.vtkVolume()
    volume.SetMapper(mapper)
    volume.SetProperty(prop)

    renderer = vtk.vtkRenderer()
    renderer.SetBackground(0, 0, 0)
    renderer.AddVolume(volume)
    window = vtk.vtkRenderWindow()
    window.SetOffScreenRendering(1)
    window.SetSize(args.size, args.size)
    window.AddRenderer(renderer)
    camera = renderer.GetActiveCamera()
    camera.ParallelProjectionOn()
    half_extent = [0.5 * (n - 1) * s for n, s in zip((nx, ny, nz), spacing)]
    radius = math.sqrt(sum(h * h for h in half_extent))

    def view(azimuth):
        camera.SetFocalPoint(0, 0, 0)
        camera.SetPosition(*orbit_position(azimuth, args.elevation, 2 * radius))
        camera.SetViewUp(0, 0, 1)
        camera.OrthogonalizeViewUp()
        camera.SetParallelScale(fit_half_width(half_extent, azimuth, args.elevation, args.zoom))
        renderer.ResetCameraClippingRange()

    result = {"renderer": "vtkFixedPointVolumeRayCastMapper", "vtk": vtk.vtkVersion.GetVTKVersion(),
              "volume": source, "dims": [nx, ny, nz], "spacing": spacing, "min": vmin, "max": vmax,
              "transfer": args.transfer, "size": args.size, "step": args.step,
              "sample_distance": args.step * min_spacing, "azimuth": args.azimuth, "elevation": args.elevation,
              "zoom": args.zoom, "frames": args.frames, "runs": []}
    for n in threads:
        vtk.vtkMultiThreader.SetGlobalMaximumNumberOfThreads(n)
        mapper.SetNumberOfThreads(n)
        mapper.Modified()
        view(args.azimuth)
        start = time.perf_counter()
        window.Render()
        first = time.perf_counter() - start
        times, cpu = [], []
        for i in range(args.frames):
            view(args.azimuth + i * 360.0 / args.frames)
            start, cpu_start = time.perf_counter(), time.process_time()
            window.Render()
            times.append(time.perf_counter() - start)
            cpu.append(time.process_time() - cpu_start)
        run = {"threads": n, "first_ms": 1e3 * first, "ms_per_frame": 1e3 * statistics.median(times),
               "cpu_ms_per_frame": 1e3 * statistics.median(cpu), "frame_ms": [1e3 * t for t in times]}
        result["runs"].append(run)
        print(f"vtk_peer: {source} {args.transfer} {args.size}x{args.size} {n} thread(s): "
              f"{run['ms_per_frame']:.1f} ms per frame (median of {args.frames}; CPU {run['cpu_ms_per_frame']:.1f} ms), "
              f"first {run['first_ms']:.1f} ms",
              flush=True)

    if args.out:
        view(args.azimuth)
        window.Render()
        grab = vtk.vtkWindowToImageFilter()
        grab.SetInput(window)
        grab.ReadFrontBufferOff()
        grab.SetInputBufferTypeToRGB()
        grab.Update()
        writer = vtk.vtkPNGWriter()
        writer.SetFileName(args.out)
        writer.SetInputConnection(grab.GetOutputPort())
        writer.Write()
        result["image"] = args.out
    if args.json:
        Path(args.json).write_text(json.dumps(result, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
