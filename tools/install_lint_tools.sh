#!/usr/bin/env bash
# Install the pinned lint tools (tools/lint-requirements.txt) into a venv, by default .ws/lint-venv.
# Pinned, not Debian's: Debian 12 ships clang-format 14 and flake8 5, Debian 13 clang-format 19 and flake8 7,
# and the two releases format and flag the same code differently. Idempotent; needs PyPI the first time.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
venv="${1:-${here}/../.ws/lint-venv}"
req="${here}/lint-requirements.txt"
stamp="${venv}/.requirements"
if [ -f "${stamp}" ] && cmp -s "${stamp}" "${req}"; then
  echo "deps: lint tools in ${venv} are current"
  exit 0
fi
rm -rf "${venv}"
/usr/bin/python3 -m venv "${venv}"
"${venv}/bin/pip" install -q --disable-pip-version-check -r "${req}"
cp "${req}" "${stamp}"
echo "deps: lint tools installed in ${venv}: $("${venv}/bin/clang-format" --version), flake8 $("${venv}/bin/flake8" --version | head -n 1)"
