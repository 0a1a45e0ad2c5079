#!/usr/bin/env bash
# Regenerate docs/img/tolerance_bfv.png, the histograms of docs/tolerances.md's worked example
# (100 000 BFV builds, seed 1). Uses .venv (scripts/setup_venv.sh).
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$root"
spec=$(mktemp --suffix=.yaml)
trap 'rm -f "$spec"' EXIT
cat > "$spec" <<'YAML'
parameters:
  spring_stiffness: {normal: {sigma_rel: 0.05}}
  bowl_mass: {uniform: {rel: 0.03}}
  parts_mass: {uniform: {rel: 0.2}}
  mount_stiffness_vertical: {lognormal: {sigma_rel: 0.15}}
  mount_stiffness_horizontal: {lognormal: {sigma_rel: 0.15}}
operating_point: {frequency_hz: 50.0, target_bowl_acceleration: 20.0, max_magnet_force: 400.0}
criteria:
  mode3_window_hz: [50.5, 54.0]
  min_bowl_acceleration: 20.0
  max_floor_force_n: 150.0
seed: 1
YAML
mkdir -p docs/img
"$root/.venv/bin/feeder-model" tolerance bfv --spec "$spec" --samples 100000 \
    --plot docs/img/tolerance_bfv.png
