#!/usr/bin/env bash
# Installs what the test suite needs on a fresh machine (Debian, as root, non-interactive).
# Idempotent: anything already present is left alone. Later issues add the external
# consumers here (gmsh, OpenCASCADE wheel, admesh, OpenFOAM).
set -euo pipefail
need_apt=()
command -v cc >/dev/null 2>&1 || need_apt+=(build-essential)
# The C++ Manifold engine (feature manifold-ffi, `manifold-rs` builds it with cmake + ninja + g++).
command -v c++ >/dev/null 2>&1 || need_apt+=(g++)
command -v cmake >/dev/null 2>&1 || need_apt+=(cmake)
command -v ninja >/dev/null 2>&1 || need_apt+=(ninja-build)
if [ ${#need_apt[@]} -gt 0 ]; then
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -q
  apt-get install -y -q --no-install-recommends "${need_apt[@]}"
fi
command -v cargo >/dev/null 2>&1 || { echo "setup: cargo (rustup) is required" >&2; exit 1; }
# STEP exporter acceptance tests (plugins/step/tests/external.rs): OpenCASCADE and gmsh wheels.
python3 -c 'import OCP, gmsh' 2>/dev/null || pip install --quiet cadquery-ocp gmsh
# STL exporter acceptance tests (plugins/stl/tests/external.rs): admesh and trimesh.
command -v admesh >/dev/null 2>&1 || { export DEBIAN_FRONTEND=noninteractive; apt-get update -q && apt-get install -y -q admesh; }
python3 -c 'import trimesh' 2>/dev/null || pip install --quiet trimesh
python3 -c 'import numpy' 2>/dev/null || pip install --quiet numpy
# The C++ Manifold peer of the STL speed benchmark (benches/stl_manifold3d_peer.py, tested in
# plugins/stl/tests/peer_bench.rs): the manifold3d wheel, pinned.
[ "$(python3 -c 'import importlib.metadata as m; print(m.version("manifold3d"))' 2>/dev/null)" = "4.0.0" ] || pip install --quiet 'manifold3d==4.0.0'
# Sweep workflow tests (tests/sweep.rs, docs/sweeps.md): Snakemake, pinned (8.30.0 runs on CPython 3.11).
[ "$(snakemake --version 2>/dev/null)" = "8.30.0" ] || python3 -m pip install --quiet 'snakemake==8.30.0'
# OpenFOAM case exporter acceptance (tests/openfoam.rs, docs/openfoam.md): Debian's openfoam
# (v1912, binaries in /usr/bin, environment in /usr/share/openfoam/etc/bashrc).
command -v simpleFoam >/dev/null 2>&1 || [ -d /usr/lib/openfoam ] || { export DEBIAN_FRONTEND=noninteractive; apt-get update -q && apt-get install -y -q openfoam; }
