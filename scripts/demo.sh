#!/usr/bin/env bash
# Set up .venv (see setup_venv.sh), start feeder_model_node with the paper's BFV feeder as its own
# process, sweep its drive frequency through the 52 Hz resonance with feeder_model_demo and
# print, for each drive, the predicted bowl acceleration, floor forces, feed rate (parts/min, from
# prediction/feed_rate) and conveying regime (from /diagnostics), as the node publishes them; then
# stop the node with Ctrl-C (SIGINT).
#   scripts/demo.sh [CONFIG.yaml] [demo options, e.g. --start 45 --stop 55 --step 0.5 --amplitude 0]
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
venv=$("$root/scripts/setup_venv.sh")
config="$root/config/bfv.yaml"
if [ $# -gt 0 ] && [ "${1#--}" = "$1" ]; then config=$1; shift; fi
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
export ROS_DOMAIN_ID=${ROS_DOMAIN_ID:-42}
echo "== feeder_model_node --ros-args --params-file $config -r __ns:=/line1/feeder_a"
"$venv/bin/feeder_model_node" --ros-args --params-file "$config" -r __ns:=/line1/feeder_a &
node=$!
trap 'kill -INT $node 2>/dev/null || true' EXIT
echo "== offline, the same model: feeder-model predict $config --frequency 49"
"$venv/bin/feeder-model" predict "$config" --frequency 49
echo "== live: feeder_model_demo sweeping drive/frequency through resonance"
"$venv/bin/feeder_model_demo" --namespace /line1/feeder_a "$@"
kill -INT $node
wait $node && echo "== node stopped cleanly (exit 0)"
trap - EXIT
