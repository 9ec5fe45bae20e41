#!/usr/bin/env python3
"""OpenCASCADE's own Boolean on the spheres of a scene, for the STEP benchmark.

usage: occ_boolean.py PRIMITIVES.step --fluid V

Reads a `--step-mode primitives` file (the spheres with the images that cut the box, and the
box, as separate solids), fuses the spheres with BRepAlgoAPI_Fuse (one call, all arguments)
and intersects the fuse with the box (BRepAlgoAPI_Common): what a CAD user who does the
Boolean himself gets. Prints one JSON line: the Boolean's time (s), its fluid volume (m3) and
its error against the exact fluid volume V (m3). Exit 0 whenever the Boolean ran.
"""
import argparse
import json
import re
import sys
import time

from OCP.BRepAlgoAPI import BRepAlgoAPI_Common, BRepAlgoAPI_Fuse
from OCP.BRepGProp import BRepGProp
from OCP.GProp import GProp_GProps
from OCP.STEPControl import STEPControl_Reader
from OCP.TopAbs import TopAbs_SOLID
from OCP.TopExp import TopExp_Explorer
try:  # cadquery-ocp 7.8 names the list type by its element
    from OCP.TopTools import TopTools_ListOfShape
except ImportError:
    from OCP.collections import List_TopoDS_Shape as TopTools_ListOfShape


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("file")
    ap.add_argument("--fluid", type=float, required=True)
    a = ap.parse_args()
    with open(a.file, encoding="ascii", errors="replace") as fh:
        names = re.findall(r"=MANIFOLD_SOLID_BREP\('([^']*)'", fh.read())
    r = STEPControl_Reader()
    r.ReadFile(a.file)
    r.TransferRoots()
    shape = r.OneShape()
    spheres, box = [], None
    ex = TopExp_Explorer(shape, TopAbs_SOLID)
    k = 0
    while ex.More():
        name = names[k] if k < len(names) else ""
        k += 1
        if name == "box":
            box = ex.Current()
        else:
            spheres.append(ex.Current())
        ex.Next()
    t0 = time.time()
    args, tools = TopTools_ListOfShape(), TopTools_ListOfShape()
    args.Append(spheres[0])
    for s in spheres[1:]:
        tools.Append(s)
    fuse = BRepAlgoAPI_Fuse()
    fuse.SetArguments(args)
    fuse.SetTools(tools)
    fuse.Build()
    fluid = BRepAlgoAPI_Common(fuse.Shape(), box).Shape()
    dt = time.time() - t0
    p = GProp_GProps()
    BRepGProp.VolumeProperties_s(fluid, p, 1e-9, True)
    v = p.Mass() * 1e-9  # OCC works in mm
    print(json.dumps({"spheres": len(spheres), "boolean_s": round(dt, 2), "fluid_m3": v,
                      "fluid_rel_error": (v - a.fluid) / a.fluid}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
