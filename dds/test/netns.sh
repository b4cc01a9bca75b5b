#!/bin/sh
# Runs "$@" confined to loopback. As root (the CI runner) the command runs in
# a private network namespace that has only `lo` (up): nothing it starts can
# reach eth0 or any multicast group, whatever Cyclone is configured to do.
# Not root: plain execution (the loopback-only CYCLONEDDS_URI still applies).
set -eu
if [ "$(id -u)" = 0 ]; then
  exec unshare -n sh -c 'ip link set lo up && exec "$@"' netns "$@"
fi
exec "$@"
