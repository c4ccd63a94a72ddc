#!/usr/bin/env bash
# Runs a command in its own mount, network and PID namespaces (root only), so an integration
# test gets its own /tmp and /dev/shm (its own RouDi), its own loopback (DDS traffic cannot
# leave it, nor meet another test's), and nothing it starts outlives it: when the command
# exits, the kernel ends every process of the namespace and the private mounts vanish.
#   tests/isolate.sh <command> [args...]
set -euo pipefail

if [[ "${MYOFLOW_ISOLATED:-}" != 1 ]]; then
  if [[ $(id -u) != 0 ]]; then
    echo "isolate.sh: integration tests need root for private namespaces (unshare)" >&2
    exit 77
  fi
  exec unshare --mount --net --pid --fork --mount-proc --propagation private \
    env MYOFLOW_ISOLATED=1 "$0" "$@"
fi

ip link set lo up
ip route add 224.0.0.0/4 dev lo 2>/dev/null || true   # DDS discovery multicast, on loopback only
mount -t tmpfs -o size=4g tmpfs /dev/shm

# A private /tmp hides whatever the host has there, including our build or source tree when
# that tree lives under /tmp (CI clones anywhere): bind those folders back in.
cmd_dir="$(dirname "$(readlink -f "$1")")"  # resolved before /tmp is replaced
exec 3</tmp
mount -t tmpfs tmpfs /tmp
for path in "$PWD" "$cmd_dir" ${MYOFLOW_SOURCE_DIR:+"$MYOFLOW_SOURCE_DIR"}; do
  case "$path" in
    /tmp/*)
      top="${path#/tmp/}"; top="${top%%/*}"
      if [[ ! -d "/tmp/$top" ]]; then
        mkdir -p "/tmp/$top"
        mount --no-canonicalize --bind "/proc/self/fd/3/$top" "/tmp/$top"  # not resolved to a path under the new /tmp
      fi ;;
  esac
done
exec 3<&-
cd "$PWD"
exec "$@"
