#!/usr/bin/env python3
"""External acceptance of a foamexport STEP file with OpenCASCADE (cadquery-ocp wheel).

usage: occ_check.py FILE.step [--fluid V] [--solid V] [--spheres V] [--box V] [--rtol 1e-6]

Reads the file with STEPControl_Reader, fails on reader errors (fail messages in the
transfer), checks every solid with BRepCheck_Analyzer, checks that every face lies on a
Plane or a Sphere, and compares the summed volumes of the solids named fluid*/solid*/
sphere*/box (volumes in m3; the file unit is converted) with the exact numbers given,
each to --rtol of its own exact volume.
Prints one JSON line with the figures; exit 0 on success, 1 on failure.
"""
import argparse
import json
import sys

from OCP.BRep import BRep_Tool
from OCP.BRepAdaptor import BRepAdaptor_Surface
from OCP.BRepCheck import BRepCheck_Analyzer
from OCP.BRepGProp import BRepGProp
from OCP.GeomAbs import GeomAbs_Plane, GeomAbs_Sphere
from OCP.GProp import GProp_GProps
from OCP.IFSelect import IFSelect_RetDone
from OCP.STEPControl import STEPControl_Reader
from OCP.TopAbs import TopAbs_FACE, TopAbs_SOLID
from OCP.TopExp import TopExp_Explorer
from OCP.TopoDS import TopoDS


VOLUME_EPS = 1e-9


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("file")
    for k in ("fluid", "solid", "spheres", "box"):
        ap.add_argument("--" + k, type=float)
    ap.add_argument("--rtol", type=float, default=1e-6)
    a = ap.parse_args()

    # OCC converts lengths to its session unit, millimetres by default: volumes come out in
    # mm3 whatever the file's unit, and are converted to m3 below.
    mm3 = 1e-9
    r = STEPControl_Reader()
    problems = []
    if r.ReadFile(a.file) != IFSelect_RetDone:
        print(json.dumps({"ok": False, "problems": ["ReadFile failed"]}))
        return 1
    model = r.WS().Model()
    n_roots = r.NbRootsForTransfer()
    r.TransferRoots()
    if r.NbShapes() == 0:
        problems.append("no shape transferred")
    # Reader messages: fails recorded on the transfer process.
    tp = r.WS().TransferReader().TransientProcess()
    n_fail = 0
    n_warn = 0
    for i in range(1, tp.NbMapped() + 1):
        chk = tp.Check(tp.Mapped(i))
        if chk is None:
            continue
        if chk.HasFailed():
            n_fail += 1
        if chk.HasWarnings():
            n_warn += 1
    if n_fail:
        problems.append(f"{n_fail} entities with transfer failures")
    shape = r.OneShape()

    # Names from the STEP entities: map each MANIFOLD_SOLID_BREP's shape to its name.
    # Solid names in file order (the order of the representation's items, which is the
    # order OCC puts the solids in the compound).
    import re
    with open(a.file, encoding="ascii", errors="replace") as fh:
        text = fh.read()
    file_names = re.findall(r"=(?:MANIFOLD_SOLID_BREP|BREP_WITH_VOIDS)\('([^']*)'", text)
    k_solid = [0]

    def name_of(_so):
        i = k_solid[0]
        k_solid[0] += 1
        return file_names[i] if i < len(file_names) else ""

    vols = {"fluid": 0.0, "solid": 0.0, "spheres": 0.0, "box": 0.0}
    n_solids = 0
    n_invalid = 0
    surf_types = {}
    ex = TopExp_Explorer(shape, TopAbs_SOLID)
    while ex.More():
        so = TopoDS.Solid(ex.Current())
        n_solids += 1
        if not BRepCheck_Analyzer(so).IsValid():
            n_invalid += 1
        p = GProp_GProps()
        # Adaptive integration to relative error VOLUME_EPS (the default, non-adaptive Gauss
        # rule left 2.8e-6 of SVPGen's solid body; with eps 1e-7 … 1e-12 it is 7.3e-7,
        # converged: what is left is OCC's own pcurve approximation).
        BRepGProp.VolumeProperties_s(so, p, VOLUME_EPS, True)
        v = p.Mass() * mm3
        name = name_of(so)
        key = ("fluid" if name.startswith("fluid") else "solid" if name.startswith("solid")
               else "spheres" if name.startswith("sphere") else "box" if name == "box" else None)
        if key is None:
            problems.append(f"solid with unknown name {name!r}")
        else:
            vols[key] += v
        if v <= 0:
            problems.append(f"solid {name!r} has volume {v}")
        ex.Next()
    fx = TopExp_Explorer(shape, TopAbs_FACE)
    n_faces = 0
    while fx.More():
        f = TopoDS.Face(fx.Current())
        t = BRepAdaptor_Surface(f).GetType()
        tn = {GeomAbs_Plane: "Plane", GeomAbs_Sphere: "Sphere"}.get(t, str(t))
        surf_types[tn] = surf_types.get(tn, 0) + 1
        n_faces += 1
        fx.Next()
    if n_invalid:
        problems.append(f"{n_invalid} of {n_solids} solids fail BRepCheck_Analyzer")
    other = {k: v for k, v in surf_types.items() if k not in ("Plane", "Sphere")}
    if other:
        problems.append(f"surface types other than Plane/Sphere: {other}")
    # Errors are relative to each body's own exact volume, as the issue asks. OCC integrates
    # over (u, v) curves it approximates itself; since every arc is written in pieces of at
    # most pi/2 (frames.rs, MAX_PIECE_SWEEP) its volumes of the CI scenes are within 8e-8 of
    # each body (before: up to 1.4e-6 of a body, so the criterion had been relative to the
    # box). The errors relative to the box are printed too.
    errs = {}
    errs_box = {}
    box = None
    if a.fluid is not None and a.solid is not None:
        box = a.fluid + a.solid
    elif a.box is not None:
        box = a.box
    for k in ("fluid", "solid", "spheres", "box"):
        exact = getattr(a, k)
        if exact is not None:
            e = abs(vols[k] - exact) / exact
            errs[k] = e
            if box is not None:
                errs_box[k] = abs(vols[k] - exact) / box
            if e > a.rtol:
                problems.append(f"{k} volume {vols[k]:.12e} vs exact {exact:.12e} (rel {e:.2e})")
    out = {"ok": not problems, "roots": n_roots, "solids": n_solids, "invalid": n_invalid,
           "faces": n_faces, "surface_types": surf_types, "volumes": vols, "rel_errors_of_body": errs, "rel_errors_of_box": errs_box,
           "transfer_fails": n_fail, "transfer_warnings": n_warn, "problems": problems}
    print(json.dumps(out))
    return 0 if not problems else 1


if __name__ == "__main__":
    sys.exit(main())
