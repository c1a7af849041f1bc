"""A ParaView scene rendered by pvbatch on every rank, for tests/icet/test_paraview.py and
bench/icet_paraview_bench.py: a Wavelet (ParaView's synthetic volume, split among the ranks) shown
as opaque geometry (a contour and a sphere, z-buffer compositing), as a volume (ordered blending),
or both. Rank 0 saves the screenshot; every rank reports which IceT libraries its process loaded,
read from /proc/self/maps.

    mpirun -n P pvbatch pv_scene.py SCENE OUT.png MAPS.json [--size WxH] [--frames N --times T.json]

SCENE is geometry, volume or both. With --frames, the view is rendered N more times, turning the
camera by 2 degrees each time, and rank 0 writes each Render()'s wall time to T.json."""
import argparse
import json
import time

from paraview.simple import (Contour, CreateRenderView, ColorBy, GetColorTransferFunction,
                             GetOpacityTransferFunction, ProgrammableSource, Render, SaveScreenshot, Show,
                             Sphere, Wavelet)
from paraview import servermanager

parser = argparse.ArgumentParser()
parser.add_argument("scene", choices=["geometry", "volume", "both"])
parser.add_argument("out")
parser.add_argument("maps")
parser.add_argument("--size", default="400x300")
parser.add_argument("--extent", type=int, default=32)
parser.add_argument("--frames", type=int, default=0)
parser.add_argument("--times", default="")
args = parser.parse_args()
width, height = (int(v) for v in args.size.split("x"))

controller = servermanager.vtkProcessModule.GetProcessModule().GetGlobalController()
rank = controller.GetLocalProcessId()

e = args.extent
wavelet = Wavelet(WholeExtent=[-e + 1, e, -e + 1, e, -e + 1, e])
view = CreateRenderView()
view.ViewSize = [width, height]
view.OrientationAxesVisibility = 0
view.Background = [0.1, 0.2, 0.3]
if hasattr(view, "UseColorPaletteForBackground"):
    view.UseColorPaletteForBackground = 0

if args.scene in ("geometry", "both"):
    contour = Contour(Input=wavelet, ContourBy=["POINTS", "RTData"], Isosurfaces=[200.0])
    shown = Show(contour, view)
    shown.DiffuseColor = [0.9, 0.6, 0.3]
    ball = Sphere(Center=[0.6 * e, 0.0, 0.4 * e], Radius=0.35 * e, ThetaResolution=48, PhiResolution=24)
    Show(ball, view).DiffuseColor = [0.3, 0.8, 0.5]
if args.scene in ("volume", "both"):
    volume = Show(wavelet, view)
    volume.SetRepresentationType("Volume")
    ColorBy(volume, ("POINTS", "RTData"))
    lut = GetColorTransferFunction("RTData")
    lut.ApplyPreset("Cool to Warm", True)
    opacity = GetOpacityTransferFunction("RTData")
    opacity.Points = [37.0, 0.0, 0.5, 0.0, 150.0, 0.05, 0.5, 0.0, 277.0, 0.6, 0.5, 0.0]

view.CameraPosition = [3.6 * e, 2.4 * e, 1.9 * e]
view.CameraFocalPoint = [0.0, 0.0, 0.0]
view.CameraViewUp = [0.0, 0.0, 1.0]
view.CameraViewAngle = 30
Render(view)
SaveScreenshot(args.out, view, ImageResolution=[width, height])

times = []
for i in range(args.frames):
    view.CameraPosition = [3.6 * e, 2.4 * e + 0.05 * e * (i + 1), 1.9 * e]
    start = time.perf_counter()
    Render(view)
    times.append(time.perf_counter() - start)
if args.times and rank == 0:
    with open(args.times, "w") as f:
        json.dump({"render_seconds": times}, f)

# pvbatch runs this script on rank 0 alone; a programmable source runs its script on every rank,
# where it lists the IceT libraries that process has loaded.
report = ProgrammableSource()
report.Script = f'''
import json
from paraview import servermanager
rank = servermanager.vtkProcessModule.GetProcessModule().GetGlobalController().GetLocalProcessId()
with open("/proc/self/maps") as f:
    loaded = sorted({{line.split()[-1] for line in f if "libvtkIceT" in line}})
with open("{args.maps}." + str(rank), "w") as f:
    json.dump(loaded, f)
'''
report.UpdatePipeline()
