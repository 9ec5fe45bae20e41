#!/usr/bin/env bash
# The whole test suite: set-up, formatting, lints, every test of every crate.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
cargo fmt --all -- --check
cargo clippy --workspace --all-targets -- -D warnings
cargo test --workspace --release
# The C++ Manifold engine (feature manifold-ffi, off in the workspace run above): a build or
# test failure fails the run (set -e); setup.sh installed cmake, ninja-build and g++.
cargo test --release -p foamexport-stl --features manifold-ffi --test manifold_cpp
