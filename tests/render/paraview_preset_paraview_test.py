#!/usr/bin/python3
"""sortlast's ParaView presets against ParaView itself (Debian's python3-paraview).

1. Writes ParaView's shipped presets (every one with RGBPoints) to a file, and the colours and
   opacity that ParaView's own colour map gives for each after ApplyPreset(name, rescale) over a
   range. paraview_preset_test's ParaViewShipped tests import the file by --transfer file:NAME
   and compare, and write two exported presets.
2. Imports the exported presets with ParaView's ImportPresets, applies each without and with
   rescaling, and checks ParaView holds the exported points.
Fails (exit 1) when ParaView is missing: usage: paraview_preset_paraview_test.py TEST_BINARY DIR
"""
import json
import os
import subprocess
import sys

RANGE = (-3.0, 7.0)
SAMPLES = 41


def fail(message):
    print("paraview_preset_paraview_test: " + message, file=sys.stderr)
    sys.exit(1)


def main():
    binary, work = sys.argv[1], sys.argv[2]
    os.makedirs(work, exist_ok=True)
    # ImportPresets keeps what it imports in the user's settings: keep those in the work folder.
    os.environ["HOME"] = os.environ["XDG_CONFIG_HOME"] = os.path.join(work, "home")
    try:
        from paraview import servermanager
        from paraview.simple import GetColorTransferFunction, GetOpacityTransferFunction, ImportPresets
    except ImportError as e:
        fail("ParaView's Python (python3-paraview) is needed: %s" % e)

    shipped = servermanager.vtkSMTransferFunctionPresets.GetInstance()
    presets = [json.loads(shipped.GetPresetAsString(i)) for i in range(shipped.GetNumberOfPresets())
               if shipped.IsPresetBuiltin(i)]
    presets = [p for p in presets if "RGBPoints" in p and p.get("ColorSpace") != "Lab/CIEDE2000"]
    names = [p["Name"] for p in presets]
    presets = [p for p in presets if names.count(p["Name"]) == 1 and ":" not in p["Name"]]
    # Left out: the three with a repeated x. sortlast keeps repeated points in the file's order, as
    # VTK does; ParaView's rescaling sorts them with std::sort, which may swap them.
    presets = [p for p in presets if len(set(p["RGBPoints"][0::4])) == len(p["RGBPoints"]) // 4]
    with open(os.path.join(work, "presets.json"), "w") as f:
        json.dump(presets, f)

    reference = {"range": RANGE, "presets": []}
    for p in presets:
        lut = GetColorTransferFunction("sortlast_" + p["Name"])
        lut.Discretize = 0  # a volume's colours are the continuous function's
        opacity = GetOpacityTransferFunction("sortlast_" + p["Name"])
        lut.RescaleTransferFunction(*RANGE)
        opacity.RescaleTransferFunction(*RANGE)
        if not lut.ApplyPreset(p["Name"], True):
            fail("ParaView did not apply its own preset " + p["Name"])
        ctf, pwf = lut.GetClientSideObject(), opacity.GetClientSideObject()
        samples = []
        for i in range(SAMPLES):
            x = RANGE[0] + (RANGE[1] - RANGE[0]) * i / (SAMPLES - 1)
            rgb = [0.0, 0.0, 0.0]
            ctf.GetColor(x, rgb)
            samples.append([x] + rgb + [pwf.GetValue(x)])
        reference["presets"].append({"name": p["Name"], "samples": samples})
    with open(os.path.join(work, "reference.json"), "w") as f:
        json.dump(reference, f)

    env = dict(os.environ, SORTLAST_PARAVIEW_PRESET_DIR=work)
    run = subprocess.run([binary, "--gtest_filter=ParaViewShipped.*"], env=env)
    if run.returncode != 0:
        fail("the ParaViewShipped tests failed")

    for file_name, name, value_range in (("export_ct_skin.json", "sortlast ct-skin", (-1024.0, 3071.0)),
                                         ("export_viridis.json", "sortlast viridis", (0.0, 255.0))):
        path = os.path.join(work, file_name)
        if not os.path.exists(path):
            fail(path + " was not written")
        with open(path) as f:
            exported = json.load(f)[0]
        ImportPresets(path)
        for rescale, lo_hi in ((False, None), (True, value_range)):
            lut = GetColorTransferFunction("check_%s_%d" % (file_name, rescale))
            opacity = GetOpacityTransferFunction("check_%s_%d" % (file_name, rescale))
            if lo_hi:
                lut.RescaleTransferFunction(-1.0, 1.0)  # anything else: the preset is rescaled back
                opacity.RescaleTransferFunction(-1.0, 1.0)
                lut.RescaleTransferFunction(*lo_hi)
                opacity.RescaleTransferFunction(*lo_hi)
            if not lut.ApplyPreset(name, rescale) or not opacity.ApplyPreset(name, rescale):
                fail("ParaView did not apply the exported preset %s from %s" % (name, path))
            for ours, theirs, what in ((exported["RGBPoints"], lut.RGBPoints, "RGBPoints"),
                                       (exported["Points"], opacity.Points, "Points")):
                theirs = list(theirs)
                if len(ours) != len(theirs) or any(abs(a - b) > 1e-9 * max(1.0, abs(a)) for a, b in zip(ours, theirs)):
                    fail("%s: ParaView's %s (rescale %s) are %s, the file's %s" % (path, what, rescale, theirs[:8], ours[:8]))
            if lut.ColorSpace != "RGB":
                fail("%s: ParaView's colour space is %s" % (path, lut.ColorSpace))
            if "NanColor" in exported and list(lut.NanColor) != exported["NanColor"]:
                fail("%s: ParaView's NanColor is %s" % (path, list(lut.NanColor)))
    print("paraview_preset_paraview_test: %d shipped presets match ParaView; ParaView loads both exports" % len(presets))


if __name__ == "__main__":
    main()
