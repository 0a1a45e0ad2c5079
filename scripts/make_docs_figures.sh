#!/usr/bin/env bash
# Regenerate the analysis figures in docs/img/ (station_bfv.png: docs/station.md;
# assembly_losses.png: docs/assembly.md; view_page.png: docs/view_page.md;
# view_layout_lichtblick.png: docs/view.md) and the validation report docs/validation.md
# (the README's "Design and analysis toolkit" section shows them). Uses .venv (scripts/setup_venv.sh).
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$root"
fm() { "$root/.venv/bin/feeder-model" "$@"; }
mkdir -p docs/img
fm sweep bfv --start 1 --stop 200 --points 4000 --log --plot docs/img/sweep_bfv.png > /dev/null
fm tune bfv --band 45 55 --target-bowl-accel 12 --max-force 400 --plot docs/img/tune_bfv.png \
    > /dev/null
fm validate --out docs --figures docs/img > /dev/null
fm station station_example --duration 1800 --plot docs/img/station_bfv.png > /dev/null
fm assembly assembly_example --duration 28800 --plot docs/img/assembly_losses.png > /dev/null
"$root/.venv/bin/python" scripts/make_measurement_figure.py > /dev/null
# the line status page as the browser test sees it (docs/view_page.md; needs Debian's chromium)
FEEDER_MODEL_DOCS_SCREENSHOTS=1 "$root/.venv/bin/python" -m pytest -p no:cacheprovider -q \
    tests/test_view_page.py -k screenshot > /dev/null
# the generated Foxglove layout in Lichtblick (docs/view.md; builds the pinned web app once)
PYTHON="$root/.venv/bin/python" bash scripts/lichtblick_screenshot.sh docs/img/view_layout_lichtblick.png \
    > /dev/null
ls -l docs/img docs/validation.md
