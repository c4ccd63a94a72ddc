#!/usr/bin/env bash
# Installs what building, running and testing myoflow needs on Debian 12: Debian's packages, and
# the web monitor's two npm packages (uPlot, built into the page; puppeteer-core, for its browser
# test) at the versions their package-lock.json pins. Idempotent: installs nothing (and asks
# neither apt nor npm anything) when all is there.
set -euo pipefail

packages=(
  cmake g++ make pkg-config       # build
  cyclonedds-tools                # idlc, the IDL compiler (a build tool)
  cyclonedds-dev                  # Cyclone DDS 0.10 (C API, with iceoryx shared memory)
  iceoryx libiceoryx-binding-c-dev  # RouDi and the iceoryx 2.0 C binding
  libeigen3-dev libfftw3-dev      # numerics
  libfmt-dev libcli11-dev doctest-dev libyaml-cpp-dev
  libbenchmark-dev                # compute micro-benchmarks (bench/)
  zlib1g-dev                      # the bundled recording's compression (stages/ingest)
  clang libclang-rt-14-dev        # the libFuzzer targets of tests/fuzz (tests/fuzz/run.sh)
  iproute2 util-linux             # ip and unshare: the integration tests' private namespaces
  python3-numpy python3-scipy python3-pywt  # tests/oracle: LibEMG's features recomputed independently
  libcpp-httplib-dev              # the web monitor's HTTP server (pipeline/src/web_monitor.cpp)
  chromium fonts-liberation       # the web monitor's browser test (tests/browser)
)
command -v npm >/dev/null || packages+=(nodejs npm)  # a machine without Node.js: Debian's

# npm ci in each folder whose lock file changed since the last install there.
npm_installs() {
  local root
  root="$(cd "$(dirname "$0")/.." && pwd)"
  for dir in pipeline/web tests/browser; do
    if ! cmp -s "$root/$dir/package-lock.json" "$root/$dir/node_modules/.myoflow-installed" 2>/dev/null; then
      echo "install-deps: npm ci in $dir"
      (cd "$root/$dir" && npm ci --no-audit --no-fund --loglevel=error)
      cp "$root/$dir/package-lock.json" "$root/$dir/node_modules/.myoflow-installed"
    fi
  done
}

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [[ ${#missing[@]} -eq 0 ]]; then
  npm_installs
  echo "install-deps: everything is installed"
  exit 0
fi

sudo=""
if [[ $(id -u) != 0 ]]; then
  command -v sudo >/dev/null || { echo "install-deps: run as root (missing: ${missing[*]})" >&2; exit 1; }
  sudo=sudo
fi
echo "install-deps: installing ${missing[*]}"
$sudo apt-get update -q
DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -q --no-install-recommends "${missing[@]}"
npm_installs
