#!/usr/bin/env bash
# Install every Debian package listed in tools/debian-packages.txt (Debian 12 and 13).
# Idempotent: installs only what is missing. Uses sudo only when not root.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
list="${here}/debian-packages.txt"
mapfile -t wanted < <(sed -e 's/#.*//' -e 's/[[:space:]]//g' "${list}" | grep -v '^$')
missing=()
for pkg in "${wanted[@]}"; do
  if ! dpkg-query -W -f='${Status}' "${pkg}" 2>/dev/null | grep -q 'install ok installed'; then
    missing+=("${pkg}")
  fi
done
if [ "${#missing[@]}" -eq 0 ]; then
  echo "deps: all ${#wanted[@]} Debian packages of ${list##*/} are installed"
  exit 0
fi
sudo=""
if [ "$(id -u)" -ne 0 ]; then sudo="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
echo "deps: Debian $(cat /etc/debian_version), installing ${#missing[@]} packages: ${missing[*]}"
${sudo} apt-get update -q
available=()
for pkg in "${missing[@]}"; do
  if apt-cache show "${pkg}" >/dev/null 2>&1; then
    available+=("${pkg}")
  else
    echo "deps: WARNING: ${pkg} (from ${list##*/}) is not in this Debian release's archive; skipping it" >&2
  fi
done
${sudo} apt-get install -y -q --no-install-recommends "${available[@]}"
