"""Tet-mesh an STL surface with gmsh and compare the tetrahedra's volume with the surface's.

usage: python3 gmsh_stl_check.py FILE.stl
Prints: <signed tet volume> <tetrahedra> <shells>, in the file's units.

gmsh needs one closed shell per volume: the file is split into connected shells (trimesh);
each is meshed on its own (gmsh keeps the STL triangles as the boundary mesh and fills it
with tetrahedra), and counted with the sign of its enclosed volume (an inward-oriented
shell is a cavity of another one).
"""
import os
import sys
import tempfile

import gmsh
import numpy as np
import trimesh


def tet_volume():
    types, _, nodes = gmsh.model.mesh.getElements(3)
    tags, coords, _ = gmsh.model.mesh.getNodes()
    xyz = np.zeros((int(tags.max()) + 1, 3))
    xyz[tags.astype(np.int64)] = coords.reshape(-1, 3)
    vol, count = 0.0, 0
    for t, n in zip(types, nodes):
        if t != 4:  # linear tetrahedra only
            raise SystemExit(f"unexpected 3D element type {t}")
        q = xyz[n.astype(np.int64).reshape(-1, 4)]
        a, b, c = q[:, 1] - q[:, 0], q[:, 2] - q[:, 0], q[:, 3] - q[:, 0]
        vol += float(np.abs(np.einsum("ij,ij->i", a, np.cross(b, c))).sum()) / 6.0
        count += len(q)
    return vol, count


def main():
    mesh = trimesh.load(sys.argv[1], force="mesh")
    mesh.merge_vertices()
    shells = mesh.split(only_watertight=False)
    gmsh.initialize()
    gmsh.option.setNumber("General.Terminal", 0)
    gmsh.option.setNumber("Mesh.Algorithm3D", 1)
    total, tets = 0.0, 0
    with tempfile.TemporaryDirectory() as tmp:
        for k, shell in enumerate(shells):
            sign = 1.0 if shell.volume > 0 else -1.0
            if sign < 0:
                shell.invert()
            path = os.path.join(tmp, f"shell{k}.stl")
            shell.export(path)
            gmsh.clear()
            gmsh.merge(path)
            surfaces = [tag for _, tag in gmsh.model.getEntities(2)]
            loop = gmsh.model.geo.addSurfaceLoop(surfaces)
            gmsh.model.geo.addVolume([loop])
            gmsh.model.geo.synchronize()
            gmsh.model.mesh.generate(3)
            v, n = tet_volume()
            if n == 0:
                raise SystemExit(f"shell {k}: gmsh made no tetrahedra")
            total += sign * v
            tets += n
    gmsh.finalize()
    print(repr(total), tets, len(shells))


main()
