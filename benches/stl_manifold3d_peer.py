#!/usr/bin/env python3
"""Peer for the STL speed target (issue 5): C++ Manifold through its Python wheel
(`manifold3d`, multithreaded) doing the Boolean route on a foamexport sphere list.

fluid = (union of polyhedral spheres and the periodic images that reach the box) ∩ box,
solid = box − union, at `--segments` circular segments (default 32, the issue's figure),
both written as STL (`--ascii`: ASCII like foamexport's default; else binary). No checks.
Prints the stage times and the fluid volume error against the exact value given with
`--exact-fluid M3` (foamexport's report: porosity × box volume), and writes nothing else.

Whole-process A/B against foamexport in the same run (the figures docs/stl.md quotes):

    python3 benches/ab_time.py -n 8 --a 'foamexport -i r400.txt --format stl -o /tmp/ours -q' \
        --b 'python3 benches/stl_manifold3d_peer.py r400.txt --ascii -o /tmp/peer'

Needs `pip install manifold3d numpy`. Units: metres, as in the sphere list.
"""

import argparse
import itertools
import sys
import time

import numpy as np
import manifold3d as mf


def read_scene(path):
    """Box edges and spheres (x, y, z, r) of a foamexport sphere list (metres)."""
    box = None
    spheres = []
    with open(path) as f:
        for line in f:
            t = line.split()
            if not t:
                continue
            if t[0] == "#":
                if len(t) >= 5 and t[1] == "box":
                    box = [float(x) for x in t[2:5]]
                continue
            spheres.append([float(x) for x in t[:4]])
    if box is None:
        sys.exit(f"{path}: no '# box' line")
    return np.array(box), np.array(spheres)


def instances(box, spheres):
    """Spheres and their periodic images whose ball reaches the box."""
    out = []
    for x, y, z, r in spheres:
        for s in itertools.product((-1, 0, 1), repeat=3):
            c = np.array([x, y, z]) + np.array(s) * box
            d = np.maximum(np.maximum(-c, c - box), 0.0)
            if float(np.dot(d, d)) < r * r:
                out.append((c, r))
    return out


def write_stl(path, mesh, ascii_out):
    v = np.asarray(mesh.vert_properties, dtype=np.float64)[:, :3]
    t = np.asarray(mesh.tri_verts, dtype=np.int64)
    p = v[t]  # (n, 3, 3)
    n = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    ln = np.linalg.norm(n, axis=1)
    ln[ln == 0] = 1.0
    n /= ln[:, None]
    if ascii_out:
        rows = np.concatenate([n[:, None, :], p], axis=1).reshape(-1, 12)
        fmt = ("facet normal %.7e %.7e %.7e\nouter loop\nvertex %.16e %.16e %.16e\n"
               "vertex %.16e %.16e %.16e\nvertex %.16e %.16e %.16e\nendloop\nendfacet")
        with open(path, "w") as f:
            f.write("solid peer\n")
            np.savetxt(f, rows, fmt=fmt)
            f.write("endsolid peer\n")
    else:
        rec = np.zeros(len(t), dtype=[("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")])
        rec["n"] = n
        rec["v"] = p
        with open(path, "wb") as f:
            f.write(b"\0" * 80)
            f.write(np.uint32(len(t)).tobytes())
            rec.tofile(f)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scene")
    ap.add_argument("--segments", type=int, default=32)
    ap.add_argument("--ascii", action="store_true")
    ap.add_argument("-o", "--output", default="peer")
    ap.add_argument("--exact-fluid", type=float, default=None)
    a = ap.parse_args()
    t0 = time.perf_counter()
    box, spheres = read_scene(a.scene)
    inst = instances(box, spheres)
    balls = [mf.Manifold.sphere(r, a.segments).translate(tuple(c)) for c, r in inst]
    t1 = time.perf_counter()
    union = mf.Manifold.batch_boolean(balls, mf.OpType.Add)
    union.num_tri()  # force evaluation
    t2 = time.perf_counter()
    cube = mf.Manifold.cube(tuple(box))
    fluid = union ^ cube
    solid = cube - union
    fm, sm = fluid.to_mesh(), solid.to_mesh()
    t3 = time.perf_counter()
    write_stl(a.output + "_fluid.stl", fm, a.ascii)
    write_stl(a.output + "_solid.stl", sm, a.ascii)
    t4 = time.perf_counter()
    vf = fluid.volume()
    err = "" if a.exact_fluid is None else f" ({(vf - a.exact_fluid) / a.exact_fluid:+.3e} rel)"
    print(
        f"manifold3d {mf.__name__}: {len(inst)} spheres at {a.segments} segments; "
        f"spheres {t1 - t0:.3f} s, union {t2 - t1:.3f} s, box Booleans {t3 - t2:.3f} s, "
        f"write {t4 - t3:.3f} s; fluid {fluid.num_tri()} / solid {solid.num_tri()} triangles; "
        f"fluid volume {vf:.6e} m3{err}; fluid+solid {vf + solid.volume():.6e} vs box {np.prod(box):.6e}"
    )


if __name__ == "__main__":
    main()
