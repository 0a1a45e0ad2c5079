#!/usr/bin/env bash
# Set up .venv (see setup_venv.sh) and run the whole test suite: core, CLI, analysis, the ROS 2
# node in-process and cross-process over DDS on loopback, and the colcon build/test of the
# package. Extra arguments go to pytest (e.g. -k node, --soak).
#   ./scripts/test.sh --quick   the developer's loop: -m "not slow and not ros and not browser" on two workers
#                               (no DDS, nothing over ~5 s; under a minute)
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
venv=$("$root/scripts/setup_venv.sh")
cd "$root"
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
# Compiled modules go to one cache in the venv, not beside the sources (a clean tree), and are
# reused: without it every process of the suite (the two workers, ~200 node and CLI
# processes) compiled every module it imported, the tests' collection 14 s of CPU per
# worker instead of 5.
unset PYTHONDONTWRITEBYTECODE
export PYTHONPYCACHEPREFIX="$venv/pycache"
# The node tests are part of the suite: a missing rclpy is a failure here, not a skip.
export FEEDER_MODEL_REQUIRE_ROS=${FEEDER_MODEL_REQUIRE_ROS:-1}
# The whole suite (no arguments) runs on two workers (pytest-xdist; the DDS tests one at a time
# on one of them, see tests/conftest.py). FEEDER_MODEL_TEST_WORKERS=N sets the workers, also
# with arguments (e.g. with --soak); 0 runs in one process.
quick=()
if [ "${1:-}" = "--quick" ]; then
  shift
  quick=(-m "not slow and not ros and not browser")
  [ -n "${FEEDER_MODEL_TEST_WORKERS:-}" ] || FEEDER_MODEL_TEST_WORKERS=2
fi
workers=${FEEDER_MODEL_TEST_WORKERS:-}
[ -n "$workers" ] || { [ $# -eq 0 ] && workers=2 || workers=0; }
parallel=()
[ "$workers" = 0 ] || parallel=(-n "$workers" --dist loadgroup)
exec "$venv/bin/python" -m pytest -p no:cacheprovider "${parallel[@]}" "${quick[@]}" "$@"
