#!/usr/bin/env bash
# Installs this build into a scratch prefix and builds, against the installed CMake package, as
# an out-of-tree author would: the example feature plug-in (examples/plugin, myoflow::plugin)
# and the example stage (examples/stage, myoflow::runtime). The stage is then put beside the
# installed tool, whose graph checker must know it, its typed parameters and its ports.
#   build_example.sh <build dir> <source dir> <scratch dir>
set -euo pipefail
build=$1 src=$2 scratch=$3
rm -rf "$scratch" && mkdir -p "$scratch"
prefix="$scratch/prefix"
cmake --install "$build" --prefix "$prefix" > "$scratch/install.log"
cmake -S "$src/examples/plugin" -B "$scratch/build" -DCMAKE_PREFIX_PATH="$prefix" > "$scratch/configure.log"
cmake --build "$scratch/build" > "$scratch/build.log"
test -f "$scratch/build/libmyoflow_feature_mav_ratio.so"
echo "built $scratch/build/libmyoflow_feature_mav_ratio.so against $prefix"

# The libraries of a sanitizer build are instrumented: a program that links them needs the same flags.
sanitize=()
if grep -q '^MYOFLOW_SANITIZE:BOOL=ON' "$build/CMakeCache.txt"; then
  sanitize=(-DCMAKE_CXX_FLAGS=-fsanitize=address,undefined -DCMAKE_EXE_LINKER_FLAGS=-fsanitize=address,undefined)
fi
cmake -S "$src/examples/stage" -B "$scratch/stage" -DCMAKE_PREFIX_PATH="$prefix" "${sanitize[@]}" > "$scratch/stage-configure.log"
cmake --build "$scratch/stage" -j2 > "$scratch/stage-build.log"
cp "$scratch/stage/myoflow-gain" "$prefix/bin/"
"$prefix/bin/myoflow" graph check "$src/examples/stage/gain.yaml"
bad="$scratch/gain-bad.yaml"
sed 's/gain: 0.5/gain: loud/' "$src/examples/stage/gain.yaml" > "$bad"
if "$prefix/bin/myoflow" graph check "$bad" 2> "$scratch/bad.txt"; then
  echo "graph check accepted gain: loud" >&2; exit 1
fi
grep -q "gain=loud is not a finite number" "$scratch/bad.txt"
echo "built myoflow-gain against $prefix; the installed myoflow checks a graph that uses it"
