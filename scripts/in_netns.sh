#!/usr/bin/env bash
# Runs a command inside a private network namespace of its own: only `lo`, up, with the
# multicast route LCM's udpm needs. Nothing sent inside can leave it.
set -euo pipefail
if [ "$(id -u)" -eq 0 ]; then
  flags=(-n)
else
  flags=(-r -n)  # an unprivileged user namespace, where the kernel allows it
fi
exec unshare "${flags[@]}" bash -c 'ip link set lo up && ip route add 224.0.0.0/4 dev lo && exec "$@"' netns "$@"
