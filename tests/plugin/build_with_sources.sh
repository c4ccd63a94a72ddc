#!/usr/bin/env bash
# Builds the example stage (examples/stage) with myoflow added by add_subdirectory, as a project
# that vendors myoflow's sources would; only the libraries the stage links are built.
#   build_with_sources.sh <source dir> <scratch dir>
set -euo pipefail
src=$1 scratch=$2
rm -rf "$scratch" && mkdir -p "$scratch"
cmake -S "$src/examples/stage" -B "$scratch" -DMYOFLOW_SOURCE="$src" > "$scratch/configure.log"
cmake --build "$scratch" -j2 --target myoflow-gain > "$scratch/build.log"
"$scratch/myoflow-gain" --describe | grep -q "^param	gain	1	0	-	-	real	"
echo "built $scratch/myoflow-gain with myoflow's sources added by add_subdirectory"
