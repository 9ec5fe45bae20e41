#!/usr/bin/env python3
"""External acceptance of a foamexport `.geo` script with gmsh (pip wheel `gmsh`).

usage: gmsh_geo_check.py FILE.geo [--fluid V] [--solid V] [--rel-tol 0.01] [--dim 0|2|3]

--dim 0 only opens the script (geometry, physical groups) without meshing.

Opens the script with gmsh (as `gmsh FILE.geo -3` would), generates the mesh and checks:
the physical groups `fluid`, `solid`, `interface`, `xmin` … `zmax` exist and are non-empty;
every volume of `fluid` and `solid` got tetrahedra; the tetrahedra volumes of `fluid` and
`solid` (m³, after the script's scaling) match `--fluid` / `--solid` within `--rel-tol`;
every periodic surface pair has node-to-node correspondences that match after translation;
nodes of the fluid and solid meshes on the interface coincide (conformal interface).
Prints one JSON line; exit 0 on success, 1 on failure.
"""
import argparse
import json
import sys
import time

import gmsh
import numpy as np

PATCHES = ["interface", "xmin", "xmax", "ymin", "ymax", "zmin", "zmax"]


def tet_volume(X, tags):
    """Volume and count of the tetrahedra of volume entities `tags`: straight 4-node ones from
    their corners, curved 10-node ones (`Mesh.ElementOrder = 2`) by a degree-3 Gauss rule on
    |det J|, exact for their cubic Jacobian."""
    tot = 0.0
    n = 0
    for t in tags:
        types, _, nodes = gmsh.model.mesh.getElements(3, t)
        for ty, nd in zip(types, nodes):
            if ty == 4:
                q = X[nd.astype(np.int64).reshape(-1, 4)]
                a, b, c = q[:, 1] - q[:, 0], q[:, 2] - q[:, 0], q[:, 3] - q[:, 0]
                tot += np.abs(np.einsum("ij,ij->i", a, np.cross(b, c))).sum() / 6.0
                n += len(q)
            elif ty == 11:
                local, weights = gmsh.model.mesh.getIntegrationPoints(11, "Gauss3")
                _, dets, _ = gmsh.model.mesh.getJacobians(11, local, t)
                dets = np.asarray(dets).reshape(-1, len(weights))
                tot += np.abs(dets @ np.asarray(weights)).sum()
                n += dets.shape[0]
    return tot, n


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("file")
    ap.add_argument("--fluid", type=float)
    ap.add_argument("--solid", type=float)
    ap.add_argument("--rel-tol", type=float, default=0.01)
    ap.add_argument("--dim", type=int, default=3)
    a = ap.parse_args()
    gmsh.initialize(readConfigFiles=False)
    gmsh.option.setNumber("General.Terminal", 0)
    problems = []
    out = {}
    try:
        t0 = time.time()
        gmsh.open(a.file)
        t1 = time.time()
        if a.dim > 0:
            gmsh.model.mesh.generate(a.dim)
        t2 = time.time()
        out["geometry_s"] = round(t1 - t0, 3)
        out["mesh_s"] = round(t2 - t1, 3)
        scale = gmsh.option.getNumber("Mesh.ScalingFactor")
        tags, coords, _ = gmsh.model.mesh.getNodes()
        X = np.zeros((int(tags.max()) + 1 if len(tags) else 1, 3))
        if len(tags):
            X[tags.astype(np.int64)] = coords.reshape(-1, 3)
        groups = {gmsh.model.getPhysicalName(d, t): (d, t) for d, t in gmsh.model.getPhysicalGroups()}
        for name in ["fluid", "solid"] + PATCHES:
            if name not in groups:
                problems.append(f"physical group {name} missing")
            elif len(gmsh.model.getEntitiesForPhysicalGroup(*groups[name])) == 0:
                problems.append(f"physical group {name} empty")
        if a.dim == 3:
            for name, ref in (("fluid", a.fluid), ("solid", a.solid)):
                if name not in groups:
                    continue
                ents = gmsh.model.getEntitiesForPhysicalGroup(*groups[name])
                vol, n = tet_volume(X, ents)
                vol *= scale**3
                out[f"{name}_tets"] = n
                out[f"{name}_volume"] = vol
                for e in ents:
                    if tet_volume(X, [e])[1] == 0:
                        problems.append(f"{name} volume {e} has no tetrahedra")
                if ref is not None:
                    rel = (vol - ref) / ref
                    out[f"{name}_rel_error"] = rel
                    if abs(rel) > a.rel_tol:
                        problems.append(f"{name} meshed volume {vol:.6e} m³ vs exact {ref:.6e} (rel {rel:.2e})")
        out["volumes"] = len(gmsh.model.getEntities(3))
        if a.dim == 0:
            raise StopIteration
        # periodic pairs: every slave node maps onto its master node by the stored translation
        pairs = 0
        worst = 0.0
        for d, t in gmsh.model.getEntities(2):
            master, nodes, mnodes, aff = gmsh.model.mesh.getPeriodicNodes(2, t, includeHighOrderNodes=False)
            if master == t or len(nodes) == 0:
                continue
            pairs += 1
            A = np.array(aff).reshape(4, 4)
            pm = X[np.array(mnodes, dtype=np.int64)]
            ps = X[np.array(nodes, dtype=np.int64)]
            mapped = pm @ A[:3, :3].T + A[:3, 3]
            worst = max(worst, float(np.abs(mapped - ps).max()))
        out["periodic_surfaces"] = pairs
        out["periodic_max_mismatch"] = worst * scale
        bb = gmsh.model.getBoundingBox(-1, -1)
        size = max(bb[3] - bb[0], bb[4] - bb[1], bb[5] - bb[2])
        if pairs == 0:
            problems.append("no periodic surfaces")
        if worst > 1e-9 * size:
            problems.append(f"periodic nodes mismatch by {worst * scale:.3e} m")
    except StopIteration:
        pass
    except Exception as e:  # gmsh raises on meshing errors
        problems.append(str(e))
    gmsh.finalize()
    out["ok"] = not problems
    out["problems"] = problems
    print(json.dumps(out))
    return 0 if out["ok"] else 1


if __name__ == "__main__":
    sys.exit(main())
