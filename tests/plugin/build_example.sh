#!/usr/bin/env bash
# Installs this build into a scratch prefix and builds examples/plugin against the installed
# CMake package, as an out-of-tree plug-in author would.
#   build_example.sh <build dir> <source dir> <scratch dir>
set -euo pipefail
build=$1 src=$2 scratch=$3
rm -rf "$scratch" && mkdir -p "$scratch"
cmake --install "$build" --prefix "$scratch/prefix" > "$scratch/install.log"
cmake -S "$src/examples/plugin" -B "$scratch/build" -DCMAKE_PREFIX_PATH="$scratch/prefix" > "$scratch/configure.log"
cmake --build "$scratch/build" > "$scratch/build.log"
test -f "$scratch/build/libmyoflow_feature_mav_ratio.so"
echo "built $scratch/build/libmyoflow_feature_mav_ratio.so against $scratch/prefix"
