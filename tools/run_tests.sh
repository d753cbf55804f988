#!/usr/bin/env bash
# Run every test of every runner (gtest and rostest through catkin, pytest, lint) into one JUnit folder,
# then count them all. The last line is "N passed, N failed"; the exit status is non-zero on any failure.
set -o pipefail
top="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
ws="${top}/.ws"
results="${ws}/build/test_results/alandr"
# shellcheck disable=SC1091
source "${ws}/devel/setup.bash"
set -u
export ROS_HOSTNAME=127.0.0.1
# ROS tools with "#!/usr/bin/env python3" (hztest, ...) must find the ROS Python, not a pyenv one.
export PATH="/usr/bin:${PATH}"
rm -rf "${results}"
mkdir -p "${results}"

echo "== gtest and rostest (catkin_make run_tests, one at a time: full stacks share 2 cores)"
(cd "${ws}" && catkin_make run_tests -j1 -DPYTHON_EXECUTABLE=/usr/bin/python3) 2>&1 | tee "${ws}/run_tests.log" \
  | grep -E '^\[( +OK|  FAILED|  PASSED) |^\[ROSTEST\]|^\[Testcase|FAILURE|ERROR' || true

echo "== pytest"
(cd "${top}" && /usr/bin/python3 -m pytest -q -p no:cacheprovider test/python --junitxml="${results}/pytest.xml") \
  | tail -n 15

echo "== lint"
/usr/bin/python3 "${top}/tools/lint.py" --junit "${results}/lint.xml" | tail -n 20

echo "== summary"
/usr/bin/python3 "${top}/tools/count_results.py" "${results}"
