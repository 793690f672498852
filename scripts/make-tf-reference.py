#!/usr/bin/env python3
"""Reference colours for the ParaView colour-space test (tests/client/test_tf_colorspace.cpp).

Evaluates VTK's own vtkColorTransferFunction with a few of ParaView's shipped presets and writes
what it returns, so the C++ test compares our interpolation with VTK's rather than with itself.

    scripts/make-tf-reference.py [--colormaps PATH/TO/ParaView/Remoting/Views/ColorMaps.json]

With --colormaps it first rewrites tests/data/tf_reference/presets/*.json, trimmed to the
presets below (ParaView's file has a trailing comma that strict JSON parsers reject, so it is
cleaned before parsing). Without it the committed preset files are read. Either way it then
writes tests/data/tf_reference/<preset file stem>.reference.json.

Needs VTK's Python bindings (Debian: python3-vtk9, run with /usr/bin/python3); not a build
dependency: the output is committed. The presets are applied as ParaView's
vtkSMTransferFunctionProxy::ApplyPreset does: "ColorSpace" names the interpolation ("CIELAB"
read as Lab), "HSVWrap" is off unless the preset sets it, duplicate x values are kept
(AllowDuplicateScalars, on in ParaView), and each colour point has midpoint 0.5, sharpness 0.
"""

import argparse
import json
import pathlib
import re

import vtk

ROOT = pathlib.Path(__file__).resolve().parent.parent
OUT = ROOT / "tests" / "data" / "tf_reference"

# ParaView preset name -> file stem: one per colour space, and a long Lab one.
PRESETS = {
    "Cool to Warm": "cool_to_warm",                 # Diverging
    "Warm to Cool": "warm_to_cool",                 # Diverging
    "Blue Orange (divergent)": "blue_orange_divergent",  # Lab
    "Cool to Warm (Extended)": "cool_to_warm_extended",  # Lab, duplicate x
    "Viridis (matplotlib)": "viridis",              # Lab, 256 points
    "Blue - Green - Orange": "blue_green_orange",   # CIELAB
    "Blue to Red Rainbow": "blue_to_red_rainbow",   # HSV (no wrap, as ParaView applies it)
    "blot": "blot",                                 # HSV
    "Black-Body Radiation": "black_body_radiation", # RGB
    "Spectrum Step": "spectrum_step",               # Step
}
# Not shipped: "Blue to Red Rainbow" with HSVWrap on, the shorter way round the hue circle.
WRAPPED = ("Blue to Red Rainbow", "blue_to_red_rainbow_wrapped")

SAMPLES = 64  # evenly over the colour points' x range, ends included
KEEP = ("Name", "ColorSpace", "HSVWrap", "NanColor", "RGBPoints", "Creator", "Source", "License")


def trim(colormaps):
    text = pathlib.Path(colormaps).read_text()
    text = re.sub(r",\s*\]\s*$", "]", text)
    shipped = {p["Name"]: p for p in json.loads(text)}
    # ParaView's file names Viridis "Viridis (matplotlib)" in older releases, "Viridis" now.
    if "Viridis (matplotlib)" not in shipped and "Viridis" in shipped:
        shipped["Viridis (matplotlib)"] = shipped["Viridis"]
    (OUT / "presets").mkdir(parents=True, exist_ok=True)
    for name, stem in PRESETS.items():
        preset = {k: shipped[name][k] for k in KEEP if k in shipped[name]}
        write(OUT / "presets" / f"{stem}.json", [preset])
    wrapped = {k: shipped[WRAPPED[0]][k] for k in KEEP if k in shipped[WRAPPED[0]]}
    wrapped["Name"] = WRAPPED[0] + " (HSVWrap on)"
    wrapped["HSVWrap"] = 1
    write(OUT / "presets" / f"{WRAPPED[1]}.json", [wrapped])


def write(path, value):
    path.write_text(json.dumps(value, indent=1) + "\n")


def vtk_function(preset):
    ctf = vtk.vtkColorTransferFunction()
    ctf.SetAllowDuplicateScalars(True)
    space = preset.get("ColorSpace", "RGB")
    setter = {
        "RGB": ctf.SetColorSpaceToRGB,
        "HSV": ctf.SetColorSpaceToHSV,
        "Lab": ctf.SetColorSpaceToLab,
        "CIELAB": ctf.SetColorSpaceToLab,
        "Diverging": ctf.SetColorSpaceToDiverging,
        "Step": ctf.SetColorSpaceToStep,
    }[space]
    setter()
    ctf.SetHSVWrap(bool(preset.get("HSVWrap", 0)))
    if "NanColor" in preset:
        ctf.SetNanColor(*preset["NanColor"][:3])
    p = preset["RGBPoints"]
    for i in range(0, len(p), 4):
        ctf.AddRGBPoint(p[i], p[i + 1], p[i + 2], p[i + 3], 0.5, 0.0)
    return ctf


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--colormaps", help="ParaView's Remoting/Views/ColorMaps.json")
    args = parser.parse_args()
    if args.colormaps:
        trim(args.colormaps)
    for path in sorted((OUT / "presets").glob("*.json")):
        preset = json.loads(path.read_text())[0]
        ctf = vtk_function(preset)
        xs = preset["RGBPoints"][0::4]
        lo, hi = xs[0], xs[-1]
        samples = []
        for i in range(SAMPLES):
            x = lo + (hi - lo) * i / (SAMPLES - 1)
            samples.append([x] + list(ctf.GetColor(x)))
        # Past both ends (clamped to the end colours) and the colour points themselves.
        for x in [lo - 0.25 * (hi - lo), hi + 0.25 * (hi - lo)] + xs:
            samples.append([x] + list(ctf.GetColor(x)))
        nan = list(ctf.GetColor(float("nan")))
        # One sample [x, r, g, b] a line; repr keeps every double exactly.
        made_by = (f"scripts/make-tf-reference.py, VTK {vtk.vtkVersion.GetVTKVersion()} "
                   "vtkColorTransferFunction::GetColor")
        lines = ",\n  ".join(json.dumps(s) for s in samples)
        (OUT / f"{path.stem}.reference.json").write_text(
            "{\n" f' "preset": "presets/{path.name}",\n' f' "made_by": "{made_by}",\n'
            f' "nan": {json.dumps(nan)},\n' f' "samples": [\n  {lines}\n ]\n' "}\n")


if __name__ == "__main__":
    main()
