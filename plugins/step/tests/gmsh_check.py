#!/usr/bin/env python3
"""External acceptance of a foamexport STEP file with gmsh (pip wheel `gmsh`).

usage: gmsh_check.py FILE.step [--clmax L] [--volumes N] [--dim 3|2] [--sizes-from X.geo]

Imports the file through gmsh's OpenCASCADE kernel (no Boolean is done), generates a coarse
3D mesh (-clmax large, in the file's length unit) and checks that every volume got
tetrahedra. Prints one JSON line; exit 0 on success, 1 on failure.

--sizes-from takes the mesh sizes instead from a foamexport `.geo` script written for the same
scene (its `Mesh.MeshSize*` options, `Field[...]` balls at the necks and `Background Field`,
all in mm): the model is then imported in mm and meshed with straight elements. Why: at a
coarse uniform size gmsh's 3D mesher leaves a REV's fluid empty; with the neck refinements it
meshes every volume.
"""
import argparse
import json
import sys

import gmsh


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("file")
    ap.add_argument("--clmax", type=float, default=1e22)
    ap.add_argument("--volumes", type=int)
    ap.add_argument("--dim", type=int, default=3)
    ap.add_argument("--sizes-from")
    a = ap.parse_args()
    gmsh.initialize(readConfigFiles=False)
    gmsh.option.setNumber("General.Terminal", 0)
    # Keep the file's unit (gmsh would otherwise scale metres to millimetres).
    gmsh.option.setString("Geometry.OCCTargetUnit", "")
    gmsh.option.setNumber("Mesh.CharacteristicLengthMax", a.clmax)
    gmsh.option.setNumber("Mesh.MeshSizeFromCurvature", 12)
    problems = []
    try:
        if a.sizes_from:
            import os
            import tempfile
            with open(a.sizes_from, encoding="utf-8") as fh:
                sizes = [l for l in fh.read().splitlines()
                         if l.startswith(("Field[", "Background Field", "Mesh.MeshSize"))]
            driver = ['SetFactory("OpenCASCADE");', 'Geometry.OCCTargetUnit = "MM";',
                      'Merge "%s";' % os.path.abspath(a.file).replace("\\", "/")] + sizes
            with tempfile.NamedTemporaryFile("w", suffix=".geo", delete=False) as fh:
                fh.write("\n".join(driver) + "\n")
            try:
                gmsh.open(fh.name)
            finally:
                os.unlink(fh.name)
        else:
            gmsh.model.occ.importShapes(a.file)
            gmsh.model.occ.synchronize()
        vols = gmsh.model.getEntities(3)
        gmsh.model.mesh.generate(a.dim)
        tets = {}
        for dim, tag in (vols if a.dim == 3 else []):
            types, elems, _ = gmsh.model.mesh.getElements(dim, tag)
            n = sum(len(e) for t, e in zip(types, elems) if t == 4)
            tets[tag] = n
            if n == 0:
                problems.append(f"volume {tag} has no tetrahedra")
        if not vols:
            problems.append("no volume imported")
        if a.volumes is not None and len(vols) != a.volumes:
            problems.append(f"{len(vols)} volumes imported, expected {a.volumes}")
        tris = 0
        for dim, tag in gmsh.model.getEntities(2):
            types, elems, _ = gmsh.model.mesh.getElements(dim, tag)
            tris += sum(len(e) for t, e in zip(types, elems) if t == 2)
            if a.dim == 2 and not any(t == 2 and len(e) for t, e in zip(types, elems)):
                problems.append(f"surface {tag} has no triangles")
        out = {"ok": not problems, "dim": a.dim, "volumes": len(vols), "triangles": tris, "tetrahedra": sum(tets.values()),
               "surfaces": len(gmsh.model.getEntities(2)), "problems": problems}
    except Exception as e:  # gmsh raises on meshing errors
        out = {"ok": False, "problems": [str(e)]}
    gmsh.finalize()
    print(json.dumps(out))
    return 0 if out["ok"] else 1


if __name__ == "__main__":
    sys.exit(main())
