#!/usr/bin/env bash
# Run the benchmarks (bench/run_all.py) with the project's venv: figures printed and written to
# bench/results.json. Not tests: they time the core and the node against the baselines a user
# would otherwise use. Extra arguments go to run_all.py (--quick, --skip-ros, --out FILE).
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
venv=$("$root/scripts/setup_venv.sh")
cd "$root"
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
export PYTHONDONTWRITEBYTECODE=1
exec "$venv/bin/python" "$root/bench/run_all.py" "$@"
