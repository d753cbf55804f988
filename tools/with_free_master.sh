#!/usr/bin/env bash
# Run a command against a ROS master on a free port, so that it never collides with another master on this machine.
# roslaunch starts the master itself (its own --port); other commands get ROS_MASTER_URI pointed at a new roscore.
set -eo pipefail
port="$(/usr/bin/python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')"
export ROS_MASTER_URI="http://127.0.0.1:${port}"
export ROS_HOSTNAME=127.0.0.1
if [ "${1:-}" = "roslaunch" ]; then
  shift
  exec roslaunch -p "${port}" "$@"
fi
roscore -p "${port}" >/dev/null 2>&1 &
core=$!
trap 'kill ${core} 2>/dev/null; wait ${core} 2>/dev/null || true' EXIT
for _ in $(seq 100); do rostopic list >/dev/null 2>&1 && break; sleep 0.1; done
"$@"
