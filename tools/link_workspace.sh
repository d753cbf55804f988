#!/usr/bin/env bash
# Make WS/src/alandr a "link farm" of this repository: one symlink per top-level entry, except the workspaces
# themselves (.ws*), .git and output/. A single symlink to the repository would put the workspace inside its own
# package and send `rosrun`'s `find -L` round a file-system loop.
set -euo pipefail
top="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
ws="${1:?usage: link_workspace.sh WORKSPACE_DIR}"
pkg="${ws}/src/alandr"
[ -L "${pkg}" ] && rm "${pkg}"
mkdir -p "${pkg}"
find "${pkg}" -maxdepth 1 -type l ! -exec test -e {} \; -delete    # entries removed from the repository
for entry in "${top}"/* "${top}"/.[!.]*; do
  name="$(basename "${entry}")"
  case "${name}" in .ws* | .git | output | .build) continue ;; esac
  [ -e "${entry}" ] || continue
  ln -sfn "$(realpath --relative-to="${pkg}" "${entry}")" "${pkg}/${name}"
done
